// A dispersion study: the model config, the dispersion spec, the seed and the number of runs, and what
// one run of it is. Everything a run computes is a function of (definition, run index) alone, so a run
// replayed alone (`ppsim run --mc-run i`) equals its row of the study, on any number of threads.
#pragma once
#include <toml++/toml.h>

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "core/config/config.hpp"
#include "core/simulator.hpp"
#include "core/stages.hpp"
#include "montecarlo/dispersion.hpp"
#include "montecarlo/io/h5.hpp"

namespace ppsim {

struct StudyDefinition {
  std::string config_path, config_text;
  toml::table config_root;  // parsed once; each run copies it and sets its values
  DispersionSpec spec;
  std::uint64_t seed = 0;
  std::size_t runs = 0;  // N, the nominal run 0 included when spec.nominal_run
  // The parts of the nominal model, all stages together (core/stages.hpp makeOutputView): which bodies,
  // lines and events a run has.
  LoadedModel view;
  std::vector<Phase> phases;  // the model file's [[phase]] tables (core/phases.hpp)
  // The scalar outputs of every run (/outputs), from the nominal model: t_end; per line its peak tension and
  // the time of the peak; per body its final position and speed; per event that watches a body, that
  // body's speed when it fired (the impact speed of a landing).
  std::vector<std::string> output_names, output_units;
  double nominal_output_interval = 0.01;  // [s], the default trajectory sample interval

  std::size_t sampledRows() const { return runs - (spec.nominal_run && runs > 0 ? 1 : 0); }
  bool isNominal(std::size_t run) const { return spec.nominal_run && run == 0; }
};

// Parses both files and checks the nominal model (every parameter at its nominal value) loads: a
// ConfigError otherwise (bad input). runs >= 1.
StudyDefinition makeStudy(const std::string& config_path, const std::string& dispersion_path, std::uint64_t seed,
                          std::size_t runs);
StudyDefinition makeStudyFromStrings(const std::string& config_text, const std::string& config_name,
                                     const std::string& dispersion_text, const std::string& dispersion_name, std::uint64_t seed,
                                     std::size_t runs);

// Saltelli sampling needs N (P + 2) sampled runs, N >= 2 (the nominal run besides): ConfigError otherwise
// naming the nearest valid --runs. Other methods take any number.
void checkSamplingRuns(const StudyDefinition& def);
// A definition with only its config set (config_path, config_text, config_root), after checking that the config
// loads as written (its errors located): ConfigError otherwise.
StudyDefinition parseStudyModel(const std::string& config_text, const std::string& config_name);
// The rest of a definition whose config (config_path, config_text, config_root) and spec are set: loads the
// nominal model (ConfigError when it does not load) and fills view, phases and the output names. For callers
// that make their own spec (ppsim calibrate: the fitted parameters and each drop's conditions).
void describeNominalRun(StudyDefinition& def);

// The parameter values of every run (runs × parameters, row-major), all drawn before any run starts.
std::vector<double> drawAllInputs(const StudyDefinition& def);
// The values of run i alone; equal to its row of drawAllInputs.
std::vector<double> drawRunInputs(const StudyDefinition& def, std::size_t run);
// The fingerprint of run i's stream, for /status/stream.
std::uint64_t runStreamId(const StudyDefinition& def, std::size_t run);

// The model of one run (all its stages): the config with the run's values set. Throws ConfigError when a
// value is invalid.
StagedModel makeRunModel(const StudyDefinition& def, const std::vector<double>& values, std::size_t run);
// Every choice of every bernoulli and categorical dispersion, one at a time with the others nominal, loads as
// a model; else ConfigError naming the dispersion, the parameter and the choice (makeStudy calls it).
void checkEveryChoiceLoads(const StudyDefinition& def);

struct RunOptions {
  double wall_limit = std::numeric_limits<double>::infinity();  // [s] per run
  bool keep_trajectory = false;
  double trajectory_interval = 0.0;                     // [s] between kept samples; 0: the nominal output interval
  bool full_trajectory = false;                         // keep the trajectory as simulated, not downsampled (a replay's --out)
  h5::Compression compression = h5::Compression::None;  // of a kept trajectory's chunks (--compression)
};

struct RunResult {
  std::size_t index = 0;
  bool ok = false;
  std::string reason;  // why it failed: "config: …", a simulation error, "wall-time limit …",
                       // "simulated-time limit: …" (a model with an `end` event that reached end_time first)
  double wall_time = 0.0, end_time = std::numeric_limits<double>::quiet_NaN();
  long steps = 0;
  long rhs_evaluations = 0, other_evaluations = 0;  // RunOutcome's (core/run.hpp)
  std::uint64_t stream = 0;
  std::vector<KeyTime> key_times;    // the first firing of each event name, in firing order (with its body's state)
  std::vector<double> outputs;       // def.output_names.size() values; NaN where not available
  std::vector<LinePeak> line_peaks;  // RunOutcome's (for `ppsim run --mc-run`'s summary; not written)
  bool has_trajectory = false;
  Trajectory trajectory;                  // as simulated, with full_trajectory
  std::vector<h5::PackedDataset> packed;  // when kept: downsampled to the trajectory interval, compressed by the worker
  LoadedModel model;                      // with full_trajectory: the run's output view (core/stages.hpp), whose text is
                                          // the sampled config
};

// Runs one member of the study. Never throws for a bad sample or a failing simulation: the result says
// why it failed.
RunResult executeRun(const StudyDefinition& def, std::size_t run, const std::vector<double>& values, const RunOptions& opt);

// The scalar outputs of a run (as executeRun computes them): final values from the trajectory's last row,
// peak tensions from the run's line peaks (RunOutcome::line_peaks), speeds from the key times.
std::vector<double> computeOutputs(const StudyDefinition& def, const Trajectory& traj, const std::vector<LinePeak>& peaks,
                                   const std::vector<KeyTime>& key_times, double end_time);
// Samples at t0 + k·dt by linear interpolation between rows (quaternions renormalised), up to the last row.
Trajectory downsample(const Trajectory& traj, double dt);
// The same into `out` (its memory reused).
void downsample(const Trajectory& traj, double dt, Trajectory& out);
// When downsample(traj, dt) is the first R rows of traj as they are (a run sampled at dt, the usual case), R;
// otherwise none. Does not copy.
std::optional<std::size_t> downsampledPrefix(const Trajectory& traj, double dt);

}  // namespace ppsim
