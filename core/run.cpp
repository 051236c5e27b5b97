#include "core/run.hpp"

#include <algorithm>
#include <chrono>

#include "core/errors.hpp"

namespace ppsim {

void mergeLinePeaks(const std::vector<LinePeak>& stage, std::vector<LinePeak>& all) {
  for (const LinePeak& p : stage) {
    auto it = std::find_if(all.begin(), all.end(), [&](const LinePeak& a) { return a.name == p.name; });
    if (it == all.end())
      all.push_back(p);
    else if (p.tension > it->tension)
      *it = p;
  }
}

RunOutcome simulate(const LoadedModel& lm, const RunLimits& limits) {
  RunOutcome out;
  const auto t0 = std::chrono::steady_clock::now();
  Simulator sim(lm.model, lm.settings, lm.initial_state);
  sim.setWallTimeLimit(limits.wall_time);
  try {
    sim.run(limits.record_trajectory ? &out.trajectory : nullptr, limits.trajectory_samples,
            limits.line_peaks ? &out.line_peaks : nullptr);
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
