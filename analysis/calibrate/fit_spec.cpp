// The fit file (FIT.toml), the conditions CSV and the measurements of each drop (docs/calibrate.md).
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include "analysis/calibrate/calibrate.hpp"
#include "core/config/reader.hpp"
#include "core/config/units.hpp"
#include "core/errors.hpp"

namespace ppsim::calib {

using namespace cfg;

namespace {

const std::vector<std::string> kTopKeys{"parameter", "target", "solver"};
const std::vector<std::string> kParameterKeys{"path", "shared", "start", "min", "max", "scale", "unit"};
const std::vector<std::string> kTargetKeys{"event", "phase", "output", "sigma", "weight"};
const std::vector<std::string> kSolverKeys{"max_iterations",      "function_tolerance", "gradient_tolerance",
                                           "parameter_tolerance", "difference_step",    "identifiability_tolerance",
                                           "covariance"};

std::string readText(const std::string& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": expected a readable " + what + ", found none (cannot open it)");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void addParameters(const std::string& file, const toml::table& t, std::size_t k, const StudyDefinition& model, FitSpec& spec) {
  const Reader r(file, t, "parameter[" + std::to_string(k) + "]", kParameterKeys);
  const std::string pattern = r.string("path", std::nullopt, "a key path into the model config, e.g. \"contact[*].stiffness\"");
  std::vector<ResolvedKey> keys;
  try {
    keys = resolveKeyPath(model.config_root, pattern);
  } catch (const KeyPathError& e) {
    r.fail("path", e.expected, e.found);
  }
  // shared = true: one parameter that sets every key the path matches (the same fill constant of four mains).
  const bool shared = r.boolean("shared", false);
  if (shared) {
    for (const ResolvedKey& rk : keys)
      if (rk.value != keys[0].value || rk.generic != keys[0].generic)
        r.fail("shared", "keys of one kind with one value in the model (a shared parameter sets them all)",
               rk.name + " = " + num(rk.value) + " besides " + keys[0].name + " = " + num(keys[0].value));
    keys.resize(1);
  }
  for (const ResolvedKey& rk : keys) {
    FitParameter p;
    p.name = shared ? pattern : rk.name;
    p.pattern = pattern;
    p.steps = rk.steps;
    p.model_value = rk.value;
    if (shared) {
      for (const ResolvedKey& all : resolveKeyPath(model.config_root, pattern)) {
        p.key_names.push_back(all.name);
        p.key_steps.push_back(all.steps);
      }
    } else {
      p.key_names = {rk.name};
      p.key_steps = {rk.steps};
    }
    p.unit = r.has("unit") ? r.string("unit", std::nullopt, "a unit (string), e.g. \"N/m\"")
                           : findConfigUnit(rk.generic, rk.component, rk.vgc_type);
    if (p.unit.empty())
      r.fail("path", "a key whose unit ppsim knows, or a unit = \"...\" key in this [[parameter]]",
             inQuotes(rk.name) + " (key " + rk.generic + ")");
    for (const FitParameter& q : spec.parameters)
      for (const std::string& kn : q.key_names)
        if (std::find(p.key_names.begin(), p.key_names.end(), kn) != p.key_names.end())
          r.fail("path", "a parameter that no other [[parameter]] fits", inQuotes(kn) + ", fitted twice");
    const std::string anum = "a number [" + p.unit + "]";
    p.start = r.number("start", rk.value, anum);
    p.lower = r.number("min", -std::numeric_limits<double>::infinity(), anum);
    p.upper = r.number("max", std::numeric_limits<double>::infinity(), anum);
    if (!(p.upper > p.lower)) r.fail("max", "an upper bound above min = " + num(p.lower) + " [" + p.unit + "]", num(p.upper));
    if (p.start < p.lower || p.start > p.upper)
      r.fail(r.has("start") ? "start" : "path",
             "a start value inside [min, max] = [" + num(p.lower) + ", " + num(p.upper) + "] [" + p.unit + "]" +
                 (r.has("start") ? "" : " (the default start is the model's value)"),
             num(p.start));
    p.scale = r.has("scale") ? r.positive("scale", std::nullopt, p.unit) : (p.start != 0.0 ? std::abs(p.start) : 1.0);
    spec.parameters.push_back(std::move(p));
  }
}

// The targets a name (wildcards allowed) stands for among `names`.
std::vector<std::size_t> matching(const Reader& r, const std::string& key, const std::string& pattern,
                                  const std::vector<std::string>& names, const std::string& what) {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < names.size(); ++i)
    if (globMatch(pattern, names[i])) out.push_back(i);
  if (out.empty())
    r.fail(key, what + (names.empty() ? std::string(" (the model has none)") : " (" + join(names, ", ", false) + ")"),
           inQuotes(pattern) + didYouMean(pattern, names));
  return out;
}

void addTargets(const std::string& file, const toml::table& t, std::size_t k, const StudyDefinition& model, FitSpec& spec) {
  const Reader r(file, t, "target[" + std::to_string(k) + "]", kTargetKeys);
  int kinds = 0;
  for (const char* key : {"event", "phase", "output"}) kinds += r.has(key) ? 1 : 0;
  if (kinds != 1)
    r.failTable("exactly one of event, phase or output (the quantity measured)", std::to_string(kinds) + " of them");
  if (r.has("sigma") == r.has("weight"))
    r.failTable("exactly one of sigma (the measurement's standard deviation) or weight (1/σ²)",
                r.has("sigma") ? "both" : "neither");
  std::vector<std::string> names, units;
  TargetKind kind = TargetKind::KeyTime;
  std::string key = "event", what = "the name of an event of the model (a key time)";
  if (r.has("event")) {
    for (const Event& e : model.view.model.events) names.push_back(e.name), units.push_back("s");
  } else if (r.has("phase")) {
    kind = TargetKind::Phase, key = "phase", what = "the name of a [[phase]] of the model";
    for (const Phase& p : model.phases) names.push_back(p.name), units.push_back("s");
  } else {
    kind = TargetKind::Output, key = "output", what = "the name of a scalar output of a run (docs/output.md, /outputs)";
    names = model.output_names, units = model.output_units;
  }
  const std::string pattern = r.string(key, std::nullopt, what);
  for (std::size_t i : matching(r, key, pattern, names, what)) {
    FitTarget ft;
    ft.name = names[i];
    ft.kind = kind;
    ft.unit = units[i];
    ft.index = i;
    ft.sigma = r.has("sigma") ? r.positive("sigma", std::nullopt, ft.unit)
                              : 1.0 / std::sqrt(r.positive("weight", std::nullopt, "1/" + ft.unit + "²"));
    for (const FitTarget& q : spec.targets)
      if (q.name == ft.name && q.kind == kind)
        r.fail(key, "a quantity that no other [[target]] names", inQuotes(ft.name) + ", named twice");
    spec.targets.push_back(std::move(ft));
  }
}

void readSolver(const Reader& top, const std::string& file, SolverSettings& s) {
  const toml::table* t = top.table("solver", "a table [solver]");
  if (!t) return;
  const Reader r(file, *t, "solver", kSolverKeys);
  const double iters = r.number("max_iterations", s.max_iterations, "an integer >= 1");
  if (!(iters >= 1.0) || iters != std::floor(iters) || iters > 1e6)
    r.fail("max_iterations", "an integer in 1 … 1000000", num(iters));
  s.max_iterations = static_cast<int>(iters);
  s.function_tolerance = r.positive("function_tolerance", s.function_tolerance, "1, relative change of the cost");
  s.gradient_tolerance = r.positive("gradient_tolerance", s.gradient_tolerance, "1, relative to the start");
  s.parameter_tolerance = r.positive("parameter_tolerance", s.parameter_tolerance, "1, relative change of the parameters");
  if (r.has("difference_step")) {
    s.difference_step = r.positive("difference_step", std::nullopt, "1, relative to each parameter's scale");
    if (s.difference_step > 0.1) r.fail("difference_step", "a relative step of at most 0.1", num(s.difference_step));
  }
  s.identifiability_tolerance = r.positive("identifiability_tolerance", s.identifiability_tolerance, "1, a singular value ratio");
  if (s.identifiability_tolerance >= 1.0)
    r.fail("identifiability_tolerance", "a ratio below 1", num(s.identifiability_tolerance));
  s.covariance = r.choice("covariance", "scaled", {"scaled", "measurement"}) == "scaled" ? CovarianceRule::Scaled
                                                                                         : CovarianceRule::Measurement;
}

}  // namespace

StudyDefinition loadModelDefinitionString(const std::string& text, const std::string& name) {
  StudyDefinition def = parseStudyModel(text, name);
  def.spec.path = name;
  def.runs = 1;
  describeNominalRun(def);
  return def;
}

StudyDefinition loadModelDefinition(const std::string& path) {
  return loadModelDefinitionString(readText(path, "TOML model file"), path);
}

const std::vector<std::string>& fitKeys() {
  static const std::vector<std::string> keys = [] {
    std::vector<std::string> out;
    for (const auto& k : kParameterKeys) out.push_back("parameter." + k);
    for (const auto& k : kTargetKeys) out.push_back("target." + k);
    for (const auto& k : kSolverKeys) out.push_back("solver." + k);
    return out;
  }();
  return keys;
}

FitSpec loadFitString(const std::string& text, const std::string& name, const StudyDefinition& model) {
  toml::table root;
  try {
    root = toml::parse(text, name);
  } catch (const toml::parse_error& e) {
    throw ConfigError(where(name, e.source()) + ": TOML syntax error: " + std::string(e.description()));
  }
  FitSpec spec;
  spec.path = name;
  spec.text = text;
  const Reader top(name, root, "", kTopKeys);
  const auto ptables = top.tables("parameter");
  if (ptables.empty()) top.missing("parameter", "at least one [[parameter]] to fit");
  for (std::size_t k = 0; k < ptables.size(); ++k) addParameters(name, *ptables[k], k, model, spec);
  const auto ttables = top.tables("target");
  if (ttables.empty()) top.missing("target", "at least one [[target]] (a measured key time, phase or output)");
  for (std::size_t k = 0; k < ttables.size(); ++k) addTargets(name, *ttables[k], k, model, spec);
  readSolver(top, name, spec.solver);
  return spec;
}

FitSpec loadFitFile(const std::string& path, const StudyDefinition& model) {
  return loadFitString(readText(path, "TOML fit file"), path, model);
}

Conditions parseConditionsCsv(const std::string& text, const std::string& path, const toml::table& model_root) {
  Conditions c;
  c.path = path;
  std::istringstream in(text);
  std::string line;
  int lineno = 0;
  bool header = false;
  std::map<std::pair<std::string, std::string>, int> seen;
  struct Row {
    std::string drop;
    std::size_t name;
    double value;
  };
  std::vector<Row> rows;
  const auto fail = [&](int col, const std::string& what, const std::string& expected, const std::string& found) {
    throw ConfigError(path + ":" + std::to_string(lineno) + ":" + std::to_string(col) + ": " + what + ": expected " + expected +
                      ", found " + found);
  };
  const std::vector<std::string> columns{"drop_id", "path", "value"};
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::size_t b = line.find_first_not_of(" \t");
    if (b == std::string::npos || line[b] == '#') continue;
    const std::vector<analysis::CsvField> f = analysis::splitCsvLine(line);
    if (!header) {
      if (f.size() != 3 || f[0].text != "drop_id" || f[1].text != "path" || f[2].text != "value")
        fail(1, "header", "the columns drop_id,path,value", inQuotes(line));
      header = true;
      continue;
    }
    if (f.size() != 3) fail(1, "row", "3 comma-separated fields (drop_id, path, value)", std::to_string(f.size()));
    if (f[0].text.empty()) fail(f[0].column, "drop_id", "a drop name", "an empty field");
    char* end = nullptr;
    const double v = std::strtod(f[2].text.c_str(), &end);
    if (f[2].text.empty() || end != f[2].text.c_str() + f[2].text.size() || !std::isfinite(v))
      fail(f[2].column, "value", "a finite number (SI units, as the model config)", inQuotes(f[2].text));
    std::vector<ResolvedKey> keys;
    try {
      keys = resolveKeyPath(model_root, f[1].text);
    } catch (const KeyPathError& e) {
      fail(f[1].column, "path " + inQuotes(f[1].text), e.expected, e.found);
    }
    if (std::find(c.drops.begin(), c.drops.end(), f[0].text) == c.drops.end()) {
      c.drops.push_back(f[0].text);
      c.lines.push_back(lineno);
    }
    for (const ResolvedKey& rk : keys) {
      const auto [it, fresh] = seen.emplace(std::make_pair(f[0].text, rk.name), lineno);
      if (!fresh)
        fail(f[1].column, f[0].text + "," + rk.name, "one value per (drop, parameter)",
             "a second one (the first on line " + std::to_string(it->second) + ")");
      auto at = std::find(c.names.begin(), c.names.end(), rk.name);
      if (at == c.names.end()) {
        c.names.push_back(rk.name);
        c.steps.push_back(rk.steps);
        c.model_values.push_back(rk.value);
        at = c.names.end() - 1;
      }
      rows.push_back({f[0].text, static_cast<std::size_t>(at - c.names.begin()), v});
    }
  }
  if (!header)
    throw ConfigError(path + ":" + std::to_string(std::max(lineno, 1)) + ":1: header: expected drop_id,path,value, found none");
  c.values.assign(c.drops.size(), c.model_values);
  for (const Row& r : rows) {
    const auto d = static_cast<std::size_t>(std::find(c.drops.begin(), c.drops.end(), r.drop) - c.drops.begin());
    c.values[d][r.name] = r.value;
  }
  return c;
}

Conditions readConditionsCsv(const std::string& path, const toml::table& model_root) {
  return parseConditionsCsv(readText(path, "conditions CSV file"), path, model_root);
}

std::vector<DropData> measurements(const analysis::TestData& tests, const FitSpec& spec, const std::vector<Phase>& phases,
                                   const Conditions& conditions) {
  for (std::size_t d = 0; d < conditions.drops.size(); ++d)
    if (std::find(tests.drops.begin(), tests.drops.end(), conditions.drops[d]) == tests.drops.end())
      throw ConfigError(conditions.path + ":" + std::to_string(conditions.lines[d]) + ":1: drop_id: expected a drop of " +
                        tests.path + " (" + join(tests.drops, ", ", false) + "), found " + inQuotes(conditions.drops[d]));
  std::vector<DropData> out;
  for (const std::string& id : tests.drops) {
    DropData dd;
    dd.id = id;
    std::vector<std::string> names;
    std::vector<double> times;
    int first_line = 0;
    for (const analysis::TestValue& v : tests.values)
      if (v.drop_id == id) {
        names.push_back(v.event);
        times.push_back(v.time);
        if (first_line == 0) first_line = v.line;
      }
    for (const FitTarget& t : spec.targets) {
      double m = std::numeric_limits<double>::quiet_NaN();
      if (t.kind == TargetKind::Phase) {
        m = phaseDuration(phases[t.index], names, times.data());
      } else {
        for (std::size_t k = 0; k < names.size(); ++k)
          if (names[k] == t.name) m = times[k];
      }
      if (!std::isfinite(m))
        throw ConfigError(tests.path + ":" + std::to_string(first_line) + ":1: drop " + inQuotes(id) +
                          ": expected a value for the target " + inQuotes(t.name) +
                          (t.kind == TargetKind::Phase ? " (the times of the events its [[phase]] names)"
                                                       : " (a row " + id + "," + t.name + ",…)") +
                          ", found none");
      dd.measured.push_back(m);
    }
    dd.conditions = conditions.model_values;
    for (std::size_t d = 0; d < conditions.drops.size(); ++d)
      if (conditions.drops[d] == id) dd.conditions = conditions.values[d];
    out.push_back(std::move(dd));
  }
  return out;
}

}  // namespace ppsim::calib
