// `ppsim check`: the regression gate of a study's key times, phase durations and selected outputs against a
// baseline (docs/compare_check.md). The rule, per quantity, with base (b) and new (a) samples:
//
//   mean:  d = m_a − m_b, SE = √(se_a² + se_b²), z_d = d/SE.
//          moved when |z_d| > mean_z  AND  |d| > abs_mean.
//   σ:     r = s_a/s_b; under equal variances of normal samples r² ~ F(n_a − 1, n_b − 1), so the two-sided
//          bounds at confidence c are r ∈ [√F⁻¹((1 − c)/2), √F⁻¹((1 + c)/2)].
//          moved when r is outside them  AND  |s_a − s_b| > abs_std.
//
// A quantity regresses (MOVED) when its mean or its σ moved: statistically significant and larger than
// the engineering tolerance, so Monte Carlo noise alone (false-alarm rate at most P(|Z| > mean_z) +
// (1 − c) per quantity, 6.3e-5 + 1e-3 at the defaults) does not fail a gate, and a shift that matters
// does.
#pragma once
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "analysis/study_view.hpp"

namespace ppsim::analysis {

struct Tolerance {
  double mean_z = 4.0;              // limit of |d|/SE (standard errors of the shift)
  double sigma_confidence = 0.999;  // two-sided confidence of the σ-ratio bounds
  double abs_mean = 0.010;          // engineering tolerance of the mean [the quantity's unit; default s]
  double abs_std = 0.005;           // engineering tolerance of σ [unit]
};

// Bounds of s_a/s_b: √ of the F(n_a − 1, n_b − 1) quantiles at (1 ∓ c)/2 (Boost.Math fisher_f).
// NaN when either n < 2.
struct RatioBounds {
  double lo = 0.0, hi = 0.0;
};
RatioBounds sigmaRatioBounds(std::size_t n_new, std::size_t n_base, double confidence);

// The summary a check compares: n, mean, σ (n − 1), SE(mean).
struct SampleSummary {
  std::size_t n = 0;
  double mean = 0.0, std = 0.0, se_mean = 0.0;
};
SampleSummary summarizeSample(const std::vector<double>& values);

enum class Verdict { Ok, Moved, New, Missing };
const char* verdictName(Verdict v);  // "ok", "MOVED", "NEW", "MISSING"
inline bool isRegression(Verdict v) { return v == Verdict::Moved || v == Verdict::Missing; }

struct QuantityCheck {
  double shift = 0.0, se = 0.0, shift_se = 0.0;  // d, √(se_a² + se_b²), d/SE (0 when d = 0 = SE)
  double ratio = 0.0;                            // s_a/s_b (1 when both are 0)
  RatioBounds bounds;
  bool mean_significant = false, mean_beyond_tolerance = false;
  bool sigma_significant = false, sigma_beyond_tolerance = false;
  bool mean_moved() const { return mean_significant && mean_beyond_tolerance; }
  bool sigma_moved() const { return sigma_significant && sigma_beyond_tolerance; }
  bool moved() const { return mean_moved() || sigma_moved(); }
};
// The rule above for one quantity (both samples with n >= 2).
QuantityCheck checkQuantity(const SampleSummary& base, const SampleSummary& now, const Tolerance& tol);

// --- What a check can see (its power), at the baseline's settings (mean_z, sigma_confidence) ---
//
//   mean:  the two-sided z test at |d|/SE > mean_z detects a true shift δ with probability `power` when
//          δ >= (mean_z + z_power) · √(s_b²/n_b + s_a²/n_a)       (z_power = Φ⁻¹(power); the far tail neglected)
//   σ:     under a true ratio ρ = σ_a/σ_b, (s_a/s_b)²/ρ² ~ F(n_a − 1, n_b − 1), so the upper bound √F⁻¹((1 + c)/2)
//          is exceeded with probability `power` when ρ >= √(F⁻¹((1 + c)/2) / F⁻¹(1 − power)), and the lower one
//          undercut when ρ <= √(F⁻¹((1 − c)/2) / F⁻¹(power)).
// A quantity is underpowered when the shift it detects is larger than abs_mean (mean), or the σ change it
// detects, (ρ_up − 1)·s_b or (1 − ρ_down)·s_b, is larger than abs_std (σ).
inline constexpr double kDefaultPower = 0.9;

struct Detectability {
  double power = kDefaultPower;
  double shift = 0.0;               // the smallest mean shift detected with `power` [unit]
  RatioBounds ratio;                // lo: the largest σ ratio below 1 detected, hi: the smallest above 1
  double runs_for_tolerance = 0.0;  // runs of the new study that detect a shift of abs_mean against this baseline
                                    // (inf when the baseline's own SE is already too large)
  double runs_both = 0.0;           // runs per study when the baseline is made again with as many
  bool mean_underpowered = false, sigma_underpowered = false;
  bool underpowered() const { return mean_underpowered || sigma_underpowered; }
};
// (mean_z + Φ⁻¹(power))·se.
double detectableShift(double se, double mean_z, double power);
// {ρ_down, ρ_up} above; NaN when either n < 2.
RatioBounds detectableSigmaRatio(std::size_t n_new, std::size_t n_base, double confidence, double power);
Detectability findDetectability(const SampleSummary& base, const SampleSummary& now, const Tolerance& tol, double power);

// --- The baseline file (TOML, format in docs/compare_check.md; parser in analysis/baseline.cpp) ---

struct BaselineEntry {
  QuantityKind kind = QuantityKind::KeyTime;
  std::string name, unit;  // unit: "s" for key times and phases
  SampleSummary summary;
  Tolerance tolerance;                 // [tolerance] with this entry's overrides
  std::vector<std::string> overrides;  // the tolerance keys the entry's table gives
  int line = 0;                        // where its table starts, for messages
};

struct Baseline {
  std::string path;
  Tolerance tolerance;
  std::vector<BaselineEntry> entries;  // file order
};

// Bad input throws ppsim::ConfigError "<path>:<line>:<col>: <key.path>: expected <X>, found <Y>".
Baseline parseBaseline(const std::string& text, const std::string& path);
Baseline readBaseline(const std::string& path);

// The baseline text of `study`: every key time and phase with n >= 2 ok values, and the outputs named in
// `outputs`; tolerances from `previous` when given (its [tolerance] table and its per-quantity overrides,
// and its outputs, which are kept). `made_by` goes into the comment header.
std::string formatBaseline(const StudyView& study, const std::vector<std::string>& outputs, const Baseline* previous,
                           const std::string& made_by);
// Writes `text` to `path` atomically (path + ".partial", then rename).
void writeTextAtomically(const std::string& path, const std::string& text);

// --- A whole check ---

struct CheckRow {
  QuantityKind kind = QuantityKind::KeyTime;
  std::string name, unit;
  Verdict verdict = Verdict::Ok;
  std::optional<SampleSummary> base, now;
  Tolerance tolerance;
  QuantityCheck check;   // when both are present with n >= 2
  Detectability detect;  // idem
  std::string why;       // for MOVED and MISSING: what moved, in words
  std::string label() const { return quantityLabel(kind, name); }
};

struct CheckReport {
  std::vector<CheckRow> rows;  // the baseline's entries in file order, then the NEW quantities in study order
  std::size_t ok = 0, moved = 0, added = 0, missing = 0;
  std::size_t underpowered = 0;  // compared quantities (ok or MOVED) whose shift of the tolerance the study cannot see
  double power = kDefaultPower;
  bool regressed() const { return moved + missing > 0; }
};

// Every baseline entry against the study (MISSING when the study lacks it or none of its ok runs has a
// value); then every key time and phase of the study that the baseline lacks (NEW, not a regression).
// Outputs are checked only when the baseline names them. ConfigError when an output's baseline unit is
// not the study's.
CheckReport checkStudy(const StudyView& study, const Baseline& baseline, double power = kDefaultPower);

}  // namespace ppsim::analysis
