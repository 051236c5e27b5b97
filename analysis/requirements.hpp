// Requirements of a study and the probability that they are violated (docs/dispersions.md, "Requirements";
// layout of /statistics/requirements in docs/output.md). A requirement bounds one quantity of every run (a
// key time, a phase duration, an output, or the difference of two of them):
//
//   [[requirement]]
//   quantity = "landing.speed"      # or "main1_full - main4_full", "phase:main_deployment", "output:t_end"
//   max = 9.0                       # and/or min = …, or within = 0.5 (|x| <= 0.5)
//   probability = 0.997             # optional: P(the bound holds) required …
//   confidence = 0.9                # … at this confidence (default 0.95)
//
// Per requirement, over the n runs it counts (ok runs; failed runs too unless failed_runs = "exclude"), k
// runs violate it (outside the bound, failed, or not reaching the quantity unless not_reached = "exclude").
// The violation probability p is estimated as k/n with Clopper–Pearson bounds (exact binomial, Boost.Math's
// beta quantile): with q = 1 − probability the allowed violation probability and c the confidence,
//   met             when the one-sided upper bound U_c(k, n) = Beta⁻¹(c; k + 1, n − k) <= q,
//   not met         when the one-sided lower bound L_c(k, n) = Beta⁻¹(1 − c; k, n − k + 1) > q,
//   not enough runs otherwise, with the runs that would decide it at the observed rate k/n.
// Without `probability` a requirement is a hard bound: met when no run violates it, not met otherwise.
#pragma once
#include <hdf5.h>

#include <cstddef>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "analysis/study_view.hpp"

namespace ppsim::analysis {

struct RequirementTerm {
  QuantityKind kind = QuantityKind::KeyTime;
  std::string name;  // as written, then (after resolveRequirements) the event, phase or output name
};

struct Requirement {
  std::string name;                    // `name`, or the bound in words ("landing.speed <= 9")
  std::string quantity;                // as written: "main1_full - main4_full"
  std::vector<RequirementTerm> terms;  // 1, or 2 for a difference (the second subtracted)
  bool resolved = false;
  double min = -std::numeric_limits<double>::infinity(), max = std::numeric_limits<double>::infinity();
  std::optional<double> probability;  // required P(the bound holds), in (0, 1)
  double confidence = 0.95;           // of the verdict's one-sided bounds and of the two-sided interval
  bool failed_runs_violate = true, not_reached_violates = true;
  std::string where;              // "<file>:<line>:<col>: requirement[k]", for messages
  std::string boundText() const;  // "landing.speed <= 9", "-0.5 <= main1_full - main4_full <= 0.5"
};

// The [[requirement]] tables of a TOML text. `only_requirements`: a file of its own (any other top-level key is
// an error); else a dispersion file (its other keys are the dispersion loader's). Located ConfigErrors.
std::vector<Requirement> parseRequirements(const std::string& text, const std::string& path, bool only_requirements);
std::vector<Requirement> readRequirementsFile(const std::string& path);

// Sets each term's kind: "phase:X" a phase, "output:X" an output, else a key time when an event of that name
// exists, else an output of that name. ConfigError at the requirement's table when a name is none of these,
// unless `unknown_is_unreached`: then it is a key time that no run reached (a study's file has a column only
// for the events some run reached; `ppsim mc` checks the names against the model first).
void resolveRequirements(std::vector<Requirement>& reqs, const std::vector<std::string>& events,
                         const std::vector<std::string>& phases, const std::vector<std::string>& outputs,
                         bool unknown_is_unreached = false);

// Clopper–Pearson bounds of a binomial proportion, k successes of n (0 <= k <= n, n >= 1).
double clopperPearsonUpper(std::size_t k, std::size_t n, double confidence);  // one-sided: P(p <= U) >= c
double clopperPearsonLower(std::size_t k, std::size_t n, double confidence);  // one-sided: P(p >= L) >= c

enum class RequirementVerdict { Met, NotMet, NotEnoughRuns };
const char* requirementVerdictName(RequirementVerdict v);  // "met", "NOT MET", "not enough runs"

struct RequirementResult {
  Requirement requirement;
  std::size_t runs = 0;                                  // counted: n
  std::size_t violations = 0;                            // k: outside the bound + failed + not reached (those counted)
  std::size_t outside = 0, failed = 0, not_reached = 0;  // k's parts
  std::size_t excluded = 0;                              // not run, or failed / not reached and excluded by the requirement
  double estimate = 0.0;                                 // k/n (NaN when n = 0)
  double ci_low = 0.0, ci_high = 0.0;                    // two-sided Clopper–Pearson interval at `confidence`
  double upper = 0.0, lower = 0.0;                       // one-sided bounds at `confidence`
  RequirementVerdict verdict = RequirementVerdict::NotEnoughRuns;
  double runs_needed = 0.0;  // not enough runs: the n that would decide it at the rate k/n (inf: never); else 0
};

// One requirement over per-run values (NaN: not reached) and codes (ppsim::RunCode as uint8).
RequirementResult evaluateRequirement(const Requirement& req, const std::vector<std::uint8_t>& status,
                                      const std::vector<double>& values);
// Resolves `reqs` against the study's names and evaluates them on its /keytimes, /phases and /outputs.
std::vector<RequirementResult> evaluateRequirements(hid_t file, std::vector<Requirement> reqs, bool unknown_is_unreached = false);
// The [[requirement]]s of the study's own dispersion file (/meta dispersion_text), evaluated.
std::vector<RequirementResult> evaluateStudyRequirements(hid_t file);
// Writes /statistics/requirements (nothing when `results` is empty).
void writeRequirements(hid_t file, const std::vector<RequirementResult>& results);

// A line per requirement, for `ppsim mc` and `ppsim check`.
std::string formatRequirementResults(const std::vector<RequirementResult>& results, const std::string& indent);

}  // namespace ppsim::analysis
