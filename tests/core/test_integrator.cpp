// The integrators as a family (STYLE.md §13): observed order of convergence, exactness on
// polynomials, and the same order on a Kane model through the Simulator.
#include <cmath>
#include <iostream>
#include <limits>

#include <gtest/gtest.h>

#include "core/config/config.hpp"
#include "core/errors.hpp"
#include "core/integrator.hpp"
#include "core/simulator.hpp"
#include "tests/support/chain_vs_rk4.hpp"
#include "tests/support/models.hpp"

using namespace ppsim;

namespace {

// x'' = −x as a first-order system; exact solution x = cos t, v = −sin t.
struct Oscillator : OdeFunction {
  void derivative(double, const Eigen::VectorXd& x, Eigen::VectorXd& dx) override {
    dx[0] = x[1];
    dx[1] = -x[0];
  }
};

// y' = 4 t^3 + 3 t^2: y = t^4 + t^3 is a quartic, integrated exactly by a 4th-order method.
struct Quartic : OdeFunction {
  void derivative(double t, const Eigen::VectorXd&, Eigen::VectorXd& dx) override { dx[0] = 4 * t * t * t + 3 * t * t; }
};

constexpr double kNoEnd = std::numeric_limits<double>::infinity();  // t_max: every step takes the full h

double oscillatorError(double h) {
  Oscillator f;
  Rk4 rk(2, h);
  Eigen::VectorXd x(2);
  x << 1.0, 0.0;
  double t = 0.0;
  const int n = static_cast<int>(std::lround(2.0 / h));
  for (int k = 0; k < n; ++k) rk.step(f, t, x, kNoEnd);
  return std::hypot(x[0] - std::cos(t), x[1] + std::sin(t));
}

}  // namespace

TEST(Rk4, ObservedOrderIsFour) {
  const double e1 = oscillatorError(0.1), e2 = oscillatorError(0.05), e3 = oscillatorError(0.025);
  // error ∝ h^p: p = log2(e(h)/e(h/2)), within 0.1 of 4 in the asymptotic range
  EXPECT_NEAR(std::log2(e1 / e2), 4.0, 0.1);
  EXPECT_NEAR(std::log2(e2 / e3), 4.0, 0.1);
}

TEST(Rk4, ExactOnQuartic) {
  Quartic f;
  Rk4 rk(1, 0.3);
  Eigen::VectorXd y = Eigen::VectorXd::Zero(1);
  double t = 0.0;
  for (int k = 0; k < 7; ++k) rk.step(f, t, y, kNoEnd);
  EXPECT_NEAR(y[0], std::pow(t, 4) + std::pow(t, 3), 1e-12 * (1.0 + y[0]));
}

TEST(Rk4, UnknownIntegratorIsRejected) { EXPECT_THROW(makeIntegrator("euler", 3, 0.1), std::invalid_argument); }

TEST(Rk4, OrderFourOnAKaneChain) {
  // A three-body cable chain under gravity: the error of q at t = 0.3 s against a step 16 × finer than the finest.
  // Two-sided lines: the tension-only kink at ℓ = ℓ0 would make the solution non-smooth there.
  Model m = test::makeCableChain(3);
  for (auto& l : m.lines) l.tension_only = false;
  State s0 = test::makeRandomState(m, 4);
  s0.t = 0.0;
  s0.qd *= 0.25;  // gentle rates: the chain stays clear of the cable singularity over the run
  auto runWith = [&](double h) {
    SimulationSettings set;
    set.step = h;
    set.end_time = 0.3;
    Simulator sim(m, set, s0);
    sim.run(nullptr);
    EXPECT_NEAR(sim.state().t, 0.3, 1e-12);
    return Eigen::VectorXd(sim.state().q);
  };
  const Eigen::VectorXd ref = runWith(2.5e-4 / 16);
  const double e1 = (runWith(1e-3) - ref).norm(), e2 = (runWith(5e-4) - ref).norm(), e3 = (runWith(2.5e-4) - ref).norm();
  EXPECT_GT(e3, 1e-11) << "errors at round-off level say nothing about the order";
  EXPECT_NEAR(std::log2(e1 / e2), 4.0, 0.2);
  EXPECT_NEAR(std::log2(e2 / e3), 4.0, 0.2);
}

namespace {
SimulationSettings adaptive(double end_time) {
  SimulationSettings set;
  set.integrator = "dopri5";
  set.rtol = 1e-10;
  set.atol = 1e-12;
  set.end_time = end_time;
  set.output_interval = 0.05;
  return set;
}
}  // namespace

TEST(Dopri5InSimulator, AgreesWithRk4AtThePapersStep) {
  // The same chain (two-sided lines) by RK4 at h = 1e-4 and by DOPRI5 at tight tolerance: both errors
  // are far below 1e-7 here, so the trajectories must agree to that.
  const test::ChainAgainstRk4 r = test::runChainAgainstRk4(adaptive(1.0));
  ASSERT_EQ(r.rk4_rows, 21u);
  ASSERT_EQ(r.rows, r.rk4_rows);  // dense output lands on the same grid
  EXPECT_LT(r.worst_position, 1e-7);
  EXPECT_LT(r.steps, r.rk4_steps / 5);  // the point of adaptivity: far fewer steps
  std::cout << "[ dopri5 vs rk4 ] max position difference " << r.worst_position << " m; steps " << r.steps << " (+" << r.rejected
            << " rejected) vs " << r.rk4_steps << "\n";
}

TEST(Dopri5InSimulator, ConfigSelectsItAndRejectsTolerancesForRk4) {
  const std::string body =
      "[[virtual_body]]\nname = \"p\"\ntype = \"cartesian\"\n[[body]]\nname = \"b\"\nvirtual_body = \"p\"\nmass = 1.0\n"
      "position = [0.0, 10.0, 0.0]\n";
  const LoadedModel lm = loadModelString(
      "[simulation]\nend_time = 1.0\nintegrator = \"dopri5\"\nrtol = 1e-9\natol = 1e-11\nmax_step = 0.2\n" + body);
  EXPECT_EQ(lm.settings.integrator, "dopri5");
  EXPECT_EQ(lm.settings.rtol, 1e-9);
  EXPECT_EQ(lm.settings.max_step, 0.2);
  Trajectory tr;
  Simulator sim(lm.model, lm.settings, lm.initial_state);
  sim.run(&tr);
  // free fall is a quadratic: exact for a 5th-order method
  EXPECT_NEAR(tr.at(tr.rows() - 1, static_cast<std::size_t>(tr.column("b.y"))), 10.0 - 0.5 * 9.80665, 1e-12);
  EXPECT_EQ(tr.rows(), 101u);
  EXPECT_THROW((void)loadModelString("[simulation]\nend_time = 1.0\nrtol = 1e-9\n" + body), ConfigError);
}
