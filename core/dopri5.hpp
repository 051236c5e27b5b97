// Dormand–Prince 5(4) with adaptive step, FSAL, dense output and event location: the method of
// Hairer, Nørsett & Wanner, Solving ODE I (2nd ed.), §II.4-5 and §II.6, Table 5.2, and their code
// dopri5.f (coefficients, error norm, step-size control, initial step, continuous extension).
// Only forward integration (t_max > t). All buffers are allocated in the constructor: step(),
// denseOutput() and locateEvent() allocate nothing (as long as `out` has the system's size).
// It is an Integrator (integrator.hpp): interpolate() is the dense output, lastErrorNorm() the embedded
// error estimate of the accepted step.
#pragma once
#include <functional>
#include <limits>
#include <optional>

#include <Eigen/Dense>

#include "core/integrator.hpp"

namespace ppsim {

struct Dopri5Options {
  // Error per step: sqrt(mean((err_i / (atol + rtol·max(|x_i|, |x_new_i|)))²)) ≤ 1.
  // A fixed step h: rtol = atol = inf, h_init = h_max = h (every step is accepted, never grows).
  double rtol = 1e-8;
  double atol = 1e-10;
  double h_init = 0.0;   // [s] first step; 0 → Hairer's starting-step algorithm (one extra evaluation)
  double h_min = 1e-12;  // [s] a step size below this is a failure (SimulationError)
  double h_max = std::numeric_limits<double>::infinity();  // [s] (the step that lands on t_max: to round-off)
  long max_steps = 10'000'000;                             // accepted + rejected attempts over the integrator's life
  // Step-size controller (dopri5.f defaults): h_new = h·clamp(safety·err^(−0.2+0.75β)·err_old^β,
  // fac_min, fac_max), with fac_max = 1 on the step right after a rejection. β = 0 is the plain
  // I-controller; β = 0.04 is Hairer's PI stabilisation.
  double safety = 0.9;
  double fac_min = 0.2;
  double fac_max = 10.0;
  double beta = 0.04;
  double event_tol = 1e-12;  // [s] width of the final event bracket in locateEvent()
};

// Scalar event function g(t, x); an event is a sign change (or a zero) of g along the solution.
using EventFunction = std::function<double(double t, const Eigen::VectorXd& x)>;

class Dopri5 final : public Integrator {
 public:
  // Throws std::invalid_argument for dim < 1 or options out of range (the message names the field).
  explicit Dopri5(int dim, const Dopri5Options& options = {});

  // Attempts steps from (t, x) until one is accepted and advances (t, x) to its end, never beyond
  // t_max (a step within 1 % of t_max is stretched to end on it exactly; a step cut short to end on t_max leaves the
  // controller's proposal for the next step as it was, or larger). Returns the accepted step [s].
  // If (t, x) is the end of the previous accepted step, the last stage is reused (FSAL) and the
  // controller continues; otherwise (a first call, or a state changed by the caller) f is
  // re-evaluated and the step restarts from h_init or Hairer's estimate.
  // Throws SimulationError (with t and h) if the step size falls below h_min or max_steps is
  // exceeded; std::invalid_argument if t_max ≤ t. A non-finite trial state counts as a rejection.
  double step(OdeFunction& f, double& t, Eigen::VectorXd& x, double t_max) override;

  // Hairer's 4th-order continuous extension over the last accepted step: x(t) for t in
  // [lastStepStart(), lastStepEnd()] with local error O(h⁵); exact at both ends (outside: extrapolation).
  // Throws std::logic_error before the first accepted step.
  void denseOutput(double t, Eigen::VectorXd& out) const;
  void interpolate(double t, Eigen::VectorXd& out) const override { denseOutput(t, out); }

  // The first event of g in the last accepted step, searched on the dense output: the step is cut
  // into `samples` equal pieces, the first piece whose end values of g differ in sign (from a nonzero
  // start) is refined by locateCrossing (integrator.hpp) to within event_tol. Returns a time within
  // event_tol of the root, on the far side of the crossing (g there has the sign of the step's end or
  // is zero), or nullopt. g_at_start is g at lastStepStart(); a zero there (an event already reported)
  // does not count. With samples = 1 two crossings inside one step cancel out and are not seen.
  // Not reentrant: uses one internal buffer for the dense state.
  std::optional<double> locateEvent(const EventFunction& g, double g_at_start, int samples = 1) const;

  // After the caller changed the system at (t, x) (an event: a line cut, a stage switch), the next step()
  // re-evaluates f there, and starts from step size h instead of Hairer's estimate (h ≤ 0: the estimate).
  // The dense output of the last accepted step stays available until the next step.
  void restart(double h) {
    restart_pending_ = true;
    restart_h_ = h;
  }
  // The Integrator's restart: from the controller's proposal, nextStepSize().
  void restart() override { restart(h_); }
  // The caller changed f at the end of the last accepted step (a discrete state such as a parachute's
  // phase): re-evaluates the stage FSAL would reuse, so the next step starts from the new f. The step-size
  // controller and the dense output of the last step are kept. No-op before the first step.
  void refreshLastStage(OdeFunction& f);

  double lastStepStart() const override { return t_old_; }  // [s]
  double lastStepEnd() const override { return t_new_; }    // [s]
  std::optional<double> lastErrorNorm() const override { return has_step_ ? std::optional<double>(err_last_) : std::nullopt; }
  double nextStepSize() const { return h_; }  // [s] the controller's proposal (before h_max, t_max)
  long acceptedSteps() const override { return accepted_; }
  long rejectedSteps() const override { return rejected_; }
  long evaluations() const { return evaluations_; }  // calls of f.derivative
  const Dopri5Options& options() const { return opt_; }
  int order() const override { return 5; }

 private:
  double initialStep(OdeFunction& f, double t, const Eigen::VectorXd& x, double t_max);

  Dopri5Options opt_;
  Eigen::VectorXd k1_, k2_, k3_, k4_, k5_, k6_, k7_, tmp_, x_trial_, x_new_;
  Eigen::VectorXd r1_, r2_, r3_, r4_, r5_;  // dense-output coefficients of the last accepted step
  mutable Eigen::VectorXd event_x_;
  double t_old_ = 0.0, t_new_ = 0.0, h_last_ = 0.0;
  double h_ = 0.0, err_old_ = 1e-4, err_last_ = 0.0;
  bool has_step_ = false;
  double restart_h_ = 0.0;
  bool restart_pending_ = false;
  long accepted_ = 0, rejected_ = 0, evaluations_ = 0;
};

// The Dormand–Prince 5th-order solution with a fixed step h (no error control, no interpolant, 6 evaluations
// per step): a reference for the adaptive class in the tests, not an Integrator the Simulator can hold.
class Dopri5Fixed final {
 public:
  explicit Dopri5Fixed(int dim);
  void step(OdeFunction& f, double& t, Eigen::VectorXd& x, double h);
  int order() const { return 5; }

 private:
  Eigen::VectorXd k1_, k2_, k3_, k4_, k5_, k6_, tmp_;
};

}  // namespace ppsim
