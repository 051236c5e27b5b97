// Dormand–Prince 5(4) as an integrator of the family (STYLE.md §13): observed order at a fixed step,
// exactness on polynomials, tolerance proportionality of the adaptive run, dense-output order, event
// times against closed forms, counted rejections, and a blow-up that ends in an error.
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <optional>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/dopri5.hpp"
#include "core/errors.hpp"
#include "tests/support/compare.hpp"

using namespace ppsim;
using ::testing::HasSubstr;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = std::numbers::pi;
// Order estimates log2(e(h)/e(h/2)) in the asymptotic range: within 0.2 of the theoretical order.
constexpr double kOrderTol = 0.2;
// "Exact" results: a few ulps per stage sum, over a handful of steps of O(1) values.
constexpr double kExactTol = 1e-13;

// Counts its own calls, so the integrator's bookkeeping can be checked from outside.
struct CountingOde : OdeFunction {
  long calls = 0;
};

// x'' = −x as a first-order system; from (1, 0) the solution is x = cos t, v = −sin t.
struct Oscillator : CountingOde {
  void derivative(double, const Eigen::VectorXd& x, Eigen::VectorXd& dx) override {
    ++calls;
    dx[0] = x[1];
    dx[1] = -x[0];
  }
};
Eigen::VectorXd oscillatorExact(double t) { return Eigen::Vector2d(std::cos(t), -std::sin(t)); }

// y_k' = t^k for k = 0..n−1: y_k = t^(k+1)/(k+1) from y = 0 (pure quadrature).
struct Monomials : CountingOde {
  void derivative(double t, const Eigen::VectorXd& y, Eigen::VectorXd& dy) override {
    ++calls;
    for (Eigen::Index k = 0; k < y.size(); ++k) dy[k] = std::pow(t, static_cast<double>(k));
  }
};

// Kepler problem with μ = 1: r'' = −r/|r|³, state (x, y, vx, vy).
struct Kepler : CountingOde {
  void derivative(double, const Eigen::VectorXd& s, Eigen::VectorXd& ds) override {
    ++calls;
    const double r = std::hypot(s[0], s[1]), r3 = r * r * r;
    ds << s[2], s[3], -s[0] / r3, -s[1] / r3;
  }
};

// Forces a fixed step h: infinite tolerances accept every step, h_max stops the growth.
Dopri5Options fixedStep(double h) {
  Dopri5Options o;
  o.rtol = o.atol = kInf;
  o.h_init = o.h_max = h;
  return o;
}

Dopri5Options tolerance(double tol) {
  Dopri5Options o;
  o.rtol = o.atol = tol;
  return o;
}

// Integrates (t, x) to t_end; returns the number of step() calls.
long integrate(Dopri5& dp, OdeFunction& f, double& t, Eigen::VectorXd& x, double t_end) {
  long n = 0;
  while (t < t_end) {
    dp.step(f, t, x, t_end);
    ++n;
  }
  return n;
}

double oscillatorErrorFixed(double h) {
  Oscillator f;
  Dopri5 dp(2, fixedStep(h));
  Eigen::VectorXd x = oscillatorExact(0.0);
  double t = 0.0;
  integrate(dp, f, t, x, 2.0);
  EXPECT_EQ(t, 2.0);
  return (x - oscillatorExact(t)).norm();
}

// First event of g from (t, x), integrating at most to t_end.
std::optional<double> firstEvent(Dopri5& dp, OdeFunction& f, double t, Eigen::VectorXd x, double t_end, const EventFunction& g) {
  double g_prev = g(t, x);
  while (t < t_end) {
    dp.step(f, t, x, t_end);
    if (auto te = dp.locateEvent(g, g_prev)) return te;
    g_prev = g(t, x);
  }
  return std::nullopt;
}

}  // namespace

TEST(Dopri5, FixedStepObservedOrderIsFive) {
  const double e1 = oscillatorErrorFixed(0.2), e2 = oscillatorErrorFixed(0.1), e3 = oscillatorErrorFixed(0.05);
  std::printf("fixed-step errors at t = 2: h=0.2 %.3e, h=0.1 %.3e, h=0.05 %.3e; orders %.3f %.3f\n", e1, e2, e3,
              std::log2(e1 / e2), std::log2(e2 / e3));
  EXPECT_GT(e3, 1e3 * std::numeric_limits<double>::epsilon()) << "errors at round-off level say nothing about the order";
  EXPECT_NEAR(std::log2(e1 / e2), 5.0, kOrderTol);
  EXPECT_NEAR(std::log2(e2 / e3), 5.0, kOrderTol);
}

TEST(Dopri5, FixedStepAdapterMatchesForcedFixedStep) {
  // The Integrator adapter and the adaptive class at infinite tolerance compute the same 5th-order
  // solution, so the trajectories agree to round-off.
  Oscillator f1, f2;
  const double h = 0.1;
  Dopri5 dp(2, fixedStep(h));
  Dopri5Fixed fixed(2);
  EXPECT_EQ(fixed.order(), 5);
  Eigen::VectorXd x1 = oscillatorExact(0.0), x2 = x1;
  double t1 = 0.0, t2 = 0.0;
  for (int k = 0; k < 20; ++k) {
    EXPECT_DOUBLE_EQ(dp.step(f1, t1, x1, 100.0), h);
    fixed.step(f2, t2, x2, h);
  }
  EXPECT_NEAR(t1, t2, kExactTol);
  EXPECT_TRUE(test::matricesNear(x1, x2, kExactTol));
  EXPECT_EQ(dp.rejectedSteps(), 0);
  // FSAL: 1 + 6 per step for the adaptive class, 6 per step for the adapter.
  EXPECT_EQ(f1.calls, 1 + 6 * 20);
  EXPECT_EQ(f2.calls, 6 * 20);
  EXPECT_EQ(dp.evaluations(), f1.calls);
}

TEST(Dopri5, ExactOnPolynomialsUpToDegreeFour) {
  // A method of order 5 integrates y' = p(t) exactly for deg p ≤ 4 (quadrature conditions Σ b_i c_i^(k−1) = 1/k,
  // k ≤ 5); the 6th condition fails, so t^5 is not exact: the check can fail.
  constexpr int kDegrees = 6;  // y_k' = t^k, k = 0..5
  Monomials f;
  Dopri5 dp(kDegrees, fixedStep(0.7));
  Eigen::VectorXd y = Eigen::VectorXd::Zero(kDegrees);
  double t = 0.0;
  integrate(dp, f, t, y, 2.1);
  for (int k = 0; k < kDegrees; ++k) {
    const double exact = std::pow(t, k + 1) / (k + 1);
    std::printf("t^%d: |y - exact| = %.3e\n", k, std::abs(y[k] - exact));
    if (k <= 4)
      EXPECT_NEAR(y[k], exact, kExactTol * exact) << "degree " << k;
    else
      EXPECT_GT(std::abs(y[k] - exact), 1e3 * kExactTol * exact) << "degree 5 is beyond order 5";
  }
}

TEST(Dopri5, DenseOutputExactOnQuarticsAndEndsOnTheSteps) {
  // Hairer's continuous extension has order 4: b_i(θ) satisfy Σ b_i(θ) c_i^(k−1) = θ^k/k for k ≤ 4, so
  // y' = t^k is reproduced exactly inside the step for k ≤ 3 (y quartic), and not for k = 4.
  Monomials f;
  Dopri5 dp(5, fixedStep(0.8));
  Eigen::VectorXd y = Eigen::VectorXd::Zero(5), out(5);
  double t = 0.0;
  dp.step(f, t, y, 10.0);
  dp.step(f, t, y, 10.0);  // the second step: t in [0.8, 1.6]
  ASSERT_DOUBLE_EQ(dp.lastStepStart(), 0.8);
  ASSERT_DOUBLE_EQ(dp.lastStepEnd(), 1.6);
  double quintic_err = 0.0;
  for (double theta : {0.0, 0.3, 0.5, 0.9, 1.0}) {
    const double s = 0.8 + 0.8 * theta;
    dp.denseOutput(s, out);
    for (int k = 0; k < 5; ++k) {
      const double exact = std::pow(s, k + 1) / (k + 1);
      if (k <= 3 || theta == 0.0 || theta == 1.0)
        EXPECT_NEAR(out[k], exact, kExactTol * exact) << "degree " << k << " at θ = " << theta;
      else
        quintic_err = std::max(quintic_err, std::abs(out[k] - exact));
    }
  }
  std::printf("dense output on y = t^5/5, interior: max error %.3e\n", quintic_err);
  EXPECT_GT(quintic_err, 1e3 * kExactTol) << "a quintic is beyond the extension's order 4";
}

TEST(Dopri5, DenseOutputLocalErrorIsOrderFive) {
  // One step from the exact state: the continuous extension has local error O(h^5) inside the step,
  // the 5th-order solution O(h^6) at its end.
  auto localErrors = [](double h) {
    Oscillator f;
    Dopri5 dp(2, fixedStep(h));
    const double t0 = 0.3;
    double t = t0;
    Eigen::VectorXd x = oscillatorExact(t0), out(2);
    dp.step(f, t, x, 10.0);
    double interior = 0.0;
    for (double theta : {0.25, 0.5, 0.75}) {
      dp.denseOutput(t0 + theta * h, out);
      interior = std::max(interior, (out - oscillatorExact(t0 + theta * h)).norm());
    }
    return std::pair{interior, (x - oscillatorExact(t)).norm()};
  };
  const auto [d1, s1] = localErrors(0.4);
  const auto [d2, s2] = localErrors(0.2);
  const auto [d3, s3] = localErrors(0.1);
  std::printf("dense local errors: %.3e %.3e %.3e (orders %.3f %.3f); step-end %.3e %.3e %.3e (orders %.3f %.3f)\n", d1, d2, d3,
              std::log2(d1 / d2), std::log2(d2 / d3), s1, s2, s3, std::log2(s1 / s2), std::log2(s2 / s3));
  EXPECT_NEAR(std::log2(d1 / d2), 5.0, kOrderTol);
  EXPECT_NEAR(std::log2(d2 / d3), 5.0, kOrderTol);
  EXPECT_NEAR(std::log2(s1 / s2), 6.0, kOrderTol);
  EXPECT_NEAR(std::log2(s2 / s3), 6.0, kOrderTol);
}

TEST(Dopri5, AdaptiveKeplerErrorScalesWithTolerance) {
  // e = 0.5 orbit, a = 1, μ = 1: start at periapsis r = a(1 − e) with speed √((1 + e)/(1 − e)) (vis-viva);
  // after one period T = 2π a^(3/2) the state returns to the start.
  const double e = 0.5, period = 2.0 * kPi;
  Eigen::VectorXd s0(4);
  s0 << 1.0 - e, 0.0, 0.0, std::sqrt((1.0 + e) / (1.0 - e));
  auto run = [&](double tol, long& steps) {
    Kepler f;
    Dopri5 dp(4, tolerance(tol));
    Eigen::VectorXd s = s0;
    double t = 0.0;
    steps = integrate(dp, f, t, s, period);
    EXPECT_EQ(t, period);
    EXPECT_EQ(dp.acceptedSteps(), steps);
    return (s - s0).norm();
  };
  long n1 = 0, n2 = 0, n3 = 0;
  const double e1 = run(1e-6, n1), e2 = run(1e-8, n2), e3 = run(1e-10, n3);
  std::printf("Kepler one period: tol 1e-6 err %.3e (%ld steps), 1e-8 err %.3e (%ld), 1e-10 err %.3e (%ld)\n", e1, n1, e2, n2, e3,
              n3);
  // Tolerance proportionality: local error ∝ tol per step, h ∝ tol^(1/5), global error ∝ h^5 ∝ tol, so
  // each factor 100 in tol is a factor ≈ 100 in error (allowed: 10^(2 ± 0.5)) and ≈ 100^(1/5) in steps.
  constexpr double kProportionalityTol = 0.5;  // in decades
  EXPECT_NEAR(std::log10(e1 / e2), 2.0, kProportionalityTol);
  EXPECT_NEAR(std::log10(e2 / e3), 2.0, kProportionalityTol);
  constexpr double kStepCountTol = 0.1;  // in decades, around 0.4 = log10(100^(1/5))
  EXPECT_NEAR(std::log10(static_cast<double>(n2) / static_cast<double>(n1)), 0.4, kStepCountTol);
  EXPECT_NEAR(std::log10(static_cast<double>(n3) / static_cast<double>(n2)), 0.4, kStepCountTol);
  // Meets the tolerance globally: error per step ≤ tol, accumulated over ~30-200 steps and amplified by the
  // orbit's linear phase drift (a period error grows into a position error), so a few hundred × tol.
  constexpr double kGlobalFactor = 1000.0;
  EXPECT_LT(e1, kGlobalFactor * 1e-6);
  EXPECT_LT(e2, kGlobalFactor * 1e-8);
  EXPECT_LT(e3, kGlobalFactor * 1e-10);
}

TEST(Dopri5, EveryAcceptedStepMeetsTheTolerance) {
  // The true local error of each accepted step, against the exact flow of x'' = −x from the step's start
  // (a rotation by h), in the integrator's own norm sqrt(mean((e_i / (atol + rtol·max(|x_i|, |x_new_i|)))²)).
  // The controller keeps the embedded 4th-order estimate ≤ 1; the propagated 5th-order solution is better.
  for (double tol : {1e-5, 1e-8, 1e-11}) {
    Oscillator f;
    Dopri5 dp(2, tolerance(tol));
    Eigen::VectorXd x = oscillatorExact(0.0);
    double t = 0.0, worst = 0.0;
    while (t < 10.0) {
      const Eigen::Vector2d x0 = x;
      const double h = dp.step(f, t, x, 10.0);
      const Eigen::Vector2d exact(x0[0] * std::cos(h) + x0[1] * std::sin(h), -x0[0] * std::sin(h) + x0[1] * std::cos(h));
      const Eigen::Array2d scale = tol + tol * x0.array().abs().max(x.array().abs());
      worst = std::max(worst, std::sqrt(((x - exact).array() / scale).square().mean()));
    }
    std::printf("oscillator tol %.0e: worst scaled local error %.3f over %ld steps\n", tol, worst, dp.acceptedSteps());
    EXPECT_LE(worst, 1.0) << "tol " << tol;
    EXPECT_GT(worst, 1e-3) << "tol " << tol << ": the steps are not needlessly small";
  }
}

TEST(Dopri5, AdaptiveDenseOutputFollowsTheOscillator) {
  // Over ten units of time, sampling the dense output inside every step: the error stays within a
  // small multiple of the tolerance everywhere, not only at the step ends.
  const double tol = 1e-9;
  Oscillator f;
  Dopri5 dp(2, tolerance(tol));
  Eigen::VectorXd x = oscillatorExact(0.0), out(2);
  double t = 0.0, worst_interior = 0.0, worst_end = 0.0;
  while (t < 10.0) {
    dp.step(f, t, x, 10.0);
    worst_end = std::max(worst_end, (x - oscillatorExact(t)).norm());
    for (double theta : {0.2, 0.5, 0.8}) {
      const double s = dp.lastStepStart() + theta * (dp.lastStepEnd() - dp.lastStepStart());
      dp.denseOutput(s, out);
      worst_interior = std::max(worst_interior, (out - oscillatorExact(s)).norm());
    }
  }
  std::printf("oscillator tol %.0e: worst step-end error %.3e, worst interior dense error %.3e, %ld steps\n", tol, worst_end,
              worst_interior, dp.acceptedSteps());
  constexpr double kGlobalFactor = 100.0;  // as for Kepler: accumulated per-step errors
  EXPECT_LT(worst_end, kGlobalFactor * tol);
  EXPECT_LT(worst_interior, kGlobalFactor * tol);
}

TEST(Dopri5, EventAtTheZeroOfCosine) {
  // x = cos t first crosses zero at t = π/2.
  Oscillator f;
  Dopri5 dp(2, tolerance(1e-12));
  const auto te = firstEvent(dp, f, 0.0, oscillatorExact(0.0), 10.0, [](double, const Eigen::VectorXd& x) { return x[0]; });
  ASSERT_TRUE(te.has_value());
  std::printf("cos zero: t_e − π/2 = %.3e\n", *te - kPi / 2);
  constexpr double kEventTol = 1e-10;  // the brief's accuracy: solution error (~tol) + bracket (1e-12)
  EXPECT_NEAR(*te, kPi / 2, kEventTol);
  EXPECT_GE(*te, kPi / 2 - dp.options().event_tol) << "the returned time lies past the crossing";
}

TEST(Dopri5, EventFallingBodyReachesTheGround) {
  // y'' = −g from height y0 with upward speed v0: y = y0 + v0 t − g t²/2 reaches 0 at
  // t = (v0 + √(v0² + 2 g y0)) / g. A quadratic in t is inside the order of both solution and dense output.
  constexpr double kG = 9.80665, y0 = 25.0, v0 = 4.0;
  struct Fall : CountingOde {
    void derivative(double, const Eigen::VectorXd& s, Eigen::VectorXd& ds) override {
      ++calls;
      ds << s[1], -kG;
    }
  } f;
  Dopri5 dp(2);
  const auto te = firstEvent(dp, f, 0.0, Eigen::Vector2d(y0, v0), 100.0, [](double, const Eigen::VectorXd& s) { return s[0]; });
  ASSERT_TRUE(te.has_value());
  const double exact = (v0 + std::sqrt(v0 * v0 + 2.0 * kG * y0)) / kG;
  std::printf("falling body: t_e = %.15f, exact %.15f, diff %.3e (%ld steps)\n", *te, exact, *te - exact, dp.acceptedSteps());
  constexpr double kEventTol = 1e-10;
  EXPECT_NEAR(*te, exact, kEventTol);
  Eigen::VectorXd s(2);
  dp.denseOutput(*te, s);
  constexpr double kImpactSpeedTol = kG * kEventTol;  // v is exact on the dense output; only t_e errs
  EXPECT_NEAR(s[1], v0 - kG * exact, kImpactSpeedTol) << "impact speed from the dense output";
}

TEST(Dopri5, EventRefinementIsFastAndWithinTheBracketTolerance) {
  // One long fixed step (h = 1.4) and g = x − 0.9 on the dense output: the root of the dense polynomial
  // itself, found here by plain bisection, is matched within event_tol, in few evaluations of g.
  Oscillator f;
  Dopri5 dp(2, fixedStep(1.4));
  double t = 0.0;
  Eigen::VectorXd x = oscillatorExact(0.0), s(2);
  dp.step(f, t, x, 10.0);
  int calls = 0;
  const EventFunction g = [&](double, const Eigen::VectorXd& v) {
    ++calls;
    return v[0] - 0.9;
  };
  const auto te = dp.locateEvent(g, 1.0 - 0.9);
  ASSERT_TRUE(te.has_value());
  const int illinois_calls = calls;
  double a = dp.lastStepStart(), b = dp.lastStepEnd();
  for (int k = 0; k < 100; ++k) {
    const double m = 0.5 * (a + b);
    dp.denseOutput(m, s);
    (g(m, s) > 0.0 ? a : b) = m;
  }
  std::printf("event refinement: %d evaluations of g, t_e − bisection root = %.3e\n", illinois_calls, *te - a);
  EXPECT_NEAR(*te, a, dp.options().event_tol);
  dp.denseOutput(*te, s);
  EXPECT_LE(g(*te, s), 0.0) << "the returned time is past the crossing";
  // Illinois converges superlinearly (order ≈ 1.44): about ten evaluations from a bracket of 1.4 s to 1e-12 s;
  // plain regula falsi needs 37 here, bisection 41.
  constexpr int kMaxIllinoisCalls = 15;
  EXPECT_LE(illinois_calls, kMaxIllinoisCalls);
}

TEST(Dopri5, EventSamplingSeesTwoCrossingsInOneStep) {
  // One fixed step over [π − 0.15, π + 0.15]: x = cos t dips below −0.995 between t = π ∓ acos(0.995), so
  // g = x + 0.995 is positive at both ends. The end signs alone miss it; sampling finds the first root.
  Oscillator f;
  const double t0 = kPi - 0.15, h = 0.3;
  Dopri5 dp(2, fixedStep(h));
  double t = t0;
  Eigen::VectorXd x = oscillatorExact(t0);
  dp.step(f, t, x, 10.0);
  const EventFunction g = [](double, const Eigen::VectorXd& s) { return s[0] + 0.995; };
  const double g0 = std::cos(t0) + 0.995;
  ASSERT_GT(g0, 0.0);
  ASSERT_GT(g(t, x), 0.0);
  EXPECT_FALSE(dp.locateEvent(g, g0).has_value());
  const auto te = dp.locateEvent(g, g0, 16);
  ASSERT_TRUE(te.has_value());
  const double exact = kPi - std::acos(0.995);
  std::printf("double crossing: t_e − exact = %.3e\n", *te - exact);
  // One step of h = 0.3: the dense error (≈ 1e-6 in x, from the order-5 constant measured above) becomes
  // ≈ 1e-5 in t where |dx/dt| = sin(0.1) ≈ 0.1.
  constexpr double kCoarseEventTol = 1e-4;
  EXPECT_NEAR(*te, exact, kCoarseEventTol);
  EXPECT_LT(*te, kPi) << "the first of the two crossings";
}

TEST(Dopri5, RejectionsOnAStiffTransientAreCounted) {
  // y' = −λ(y − cos t), y(0) = 0 (Prothero-Robinson type): y = (λ² cos t + λ sin t − λ² e^(−λt))/(1 + λ²).
  // After the transient (1/λ) the step is limited by explicit stability, |hλ| ≈ 3.3, not by accuracy: the
  // plain I-controller oscillates there with frequent rejections, the PI controller (β = 0.04) damps it
  // (Hairer & Wanner, Solving ODE II §IV.2).
  constexpr double kLambda = 1000.0;
  struct Stiff : CountingOde {
    void derivative(double t, const Eigen::VectorXd& y, Eigen::VectorXd& dy) override {
      ++calls;
      dy[0] = -kLambda * (y[0] - std::cos(t));
    }
  };
  const double tol = 1e-3, t_end = 2.0;
  auto run = [&](double beta) {
    Dopri5Options o = tolerance(tol);
    o.beta = beta;
    Dopri5 dp(1, o);
    Stiff f;
    Eigen::VectorXd y = Eigen::VectorXd::Zero(1);
    double t = 0.0;
    const long calls = integrate(dp, f, t, y, t_end);
    const double l2 = kLambda * kLambda;
    const double exact = (l2 * std::cos(t) + kLambda * std::sin(t) - l2 * std::exp(-kLambda * t)) / (1.0 + l2);
    std::printf("stiff transient, beta %.2f: %ld accepted, %ld rejected, %ld evaluations, error %.3e\n", beta, dp.acceptedSteps(),
                dp.rejectedSteps(), dp.evaluations(), std::abs(y[0] - exact));
    EXPECT_EQ(dp.acceptedSteps(), calls);
    // Bookkeeping: f(t0) + Hairer's starting step + 6 per attempt (FSAL reuses the 7th stage).
    EXPECT_EQ(dp.evaluations(), f.calls);
    EXPECT_EQ(f.calls, 2 + 6 * (dp.acceptedSteps() + dp.rejectedSteps()));
    // Contractive problem: local errors are damped, the global error stays within a few × tol.
    constexpr double kGlobalFactor = 10.0;
    EXPECT_NEAR(y[0], exact, kGlobalFactor * tol) << "rejections keep the run stable and accurate";
    return static_cast<double>(dp.rejectedSteps()) / static_cast<double>(dp.acceptedSteps());
  };
  const double rejected_i = run(0.0), rejected_pi = run(0.04);
  EXPECT_GT(rejected_i, 0.05) << "the I-controller is rejected often at the stability limit";
  EXPECT_LT(rejected_pi, 0.2 * rejected_i) << "the PI controller rejects far fewer steps";
}

TEST(Dopri5, BlowUpEndsWithTheMinimumStepError) {
  // y' = y², y(0) = 1: y = 1/(1 − t) blows up at t = 1. The step must shrink to h_min and throw,
  // not return NaN or hang. The numerical pole sits near t = 1 shifted by the accumulated relative error
  // (≈ rtol), so the stop is near 1, on either side.
  struct Riccati : CountingOde {
    void derivative(double, const Eigen::VectorXd& y, Eigen::VectorXd& dy) override {
      ++calls;
      dy[0] = y[0] * y[0];
    }
  } f;
  Dopri5 dp(1);
  const double h_min = dp.options().h_min;
  Eigen::VectorXd y = Eigen::VectorXd::Ones(1);
  double t = 0.0;
  EXPECT_THAT([&] { integrate(dp, f, t, y, 2.0); }, ::testing::ThrowsMessage<SimulationError>(::testing::AllOf(
                                                        HasSubstr("below h_min"), HasSubstr("at t = "), HasSubstr("step h = "))));
  std::printf("blow-up: stopped at t = %.15f (t − 1 = %.3e), y = %.3e, %ld accepted, %ld rejected\n", t, t - 1.0, y[0],
              dp.acceptedSteps(), dp.rejectedSteps());
  EXPECT_TRUE(std::isfinite(y[0]));
  // Stopped by h_min, not by the resolution of t: one shrink (≥ fac_min) took h below h_min.
  EXPECT_LT(dp.nextStepSize(), h_min);
  EXPECT_GE(dp.nextStepSize(), dp.options().fac_min * h_min);
  EXPECT_GT(y[0], 1e9) << "the integration followed the blow-up before giving up";
  constexpr double kPoleShiftTol = 1e-6;  // ≫ rtol = 1e-8 times the O(10²) steps' accumulated relative error
  EXPECT_NEAR(t, 1.0, kPoleShiftTol);
  EXPECT_EQ(dp.evaluations(), f.calls);
  EXPECT_LT(dp.acceptedSteps() + dp.rejectedSteps(), 10'000) << "the geometric approach to the pole is short";
}

TEST(Dopri5, NonFiniteDerivativeEndsWithAnErrorNotANaN) {
  // y' = 1 for t < 1 and NaN beyond (a model that breaks down): trial steps across t = 1 are rejected
  // until h < h_min, the state stays finite and exact (y = t), and the message says why.
  struct BreaksAtOne : OdeFunction {
    void derivative(double t, const Eigen::VectorXd&, Eigen::VectorXd& dy) override {
      dy[0] = t < 1.0 ? 1.0 : std::numeric_limits<double>::quiet_NaN();
    }
  } f;
  Dopri5 dp(1);
  Eigen::VectorXd y = Eigen::VectorXd::Zero(1);
  double t = 0.0;
  EXPECT_THAT([&] { integrate(dp, f, t, y, 2.0); },
              ::testing::ThrowsMessage<SimulationError>(::testing::AllOf(HasSubstr("below h_min"), HasSubstr("not finite"))));
  EXPECT_GT(dp.rejectedSteps(), 0);
  EXPECT_LT(t, 1.0);
  EXPECT_GT(t, 1.0 - 1e3 * dp.options().h_min) << "it got as close to the breakdown as h_min allows";
  EXPECT_NEAR(y[0], t, kExactTol);
}

TEST(Dopri5, StartingStepScalesLikeTolToTheOneFifth) {
  // Hairer's starting step h ≈ (0.01 / ‖f'‖)^(1/5) in the tolerance-scaled norm, so h ∝ tol^(1/5): eight decades
  // of tolerance are 8/5 decades of h. The first step is accepted, and within the controller's growth limit
  // fac_max of the step that follows.
  std::vector<double> h1;
  for (double tol : {1e-4, 1e-12}) {
    Oscillator f;
    Dopri5 dp(2, tolerance(tol));
    Eigen::VectorXd x = oscillatorExact(0.0);
    double t = 0.0;
    h1.push_back(dp.step(f, t, x, 10.0));
    const double h2 = dp.step(f, t, x, 10.0);
    EXPECT_EQ(dp.rejectedSteps(), 0) << "tol " << tol;
    EXPECT_GT(h1.back(), h2 / dp.options().fac_max) << "tol " << tol;
  }
  std::printf("starting steps: %.3e (tol 1e-4), %.3e (tol 1e-12)\n", h1[0], h1[1]);
  EXPECT_NEAR(std::log10(h1[0] / h1[1]), 8.0 / 5.0, 0.1);
}

TEST(Dopri5, StepsLandOnTMaxAndRespectHMax) {
  Oscillator f;
  Dopri5Options o = tolerance(1e-6);
  o.h_max = 0.07;
  Dopri5 dp(2, o);
  Eigen::VectorXd x = oscillatorExact(0.0);
  double t = 0.0;
  double largest = 0.0;
  for (double t_out : {0.5, 1.0, 1.25, 3.0}) {
    while (t < t_out) largest = std::max(largest, dp.step(f, t, x, t_out));
    EXPECT_EQ(t, t_out);
    EXPECT_EQ(dp.lastStepEnd(), t_out);
  }
  EXPECT_LE(largest, o.h_max * (1.0 + 1e-12)) << "h_max holds up to round-off";
  EXPECT_THROW(dp.step(f, t, x, t), std::invalid_argument);
}

TEST(Dopri5, StateChangedByTheCallerRestartsTheStep) {
  // After a step the caller resets the state (an impact, say): the stored last stage f(t, x_old) must not
  // be reused. From x = (0, 1) at t1 the exact solution is x = sin(t − t1).
  Oscillator f;
  Dopri5Options o = fixedStep(0.1);
  Dopri5 dp(2, o);
  Eigen::VectorXd x = oscillatorExact(0.0);
  double t = 0.0;
  dp.step(f, t, x, 10.0);
  const double t1 = t;
  x << 0.0, 1.0;
  const long before = f.calls;
  dp.step(f, t, x, 10.0);
  EXPECT_EQ(f.calls - before, 7) << "f(t, x) re-evaluated, then 6 stages";
  // One step of h = 0.1 from the exact state: local error 2.8e-10 (DenseOutputLocalErrorIsOrderFive); a reused
  // stale stage would be wrong by O(h).
  constexpr double kOneStepTol = 1e-9;
  EXPECT_TRUE(test::matricesNear(x, Eigen::Vector2d(std::sin(t - t1), std::cos(t - t1)), kOneStepTol));
  dp.step(f, t, x, 10.0);
  EXPECT_EQ(f.calls - before, 13) << "continuing: FSAL, 6 per step";
}

TEST(Dopri5, RefreshedLastStageFollowsAChangedRightHandSide) {
  // The caller changes f between steps (a discrete state, such as a parachute starting to inflate) but
  // not (t, x): FSAL would reuse f_old(t, x). Here f switches from x' = 0 to x' = 1, which one step
  // integrates exactly (x + h) only if its first stage is the new f; the stale stage would give
  // x + (1 − b1) h, b1 = 35/384.
  struct Switch : CountingOde {
    double rate = 0.0;
    void derivative(double, const Eigen::VectorXd&, Eigen::VectorXd& dx) override {
      ++calls;
      dx[0] = rate;
    }
  } f;
  Dopri5 dp(1, fixedStep(0.1));
  Eigen::VectorXd x = Eigen::VectorXd::Ones(1);  // not 0: the infinite rtol of fixedStep times |x| = 0 is NaN
  double t = 0.0;
  dp.step(f, t, x, 10.0);
  f.rate = 1.0;
  const long before = f.calls;
  dp.refreshLastStage(f);
  EXPECT_EQ(f.calls - before, 1);
  dp.step(f, t, x, 10.0);
  EXPECT_EQ(f.calls - before, 7) << "the refreshed stage is reused, then 6 stages";
  EXPECT_NEAR(x[0], 1.1, kExactTol);
}

TEST(Dopri5, MaxStepsStopsALongRun) {
  Oscillator f;
  Dopri5Options o = tolerance(1e-8);
  o.max_steps = 5;
  Dopri5 dp(2, o);
  Eigen::VectorXd x = oscillatorExact(0.0);
  double t = 0.0;
  EXPECT_THAT([&] { integrate(dp, f, t, x, 100.0); }, ::testing::ThrowsMessage<SimulationError>(HasSubstr("max_steps = 5")));
  EXPECT_EQ(dp.acceptedSteps() + dp.rejectedSteps(), 5);
}

TEST(Dopri5, RejectsBadInput) {
  EXPECT_THAT([] { Dopri5(0); }, ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("dimension")));
  Dopri5Options o;
  o.atol = 0.0;
  EXPECT_THAT([&] { Dopri5(2, o); }, ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("atol")));
  o = {};
  o.fac_max = 0.5;
  EXPECT_THAT([&] { Dopri5(2, o); }, ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("fac_max")));
  Dopri5 dp(2);
  Eigen::VectorXd out(2);
  EXPECT_THROW(dp.denseOutput(0.0, out), std::logic_error);
  Oscillator f;
  Eigen::VectorXd wrong(3);
  double t = 0.0;
  EXPECT_THROW(dp.step(f, t, wrong, 1.0), std::invalid_argument);
}
