// The state of a model: time, the generalized coordinates of all virtual bodies, and the discrete part
// that events change between steps (constant within a step).
#pragma once
#include <vector>

#include <Eigen/Dense>

#include "core/model.hpp"

namespace ppsim {

// Changed only by events (core/events.hpp), never by the integrator. Empty vectors mean "nothing
// changed yet", so a State built by hand for a test needs no discrete part.
struct DiscreteState {
  std::vector<char> line_cut;         // per model line: 1 once cut or broken; it carries no force afterwards
  std::vector<double> event_time;     // per model event: the instant it fired [s], NaN before
  std::vector<CanopyState> canopies;  // per model parachute (parachute.hpp); shorter: the rest are in
                                      // their configured initial phase (findCanopyState)
  std::vector<char> deployment_done;  // per model deployment: 1 once its line stretched (deployment.hpp); the
                                      // pay-out is over for good (shorter: not yet)
  bool isLineCut(std::size_t l) const { return l < line_cut.size() && line_cut[l] != 0; }
  bool isDeploymentDone(std::size_t k) const { return k < deployment_done.size() && deployment_done[k] != 0; }
  bool hasFired(std::size_t e) const { return e < event_time.size() && event_time[e] == event_time[e]; }
};

struct State {
  double t = 0.0;      // [s]
  Eigen::VectorXd q;   // dim 3n: (q_1 … q_n), each [rad] or [m] by VGC type
  Eigen::VectorXd qd;  // dim 3n: q̇ [rad/s] or [m/s]; locked components stay 0
  DiscreteState discrete;

  State() = default;
  explicit State(const Model& m) : q(Eigen::VectorXd::Zero(m.nq())), qd(Eigen::VectorXd::Zero(m.nq())) {
    for (const Parachute& p : m.parachutes) discrete.canopies.push_back(makeInitialCanopyState(p));
  }
};

}  // namespace ppsim
