// SUNDIALS CVODE (BDF) as an Integrator (STYLE.md §13): a stiff damped spring that follows a slow load, against
// its closed form, with steps far beyond an explicit method's stability boundary (ω h ≫ 3.3); the interpolant
// (exact at both ends, accurate inside), an event located on it, a restart after the caller changed the state,
// stop times, errors; and the Simulator with integrator = "cvode" against RK4 at the paper's step.
#include <cmath>
#include <iostream>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/adaptive.hpp"
#include "core/config/config.hpp"
#include "core/cvode.hpp"
#include "core/dopri5.hpp"
#include "core/errors.hpp"
#include "core/simulator.hpp"
#include "tests/support/chain_vs_rk4.hpp"
#include "tests/support/models.hpp"

using namespace ppsim;
using ::testing::HasSubstr;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// x'' + 2ζω x' + ω² x = ω² sin t from rest: a stiff spring-damper (ω = 1000 rad/s, ζ = 0.9)
// dragged by a slow load. Closed form: the particular solution A sin t + B cos t plus the decaying transient.
struct StiffSpring : OdeFunction {
  static constexpr double w = 1000.0, zeta = 0.9;
  long calls = 0;
  void derivative(double t, const Eigen::VectorXd& x, Eigen::VectorXd& dx) override {
    ++calls;
    dx[0] = x[1];
    dx[1] = w * w * (std::sin(t) - x[0]) - 2.0 * zeta * w * x[1];
  }
  static Eigen::Vector2d exact(double t) {
    const double k = w * w, c = 2.0 * zeta * w, d = (k - 1.0) * (k - 1.0) + c * c;
    const double A = k * (k - 1.0) / d, B = -k * c / d;
    const double wd = w * std::sqrt(1.0 - zeta * zeta), s = zeta * w;
    const double C1 = -B, C2 = (s * C1 - A) / wd;  // x(0) = 0, x'(0) = 0
    const double e = std::exp(-s * t), cs = std::cos(wd * t), sn = std::sin(wd * t);
    const double x = A * std::sin(t) + B * std::cos(t) + e * (C1 * cs + C2 * sn);
    const double v = A * std::cos(t) - B * std::sin(t) + e * ((-s * C1 + wd * C2) * cs + (-s * C2 - wd * C1) * sn);
    return {x, v};
  }
};

// x'' = −x from (1, 0): x = cos t.
struct Oscillator : OdeFunction {
  void derivative(double, const Eigen::VectorXd& x, Eigen::VectorXd& dx) override {
    dx[0] = x[1];
    dx[1] = -x[0];
  }
};

CvodeOptions tolerances(double rtol, double atol) {
  CvodeOptions o;
  o.rtol = rtol;
  o.atol = atol;
  return o;
}

}  // namespace

TEST(Cvode, StiffSpringFollowsItsClosedFormWithStepsBeyondExplicitStability) {
  StiffSpring f;
  Cvode cv(2, tolerances(1e-6, 1e-8));
  Eigen::VectorXd x = Eigen::Vector2d::Zero();
  double t = 0.0, worst = 0.0, largest_wh = 0.0;
  std::vector<double> wh_late;
  while (t < 10.0) {
    const double h = cv.step(f, t, x, 10.0);
    worst = std::max(worst, std::abs(x[0] - StiffSpring::exact(t)[0]));
    largest_wh = std::max(largest_wh, StiffSpring::w * h);
    if (t > 1.0) wh_late.push_back(StiffSpring::w * h);
  }
  EXPECT_EQ(t, 10.0);
  EXPECT_LT(worst, 1e-4);  // on an amplitude of 1
  std::sort(wh_late.begin(), wh_late.end());
  const double median_wh = wh_late[wh_late.size() / 2];
  EXPECT_GT(median_wh, 3.3);  // beyond dopri5's stability boundary, |ω h| ≈ 3.3
  // The explicit method at the same tolerance is held at that boundary: many times the steps.
  StiffSpring g;
  Dopri5Options o;
  o.rtol = 1e-6;
  o.atol = 1e-8;
  Dopri5 dp(2, o);
  Eigen::VectorXd y = Eigen::Vector2d::Zero();
  double s = 0.0;
  while (s < 10.0) dp.step(g, s, y, 10.0);
  EXPECT_GT(dp.acceptedSteps(), 5 * cv.acceptedSteps());
  std::cout << "[ cvode ] stiff spring: max |x - exact| " << worst << ", median w h after t = 1: " << median_wh << ", largest "
            << largest_wh << "; steps " << cv.acceptedSteps() << " (+" << cv.rejectedSteps() << " rejected), " << f.calls
            << " evaluations, " << cv.jacobians() << " Jacobians; dopri5: " << dp.acceptedSteps() << " steps, " << g.calls
            << " evaluations\n";
}

TEST(Cvode, GlobalErrorFallsWithTheTolerance) {
  double err[2];
  const double tol[2] = {1e-6, 1e-9};
  for (int i = 0; i < 2; ++i) {
    StiffSpring f;
    Cvode cv(2, tolerances(tol[i], tol[i] * 1e-3));
    Eigen::VectorXd x = Eigen::Vector2d::Zero();
    double t = 0.0;
    err[i] = 0.0;
    while (t < 3.0) {
      cv.step(f, t, x, 3.0);
      err[i] = std::max(err[i], std::abs(x[0] - StiffSpring::exact(t)[0]));
    }
  }
  EXPECT_LT(err[1], err[0] / 100.0);  // 1000× tighter tolerance: at least 100× smaller error
}

TEST(Cvode, InterpolantIsExactAtTheEndsAndAccurateInside) {
  Oscillator f;
  Cvode cv(2, tolerances(1e-10, 1e-12));
  Eigen::VectorXd x(2), out(2), before(2);
  x << 1.0, 0.0;
  double t = 0.0, worst_inside = 0.0;
  while (t < 6.0) {
    before = x;
    cv.step(f, t, x, 6.0);
    const double a = cv.lastStepStart(), b = cv.lastStepEnd();
    EXPECT_EQ(b, t);
    cv.interpolate(a, out);
    EXPECT_LT((out - before).cwiseAbs().maxCoeff(), 1e-15);
    cv.interpolate(b, out);
    EXPECT_LT((out - x).cwiseAbs().maxCoeff(), 1e-15);
    for (double th : {0.25, 0.5, 0.75}) {
      const double tm = a + th * (b - a);
      cv.interpolate(tm, out);
      worst_inside = std::max(worst_inside, std::abs(out[0] - std::cos(tm)));
    }
    ASSERT_TRUE(cv.lastErrorNorm().has_value());
    EXPECT_LE(*cv.lastErrorNorm(), 1.0 + 1e-12);  // CVODE's own test on the accepted step
  }
  EXPECT_LT(worst_inside, 1e-7);
}

TEST(Cvode, EventOnTheInterpolantAtTheZeroOfCosine) {
  Oscillator f;
  Cvode cv(2, tolerances(1e-10, 1e-12));
  Eigen::VectorXd x(2), out(2);
  x << 1.0, 0.0;
  double t = 0.0, g_start = 1.0, te = kInf;
  while (t < 3.0 && te == kInf) {
    cv.step(f, t, x, 3.0);
    if (g_start > 0.0 && x[0] <= 0.0) {
      te = locateCrossing(
          [&](double s) {
            cv.interpolate(s, out);
            return -out[0];
          },
          cv.lastStepStart(), -g_start, cv.lastStepEnd(), -x[0], 1e-12);
    }
    g_start = x[0];
  }
  EXPECT_NEAR(te, std::numbers::pi / 2.0, 1e-8);
}

TEST(Cvode, StopTimeIsMetExactlyAndAChangedStateRestarts) {
  // A step never passes t_max and ends on it; after the caller halves the state (an event), the solution is
  // that of the new initial-value problem: x = cos(t)/2 continued.
  Oscillator f;
  Cvode cv(2, tolerances(1e-10, 1e-12));
  Eigen::VectorXd x(2);
  x << 1.0, 0.0;
  double t = 0.0;
  for (double stop : {0.3, 0.7, 1.0}) {
    while (t < stop) {
      cv.step(f, t, x, stop);
      EXPECT_LE(t, stop);
    }
    EXPECT_EQ(t, stop);
  }
  x *= 0.5;
  cv.restart();
  while (t < 2.0) cv.step(f, t, x, 2.0);
  EXPECT_NEAR(x[0], 0.5 * std::cos(2.0), 1e-8);
  EXPECT_NEAR(x[1], -0.5 * std::sin(2.0), 1e-8);
  EXPECT_THROW(cv.step(f, t, x, 2.0), std::invalid_argument);  // t_max ≤ t
}

TEST(Cvode, FailuresAreErrorsNotNaNs) {
  struct Throws : OdeFunction {
    void derivative(double t, const Eigen::VectorXd&, Eigen::VectorXd& dx) override {
      if (t > 0.5) throw SimulationError("diverged at t > 0.5");
      dx.setOnes();
    }
  } thrower;
  Cvode a(1, tolerances(1e-8, 1e-10));
  Eigen::VectorXd x = Eigen::VectorXd::Zero(1);
  double t = 0.0;
  EXPECT_THROW(
      {
        while (t < 1.0) a.step(thrower, t, x, 1.0);
      },
      SimulationError);
  struct Nan : OdeFunction {
    void derivative(double, const Eigen::VectorXd& x, Eigen::VectorXd& dx) override {
      dx[0] = x[0] > 2.0 ? std::nan("") : x[0] * x[0];  // blows up at t = 1 from x = 1 (x = 1/(1 − t))
    }
  } nan;
  Cvode b(1, tolerances(1e-8, 1e-10));
  x.setOnes();
  t = 0.0;
  try {
    while (t < 1.0) b.step(nan, t, x, 1.0);
    FAIL() << "no error";
  } catch (const SimulationError& e) {
    EXPECT_THAT(e.what(), HasSubstr("CVODE failed"));
  }
  EXPECT_THROW(Cvode(0), std::invalid_argument);
  EXPECT_THROW(Cvode(2, tolerances(-1.0, 1e-6)), std::invalid_argument);
}

TEST(Cvode, StepAndInterpolateDoNotAllocate) {
  StiffSpring f;
  Cvode cv(2, tolerances(1e-7, 1e-10));
  Eigen::VectorXd x = Eigen::Vector2d::Zero(), out(2);
  double t = 0.0;
  cv.step(f, t, x, 1.0);
  Eigen::internal::set_is_malloc_allowed(false);
  for (int i = 0; i < 50 && t < 1.0; ++i) {
    cv.step(f, t, x, 1.0);
    cv.interpolate(0.5 * (cv.lastStepStart() + cv.lastStepEnd()), out);
  }
  cv.restart();
  cv.step(f, t, x, 1.0);
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_GT(t, 0.0);
}

namespace {
SimulationSettings cvodeSettings(double end_time) {
  SimulationSettings set;
  set.integrator = "cvode";
  set.rtol = 1e-10;
  set.atol = 1e-12;
  set.max_step = kInf;
  set.end_time = end_time;
  set.output_interval = 0.05;
  return set;
}
}  // namespace

TEST(CvodeInSimulator, AgreesWithRk4AtThePapersStep) {
  const test::ChainAgainstRk4 r = test::runChainAgainstRk4(cvodeSettings(1.0));
  ASSERT_EQ(r.rk4_rows, 21u);
  ASSERT_EQ(r.rows, r.rk4_rows);  // the interpolant lands on the same grid
  EXPECT_LT(r.worst_position, 1e-6);
  std::cout << "[ cvode vs rk4 ] max position difference " << r.worst_position << " m; steps " << r.steps << " (+" << r.rejected
            << " rejected) vs " << r.rk4_steps << "\n";
}

TEST(CvodeInSimulator, ConfigSelectsItAndNamesTheChoices) {
  const std::string body =
      "[[virtual_body]]\nname = \"p\"\ntype = \"cartesian\"\n[[body]]\nname = \"b\"\nvirtual_body = \"p\"\nmass = 1.0\n"
      "position = [0.0, 10.0, 0.0]\n";
  const LoadedModel lm =
      loadModelString("[simulation]\nend_time = 1.0\nintegrator = \"cvode\"\nrtol = 1e-9\natol = 1e-11\nmax_step = 0.5\n" + body);
  EXPECT_EQ(lm.settings.integrator, "cvode");
  EXPECT_TRUE(isAdaptiveIntegrator(lm.settings.integrator));
  Trajectory tr;
  Simulator sim(lm.model, lm.settings, lm.initial_state);
  sim.run(&tr);
  EXPECT_EQ(tr.rows(), 101u);
  EXPECT_NEAR(tr.at(tr.rows() - 1, static_cast<std::size_t>(tr.column("b.y"))), 10.0 - 0.5 * 9.80665, 1e-7);
  try {
    (void)loadModelString("[simulation]\nend_time = 1.0\nintegrator = \"bdf\"\n" + body);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("\"cvode\""));
    EXPECT_THAT(e.what(), HasSubstr("simulation.integrator"));
  }
  SimulationSettings bad;
  bad.integrator = "rk4";
  EXPECT_THROW((void)makeAdaptiveIntegrator(bad, 2), std::invalid_argument);
}

TEST(CvodeInSimulator, EventsAreLocatedAsWithDopri5) {
  // The bungee model (a cord going taut, a depth reached, …): every key time located on CVODE's interpolant
  // agrees with dopri5's at tight tolerances (both far below 1e-7 s from the exact instants here).
  LoadedModel lm = loadModelFile(std::string(PPSIM_SOURCE_DIR) + "/tests/configs/mc/bungee_events.toml");
  ASSERT_EQ(lm.settings.integrator, "dopri5");
  Simulator a(lm.model, lm.settings, lm.initial_state);
  a.run(nullptr);
  lm.settings.integrator = "cvode";
  lm.settings.rtol = 1e-11;
  lm.settings.atol = 1e-13;
  Simulator b(lm.model, lm.settings, lm.initial_state);
  b.run(nullptr);
  ASSERT_GE(a.keyTimes().size(), 2u);
  ASSERT_EQ(b.keyTimes().size(), a.keyTimes().size());
  for (std::size_t k = 0; k < a.keyTimes().size(); ++k) {
    EXPECT_EQ(b.keyTimes()[k].name, a.keyTimes()[k].name);
    EXPECT_NEAR(b.keyTimes()[k].time, a.keyTimes()[k].time, 1e-7) << a.keyTimes()[k].name;
  }
}
