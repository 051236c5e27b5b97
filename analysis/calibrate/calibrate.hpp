// `ppsim calibrate`: model parameters reconstructed from drop tests (docs/calibrate.md). A fit file (FIT.toml)
// names the parameters (key paths with wildcards, as dispersion files do), their start values, bounds and
// scales, and the targets (key times, phases, scalar outputs of a run, named as in the test CSV) with their
// measurement σ; Ceres Solver minimises ½ Σ ((simulated − measured)/σ)² inside the bounds, the Jacobian by
// central differences whose simulations run on OpenMP threads. At the optimum: the Gauss–Newton covariance
// (scaled by the residual variance), the correlations, and a verdict per parameter from the SVD of the
// scaled Jacobian. Every simulation is deterministic, so a calibration is reproducible bit for bit.
#pragma once
#include <Eigen/Dense>
#include <cstddef>
#include <string>
#include <vector>

#include "analysis/compare.hpp"
#include "montecarlo/study.hpp"

namespace ppsim::calib {

// The model as a study definition with no dispersion (its events, phases and output names); ConfigError,
// located, when it does not load.
StudyDefinition loadModelDefinitionString(const std::string& text, const std::string& name);
StudyDefinition loadModelDefinition(const std::string& path);

// One fitted number of the model config.
struct FitParameter {
  std::string name, pattern, unit;              // concrete key path (shared: the pattern), the path as written, its unit
  std::vector<KeyStep> steps;                   // of the first key it sets
  std::vector<std::string> key_names;           // every key it sets: one, or with shared = true all its path matches
  std::vector<std::vector<KeyStep>> key_steps;  // of each
  double model_value = 0.0;                     // in the model config (shared: the first key's; they must all be equal)
  double start = 0.0, lower = 0.0, upper = 0.0, scale = 1.0;
};

enum class TargetKind { KeyTime, Phase, Output };

struct FitTarget {
  std::string name;  // the event, phase or output name, as in the test CSV's `event` column
  TargetKind kind = TargetKind::KeyTime;
  std::string unit;
  double sigma = 1.0;     // measurement standard deviation [unit]
  std::size_t index = 0;  // into the phases (Phase) or the output names (Output)
};

enum class CovarianceRule { Scaled, Measurement };

struct SolverSettings {
  int max_iterations = 50;
  double function_tolerance = 1e-12, gradient_tolerance = 1e-14, parameter_tolerance = 1e-12;
  double difference_step = 0.0;             // relative to each parameter's scale; 0: cbrt of the simulation's noise (docs)
  double identifiability_tolerance = 1e-6;  // a singular value below it × the largest is near zero
  CovarianceRule covariance = CovarianceRule::Scaled;
};

struct FitSpec {
  std::string path, text;
  std::vector<FitParameter> parameters;
  std::vector<FitTarget> targets;
  SolverSettings solver;
};

// Reads a fit file against the model (its definition with no dispersion: def.view, def.phases,
// def.output_names). Throws ConfigError "<file>:<line>:<col>: <key.path>: expected X, found Y".
FitSpec loadFitString(const std::string& text, const std::string& name, const StudyDefinition& model);
FitSpec loadFitFile(const std::string& path, const StudyDefinition& model);
const std::vector<std::string>& fitKeys();  // the keys the loader accepts, as dotted paths

// COND.csv: drop_id, path, value. Each drop's own release conditions (key paths, wildcards allowed).
struct Conditions {
  std::string path;
  std::vector<std::string> names;           // concrete key paths, in order of first appearance
  std::vector<std::vector<KeyStep>> steps;  // of each name
  std::vector<double> model_values;         // the model's value of each name
  std::vector<std::string> drops;           // drop ids, in order of first appearance
  std::vector<std::vector<double>> values;  // per drop (as `drops`), per name; the model's value where not given
  std::vector<int> lines;                   // first line of each drop in the file
};
Conditions parseConditionsCsv(const std::string& text, const std::string& path, const toml::table& model_root);
Conditions readConditionsCsv(const std::string& path, const toml::table& model_root);

// The drops with their measured targets and conditions.
struct DropData {
  std::string id;
  std::vector<double> measured;    // per target
  std::vector<double> conditions;  // per Conditions name
};

// The measured value of every target for every drop of the test file (a phase: from the drop's event times);
// ConfigError naming the file and line when a drop has no value for a target. Drops missing from the
// conditions keep the model's values; a conditions drop that is not in the tests is an error.
std::vector<DropData> measurements(const analysis::TestData& tests, const FitSpec& spec, const std::vector<Phase>& phases,
                                   const Conditions& conditions);

struct Options {
  bool per_drop = false;
  int threads = 1;
};

// One fit: all drops together (joint) or one drop (per drop).
struct FitResult {
  std::string name;                // "joint" or the drop id
  std::vector<std::size_t> drops;  // into the DropData
  std::string status;              // "converged", "not converged: …", "stopped: unidentifiable", "failed: …"
  bool identified = true;          // every parameter identified
  std::vector<double> start, value, std_error;
  Eigen::MatrixXd covariance, correlation;     // P × P
  Eigen::VectorXd singular_values;             // of the scaled Jacobian, descending
  Eigen::MatrixXd singular_vectors;            // P × P, column k the right singular vector of singular_values[k]
  std::vector<std::string> verdict;            // per parameter: "identified", "not identified (…)", "at a bound (…)"
  std::vector<std::string> null_combinations;  // what the data cannot separate, one per near-zero singular value
  Eigen::MatrixXd simulated, measured;         // drops × targets, at the optimum (at the start when stopped)
  std::vector<double> cost_history;            // ½ Σ r² at each Ceres iteration (0: the start)
  double residual_variance = 0.0;              // Σ r² / (m − P)
  int iterations = 0;
  std::size_t simulations = 0;
  double wall_time = 0.0;     // [s]
  std::string solver_report;  // Ceres' brief report
};

struct Calibration {
  std::string model_path, tests_path, fit_path, conditions_path;
  bool per_drop = false, illustrative = false;
  int threads = 1;
  FitSpec spec;
  Conditions conditions;
  std::vector<DropData> drops;
  std::vector<FitResult> fits;
  std::size_t simulations = 0;
  double wall_time = 0.0;
  bool ok() const;  // every fit converged and identified
};

// The whole calibration. ConfigError (bad input) when a simulation at the start values fails or misses a
// target, or when there are fewer measurements than parameters.
Calibration calibrate(const StudyDefinition& model, const FitSpec& spec, const analysis::TestData& tests,
                      const Conditions& conditions, const Options& opt);

// The difference step of parameter j relative to its scale (docs/calibrate.md): the fit file's, or cbrt of
// the simulation's relative noise (dopri5: rtol; rk4: the event-location tolerance 1e-12), clipped to [1e-6, 1e-2].
double differenceStep(const SolverSettings& s, const SimulationSettings& sim);

// calib.h5 (docs/output.md); written to <path>.partial and renamed.
void writeCalibration(const std::string& path, const Calibration& c, const std::string& created_utc);
// The model text with the joint fit's values put in place of the config's numbers (comments kept), and a
// comment naming the calibration at the top. ConfigError for a per-drop calibration; runtime_error when the fit
// did not converge or a parameter is not identified (nothing is written then).
std::string fittedModelText(const Calibration& c, const StudyDefinition& model);
// A dispersion file (docs/dispersions.md) from the per-drop reconstructions: per parameter the sample mean
// and σ (n − 1), lognormal when its lower bound is >= 0 and every reconstruction > 0, normal otherwise; their
// sample correlation as one [[correlation]]. ConfigError unless per drop with at least two drops; runtime_error
// when a reconstruction did not converge or a parameter is not identified.
std::string dispersionText(const Calibration& c);

}  // namespace ppsim::calib
