// The baseline file of `ppsim check` (TOML; format in docs/compare_check.md): read with cfg::Reader, so
// its errors read like the model config's, and written as plain text with a provenance header.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "analysis/check.hpp"
#include "core/config/reader.hpp"
#include "core/errors.hpp"

namespace ppsim::analysis {

namespace {

const std::vector<std::string> kToleranceKeys{"mean_z", "sigma_confidence", "abs_mean", "abs_std"};

// A key as TOML needs it: bare when it can be, else quoted.
std::string tomlKey(const std::string& name) {
  const bool bare = !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
  });
  if (bare) return name;
  std::string out = "\"";
  for (char c : name) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

// The shortest text that reads back as the same double.
std::string number(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, r.ptr);
  return s;
}

const char* tableOf(QuantityKind k) {
  switch (k) {
    case QuantityKind::KeyTime:
      return "keytimes";
    case QuantityKind::Phase:
      return "phases";
    case QuantityKind::Output:
      return "outputs";
  }
  return "?";
}

double confidence(const cfg::Reader& r, const std::string& key, double def) {
  const std::string expected = "a confidence between 0 and 1 (exclusive), e.g. 0.999";
  const double v = r.number(key, def, expected);
  if (!(v > 0.0 && v < 1.0)) r.fail(key, expected, cfg::num(v));
  return v;
}

// The tolerance keys of a table, over `base`; `given` collects those present.
Tolerance readTolerance(const cfg::Reader& r, const Tolerance& base, const std::string& unit, std::vector<std::string>* given) {
  Tolerance t;
  t.mean_z = r.positive("mean_z", base.mean_z, "standard errors");
  t.sigma_confidence = confidence(r, "sigma_confidence", base.sigma_confidence);
  t.abs_mean = r.nonNegative("abs_mean", base.abs_mean, unit);
  t.abs_std = r.nonNegative("abs_std", base.abs_std, unit);
  if (given)
    for (const std::string& k : kToleranceKeys)
      if (r.has(k)) given->push_back(k);
  return t;
}

}  // namespace

Baseline parseBaseline(const std::string& text, const std::string& path) {
  toml::table root;
  try {
    root = toml::parse(text, path);
  } catch (const toml::parse_error& e) {
    throw ConfigError(cfg::where(path, e.source()) + ": TOML syntax error: " + std::string(e.description()));
  }
  Baseline b;
  b.path = path;
  const cfg::Reader top(path, root, "", {"tolerance", "keytimes", "phases", "outputs"});
  if (const toml::table* t = top.table("tolerance", "a table [tolerance]")) {
    const cfg::Reader r(path, *t, "tolerance", kToleranceKeys);
    b.tolerance = readTolerance(r, Tolerance{}, "s", nullptr);
  }
  for (const QuantityKind kind : {QuantityKind::KeyTime, QuantityKind::Phase, QuantityKind::Output}) {
    const std::string group = tableOf(kind);
    const bool output = kind == QuantityKind::Output;
    const toml::table* g = top.table(group, "a table of quantities [" + group + ".<name>]");
    if (!g) continue;
    for (auto&& [k, node] : *g) {
      const std::string name(k.str());
      const std::string key_path = group + "." + tomlKey(name);
      if (!node.is_table())
        throw ConfigError(cfg::where(path, node.source()) + ": " + key_path + ": expected a table [" + key_path +
                          "] with n, mean, std, found " + cfg::describe(node));
      std::vector<std::string> allowed{"n", "mean", "std", "se_mean"};
      if (output) allowed.push_back("unit");
      allowed.insert(allowed.end(), kToleranceKeys.begin(), kToleranceKeys.end());
      const cfg::Reader r(path, *node.as_table(), key_path, allowed);
      BaselineEntry e;
      e.kind = kind;
      e.name = name;
      e.line = static_cast<int>(node.source().begin.line);
      e.unit = output ? r.string("unit", std::nullopt, "the output's unit (a string, as in the study's /outputs/units)") : "s";
      const std::string u = e.unit.empty() ? "1" : e.unit;
      const toml::node* n = r.node("n");
      if (!n) r.missing("n", "the number of runs (an integer >= 2)");
      if (!n->is_integer() || *n->value<std::int64_t>() < 2)
        r.fail("n", "the number of runs (an integer >= 2)", cfg::describe(*n));
      e.summary.n = static_cast<std::size_t>(*n->value<std::int64_t>());
      e.summary.mean = r.number("mean", std::nullopt, "a finite number [" + u + "]");
      e.summary.std = r.nonNegative("std", std::nullopt, u);
      e.summary.se_mean = r.nonNegative("se_mean", e.summary.std / std::sqrt(static_cast<double>(e.summary.n)), u);
      if (output) {
        // The [tolerance] defaults are in seconds: an output states its own.
        if (!r.has("abs_mean")) r.missing("abs_mean", "the engineering tolerance of the output's mean [" + u + "]");
        if (!r.has("abs_std")) r.missing("abs_std", "the engineering tolerance of the output's sigma [" + u + "]");
      }
      e.tolerance = readTolerance(r, b.tolerance, u, &e.overrides);
      b.entries.push_back(std::move(e));
    }
  }
  std::stable_sort(b.entries.begin(), b.entries.end(),
                   [](const BaselineEntry& x, const BaselineEntry& y) { return x.line < y.line; });
  return b;
}

Baseline readBaseline(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": expected a readable baseline file (TOML; write one with --write-baseline), found none");
  std::stringstream ss;
  ss << in.rdbuf();
  return parseBaseline(ss.str(), path);
}

std::string formatBaseline(const StudyView& study, const std::vector<std::string>& outputs, const Baseline* previous,
                           const std::string& made_by) {
  const Tolerance tol = previous ? previous->tolerance : Tolerance{};
  const StudyInfo& in = study.info;
  const auto orUnknown = [](const std::string& s) { return s.empty() ? std::string("(unknown)") : s; };
  std::ostringstream os;
  os << "# ppsim check baseline (docs/compare_check.md): the mean and sigma of every key time and phase duration of a\n"
     << "# study, and the tolerances a later study is held to.\n"
     << "# made by:     " << made_by << "\n"
     << "# study:       " << in.path << " (ppsim " << orUnknown(in.ppsim_version) << ", created " << orUnknown(in.created_utc)
     << ")\n"
     << "# config:      " << orUnknown(in.config_path) << "\n"
     << "# dispersions: " << orUnknown(in.dispersion_path) << "\n"
     << "# seed " << orUnknown(in.seed) << ", " << orUnknown(in.runs_text) << " runs, " << in.ok << " ok\n"
     << "# Rule: a mean (a sigma) regresses only when its change is statistically significant AND larger than\n"
     << "# abs_mean (abs_std). Edit [tolerance], or override any of its keys in a quantity's table.\n\n"
     << "[tolerance]\n"
     << "mean_z = " << number(tol.mean_z) << "    # a mean shift beyond mean_z * sqrt(se_base^2 + se_new^2) is significant\n"
     << "sigma_confidence = " << number(tol.sigma_confidence)
     << "    # two-sided: sigma_new/sigma_base outside the F(n_new-1, n_base-1) bounds is significant\n"
     << "abs_mean = " << number(tol.abs_mean) << "    # s: engineering tolerance of a mean (key times and phases)\n"
     << "abs_std = " << number(tol.abs_std) << "    # s: engineering tolerance of a sigma\n";
  const auto findPrevious = [&](QuantityKind kind, const std::string& name) -> const BaselineEntry* {
    if (!previous) return nullptr;
    for (const BaselineEntry& e : previous->entries)
      if (e.kind == kind && e.name == name) return &e;
    return nullptr;
  };
  const auto writeEntry = [&](const StudyQuantity& q, const BaselineEntry* prev, const std::string& output_note) {
    const SampleSummary s = summarizeSample(q.values);
    const std::string u = q.unit.empty() ? "1" : q.unit;
    os << "\n[" << tableOf(q.kind) << "." << tomlKey(q.name) << "]\n";
    if (q.kind == QuantityKind::Output) os << "unit = " << cfg::inQuotes(q.unit) << "\n";
    os << "n = " << s.n << "\n"
       << "mean = " << number(s.mean) << "    # " << u << "\n"
       << "std = " << number(s.std) << "\n"
       << "se_mean = " << number(s.se_mean) << "\n";
    if (prev) {
      for (const std::string& k : prev->overrides) {
        const Tolerance& t = prev->tolerance;
        const double v = k == "mean_z"             ? t.mean_z
                         : k == "sigma_confidence" ? t.sigma_confidence
                         : k == "abs_mean"         ? t.abs_mean
                                                   : t.abs_std;
        os << k << " = " << number(v) << "\n";
      }
    } else if (q.kind == QuantityKind::Output) {
      os << "abs_mean = " << number(0.01 * std::abs(s.mean)) << "    # " << u << output_note << "\n"
         << "abs_std = " << number(0.1 * s.std) << "\n";
    }
  };
  std::vector<std::string> skipped;
  for (const StudyQuantity& q : study.quantities) {
    if (q.kind == QuantityKind::Output) continue;
    if (summarizeSample(q.values).n < 2) {
      skipped.push_back(q.label() + " (" + std::to_string(q.values.size()) + " ok run(s) reached it)");
      continue;
    }
    writeEntry(q, findPrevious(q.kind, q.name), "");
  }
  // Outputs: those of the previous baseline, then those asked for.
  std::vector<std::string> names;
  if (previous)
    for (const BaselineEntry& e : previous->entries)
      if (e.kind == QuantityKind::Output) names.push_back(e.name);
  for (const std::string& o : outputs)
    if (std::find(names.begin(), names.end(), o) == names.end()) names.push_back(o);
  for (const std::string& o : names) {
    const StudyQuantity* q = study.find(QuantityKind::Output, o);
    if (!q || summarizeSample(q->values).n < 2) {
      if (std::find(outputs.begin(), outputs.end(), o) != outputs.end()) {
        std::vector<std::string> known;
        for (const StudyQuantity& x : study.quantities)
          if (x.kind == QuantityKind::Output) known.push_back(x.name);
        throw ConfigError("--output: expected an output of the study with at least 2 ok values" + cfg::didYouMean(o, known) +
                          ", found " + cfg::inQuotes(o));
      }
      skipped.push_back("output:" + o + " (of the previous baseline; not in the study)");
      continue;
    }
    writeEntry(*q, findPrevious(QuantityKind::Output, o), " (1 % of the mean and 10 % of sigma: set your engineering tolerance)");
  }
  if (!skipped.empty()) {
    os << "\n# Not in the baseline (fewer than 2 ok values in the study):\n";
    for (const std::string& s : skipped) os << "#   " << s << "\n";
  }
  return os.str();
}

void writeTextAtomically(const std::string& path, const std::string& text) {
  const std::string partial = path + ".partial";
  {
    std::ofstream out(partial, std::ios::binary | std::ios::trunc);
    out << text;
    out.flush();
    if (!out) {
      std::remove(partial.c_str());
      throw std::runtime_error("cannot write " + partial);
    }
  }
  if (std::rename(partial.c_str(), path.c_str()) != 0) {
    std::remove(partial.c_str());
    throw std::runtime_error("cannot rename " + partial + " to " + path);
  }
}

}  // namespace ppsim::analysis
