// One whole run of a loaded model, as `ppsim run` and the dispersion driver do it: integrate to the end
// (or to an event that ends the run), record the trajectory and the key times, and turn a numerical
// failure into a recorded reason instead of an exception.
#pragma once
#include <limits>
#include <string>
#include <vector>

#include "core/loaded_model.hpp"
#include "core/simulator.hpp"

namespace ppsim {

struct RunLimits {
  double wall_time = std::numeric_limits<double>::infinity();  // [s]: past it the run fails ("wall-time limit")
  bool record_trajectory = true;
  bool trajectory_samples = true;  // false: the trajectory's first and last instants only (Simulator::run)
  bool line_peaks = false;         // track RunOutcome::line_peaks (at the instants of the samples, stored or not)
};

// Each line's peak over the samples of every stage, by name in the order the lines first appear; the first
// sample that reached the largest tension (stages in time order).
void mergeLinePeaks(const std::vector<LinePeak>& stage, std::vector<LinePeak>& all);

struct RunOutcome {
  bool ok = true;
  std::string reason;                // why the run failed (empty when ok)
  Trajectory trajectory;             // rows up to the failure when it failed
  std::vector<KeyTime> key_times;    // in the order they fired
  std::vector<LinePeak> line_peaks;  // with RunLimits::line_peaks (empty for a model without lines)
  double end_time = 0.0;             // simulated time reached [s]
  long steps = 0, rejected = 0;
  // Evaluations of the model (Simulator::rhsEvaluations, otherEvaluations): the integrator's right-hand
  // sides, and those of event location and output sampling.
  long rhs_evaluations = 0, other_evaluations = 0;
  double wall_time = 0.0;  // [s]
};

RunOutcome simulate(const LoadedModel& lm, const RunLimits& limits = {});

}  // namespace ppsim
