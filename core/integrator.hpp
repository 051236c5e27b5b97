// Time integration: a first-order system dx/dt = f(t, x), one interface that every one-step method the
// Simulator can hold implements (Rk4 here, Dopri5 in dopri5.hpp), and the one event locator.
#pragma once
#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>
#include <string>

#include <Eigen/Dense>

namespace ppsim {

class OdeFunction {
 public:
  virtual ~OdeFunction() = default;
  virtual void derivative(double t, const Eigen::VectorXd& x, Eigen::VectorXd& dxdt) = 0;
};

// A one-step method with an interpolant on its last accepted step. No call-order rules beyond these: step()
// may be called at any (t, x); interpolate() and the lastStep…() getters describe the last accepted step.
class Integrator {
 public:
  virtual ~Integrator() = default;
  // Attempts steps from (t, x) until one is accepted, and advances (t, x) to its end, never beyond t_max
  // (a step that lands on t_max ends there exactly). A fixed-step method takes min(its h, t_max − t) and
  // stretches by up to 1e-9 h to land on t_max; an adaptive one takes what its controller accepts.
  // If (t, x) is the end of the last accepted step and restart() was not called, f there is reused.
  // Returns the accepted step [s].
  virtual double step(OdeFunction& f, double& t, Eigen::VectorXd& x, double t_max) = 0;
  // x(t) on the last accepted step, t in [lastStepStart(), lastStepEnd()]; exact at both ends.
  virtual void interpolate(double t, Eigen::VectorXd& out) const = 0;
  virtual double lastStepStart() const = 0;  // [s]
  virtual double lastStepEnd() const = 0;    // [s]
  // The caller changed the system or the state at the end of the last step (an event): the next step
  // evaluates f afresh. An adaptive method keeps its proposed step size.
  virtual void restart() = 0;
  // The scaled error norm of the last accepted step (≤ 1), or nullopt for a method without an estimate.
  virtual std::optional<double> lastErrorNorm() const = 0;
  virtual long acceptedSteps() const = 0;
  virtual long rejectedSteps() const = 0;  // 0 for a fixed-step method
  virtual int order() const = 0;
};

// Classical fourth-order Runge-Kutta, fixed step h (the paper's, h = 1e-4 s). No error estimate
// (lastErrorNorm() is nullopt), never rejects. Interpolant: the cubic Hermite on (x, ẋ) at both ends of
// the step, error O(h⁴), ample for locating an event; ẋ at the end is the next step's first stage (FSAL),
// so it costs no evaluation in a run. Buffers sized once.
class Rk4 final : public Integrator {
 public:
  Rk4(int dim, double h);
  double step(OdeFunction& f, double& t, Eigen::VectorXd& x, double t_max) override;
  void interpolate(double t, Eigen::VectorXd& out) const override;
  double lastStepStart() const override { return t_old_; }
  double lastStepEnd() const override { return t_new_; }
  void restart() override { has_end_derivative_ = false; }
  std::optional<double> lastErrorNorm() const override { return std::nullopt; }
  long acceptedSteps() const override { return accepted_; }
  long rejectedSteps() const override { return 0; }
  int order() const override { return 4; }
  double stepSize() const { return h_; }

 private:
  double h_;
  Eigen::VectorXd k2_, k3_, k4_, tmp_;
  Eigen::VectorXd x_old_, f_old_, x_new_, f_new_;  // the ends of the last step and ẋ there
  double t_old_ = 0.0, t_new_ = 0.0;
  bool has_end_derivative_ = false;  // f_new_ = f(t_new_, x_new_)
  long accepted_ = 0;
};

// "rk4" → Rk4 with step h. Throws std::invalid_argument for an unknown name.
std::unique_ptr<Integrator> makeIntegrator(const std::string& name, int dim, double h);

// The event locator, for every trigger and every integrator: g(t) changes sign on [a, b], ga = g(a) ≠ 0 on
// the near side, gb = g(b) ≠ 0 on the far side; returns a time on the far side (g of gb's sign, or zero)
// within tol of the crossing. Illinois method (modified regula falsi: the retained end's g is halved when
// the same end is kept twice; Dowell & Jarratt, BIT 11 (1971) 168-174); a trial within tol/2 of an end is
// moved tol/2 inward, so the bracket closes from both sides. g is called at most 200 times; it typically
// evaluates the integrator's interpolant.
template <class G>
double locateCrossing(G&& g, double a, double ga, double b, double gb, double tol) {
  int kept = 0;  // −1: a was kept last, +1: b was kept last
  for (int it = 0; it < 200 && b - a > tol; ++it) {
    double c = (a * gb - b * ga) / (gb - ga);
    if (!(c > a && c < b)) c = 0.5 * (a + b);
    c = std::clamp(c, a + 0.5 * tol, b - 0.5 * tol);
    if (b - a <= 2.0 * tol) c = 0.5 * (a + b);
    const double gc = g(c);
    if (gc == 0.0) return c;
    if ((gc < 0.0) == (ga < 0.0)) {
      a = c;
      ga = gc;
      if (kept == 1) gb *= 0.5;
      kept = 1;
    } else {
      b = c;
      gb = gc;
      if (kept == -1) ga *= 0.5;
      kept = -1;
    }
  }
  return b;
}

}  // namespace ppsim
