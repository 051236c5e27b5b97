#include "analysis/requirements.hpp"

#include "analysis/study_tables.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <boost/math/distributions/beta.hpp>

#include "core/config/reader.hpp"
#include "core/errors.hpp"
#include "montecarlo/io/h5.hpp"
#include "montecarlo/io/study_layout.hpp"

namespace ppsim::analysis {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
const std::vector<std::string> kRequirementKeys{"name",        "quantity",   "min",         "max",        "within",
                                                "probability", "confidence", "failed_runs", "not_reached"};
const std::vector<std::string> kCountChoices{"violation", "exclude"};
constexpr char kDifference[] = " - ";

std::string g(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// A probability or confidence in the open interval (0, 1).
double openUnit(const cfg::Reader& r, const char* key, std::optional<double> def) {
  const std::string expected = "a number in (0, 1)";
  const double v = r.number(key, def, expected);
  if (!(v > 0.0 && v < 1.0)) r.fail(key, expected, cfg::num(v));
  return v;
}

Requirement makeRequirement(const std::string& file, const toml::table& t, std::size_t k) {
  const std::string path = "requirement[" + std::to_string(k) + "]";
  const cfg::Reader r(file, t, path, kRequirementKeys);
  Requirement q;
  q.where = cfg::where(file, t.source()) + ": " + path;
  q.quantity = r.string("quantity", std::nullopt,
                        "a key time, phase (\"phase:<name>\") or output (\"landing.speed\"), or the difference "
                        "\"a - b\" of two of them");
  std::string rest = q.quantity;
  for (std::size_t at; (at = rest.find(kDifference)) != std::string::npos; rest = rest.substr(at + 3))
    q.terms.push_back({QuantityKind::KeyTime, rest.substr(0, at)});
  q.terms.push_back({QuantityKind::KeyTime, rest});
  for (const RequirementTerm& term : q.terms)
    if (q.terms.size() > 2 || term.name.empty() || term.name.find(' ') != std::string::npos)
      r.fail("quantity", "one quantity name, or two joined by \" - \" (a difference)", cfg::inQuotes(q.quantity));
  if (r.has("within")) {
    if (r.has("min") || r.has("max")) r.fail("within", "either within or min/max, not both", "both");
    const double w = r.positive("within", std::nullopt, "the quantity's unit");
    q.min = -w;
    q.max = w;
  } else {
    if (!r.has("min") && !r.has("max")) r.failTable("a bound: min, max (or both), or within", "none");
    q.min = r.number("min", -kInf, "a number [the quantity's unit]");
    q.max = r.number("max", kInf, "a number [the quantity's unit]");
    if (!(q.max >= q.min)) r.fail("max", "a number >= min = " + cfg::num(q.min), cfg::num(q.max));
  }
  if (r.has("probability")) q.probability = openUnit(r, "probability", std::nullopt);
  q.confidence = openUnit(r, "confidence", 0.95);
  q.failed_runs_violate = r.choice("failed_runs", "violation", kCountChoices) == "violation";
  q.not_reached_violates = r.choice("not_reached", "violation", kCountChoices) == "violation";
  q.name = r.has("name") ? r.string("name", std::nullopt, "a name (string)") : q.boundText();
  return q;
}

// The smallest n' >= n at which `decided(n')` holds, by doubling and bisection; inf beyond 10^12 runs.
template <class F>
double smallestRuns(std::size_t n, F decided) {
  std::size_t hi = std::max<std::size_t>(n, 1);
  while (!decided(hi)) {
    if (hi > 1'000'000'000'000ULL) return kInf;
    hi *= 2;
  }
  std::size_t lo = std::max<std::size_t>(n, 1);
  if (decided(lo)) return static_cast<double>(lo);
  while (hi - lo > 1) {
    const std::size_t mid = lo + (hi - lo) / 2;
    (decided(mid) ? hi : lo) = mid;
  }
  return static_cast<double>(hi);
}

}  // namespace

std::string Requirement::boundText() const {
  if (std::isfinite(min) && std::isfinite(max) && min == -max) return "|" + quantity + "| <= " + g(max);
  std::string s;
  if (std::isfinite(min)) s += g(min) + " <= ";
  s += quantity;
  if (std::isfinite(max)) s += " <= " + g(max);
  return s;
}

std::vector<Requirement> parseRequirements(const std::string& text, const std::string& path, bool only_requirements) {
  toml::table root;
  try {
    root = toml::parse(text, path);
  } catch (const toml::parse_error& e) {
    throw ConfigError(cfg::where(path, e.source()) + ": TOML syntax error: " + std::string(e.description()));
  }
  std::vector<std::string> top{"requirement"};
  if (!only_requirements)
    for (auto&& [k, v] : root) top.push_back(std::string(k.str()));
  const cfg::Reader r(path, root, "", top);
  std::vector<Requirement> out;
  const auto tables = r.tables("requirement");
  for (std::size_t k = 0; k < tables.size(); ++k) out.push_back(makeRequirement(path, *tables[k], k));
  if (only_requirements && out.empty()) r.missing("requirement", "at least one [[requirement]] table");
  return out;
}

std::vector<Requirement> readRequirementsFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": expected a readable TOML file of [[requirement]] tables, found none (cannot open it)");
  std::stringstream ss;
  ss << in.rdbuf();
  return parseRequirements(ss.str(), path, true);
}

void resolveRequirements(std::vector<Requirement>& reqs, const std::vector<std::string>& events,
                         const std::vector<std::string>& phases, const std::vector<std::string>& outputs,
                         bool unknown_is_unreached) {
  const auto has = [](const std::vector<std::string>& v, const std::string& s) {
    return std::find(v.begin(), v.end(), s) != v.end();
  };
  for (Requirement& q : reqs) {
    if (q.resolved) continue;
    for (RequirementTerm& t : q.terms) {
      const std::string n = t.name;
      if (n.rfind("phase:", 0) == 0 && has(phases, n.substr(6))) {
        t = {QuantityKind::Phase, n.substr(6)};
      } else if (n.rfind("output:", 0) == 0 && has(outputs, n.substr(7))) {
        t = {QuantityKind::Output, n.substr(7)};
      } else if (has(events, n)) {
        t = {QuantityKind::KeyTime, n};
      } else if (has(outputs, n)) {
        t = {QuantityKind::Output, n};
      } else if (unknown_is_unreached) {
        t = {QuantityKind::KeyTime, n};
      } else {
        std::vector<std::string> all = events;
        for (const auto& p : phases) all.push_back("phase:" + p);
        all.insert(all.end(), outputs.begin(), outputs.end());
        throw ConfigError(q.where + ".quantity: expected a key time, phase (\"phase:<name>\") or output of the study, found " +
                          cfg::inQuotes(n) + cfg::didYouMean(n, all));
      }
    }
    q.resolved = true;
  }
}

double clopperPearsonUpper(std::size_t k, std::size_t n, double confidence) {
  if (k >= n) return 1.0;
  const boost::math::beta_distribution<> b(static_cast<double>(k + 1), static_cast<double>(n - k));
  return boost::math::quantile(b, confidence);
}

double clopperPearsonLower(std::size_t k, std::size_t n, double confidence) {
  if (k == 0) return 0.0;
  const boost::math::beta_distribution<> b(static_cast<double>(k), static_cast<double>(n - k + 1));
  return boost::math::quantile(b, 1.0 - confidence);
}

const char* requirementVerdictName(RequirementVerdict v) {
  switch (v) {
    case RequirementVerdict::Met:
      return "met";
    case RequirementVerdict::NotMet:
      return "NOT MET";
    case RequirementVerdict::NotEnoughRuns:
      return "not enough runs";
  }
  return "?";
}

RequirementResult evaluateRequirement(const Requirement& req, const std::vector<std::uint8_t>& status,
                                      const std::vector<double>& values) {
  RequirementResult res;
  res.requirement = req;
  for (std::size_t i = 0; i < status.size(); ++i) {
    const double v = i < values.size() ? values[i] : kNaN;
    if (status[i] == static_cast<std::uint8_t>(RunCode::Failed)) {
      if (req.failed_runs_violate)
        ++res.failed, ++res.runs;
      else
        ++res.excluded;
    } else if (status[i] != static_cast<std::uint8_t>(RunCode::Ok)) {
      ++res.excluded;
    } else if (std::isnan(v)) {
      if (req.not_reached_violates)
        ++res.not_reached, ++res.runs;
      else
        ++res.excluded;
    } else {
      ++res.runs;
      if (v < req.min || v > req.max) ++res.outside;
    }
  }
  const std::size_t k = res.outside + res.failed + res.not_reached, n = res.runs;
  res.violations = k;
  const double c = req.confidence;
  if (n == 0) {
    res.estimate = res.ci_low = res.ci_high = res.upper = res.lower = kNaN;
    res.verdict = RequirementVerdict::NotEnoughRuns;
    res.runs_needed = kInf;
    return res;
  }
  res.estimate = static_cast<double>(k) / static_cast<double>(n);
  res.ci_low = clopperPearsonLower(k, n, 0.5 * (1.0 + c));
  res.ci_high = clopperPearsonUpper(k, n, 0.5 * (1.0 + c));
  res.upper = clopperPearsonUpper(k, n, c);
  res.lower = clopperPearsonLower(k, n, c);
  if (!req.probability) {
    res.verdict = k == 0 ? RequirementVerdict::Met : RequirementVerdict::NotMet;
    return res;
  }
  const double q = 1.0 - *req.probability;
  if (res.upper <= q) {
    res.verdict = RequirementVerdict::Met;
  } else if (res.lower > q) {
    res.verdict = RequirementVerdict::NotMet;
  } else {
    res.verdict = RequirementVerdict::NotEnoughRuns;
    // At the observed rate p = k/n, the violations of n' runs are taken as round(p n').
    const double p = res.estimate;
    const auto at = [p](std::size_t m) {
      return static_cast<std::size_t>(std::min(std::llround(p * static_cast<double>(m)), static_cast<long long>(m)));
    };
    if (p < q)
      res.runs_needed = smallestRuns(n, [&](std::size_t m) { return clopperPearsonUpper(at(m), m, c) <= q; });
    else if (p > q)
      res.runs_needed = smallestRuns(n, [&](std::size_t m) { return clopperPearsonLower(at(m), m, c) > q; });
    else
      res.runs_needed = kInf;
  }
  return res;
}

std::vector<RequirementResult> evaluateRequirements(hid_t file, std::vector<Requirement> reqs, bool unknown_is_unreached) {
  const StudyTables t = readStudyTables(file);
  resolveRequirements(reqs, t.events, t.phases, t.outputs, unknown_is_unreached);
  std::vector<RequirementResult> out;
  for (const Requirement& q : reqs) {
    std::vector<double> v = t.column(q.terms[0].kind, q.terms[0].name);
    if (q.terms.size() == 2) {
      const std::vector<double> b = t.column(q.terms[1].kind, q.terms[1].name);
      for (std::size_t i = 0; i < v.size(); ++i) v[i] -= b[i];
    }
    out.push_back(evaluateRequirement(q, t.status, v));
  }
  return out;
}

std::vector<RequirementResult> evaluateStudyRequirements(hid_t file) {
  h5::Handle meta = h5::openGroup(file, layout::kMeta);
  if (!h5::hasAttribute(meta.id(), layout::kMetaDispersionText)) return {};
  const std::string text = h5::readStringAttribute(meta.id(), layout::kMetaDispersionText);
  const std::string path = h5::hasAttribute(meta.id(), layout::kMetaDispersionPath)
                               ? h5::readStringAttribute(meta.id(), layout::kMetaDispersionPath)
                               : "the study's dispersion file";
  // `ppsim mc` checked the names against the model: an event of it that no run reached has no column.
  return evaluateRequirements(file, parseRequirements(text, path, false), true);
}

void writeRequirements(hid_t file, const std::vector<RequirementResult>& results) {
  using namespace layout;
  if (results.empty()) return;
  h5::Handle g = h5::makeGroup(file, kStatisticsRequirements);
  const hsize_t R = results.size();
  const auto strings = [&](const char* name, auto get) {
    std::vector<std::string> v;
    for (const RequirementResult& r : results) v.push_back(get(r));
    h5::writeStrings(g.id(), name, v);
  };
  const auto doubles = [&](const char* name, const char* unit, auto get) {
    std::vector<double> v;
    for (const RequirementResult& r : results) v.push_back(static_cast<double>(get(r)));
    h5::writeDoubles(g.id(), name, {R}, v.data(), unit);
  };
  using RR = const RequirementResult&;
  strings(kRequirementName, [](RR r) { return r.requirement.name; });
  strings(kRequirementQuantity, [](RR r) { return r.requirement.quantity; });
  strings(kRequirementBound, [](RR r) { return r.requirement.boundText(); });
  doubles(kRequirementMin, "the quantity's", [](RR r) { return r.requirement.min; });
  doubles(kRequirementMax, "the quantity's", [](RR r) { return r.requirement.max; });
  doubles(kRequirementProbability, "1", [](RR r) { return r.requirement.probability.value_or(kNaN); });
  doubles(kRequirementConfidence, "1", [](RR r) { return r.requirement.confidence; });
  doubles(kRequirementRuns, "1", [](RR r) { return r.runs; });
  doubles(kRequirementViolations, "1", [](RR r) { return r.violations; });
  doubles(kRequirementOutside, "1", [](RR r) { return r.outside; });
  doubles(kRequirementFailed, "1", [](RR r) { return r.failed; });
  doubles(kRequirementNotReached, "1", [](RR r) { return r.not_reached; });
  doubles(kRequirementExcluded, "1", [](RR r) { return r.excluded; });
  doubles(kRequirementEstimate, "1", [](RR r) { return r.estimate; });
  doubles(kRequirementCiLow, "1", [](RR r) { return r.ci_low; });
  doubles(kRequirementCiHigh, "1", [](RR r) { return r.ci_high; });
  doubles(kRequirementUpper, "1", [](RR r) { return r.upper; });
  doubles(kRequirementLower, "1", [](RR r) { return r.lower; });
  strings(kRequirementVerdict, [](RR r) { return std::string(requirementVerdictName(r.verdict)); });
  doubles(kRequirementRunsNeeded, "1", [](RR r) { return r.runs_needed; });
}

std::string formatRequirementResults(const std::vector<RequirementResult>& results, const std::string& indent) {
  std::string out;
  for (const RequirementResult& r : results) {
    const Requirement& q = r.requirement;
    char buf[512];
    std::snprintf(buf, sizeof buf, "%s%-40s %zu of %zu runs violate it (%zu outside, %zu failed, %zu not reached)",
                  indent.c_str(), q.name.c_str(), r.violations, r.runs, r.outside, r.failed, r.not_reached);
    out += buf;
    if (q.name != q.boundText()) out += "; " + q.boundText();
    out += "\n";
    std::snprintf(buf, sizeof buf, "%s    P(violation) = %s, %g %% Clopper-Pearson interval [%s, %s]", indent.c_str(),
                  g(r.estimate).c_str(), 100.0 * q.confidence, g(r.ci_low).c_str(), g(r.ci_high).c_str());
    out += buf;
    if (q.probability) {
      const bool low = r.verdict == RequirementVerdict::NotMet;
      std::snprintf(buf, sizeof buf, "; required P(meet) >= %g at %g %%: %s bound %s %s allowed %s", *q.probability,
                    100.0 * q.confidence, low ? "lower" : "upper", g(low ? r.lower : r.upper).c_str(),
                    low ? ">" : (r.verdict == RequirementVerdict::Met ? "<=" : ">"), g(1.0 - *q.probability).c_str());
      out += buf;
    } else {
      out += "; no probability given: a hard bound (no run may violate it)";
    }
    out += std::string(" -> ") + requirementVerdictName(r.verdict);
    if (r.verdict == RequirementVerdict::NotEnoughRuns)
      out += std::isfinite(r.runs_needed) ? " (about " + g(r.runs_needed) + " runs would decide it at the observed rate)"
                                          : " (no number of runs decides it at the observed rate)";
    out += "\n";
  }
  return out;
}

}  // namespace ppsim::analysis
