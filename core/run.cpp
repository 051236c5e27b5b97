#include "core/run.hpp"

#include <chrono>

#include "core/errors.hpp"

namespace ppsim {

RunOutcome simulate(const LoadedModel& lm, const RunLimits& limits) {
  RunOutcome out;
  const auto t0 = std::chrono::steady_clock::now();
  Simulator sim(lm.model, lm.settings, lm.initial_state);
  sim.setWallTimeLimit(limits.wall_time);
  try {
    sim.run(limits.record_trajectory ? &out.trajectory : nullptr, limits.trajectory_samples);
  } catch (const SimulationError& e) {
    out.ok = false;
    out.reason = e.what();
  }
  out.key_times = sim.keyTimes();
  out.end_time = sim.state().t;
  out.steps = sim.acceptedSteps();
  out.rejected = sim.rejectedSteps();
  out.rhs_evaluations = sim.rhsEvaluations();
  out.other_evaluations = sim.otherEvaluations();
  out.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace ppsim
