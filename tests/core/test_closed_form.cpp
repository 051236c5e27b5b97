// Closed-form checks of whole simulations (STYLE §12): free fall, the pendulum period (exact, via the
// complete elliptic integral), a damped mass on an elastic line, and the torque-free axisymmetric body.
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "core/data.hpp"
#include "core/dynamics.hpp"
#include "core/initial.hpp"
#include "core/kinematics.hpp"
#include "core/model.hpp"
#include "core/simulator.hpp"
#include "tests/support/builders.hpp"

using namespace ppsim;
using namespace ppsim::test;

namespace {

constexpr double kG = 9.80665;  // standard gravity [m/s^2], the Model default

// RK4 integrates ẍ = const exactly (x is a quadratic in t), so only round-off is left: at most about one
// ulp of the scale per step, over the 2000 steps of the run.
constexpr double kFreeFallRoundoff = 2000 * std::numeric_limits<double>::epsilon();
// 6-DOF free fall: the root's coordinates are p_cm − R(t)c, not a polynomial in t, so RK4's truncation
// error (≈ (ωh)^4 ω t / 120 ≈ 1e-10 at ωh = 6e-3, t = 2 s) enters; measured well below it.
constexpr double kFreeFall6DofTol = 1e-10;
// The requirement on the measured pendulum period.
constexpr double kPeriodTol = 1e-6;
// RK4 at ωh ≈ 3e-3 over 10 periods: global error ≈ t ω (ωh)^4 / 120 ≈ 5e-11 of the amplitude; 1e-8
// leaves margin and still fails at a wrong frequency or damping by 1e-7 relative.
constexpr double kOscillatorTol = 1e-8;
// Two force paths of the same line (Eq. 18 on d vs a two-point line): round-off only, amplified a little
// along the trajectory.
constexpr double kSameLineTol = 1e-9;
// Motion that symmetry keeps in a plane (or on a line): only round-off may leave it.
constexpr double kPlanarTol = 1e-12;
// Torque-free body: rates ≈ 4 rad/s at h = 1e-4, RK4 error ≈ (ωh)^4 ω t ≈ 1e-13 relative; margin 1e3.
constexpr double kTorqueFreeTol = 1e-10;

// Complete elliptic integral of the first kind by the arithmetic-geometric mean:
// K(k) = π / (2 AGM(1, sqrt(1 − k²))) (Abramowitz & Stegun 17.6).
double ellipticK(double k) {
  double a = 1.0, b = std::sqrt(1.0 - k * k);
  for (int it = 0; it < 40 && std::abs(a - b) > 4.0 * std::numeric_limits<double>::epsilon() * a; ++it) {
    const double an = 0.5 * (a + b);
    b = std::sqrt(a * b);
    a = an;
  }
  return M_PI / (2.0 * a);
}

// The root in (0, 1] of the cubic Hermite interpolant through (0, y0, h·yd0) and (1, y1, h·yd1), given a
// sign change; by bisection, then Newton polishing.
double hermiteRoot(double y0, double yd0, double y1, double yd1, double h) {
  auto p = [&](double s) {
    const double s2 = s * s, s3 = s2 * s;
    return (2 * s3 - 3 * s2 + 1) * y0 + (s3 - 2 * s2 + s) * h * yd0 + (-2 * s3 + 3 * s2) * y1 + (s3 - s2) * h * yd1;
  };
  auto dp = [&](double s) {
    const double s2 = s * s;
    return (6 * s2 - 6 * s) * y0 + (3 * s2 - 4 * s + 1) * h * yd0 + (-6 * s2 + 6 * s) * y1 + (3 * s2 - 2 * s) * h * yd1;
  };
  double lo = 0.0, hi = 1.0;
  for (int it = 0; it < 60; ++it) {
    const double mid = 0.5 * (lo + hi);
    if ((p(mid) > 0.0) == (p(lo) > 0.0))
      lo = mid;
    else
      hi = mid;
  }
  double s = 0.5 * (lo + hi);
  for (int it = 0; it < 3; ++it) s -= p(s) / dp(s);
  return s;
}

}  // namespace

// ---------------------------------------------------------------------------------------------------------
// 1. Free fall: p(t) = p0 + v0 t + ½ g t², v(t) = v0 + g t.

TEST(ClosedFormFreeFall, CartesianRootFollowsTheParabolaToRoundoff) {
  Model m;
  addVirtualBody(m, "pos", -1, VgcType::Cartesian);
  addBody(m, "payload", 0, 50.0, Vector3d(0.1, -0.2, 0.05), Vector3d(3.0, 4.0, 5.0).asDiagonal());
  m.finalize();
  InitialConditions ic = makeEmptyInitialConditions(m);
  const Vector3d p0(1.0, 200.0, -3.0), v0(40.0, 12.0, -5.0);
  ic.bodies[0].given = true;
  ic.bodies[0].position = p0;
  ic.bodies[0].velocity = v0;
  SimulationSettings set;
  set.step = 1e-3;
  Simulator sim(m, set, makeInitialState(m, ic));
  const long nsteps = 2000;
  double err_p = 0.0, err_v = 0.0, scale = 0.0;
  runSteps(sim, nsteps, 1, [&](Simulator& s, long) {
    const double t = s.state().t;
    const Data& d = s.evaluateNow();
    const PointKinematics pk = findPointKinematics(d, 0, m.bodies[0].com);
    const Vector3d pe = p0 + v0 * t + 0.5 * t * t * m.gravity;
    const Vector3d ve = v0 + t * m.gravity;
    err_p = std::max(err_p, (pk.p - pe).norm());
    err_v = std::max(err_v, (pk.v - ve).norm());
    scale = std::max(scale, std::max(pe.norm(), ve.norm()));
  });
  std::printf("[measured] cartesian free fall: max |dp| = %.3e m, max |dv| = %.3e m/s (scale %.1f)\n", err_p, err_v, scale);
  EXPECT_LT(err_p, kFreeFallRoundoff * scale);
  EXPECT_LT(err_v, kFreeFallRoundoff * scale);
  EXPECT_NEAR(sim.state().t, 2.0, 1e-15);  // the run really covered the interval
}

TEST(ClosedFormFreeFall, SixDofBodyWithComOffsetAndSpinFollowsTheParabola) {
  // Cartesian carrier + euler VGC: the CoM (offset from the joint) falls on the parabola while the body
  // spins torque-free about a principal axis, so ω stays constant and R(t) = exp(S(ω)t) R0.
  Model m;
  addVirtualBody(m, "pos", -1, VgcType::Cartesian);
  addVirtualBody(m, "rot", 0, VgcType::Euler);
  const Matrix3d Q = rotZ(0.2) * rotY(0.1);  // principal axes of the body, in its own frame
  const Matrix3d J = Q * Vector3d(1.0, 2.0, 3.0).asDiagonal() * Q.transpose();
  addBody(m, "payload", 1, 20.0, Vector3d(0.3, -0.1, 0.2), J);
  m.finalize();
  const Vector3d p0(0.0, 500.0, 0.0), v0(60.0, 5.0, 2.0);
  const double spin = 6.0;                      // [rad/s], about the axis of least inertia (stable)
  const Vector3d w_body = spin * Q.col(0);      // body axes
  const Matrix3d R0 = rotX(0.4) * rotZ(-0.05);  // initial attitude, body → global
  InitialConditions ic = makeEmptyInitialConditions(m);
  auto& bi = ic.bodies[0];
  bi.given = true;
  bi.position = p0;
  bi.velocity = v0;
  bi.has_attitude = true;
  bi.attitude = R0;
  bi.has_rate = true;
  bi.body_rate = w_body;
  SimulationSettings set;
  set.step = 1e-3;
  Simulator sim(m, set, makeInitialState(m, ic));
  const Vector3d w_global = R0 * w_body;
  const long nsteps = 2000;
  double err_p = 0.0, err_v = 0.0, err_w = 0.0, err_R = 0.0, scale = 0.0, max_pitch = 0.0;
  runSteps(sim, nsteps, 1, [&](Simulator& s, long) {
    const double t = s.state().t;
    const Data& d = s.evaluateNow();
    const PointKinematics pk = findPointKinematics(d, 1, m.bodies[0].com);
    const Vector3d pe = p0 + v0 * t + 0.5 * t * t * m.gravity;
    const Vector3d ve = v0 + t * m.gravity;
    const Matrix3d Re = Eigen::AngleAxisd(spin * t, w_global.normalized()).toRotationMatrix() * R0;
    err_p = std::max(err_p, (pk.p - pe).norm());
    err_v = std::max(err_v, (pk.v - ve).norm());
    err_w = std::max(err_w, (d.kin.w[1] - w_global).norm());
    err_R = std::max(err_R, (d.kin.R[1] - Re).cwiseAbs().maxCoeff());
    scale = std::max(scale, std::max(pe.norm(), ve.norm()));
    max_pitch = std::max(max_pitch, std::abs(s.state().q[5]));
  });
  std::printf("[measured] 6-DOF free fall: |dp| = %.3e m, |dv| = %.3e m/s, |dw| = %.3e rad/s, |dR| = %.3e, max |pitch| = %.3f\n",
              err_p, err_v, err_w, err_R, max_pitch);
  EXPECT_LT(err_p, kFreeFall6DofTol * scale);
  EXPECT_LT(err_v, kFreeFall6DofTol * scale);
  EXPECT_LT(err_w, kFreeFall6DofTol * spin);
  EXPECT_LT(err_R, kFreeFall6DofTol);
  EXPECT_LT(max_pitch, 1.0);          // well clear of the euler singularity at |ϑ| = π/2
  EXPECT_GT(spin * 2.0, 2.0 * M_PI);  // the body made more than a full turn
}

// ---------------------------------------------------------------------------------------------------------
// 2. Pendulum on a cable VGC with d locked: exact period T = 4 sqrt(L/g) K(sin(θ0/2)).

namespace {

// A point mass on a cable VGC hung from the origin; mount Rz(π) turns the joint's +Y to global −Y, so with
// γ = 0 the line is (sin ϑ, −cos ϑ, 0): ϑ swings in the global XY plane, away from the cable singularity
// (line along the joint's ±Z).
Model makePendulum() {
  Model m;
  addVirtualBody(m, "bob", -1, VgcType::Cable, Vector3d::Zero(), rotZ(M_PI), {false, true, false});  // d locked
  addBody(m, "bob", 0, 2.0, Vector3d::Zero(), Matrix3d::Zero());
  m.finalize();
  return m;
}

struct PeriodResult {
  double period = 0.0;          // from successive zero crossings of ϑ [s]
  double first_crossing = 0.0;  // should be T/4 [s]
  int crossings = 0;
  double max_gamma = 0.0;
};

PeriodResult measurePeriod(double L, double theta0, double h, double t_end, Solver solver) {
  const Model m = makePendulum();
  State s0(m);
  s0.q = Eigen::Vector3d(0.0, L, theta0);
  SimulationSettings set;
  set.step = h;
  set.solver = solver;
  Simulator sim(m, set, s0);
  std::vector<double> crossings;
  double th_prev = theta0, thd_prev = 0.0, t_prev = 0.0;
  PeriodResult r;
  const long nsteps = std::lround(t_end / h);
  for (long k = 1; k <= nsteps; ++k) {
    sim.step();
    const State& s = sim.state();
    const double th = s.q[2], thd = s.qd[2];
    r.max_gamma = std::max(r.max_gamma, std::abs(s.q[0]));
    if ((th > 0.0) != (th_prev > 0.0)) crossings.push_back(t_prev + h * hermiteRoot(th_prev, thd_prev, th, thd, h));
    th_prev = th;
    thd_prev = thd;
    t_prev = s.t;
  }
  r.crossings = static_cast<int>(crossings.size());
  if (crossings.size() >= 2) {
    r.first_crossing = crossings.front();
    r.period = 2.0 * (crossings.back() - crossings.front()) / static_cast<double>(crossings.size() - 1);
  }
  return r;
}

struct PendulumCase {
  double theta0;  // [rad]
  Solver solver;
};

}  // namespace

class ClosedFormPendulum : public ::testing::TestWithParam<PendulumCase> {};

TEST_P(ClosedFormPendulum, PeriodMatchesTheEllipticIntegral) {
  const PendulumCase c = GetParam();
  const double L = 1.5;
  const double T_exact = 4.0 * std::sqrt(L / kG) * ellipticK(std::sin(0.5 * c.theta0));
  const PeriodResult r = measurePeriod(L, c.theta0, 1e-3, 5.2 * T_exact, c.solver);
  const double rel = std::abs(r.period - T_exact) / T_exact;
  const double rel_quarter = std::abs(4.0 * r.first_crossing - T_exact) / T_exact;
  std::printf(
      "[measured] pendulum theta0 = %.2f rad (%s): T = %.12f s, exact %.12f s, rel err %.3e; 4 t_1 rel err %.3e; %d crossings\n",
      c.theta0, c.solver == Solver::Articulated ? "articulated" : "reference", r.period, T_exact, rel, rel_quarter, r.crossings);
  ASSERT_GE(r.crossings, 9);  // ~5 periods: 10 zero crossings
  EXPECT_LT(rel, kPeriodTol);
  EXPECT_LT(rel_quarter, kPeriodTol);  // released at rest, the first crossing is at T/4
  EXPECT_LT(r.max_gamma, kPlanarTol);  // a planar swing stays planar: γ is never excited
}

INSTANTIATE_TEST_SUITE_P(Amplitudes, ClosedFormPendulum,
                         ::testing::Values(PendulumCase{0.05, Solver::Articulated}, PendulumCase{2.5, Solver::Articulated},
                                           PendulumCase{0.05, Solver::Reference}, PendulumCase{2.5, Solver::Reference}));

TEST(ClosedFormPendulumLimit, SmallAmplitudeApproachesTwoPiSqrtLOverG) {
  // T / (2π sqrt(L/g)) = 1 + θ0²/16 + 11 θ0⁴/3072 + … : the measured excess must follow the series and vanish
  // as θ0 → 0.
  const double L = 1.5;
  const double T0 = 2.0 * M_PI * std::sqrt(L / kG);
  double prev_excess = 1.0;
  for (double theta0 : {0.2, 0.05, 0.01}) {
    const PeriodResult r = measurePeriod(L, theta0, 1e-3, 3.2 * T0, Solver::Articulated);
    const double excess = r.period / T0 - 1.0;
    const double series = theta0 * theta0 / 16.0;
    const double next_term = 11.0 * std::pow(theta0, 4) / 3072.0;
    std::printf("[measured] small-angle limit theta0 = %.2f: T/T0 - 1 = %.6e, theta0^2/16 = %.6e\n", theta0, excess, series);
    EXPECT_NEAR(excess, series, 2.0 * next_term + kPeriodTol) << "theta0 = " << theta0;
    EXPECT_LT(excess, prev_excess);
    prev_excess = excess;
  }
  EXPECT_LT(prev_excess, 1e-5);
}

// ---------------------------------------------------------------------------------------------------------
// 3. A mass on an elastic line: m ẍ = −k x − c ẋ about the static stretch mg/k, so
//    x(t) = e^{−ζωt} (x0 cos ω_d t + (v0 + ζω x0)/ω_d sin ω_d t), ω = sqrt(k/m), ζ = c/(2 sqrt(km)), ω_d = ω sqrt(1−ζ²).

namespace {

struct Oscillator {
  double m, k, c;
  double x(double t, double x0, double v0) const {
    const double w = std::sqrt(k / m), zeta = c / (2.0 * std::sqrt(k * m)), wd = w * std::sqrt(1.0 - zeta * zeta);
    return std::exp(-zeta * w * t) * (x0 * std::cos(wd * t) + (v0 + zeta * w * x0) / wd * std::sin(wd * t));
  }
};

}  // namespace

TEST(ClosedFormElasticLine, TwoSidedLineOnCartesianRootOscillatesAndDecaysAnalytically) {
  const Oscillator osc{10.0, 1e4, 63.2};                // ζ ≈ 0.1
  const double l0 = 2.0, le = l0 + osc.m * kG / osc.k;  // equilibrium length
  Model m;
  addVirtualBody(m, "pos", -1, VgcType::Cartesian);
  addBody(m, "mass", 0, osc.m, Vector3d::Zero(), Matrix3d::Zero());
  m.lines.push_back(makePointLine("spring", {-1, Vector3d::Zero()}, {0, Vector3d::Zero()}, osc.k, osc.c, l0, false));
  m.finalize();
  const double x0 = 0.05, v0 = 0.3;  // stretch beyond equilibrium [m], its rate [m/s]
  State s0(m);
  s0.q = Eigen::Vector3d(0.0, -(le + x0), 0.0);
  s0.qd = Eigen::Vector3d(0.0, -v0, 0.0);
  SimulationSettings set;
  set.step = 1e-4;
  Simulator sim(m, set, s0);
  double err = 0.0, err_lat = 0.0, x_end = 0.0;
  runSteps(sim, 20000, 10, [&](Simulator& s, long) {
    const double t = s.state().t;
    const double x = -s.state().q[1] - le;
    err = std::max(err, std::abs(x - osc.x(t, x0, v0)));
    err_lat = std::max(err_lat, std::abs(s.state().q[0]) + std::abs(s.state().q[2]));
    x_end = osc.x(t, x0, v0);
  });
  const double amp = std::hypot(x0, v0 / std::sqrt(osc.k / osc.m));
  std::printf("[measured] two-sided line: max |x - x_exact| = %.3e m (amplitude %.3e m, rel %.3e); lateral %.1e\n", err, amp,
              err / amp, err_lat);
  EXPECT_LT(err, kOscillatorTol * amp);
  EXPECT_LT(err_lat, kPlanarTol);         // the line is exactly vertical: no lateral force
  EXPECT_LT(std::abs(x_end), 0.2 * amp);  // the run covered enough decay to test ζ
}

TEST(ClosedFormElasticLine, TautLineAlongCableVgcOscillatesAndDecaysAnalytically) {
  // Eq. (18): the line along a cable VGC acts as −f on d alone; tension-only but always taut here.
  const Oscillator osc{10.0, 1e4, 31.6};  // ζ ≈ 0.05
  const double l0 = 2.0, le = l0 + osc.m * kG / osc.k;
  Model m;
  addVirtualBody(m, "bob", -1, VgcType::Cable, Vector3d::Zero(), rotZ(M_PI));
  addBody(m, "mass", 0, osc.m, Vector3d::Zero(), Matrix3d::Zero());
  m.lines.push_back(makeCableLine("line", 0, osc.k, osc.c, l0, true));
  m.finalize();
  const double x0 = 2e-3, v0 = -0.02;
  State s0(m);
  s0.q = Eigen::Vector3d(0.0, le + x0, 0.0);
  s0.qd = Eigen::Vector3d(0.0, v0, 0.0);
  SimulationSettings set;
  set.step = 1e-4;
  Simulator sim(m, set, s0);
  double err = 0.0, min_tension = 1e300, x_end = 0.0;
  runSteps(sim, 20000, 10, [&](Simulator& s, long) {
    const double t = s.state().t;
    const double x = s.state().q[1] - le;
    err = std::max(err, std::abs(x - osc.x(t, x0, v0)));
    min_tension = std::min(min_tension, s.evaluateNow().forces.line_tension[0]);
    x_end = osc.x(t, x0, v0);
  });
  const double amp = std::hypot(x0, v0 / std::sqrt(osc.k / osc.m));
  std::printf("[measured] cable-VGC line: max |x - x_exact| = %.3e m (amplitude %.3e m, rel %.3e); min tension %.2f N\n", err,
              amp, err / amp, min_tension);
  EXPECT_LT(err, kOscillatorTol * amp);
  EXPECT_GT(min_tension, 0.0);  // never slack and never clamped: the linear solution applies
  EXPECT_LT(std::abs(x_end), 0.2 * amp);
}

TEST(ClosedFormElasticLine, CableVgcLineEqualsTwoPointLineOnASwingingElasticPendulum) {
  // The same line two ways: Eq. (18) on d, and a two-point line from the pivot to the cable's origin
  // (Eqs. 28-31). With a lateral swing in both γ and ϑ, going slack and taut, the two trajectories must
  // agree to round-off.
  auto build = [](bool eq18) {
    Model m;
    const Vector3d pivot(0.0, 10.0, 0.0);
    addVirtualBody(m, "bob", -1, VgcType::Cable, pivot, rotZ(M_PI));
    addBody(m, "mass", 0, 5.0, Vector3d::Zero(), Matrix3d::Zero());
    const double k = 5e3, c = 20.0, l0 = 2.0;
    m.lines.push_back(eq18 ? makeCableLine("line", 0, k, c, l0, true)
                           : makePointLine("line", {-1, pivot}, {0, Vector3d::Zero()}, k, c, l0, true));
    m.finalize();
    return m;
  };
  const Model m18 = build(true), m2p = build(false);
  State s0(m18);
  s0.q = Eigen::Vector3d(0.3, 2.02, 0.6);
  s0.qd = Eigen::Vector3d(-0.5, 0.1, 0.8);
  SimulationSettings set;
  set.step = 1e-4;
  Simulator a(m18, set, s0), b(m2p, set, s0);
  Eigen::VectorXd x0(6);
  x0 << s0.q, s0.qd;
  double err = 0.0, max_dev = 0.0, min_tension = 1e300, max_tension = 0.0;
  for (long k = 1; k <= 10000; ++k) {
    a.step();
    b.step();
    Eigen::VectorXd da(6), db(6);
    da << a.state().q, a.state().qd;
    db << b.state().q, b.state().qd;
    err = std::max(err, (da - db).cwiseAbs().maxCoeff() / std::max(1.0, da.cwiseAbs().maxCoeff()));
    max_dev = std::max(max_dev, (da - x0).cwiseAbs().maxCoeff());
    if (k % 10 == 0) {
      const double f = a.evaluateNow().forces.line_tension[0];
      min_tension = std::min(min_tension, f);
      max_tension = std::max(max_tension, f);
    }
  }
  std::printf("[measured] Eq. 18 vs two-point line: max rel state difference %.3e (state moved by %.2f); tension %.1f..%.1f N\n",
              err, max_dev, min_tension, max_tension);
  EXPECT_LT(err, kSameLineTol);
  EXPECT_GT(max_dev, 0.1);  // the motion is not trivial
  // The swing visits both branches of the tension-only rule: slack (f = 0) and taut.
  EXPECT_EQ(min_tension, 0.0);
  EXPECT_GT(max_tension, 100.0);
}

// ---------------------------------------------------------------------------------------------------------
// 4. Torque-free axisymmetric rigid body (euler VGC): ω = (|H|/I1) ĥ − Ω e3 with Ω = (I3 − I1)/I1 · ω3, so
//    R(t) = exp(S(ĥ)|H|t/I1) R0 exp(−S(e3)Ωt) and the transverse body rates rotate at Ω about e3.

namespace {

struct TorqueFreeResult {
  double err_w_body = 0.0, err_R = 0.0, err_H = 0.0, err_w3 = 0.0, max_pitch = 0.0, w_scale = 0.0, H_scale = 0.0;
  double err_fall = 0.0, fell = 0.0;  // joint vs p0 + v0 t + ½ g t² [m], and how far it fell [m]
  double turned = 0.0;                // Ω t_end: how far the transverse rates precessed [rad]
};

TorqueFreeResult runTorqueFree(bool gravity_on_root) {
  const double I1 = 1.0, I3 = 1.6;  // transverse, axial [kg m^2]; symmetry axis e3 = body X
  Model m;
  addVirtualBody(m, "pos", -1, VgcType::Cartesian);
  addVirtualBody(m, "rot", 0, VgcType::Euler);
  if (gravity_on_root)
    addBody(m, "carrier", 0, 30.0, Vector3d::Zero(), Matrix3d::Zero());
  else
    m.gravity.setZero();
  // CoM at the joint: gravity, if any, exerts no torque about it.
  addBody(m, "spinner", 1, 4.0, Vector3d::Zero(), Vector3d(I3, I1, I1).asDiagonal());
  m.finalize();
  const int spinner = gravity_on_root ? 1 : 0;
  const double w3 = 4.0;
  const Vector3d w0_body(w3, 1.0, -0.5);
  // Attitude that puts H = J ω near global X (the joint frame's X), so |ϑ| stays near the nutation angle.
  const Vector3d H_body = Vector3d(I3, I1, I1).asDiagonal() * w0_body;
  const Matrix3d R0 = Eigen::Quaterniond::FromTwoVectors(H_body, Vector3d(1.0, 0.2, 0.1)).toRotationMatrix();
  InitialConditions ic = makeEmptyInitialConditions(m);
  const Vector3d p0(0.0, 100.0, 0.0), v0(3.0, 0.0, 1.0);
  if (gravity_on_root) {  // the carrier sits at the joint, where the spinner's CoM is
    ic.bodies[0].given = true;
    ic.bodies[0].position = p0;
    ic.bodies[0].velocity = v0;
  }
  auto& bi = ic.bodies[spinner];
  bi.given = true;
  bi.position = p0;
  bi.velocity = v0;
  bi.has_attitude = true;
  bi.attitude = R0;
  bi.has_rate = true;
  bi.body_rate = w0_body;
  const State s0 = makeInitialState(m, ic);
  SimulationSettings set;
  set.step = 1e-4;
  Simulator sim(m, set, s0);

  const double Omega = (I3 - I1) / I1 * w3;
  const Vector3d H0 = R0 * H_body;
  const Vector3d hhat = H0.normalized();
  const double wp = H0.norm() / I1;
  TorqueFreeResult r;
  r.w_scale = w0_body.norm();
  r.H_scale = H0.norm();
  const long nsteps = 30000;
  Vector3d Hsys0 = Vector3d::Zero();
  runSteps(sim, nsteps, 50, [&](Simulator& s, long k) {
    const double t = s.state().t;
    const Data& d = s.evaluateNow();
    const Matrix3d& R = d.kin.R[1];
    const Vector3d wb = R.transpose() * d.kin.w[1];
    // Euler's equations: ω1 = ω3 const; (ω2 + iω3') rotates at +Ω.
    const double c = std::cos(Omega * t), sn = std::sin(Omega * t);
    const Vector3d wb_exact(w3, w0_body[1] * c - w0_body[2] * sn, w0_body[1] * sn + w0_body[2] * c);
    const Matrix3d R_exact = Eigen::AngleAxisd(wp * t, hhat).toRotationMatrix() * R0 *
                             Eigen::AngleAxisd(-Omega * t, Vector3d::UnitX()).toRotationMatrix();
    // Angular momentum of the spinner about its own CoM (the carrier, if any, is a point mass at the joint).
    const Vector3d H = R * m.bodies[spinner].inertia * wb;
    r.err_w_body = std::max(r.err_w_body, (wb - wb_exact).norm());
    r.err_w3 = std::max(r.err_w3, std::abs(wb[0] - w3));
    r.err_R = std::max(r.err_R, (R - R_exact).cwiseAbs().maxCoeff());
    r.err_H = std::max(r.err_H, (H - H0).norm());
    r.max_pitch = std::max(r.max_pitch, std::abs(s.state().q[5]));
    // The whole system's angular momentum about the CoM of everything: also constant.
    const Vector3d Hsys = computeAngularMomentum(m, d, d.kin.p[1]);
    if (k == 0) Hsys0 = Hsys;
    r.err_H = std::max(r.err_H, (Hsys - Hsys0).norm());
    r.turned = Omega * t;
    const Vector3d p_exact = p0 + v0 * t + 0.5 * t * t * m.gravity;
    r.err_fall = std::max(r.err_fall, (d.kin.p[1] - p_exact).norm());
    r.fell = p0.y() - d.kin.p[1].y();
  });
  return r;
}

}  // namespace

class ClosedFormTorqueFree : public ::testing::TestWithParam<bool> {};

TEST_P(ClosedFormTorqueFree, BodyRatesPrecessAtTheAnalyticRate) {
  const bool gravity = GetParam();
  const TorqueFreeResult r = runTorqueFree(gravity);
  const double p0_scale = 100.0;  // [m], the height the run starts from
  std::printf(
      "[measured] torque-free (%s): |w_B - exact| = %.3e rad/s, |w3 - w3(0)| = %.3e, |R - exact| = %.3e, "
      "|H - H0| = %.3e kg m^2/s, max |pitch| = %.3f rad, Omega t = %.2f rad, |p - parabola| = %.3e m\n",
      gravity ? "gravity on root" : "no gravity", r.err_w_body, r.err_w3, r.err_R, r.err_H, r.max_pitch, r.turned, r.err_fall);
  EXPECT_LT(r.err_w_body, kTorqueFreeTol * r.w_scale);
  EXPECT_LT(r.err_w3, kTorqueFreeTol * r.w_scale);
  EXPECT_LT(r.err_R, kTorqueFreeTol);
  EXPECT_LT(r.err_H, kTorqueFreeTol * r.H_scale);
  EXPECT_LT(r.max_pitch, 0.5);                       // cos ϑ > 0.87: clear of the euler singularity
  EXPECT_GT(r.turned, 2.0 * M_PI);                   // the transverse rates made more than one full precession
  EXPECT_LT(r.err_fall, kTorqueFreeTol * p0_scale);  // the joint moves on the free-fall parabola (or a line)
  if (gravity) {
    EXPECT_GT(r.fell, 40.0);  // ½ g t² = 44 m at t = 3 s: gravity really acted
  }
}

INSTANTIATE_TEST_SUITE_P(Gravity, ClosedFormTorqueFree, ::testing::Values(false, true),
                         [](const ::testing::TestParamInfo<bool>& i) { return i.param ? "GravityOnRoot" : "NoGravity"; });
