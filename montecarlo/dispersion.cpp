#include "montecarlo/dispersion.hpp"

#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <numeric>
#include <sstream>

#include "core/config/reader.hpp"
#include "core/config/units.hpp"
#include "core/errors.hpp"

namespace ppsim {

using namespace cfg;

namespace {

// [[requirement]] tables are read by analysis/requirements.cpp (the dispersion loader leaves them alone).
const std::vector<std::string> kTopKeys{"sampling", "dispersion", "correlation", "requirement"};
const std::vector<std::string> kSamplingKeys{"method", "nominal_run"};
const std::vector<std::string> kCommonKeys{"path", "distribution", "relative", "unit"};
const std::vector<std::string> kCorrelationKeys{"parameters", "matrix"};
const std::vector<std::string> kMethods{"random", "lhs", "sobol", "saltelli"};

// The keys of each distribution, besides kCommonKeys; docs/dispersions.md lists them in this order.
const std::vector<std::pair<std::string, std::vector<std::string>>>& distributionKeys() {
  static const std::vector<std::pair<std::string, std::vector<std::string>>> d{
      {"constant", {"value"}},
      {"normal", {"mean", "sigma"}},
      {"truncated_normal", {"mean", "sigma", "min", "max", "min_sigma", "max_sigma"}},
      {"uniform", {"min", "max"}},
      {"lognormal", {"mean", "sigma"}},
      {"triangular", {"min", "mode", "max"}},
      {"discrete", {"values", "weights"}},
      {"bernoulli", {"p"}},
      {"categorical", {"choices"}},
  };
  return d;
}

std::vector<std::string> allDispersionKeys() {
  std::vector<std::string> all = kCommonKeys;
  for (const auto& [name, keys] : distributionKeys())
    for (const auto& k : keys)
      if (std::find(all.begin(), all.end(), k) == all.end()) all.push_back(k);
  return all;
}

std::string numbers(const Eigen::VectorXd& v) {
  std::string s;
  for (int i = 0; i < v.size(); ++i) s += (i ? ", " : "") + num(v[i]);
  return s;
}

// The truncated_normal of a [[dispersion]]: the bounds absolute (min, max) or in standard deviations from
// the mean (min_sigma, max_sigma), at least one of them, holding some probability.
TruncatedNormal makeTruncatedNormal(const Reader& r, double center, const std::string& unit, const std::string& anum) {
  const double inf = std::numeric_limits<double>::infinity();
  TruncatedNormal d;
  d.mu = r.number("mean", center, anum);
  d.sigma = r.nonNegative("sigma", std::nullopt, unit);
  auto bound = [&](const char* abs, const char* rel, double none) {
    if (r.has(abs) && r.has(rel)) r.fail(rel, std::string("either ") + abs + " or " + rel + ", not both", "both");
    if (r.has(abs)) return r.number(abs, std::nullopt, anum);
    if (r.has(rel)) return d.mu + d.sigma * r.number(rel, std::nullopt, "a number [standard deviations from the mean]");
    return none;
  };
  d.lo = bound("min", "min_sigma", -inf);
  d.hi = bound("max", "max_sigma", inf);
  if (std::isinf(d.lo) && std::isinf(d.hi))
    r.failTable("at least one bound (min, max, min_sigma or max_sigma) on a truncated_normal", "none");
  if (!(d.hi > d.lo)) {
    const char* key = r.has("max") ? "max" : "max_sigma";
    r.fail(key, "an upper bound above the lower bound " + num(d.lo) + " [" + unit + "]", num(d.hi));
  }
  const double a = (d.lo - d.mu) / d.sigma, b = (d.hi - d.mu) / d.sigma;
  const double mass = a > 0.0 ? normalCdf(-a) - normalCdf(-b) : normalCdf(b) - normalCdf(a);
  if (d.sigma > 0.0 && !(mass > 1e-300))
    r.failTable("bounds that hold some probability of the normal distribution",
                "[" + num(d.lo) + ", " + num(d.hi) + "], beyond 37 standard deviations from the mean");
  if (d.sigma == 0.0 && (d.mu < d.lo || d.mu > d.hi))
    r.fail("sigma", "sigma > 0, or a mean inside the bounds", "sigma = 0 with the mean " + num(d.mu) + " outside them");
  return d;
}

Triangular makeTriangular(const Reader& r, double center, const std::string& unit, const std::string& anum) {
  Triangular d;
  d.lo = r.number("min", std::nullopt, anum);
  d.hi = r.number("max", std::nullopt, anum);
  if (!(d.hi > d.lo)) r.fail("max", "a number above min = " + num(d.lo) + " [" + unit + "]", num(d.hi));
  d.mode = r.number("mode", center, anum);
  if (d.mode < d.lo || d.mode > d.hi)
    r.fail("mode",
           "a mode between min = " + num(d.lo) + " and max = " + num(d.hi) + " [" + unit + "]" +
               (r.has("mode") ? "" : " (the default is the nominal)"),
           num(d.mode));
  return d;
}

// A non-empty array of finite numbers at `key`.
std::vector<double> readNumberList(const Reader& r, const char* key, const std::string& expected) {
  std::vector<double> out;
  const toml::node* n = r.node(key);
  const toml::array* a = n ? n->as_array() : nullptr;
  if (!n) r.missing(key, expected);
  if (!a || a->empty()) r.fail(key, expected, describe(*n));
  for (std::size_t i = 0; i < a->size(); ++i) {
    const toml::node& e = *a->get(i);
    if (!e.is_number() || !std::isfinite(*e.value<double>()))
      r.failAt(e.source(), r.full(key) + "[" + std::to_string(i) + "]", "a finite number", describe(e));
    out.push_back(*e.value<double>());
  }
  return out;
}

// The discrete distribution: values, and weights (one per value, >= 0, a positive sum; equal if not given).
Discrete makeDiscrete(const Reader& r, const std::string& unit) {
  Discrete d;
  d.values = readNumberList(r, "values", "a non-empty array of numbers [" + unit + "]");
  if (!r.has("weights")) {
    d.weights.assign(d.values.size(), 1.0);
    return d;
  }
  d.weights = readNumberList(r, "weights", "a non-empty array of weights >= 0");
  if (d.weights.size() != d.values.size())
    r.fail("weights", "one weight per value (" + std::to_string(d.values.size()) + ")",
           "an array of " + std::to_string(d.weights.size()) + " element(s)");
  double total = 0.0;
  for (std::size_t i = 0; i < d.weights.size(); ++i) {
    if (d.weights[i] < 0.0)
      r.failAt(r.elementRegion("weights", i), r.full("weights") + "[" + std::to_string(i) + "]", "a weight >= 0",
               num(d.weights[i]));
    total += d.weights[i];
  }
  if (!(total > 0.0)) r.fail("weights", "weights with a positive sum", "all zero");
  return d;
}

// The categorical distribution: choices = { label = weight, … }, weights >= 0 with a positive sum, in the
// order the file writes them (toml++ keeps a table's keys sorted, so the order is that of their positions).
Categorical makeCategorical(const Reader& r) {
  const std::string expected = "an inline table of choices and their weights, e.g. { none = 0.95, no_inflation = 0.05 }";
  const toml::node* n = r.node("choices");
  if (!n) r.missing("choices", expected);
  const toml::table* t = n->as_table();
  if (!t || t->empty()) r.fail("choices", expected, describe(*n));
  struct Entry {
    std::string label;
    double weight;
    toml::source_position at;
  };
  std::vector<Entry> entries;
  for (auto&& [key, value] : *t) {
    const std::string at = r.full("choices") + "." + std::string(key.str());
    if (!value.is_number() || !std::isfinite(*value.value<double>()) || *value.value<double>() < 0.0)
      r.failAt(value.source(), at, "a weight >= 0", describe(value));
    entries.push_back({std::string(key.str()), *value.value<double>(), key.source().begin});
  }
  std::sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) {
    return a.at.line != b.at.line ? a.at.line < b.at.line : a.at.column < b.at.column;
  });
  Categorical c;
  for (const Entry& e : entries) {
    c.labels.push_back(e.label);
    c.weights.push_back(e.weight);
  }
  if (!(std::accumulate(c.weights.begin(), c.weights.end(), 0.0) > 0.0))
    r.fail("choices", "weights with a positive sum", "all zero");
  return c;
}

// `center`: the default mean/mode (the nominal for an absolute dispersion, 1 for a relative one).
Distribution makeDistribution(const Reader& r, const std::string& kind, double center, const std::string& unit) {
  const std::string anum = "a number [" + unit + "]";
  if (kind == "constant") return Constant{r.number("value", std::nullopt, anum)};
  if (kind == "normal") return Normal{r.number("mean", center, anum), r.nonNegative("sigma", std::nullopt, unit)};
  if (kind == "truncated_normal") return makeTruncatedNormal(r, center, unit, anum);
  if (kind == "uniform") {
    const double lo = r.number("min", std::nullopt, anum);
    const double hi = r.number("max", std::nullopt, anum);
    if (!(hi > lo)) r.fail("max", "a number above min = " + num(lo) + " [" + unit + "]", num(hi));
    return Uniform{lo, hi};
  }
  if (kind == "lognormal") {
    if (!r.has("mean") && !(center > 0.0))
      r.missing("mean", "a positive mean [" + unit + "] (its default, the nominal " + num(center) + ", is not positive)");
    const double m = r.positive("mean", center, unit);
    return LogNormal::fromMeanStd(m, r.nonNegative("sigma", std::nullopt, unit));
  }
  if (kind == "triangular") return makeTriangular(r, center, unit, anum);
  if (kind == "bernoulli") {
    const double p = r.number("p", std::nullopt, "a probability in [0, 1]");
    if (!(p >= 0.0 && p <= 1.0)) r.fail("p", "a probability in [0, 1]", num(p));
    return Bernoulli{p};
  }
  if (kind == "categorical") return makeCategorical(r);
  return makeDiscrete(r, unit);
}

// A choice (bernoulli, categorical) fits any key, the other distributions only numbers; relative only
// multiplies a number (checked before the distribution's own keys are read).
void checkKindFits(const Reader& r, const std::string& dist, const DispersedParameter& p) {
  const bool choice = dist == "bernoulli" || dist == "categorical";
  const std::string what = std::string("the ") + keyKindName(p.kind) + " key " + p.name;
  if (p.kind == KeyKind::String && dist != "categorical")
    r.fail("distribution", "\"categorical\" for " + what + " (a string takes one of its choices)", inQuotes(dist));
  if (p.kind == KeyKind::Boolean && !choice)
    r.fail("distribution", "\"bernoulli\" or \"categorical\" for " + what, inQuotes(dist));
  if (p.relative && (p.kind != KeyKind::Number || dist == "categorical"))
    r.fail("relative", "relative = false for a " + dist + " of " + what + " (its choices are the values)", "true");
}

// A categorical's labels are values of the key's kind: "true"/"false" for a boolean, numbers for a number.
void checkChoiceLabels(const Reader& r, const DispersedParameter& p) {
  const std::string what = std::string("the ") + keyKindName(p.kind) + " key " + p.name;
  const auto* c = std::get_if<Categorical>(&p.distribution);
  if (!c) return;
  for (const std::string& label : c->labels) {
    char* end = nullptr;
    const double v = std::strtod(label.c_str(), &end);
    const bool number = !label.empty() && end == label.c_str() + label.size() && std::isfinite(v);
    if (p.kind == KeyKind::Boolean && label != "true" && label != "false")
      r.fail("choices", "the choices true and false for " + what, inQuotes(label));
    if (p.kind == KeyKind::Number && !number)
      r.fail("choices", "numbers as the choices of " + what + " (\"2.5\" = 0.3; or use \"discrete\")", inQuotes(label));
  }
}

}  // namespace

const std::vector<std::string>& dispersionKeys() {
  static const std::vector<std::string> keys = [] {
    std::vector<std::string> out;
    for (const auto& k : kSamplingKeys) out.push_back("sampling." + k);
    for (const auto& k : allDispersionKeys()) out.push_back("dispersion." + k);
    for (const auto& k : kCorrelationKeys) out.push_back("correlation." + k);
    return out;
  }();
  return keys;
}

std::vector<std::string> DispersionSpec::names() const {
  std::vector<std::string> out;
  for (const auto& p : parameters) out.push_back(p.name);
  return out;
}

std::vector<std::string> DispersionSpec::units() const {
  std::vector<std::string> out;
  for (const auto& p : parameters) out.push_back(p.unit);
  return out;
}

std::vector<double> DispersionSpec::values(std::vector<double> u) const {
  // Φ(z) of |z| > 8.3 rounds to 1: keep u inside (0, 1) so that every marginal stays finite.
  constexpr double kLo = 0x1.0p-60, kHi = 1.0 - 0x1.0p-53;
  for (const CorrelationGroup& g : groups) {
    const auto n = static_cast<Eigen::Index>(g.columns.size());
    Eigen::VectorXd z(n);
    for (Eigen::Index k = 0; k < n; ++k) z[k] = normalQuantile(u[g.columns[static_cast<std::size_t>(k)]]);
    const Eigen::VectorXd zc = g.factor * z;
    for (Eigen::Index k = 0; k < n; ++k) u[g.columns[static_cast<std::size_t>(k)]] = std::clamp(normalCdf(zc[k]), kLo, kHi);
  }
  std::vector<double> out(parameters.size());
  for (std::size_t j = 0; j < parameters.size(); ++j) out[j] = parameters[j].valueAt(u[j]);
  return out;
}

std::vector<double> DispersionSpec::nominalValues() const {
  std::vector<double> out;
  for (const auto& p : parameters) out.push_back(p.nominalValue());
  return out;
}

void DispersionSpec::apply(toml::table& root, const std::vector<double>& values) const {
  for (std::size_t j = 0; j < parameters.size(); ++j) parameters[j].apply(root, values[j]);
}

void DispersedParameter::apply(toml::table& root, double value) const {
  if (const auto* c = std::get_if<Categorical>(&distribution)) {
    const std::string& label = c->labels[static_cast<std::size_t>(value)];
    if (kind == KeyKind::String) return setKeyValue(root, steps, label);
    if (kind == KeyKind::Boolean) return setKeyValue(root, steps, label == "true");
    return setKeyValue(root, steps, std::strtod(label.c_str(), nullptr));  // a number: checkKindFits
  }
  if (kind == KeyKind::Boolean) return setKeyValue(root, steps, value != 0.0);
  setKeyValue(root, steps, value);
}

std::vector<std::string> DispersedParameter::labels() const {
  if (const auto* c = std::get_if<Categorical>(&distribution)) return c->labels;
  if (kind == KeyKind::Boolean) return {"false", "true"};
  if (std::holds_alternative<Bernoulli>(distribution)) return {"0", "1"};  // of X, on a number key
  return {};
}

std::string DispersedParameter::labelOf(double value) const {
  const std::vector<std::string> l = labels();
  const auto k = static_cast<std::size_t>(value);
  return value >= 0.0 && k < l.size() ? l[k] : "";
}

namespace {

toml::table parseDispersionToml(const std::string& text, const std::string& name) {
  try {
    return toml::parse(text, name);
  } catch (const toml::parse_error& e) {
    throw ConfigError(where(name, e.source()) + ": TOML syntax error: " + std::string(e.description()));
  }
}

void readSampling(const Reader& top, const std::string& file, DispersionSpec& spec) {
  const toml::table* t = top.table("sampling", "a table [sampling]");
  if (!t) return;
  const Reader r(file, *t, "sampling", kSamplingKeys);
  const std::string m = r.choice("method", "random", kMethods);
  spec.method = m == "lhs"        ? SamplingMethod::LatinHypercube
                : m == "sobol"    ? SamplingMethod::Sobol
                : m == "saltelli" ? SamplingMethod::Saltelli
                                  : SamplingMethod::Random;
  spec.nominal_run = r.boolean("nominal_run", true);
}

// The keys a [[dispersion]] of this distribution may have.
std::vector<std::string> allowedKeys(const std::string& kind) {
  std::vector<std::string> allowed = kCommonKeys;
  for (const auto& [kn, keys] : distributionKeys())
    if (kn == kind) allowed.insert(allowed.end(), keys.begin(), keys.end());
  return allowed;
}

// The parameter of dispersion[k] at one key its path resolved to (its distribution not yet made).
DispersedParameter makeParameter(const Reader& r, std::size_t k, const ResolvedKey& rk, const std::string& pattern, bool relative,
                                 const std::string& given_unit) {
  DispersedParameter p;
  p.name = rk.name;
  p.pattern = pattern;
  p.steps = rk.steps;
  p.kind = rk.kind;
  p.config_value = rk.value;
  p.relative = relative;
  p.source = k;
  p.unit = given_unit.empty() ? findConfigUnit(rk.generic, rk.component, rk.vgc_type) : given_unit;
  if (p.unit.empty() && rk.kind != KeyKind::Number) p.unit = "1";  // a boolean's 0/1, a string's choice index
  if (p.unit.empty())
    r.fail("path", "a key whose unit ppsim knows, or a unit = \"...\" key in this [[dispersion]]",
           inQuotes(rk.name) + " (key " + rk.generic + ")");
  return p;
}

// dispersion[k]: one parameter per key its path resolves to, appended to spec; column_of maps the names
// set so far to their columns.
void addDispersion(const std::string& file, const toml::table& table, std::size_t k, const toml::table& model_root,
                   DispersionSpec& spec, std::map<std::string, std::size_t>& column_of) {
  std::vector<std::string> kinds;
  for (const auto& [kn, keys] : distributionKeys()) kinds.push_back(kn);
  const std::string path = "dispersion[" + std::to_string(k) + "]";
  const Reader any(file, table, path, allDispersionKeys());
  const std::string kind = any.choice("distribution", std::nullopt, kinds);
  const Reader r(file, table, path, allowedKeys(kind));
  const std::string pattern = r.string("path", std::nullopt, "a key path into the model config, e.g. \"body[payload].mass\"");
  std::vector<ResolvedKey> keys;
  try {
    keys = resolveKeyPath(model_root, pattern);
  } catch (const KeyPathError& e) {
    r.fail("path", e.expected, e.found);
  }
  const bool relative = r.boolean("relative", false);
  std::string given_unit;
  if (r.has("unit")) {
    given_unit = r.string("unit", std::nullopt, "a unit (string), e.g. \"kg\"");
    if (given_unit.empty()) r.fail("unit", "a non-empty unit (\"1\" for a pure number)", "an empty string");
  }
  for (const ResolvedKey& rk : keys) {
    DispersedParameter p = makeParameter(r, k, rk, pattern, relative, given_unit);
    if (auto it = column_of.find(p.name); it != column_of.end())
      r.fail("path", "a parameter that no other [[dispersion]] sets",
             inQuotes(p.name) + ", already set by dispersion[" + std::to_string(spec.parameters[it->second].source) + "]");
    if (relative && p.kind == KeyKind::Number && p.config_value == 0.0)
      r.fail("relative", "a parameter with a nonzero nominal value for relative = true (the sample multiplies it)",
             p.name + " = 0 in the model config");
    const std::string unit = relative ? "1, a multiple of the nominal " + num(p.config_value) + " " + p.unit : p.unit;
    checkKindFits(r, kind, p);
    p.distribution = makeDistribution(r, kind, relative ? 1.0 : p.config_value, unit);
    checkChoiceLabels(r, p);
    column_of[p.name] = spec.parameters.size();
    spec.parameters.push_back(std::move(p));
  }
}

// The columns correlation[k] lists (names with wildcards), each marked as in group k.
std::vector<std::size_t> correlatedColumns(const Reader& r, std::size_t k, DispersionSpec& spec) {
  std::vector<std::size_t> columns;
  const toml::node* pn = r.node("parameters");
  if (!pn) r.missing("parameters", "an array of dispersed parameter names (wildcards allowed)");
  const toml::array* pa = pn->as_array();
  if (!pa || pa->empty()) r.fail("parameters", "an array of dispersed parameter names (wildcards allowed)", describe(*pn));
  const std::vector<std::string> names = spec.names();
  for (std::size_t i = 0; i < pa->size(); ++i) {
    const toml::node& e = *pa->get(i);
    const std::string at = r.full("parameters") + "[" + std::to_string(i) + "]";
    const auto s = e.value<std::string>();
    if (!s || !e.is_string()) r.failAt(e.source(), at, "the name of a dispersed parameter (string)", describe(e));
    std::size_t found = 0;
    for (std::size_t c = 0; c < names.size(); ++c) {
      if (!globMatch(*s, names[c])) continue;
      ++found;
      DispersedParameter& p = spec.parameters[c];
      if (p.group >= 0)
        r.failAt(
            e.source(), at, "a parameter in no other correlation (or listed once)",
            inQuotes(p.name) + (p.group == static_cast<int>(k) ? ", listed twice"
                                                               : ", already in correlation[" + std::to_string(p.group) + "]"));
      p.group = static_cast<int>(k);
      columns.push_back(c);
    }
    if (found == 0)
      r.failAt(e.source(), at, "the name of a dispersed parameter (" + join(names, ", ", false) + ")",
               inQuotes(*s) + didYouMean(*s, names));
  }
  return columns;
}

// The n x n `matrix` of a correlation: finite numbers, 1 on the diagonal, [-1, 1] off it, symmetric.
Eigen::MatrixXd readCorrelationMatrix(const Reader& r, const std::vector<std::size_t>& columns, const DispersionSpec& spec) {
  const std::size_t n = columns.size();
  std::string cols;
  for (std::size_t c : columns) cols += (cols.empty() ? "" : ", ") + spec.parameters[c].name;
  const std::string shape =
      "a " + std::to_string(n) + " x " + std::to_string(n) + " matrix, one row and column per parameter (" + cols + ")";
  const toml::node* mn = r.node("matrix");
  if (!mn) r.missing("matrix", shape);
  const toml::array* rows = mn->as_array();
  if (!rows || rows->size() != n) r.fail("matrix", shape, describe(*mn));
  Eigen::MatrixXd m(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
  for (std::size_t i = 0; i < n; ++i) {
    const toml::node& rn = *rows->get(i);
    const toml::array* row = rn.as_array();
    const std::string rpath = r.full("matrix") + "[" + std::to_string(i) + "]";
    if (!row || row->size() != n) r.failAt(rn.source(), rpath, "a row of " + std::to_string(n) + " numbers", describe(rn));
    for (std::size_t j = 0; j < n; ++j) {
      const toml::node& e = *row->get(j);
      const std::string epath = rpath + "[" + std::to_string(j) + "]";
      if (!e.is_number() || !std::isfinite(*e.value<double>())) r.failAt(e.source(), epath, "a finite number", describe(e));
      const double v = *e.value<double>();
      if (i == j && v != 1.0) r.failAt(e.source(), epath, "1 on the diagonal of a correlation matrix", num(v));
      if (i != j && std::abs(v) > 1.0) r.failAt(e.source(), epath, "a correlation in [-1, 1]", num(v));
      m(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = v;
    }
  }
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      const double a = m(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j));
      const double b = m(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(i));
      if (a != b)
        r.failAt(rows->get(i)->as_array()->get(j)->source(),
                 r.full("matrix") + "[" + std::to_string(i) + "][" + std::to_string(j) + "]",
                 "a symmetric matrix (element [" + std::to_string(j) + "][" + std::to_string(i) + "] = " + num(b) + ")", num(a));
    }
  return m;
}

// correlation[k]: its columns, its matrix (positive semi-definite) and the matrix's symmetric square root.
CorrelationGroup makeCorrelationGroup(const std::string& file, const toml::table& table, std::size_t k, DispersionSpec& spec) {
  const Reader r(file, table, "correlation[" + std::to_string(k) + "]", kCorrelationKeys);
  CorrelationGroup g;
  g.columns = correlatedColumns(r, k, spec);
  if (g.columns.size() < 2)
    r.fail("parameters", "at least two dispersed parameters to correlate", "only " + spec.parameters[g.columns[0]].name);
  g.matrix = readCorrelationMatrix(r, g.columns, spec);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(g.matrix);
  const Eigen::VectorXd ev = es.eigenvalues();  // ascending
  if (ev[0] < -1e-10)
    r.fail("matrix", "a positive semi-definite correlation matrix (every eigenvalue >= 0)", "eigenvalues (" + numbers(ev) + ")");
  g.factor = es.eigenvectors() * ev.cwiseMax(0.0).cwiseSqrt().asDiagonal() * es.eigenvectors().transpose();
  return g;
}

}  // namespace

DispersionSpec loadDispersionString(const std::string& text, const std::string& name, const toml::table& model_root) {
  const toml::table root = parseDispersionToml(text, name);
  DispersionSpec spec;
  spec.path = name;
  spec.text = text;
  const std::string& file = spec.path;
  const Reader top(file, root, "", kTopKeys);
  readSampling(top, file, spec);
  const auto dtables = top.tables("dispersion");
  if (dtables.empty()) top.missing("dispersion", "at least one [[dispersion]]");
  std::map<std::string, std::size_t> column_of;
  for (std::size_t k = 0; k < dtables.size(); ++k) addDispersion(file, *dtables[k], k, model_root, spec, column_of);
  const auto ctables = top.tables("correlation");
  for (std::size_t k = 0; k < ctables.size(); ++k) spec.groups.push_back(makeCorrelationGroup(file, *ctables[k], k, spec));
  return spec;
}

DispersionSpec loadDispersionFile(const std::string& path, const toml::table& model_root) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": expected a readable TOML file, found none (cannot open it)");
  std::stringstream ss;
  ss << in.rdbuf();
  return loadDispersionString(ss.str(), path, model_root);
}

}  // namespace ppsim
