// The apparent mass complete (KANE.md "Apparent mass"): the fluid's impulse M_a v_r, H_f = J_a ω relative to
// the air, the rotating-tensor force, the Munk moment, the wind's rate along the path. Closed forms and
// first integrals written here, not taken from the core (STYLE.md §12); the Newton–Euler comparison with
// Fossen's form is in test_newton_euler.cpp.
#include <cmath>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "core/config/config.hpp"
#include "core/data.hpp"
#include "core/dynamics.hpp"
#include "core/environment.hpp"
#include "core/forces.hpp"
#include "core/kinematics.hpp"
#include "core/model.hpp"
#include "core/simulator.hpp"
#include "tests/support/builders.hpp"
#include "tests/support/compare.hpp"
#include "tests/support/models.hpp"

using namespace ppsim;
using namespace ppsim::test;

namespace {

constexpr double kDeg = M_PI / 180.0;

// A free body with anisotropic apparent mass tumbling in still air without gravity (issue 13 §1).
const char* kTumblingBody = R"(
[simulation]
end_time = 20.0
step = 1e-4
[environment]
gravity = [0.0, 0.0, 0.0]
[[virtual_body]]
name = "position"
type = "cartesian"
[[virtual_body]]
name = "attitude"
parent = "position"
type = "euler"
[[body]]
name = "body"
virtual_body = "attitude"
mass = 2.0
inertia = [1.0, 2.0, 2.5]
added_mass = [8.0, 3.0, 3.0]
added_inertia = [0.2, 0.5, 0.5]
position = [0.0, 1000.0, 0.0]
velocity = [3.0, 1.0, 0.5]
attitude_deg = [0.0, 0.0, 30.0]
body_rate_deg = [20.0, 40.0, 10.0]
)";

// Kirchhoff's first integrals of one body in still air (Lamb, Hydrodynamics §§117–119): the impulse
// P = R (m I + M_a,b) Rᵀ v and, about a fixed point O, H = (p − O) × P + R (J + J_a,b) Rᵀ ω.
struct Impulse {
  Vector3d P, H;
};
Impulse findImpulse(const Model& m, const Data& d, int b, const Vector3d& about) {
  const RealBody& rb = m.bodies[b];
  const Matrix3d& R = d.kin.R[rb.vbody];
  const PointKinematics pk = findPointKinematics(d, rb.vbody, rb.com);
  const Vector3d P = R * (rb.mass * Matrix3d::Identity() + rb.added_mass) * R.transpose() * pk.v;
  const Vector3d H = (pk.p - about).cross(P) + R * (rb.inertia + rb.added_inertia) * R.transpose() * d.kin.w[rb.vbody];
  return {P, H};
}

}  // namespace

// E, P and H of body + fluid stay put while the body tumbles; before the rotating-tensor terms and the Munk
// moment E drifted by 48 % and P by 51 % over these 20 s. RK4's truncation at ωh ≈ 1e-4 is far below 1e-9.
TEST(ApparentMassKirchhoff, TumblingBodyKeepsEnergyImpulseAndAngularImpulse) {
  const LoadedModel lm = loadModelString(kTumblingBody);
  const Model& m = lm.model;
  Simulator sim(m, lm.settings, lm.initial_state);
  const Vector3d O(1.0, 990.0, -2.0);  // a fixed point off the path
  const Data& d0 = sim.evaluateNow();
  const double E0 = computeKineticEnergy(m, d0);
  const Impulse I0 = findImpulse(m, d0, 0, O);
  const Vector3d v0 = findPointKinematics(d0, 1, Vector3d::Zero()).v;
  double errE = 0.0, errP = 0.0, errH = 0.0, dv = 0.0, min_cos = 1.0;
  const long steps = std::lround(lm.settings.end_time / lm.settings.step);
  runSteps(sim, steps, 100, [&](Simulator& s, long) {
    const Data& d = s.evaluateNow();
    const Impulse I = findImpulse(m, d, 0, O);
    errE = std::max(errE, std::abs(computeKineticEnergy(m, d) - E0) / E0);
    errP = std::max(errP, (I.P - I0.P).norm() / I0.P.norm());
    errH = std::max(errH, (I.H - I0.H).norm() / I0.H.norm());
    dv = std::max(dv, (findPointKinematics(d, 1, Vector3d::Zero()).v - v0).norm() / v0.norm());
    min_cos = std::min(min_cos, std::abs(std::cos(s.state().q[5])));
  });
  std::printf(
      "[measured] tumbling body 20 s: |dE|/E = %.3e, |dP|/|P| = %.3e, |dH|/|H| = %.3e; "
      "velocity changed by %.3f of |v0|; min |cos theta| %.3f\n",
      errE, errP, errH, dv, min_cos);
  EXPECT_LT(errE, 1e-9);
  EXPECT_LT(errP, 1e-9);
  EXPECT_LT(errH, 1e-9);
  EXPECT_GT(dv, 0.1);  // the rotating tensor really traded the body's velocity with the fluid's
}

// The same body in a moving air mass (profile, gust, turbulence): the air does work on the body, E − W_nc = E(0)
// (apparent_mass.hpp's P_v), and the reference and articulated solvers agree along the way.
TEST(ApparentMassKirchhoff, WorkEnergyBalanceInAMovingAirMass) {
  LoadedModel lm = loadModelString(std::string(kTumblingBody) + R"(
[environment.wind]
constant = [1.0, 0.0, -0.5]
profile = [[900.0, 0.0, 0.0], [1100.0, 20.0, -10.0]]
gust = [{ start = 0.5, duration = 1.5, amplitude = [4.0, 2.0, -3.0] }]
turbulence = { wind_speed_20ft = 10.0, airspeed = 20.0, reference_height = 300.0, seed = 7 }
)");
  const Model& m = lm.model;
  SimulationSettings set = lm.settings;
  set.end_time = 3.0;
  Simulator sim(m, set, lm.initial_state);
  const double E0 = sim.totalEnergy();
  double worst = 0.0, W = 0.0, worst_solver = 0.0;
  Data dr(m);
  runSteps(sim, std::lround(set.end_time / set.step), 100, [&](Simulator& s, long) {
    worst = std::max(worst, std::abs(s.totalEnergy() - s.nonconservativeWork() - E0));
    W = std::max(W, std::abs(s.nonconservativeWork()));
    const Data& d = s.evaluateNow();
    evaluate(m, dr, s.state(), Solver::Reference);
    worst_solver = std::max(worst_solver, (dr.dyn.qdd - d.dyn.qdd).cwiseAbs().maxCoeff() / d.dyn.qdd.cwiseAbs().maxCoeff());
  });
  std::printf(
      "[measured] tumbling body in wind 3 s: max |E - W_nc - E0| = %.3e J (E0 %.4f J, max |W_nc| %.4f J); "
      "reference vs articulated %.3e\n",
      worst, E0, W, worst_solver);
  EXPECT_LT(worst, 1e-9 * E0);
  EXPECT_GT(W, 1.0);  // the air did work
  EXPECT_LT(worst_solver, kRoundoff);
}

// Reference and articulated solutions, and λ, μ against the inverse dynamics, on random trees with full
// apparent-mass tensors in a wind with every part that has a rate.
TEST(ApparentMassSolvers, ReferenceArticulatedAndInverseDynamicsAgreeInWind) {
  for (int n : {3, 7}) {
    Model m = makeRandomTree(n, 31u + static_cast<unsigned>(n), /*with_added_mass=*/true);
    m.wind.constant = Vector3d(2.0, 0.0, 1.0);
    m.wind.profile = WindProfile({{-5.0, 0.0, 0.0}, {5.0, 30.0, -20.0}});
    m.wind.gusts.emplace_back(0.0, 1.0, Vector3d(5.0, -2.0, 3.0));
    m.wind.shear = PowerLawShear(Vector3d(3.0, 0.0, 4.0), 10.0, 0.3);
    for (unsigned seed = 1; seed <= 3; ++seed) {
      State s = makeRandomState(m, seed);
      s.q.head<3>() += Vector3d(0.0, 2.0, 0.0);  // above the ground: the shear has a slope
      Data d(m);
      evaluate(m, d, s, Solver::Reference);
      const Eigen::VectorXd ref = d.dyn.qdd;
      const Eigen::MatrixXd lambda = d.dyn.lambda;
      const Eigen::VectorXd mu = d.dyn.mu;
      evaluate(m, d, s, Solver::Articulated);
      EXPECT_TRUE(matricesNear(d.dyn.qdd, ref, kRoundoff)) << "n = " << n << ", seed " << seed;
      const Eigen::VectorXd id0 = computeInverseDynamics(m, d, Eigen::VectorXd::Zero(m.nq()));
      EXPECT_TRUE(matricesNear(id0, -mu, kRoundoff)) << "n = " << n << ", seed " << seed;
      const Eigen::VectorXd e0 = Eigen::VectorXd::Unit(m.nq(), 0);
      EXPECT_TRUE(matricesNear(computeInverseDynamics(m, d, e0) - id0, lambda.col(0), kRoundoff));
      // the velocity terms are really there: μ without them differs
      Data d0(m);
      computeKinematics_BaseToTip(m, d0, s);
      updateBodyProperties(m, d0, s);
      computeForces(m, d0, s);
      computePartials_BaseToTip(m, d0);
      computeMassMatrixAndBias_Reference(m, d0);  // added_wrench left at zero
      EXPECT_GT((d0.dyn.mu - mu).norm(), 1e-2 * mu.norm()) << "n = " << n;
    }
  }
}

// Munk moment (KANE.md): an axisymmetric body with m_A along its axis a and m_N across it, translating
// steadily (ω = 0, v̇ = 0) at v = V (cos α a + sin α n) in still air, feels M = −v × (M_a v)
// = (m_A − m_N) V² sin α cos α (a × n) and no force. At zero euler angles β = I, so the rotational rows of μ
// are M itself and the translational rows F.
TEST(ApparentMassMunk, SteadyTranslationAtAnAngleOfAttack) {
  const double mA = 3.0, mN = 7.0, V = 12.0;
  const Vector3d a = Vector3d(1.0, 2.0, -0.5).normalized();
  const Vector3d n = a.unitOrthogonal();
  Model m;
  m.gravity.setZero();
  const int pos = addVirtualBody(m, "position", -1, VgcType::Cartesian);
  const int rot = addVirtualBody(m, "attitude", pos, VgcType::Euler);
  const int b = addBody(m, "body", rot, 5.0, Vector3d::Zero(), Vector3d(1.0, 1.5, 2.0).asDiagonal());
  m.bodies[b].added_mass = mN * Matrix3d::Identity() + (mA - mN) * a * a.transpose();
  m.finalize();
  double largest = 0.0;
  for (double alpha_deg : {0.0, 20.0, 45.0, 70.0, 90.0, 135.0}) {
    const double al = alpha_deg * kDeg;
    State s(m);
    s.q.head<3>() = Vector3d(0.0, 500.0, 0.0);
    s.qd.head<3>() = V * (std::cos(al) * a + std::sin(al) * n);
    Data d(m);
    evaluate(m, d, s, Solver::Reference);
    const Vector3d M = (mA - mN) * V * V * std::sin(al) * std::cos(al) * a.cross(n);
    EXPECT_TRUE(matricesNear(d.dyn.mu.segment<3>(3), M, 1e-12)) << "alpha " << alpha_deg;
    EXPECT_TRUE(matricesNear(d.dyn.mu.head<3>(), Vector3d::Zero(), 1e-12)) << "alpha " << alpha_deg;
    largest = std::max(largest, M.norm());
    // m_A < m_N: the moment raises α (turns the body broadside), i.e. it is along −(a × n) for 0 < α < 90°
    if (alpha_deg > 0.0 && alpha_deg < 90.0) {
      EXPECT_LT(d.dyn.mu.segment<3>(3).dot(a.cross(n)), 0.0);
    }
    const Eigen::VectorXd ref = d.dyn.qdd;
    evaluate(m, d, s, Solver::Articulated);
    EXPECT_TRUE(matricesNear(d.dyn.qdd, ref, kRoundoff)) << "alpha " << alpha_deg;
  }
  EXPECT_NEAR(largest, 4.0 * V * V * 0.5, 1e-9);  // |m_A − m_N| V² / 2 at α = 45°
}

// Small oscillations of a canopy on a rigid riser of length ℓ from a payload held fixed in a vertical wind
// tunnel (air rising at U: the steady descent seen from the payload). The canopy (mass m, inertia J_z about
// its centre of mass at the riser's end, apparent mass m_A along the riser e, m_N across, J_a about z)
// swings by θ about z, θ = 0 straight up. With n = de/dθ and v = ℓθ̇ n, v_r = v − U ŷ =
// −U cos θ e + (ℓθ̇ + U sin θ) n; its impulse P = (m_A v_e, m_N v_n) in (e, n). The generalized force
// of the fluid on θ is ℓ F·n + M·z with F = −d/dt P (d/dt n-component: Ṗ_n + θ̇ P_e) and
// M_z = −J_a θ̈ − (v_r × P)_z:
//   ℓ F_n = −m_N ℓ² θ̈ − (m_N − m_A) U ℓ θ̇ cos θ,
//   M_z   = −J_a θ̈ + (m_N − m_A) U cos θ (ℓθ̇ + U sin θ),
// whose θ̇ terms cancel (the rotating-tensor force against the Munk moment): what is left is
//   ((m + m_N) ℓ² + J_z + J_a) θ̈ = m g ℓ sin θ − (m_A − m_N) U² sin θ cos θ,
// an inverted pendulum held up by the Munk moment when (m_A − m_N) U² > m g ℓ. Linearised:
//   ω² = ((m_A − m_N) U² − m g ℓ) / ((m + m_N) ℓ² + J_z + J_a).
// With I θ̈ = −K θ + c3 θ³ + O(θ⁵), K = (m_A − m_N) U² − m g ℓ, c3 = (2/3)(m_A − m_N) U² − m g ℓ / 6 (from
// sin θ cos θ = θ − (2/3)θ³, sin θ = θ − θ³/6), the Duffing (Lindstedt) period at amplitude θ0 is
// T0 (1 + (3/8)(c3/K) θ0²), 2.9e-7 longer than T0 at θ0 = 1e-3. The amplitude stays put (no θ̇ term
// survives), which it would not without the rotating-tensor force (a θ̇ coefficient of (m_A − m_N) U ℓ).
TEST(ApparentMassPendulum, SmallOscillationPeriodInAVerticalWind) {
  const double m = 10.0, ell = 2.0, U = 10.0, mA = 20.0, mN = 8.0, Jz = 2.0, Ja = 1.0, g = 9.80665, th0 = 1e-3;
  Model md;
  md.wind.constant = Vector3d(0.0, U, 0.0);
  const int riser = addVirtualBody(md, "riser", -1, VgcType::Cable, Vector3d::Zero(), Matrix3d::Identity(),
                                   {true, true, false});  // γ and d locked: a planar rigid riser
  const int b = addBody(md, "canopy", riser, m, Vector3d::Zero(), Vector3d(3.0, 1.5, Jz).asDiagonal());
  md.bodies[b].added_mass = Vector3d(mN, mA, mN).asDiagonal();
  md.bodies[b].added_inertia = Vector3d(0.7, 0.5, Ja).asDiagonal();
  md.finalize();
  State s(md);
  s.q = Vector3d(0.0, ell, th0);
  SimulationSettings set;
  set.step = 1e-3;
  Simulator sim(md, set, s);
  const double omega = std::sqrt(((mA - mN) * U * U - m * g * ell) / ((m + mN) * ell * ell + Jz + Ja));
  const double K = (mA - mN) * U * U - m * g * ell, c3 = (2.0 / 3.0) * (mA - mN) * U * U - m * g * ell / 6.0;
  const double T = 2.0 * M_PI / omega * (1.0 + 0.375 * c3 / K * th0 * th0);
  // upward zero crossings of θ, by linear interpolation between steps (θ̈ = 0 there: exact to O(h³))
  std::vector<double> up;
  double prev = th0, peak_first = 0.0, peak_last = 0.0;
  const long steps = std::lround(10.5 * T / set.step);
  for (long k = 0; k < steps; ++k) {
    const double t0 = sim.state().t;
    sim.step();
    const double th = sim.state().q[2];
    if (prev < 0.0 && th >= 0.0) up.push_back(t0 + set.step * prev / (prev - th));
    if (sim.state().t < T) peak_first = std::max(peak_first, std::abs(th));
    if (sim.state().t > 9.0 * T) peak_last = std::max(peak_last, std::abs(th));
    prev = th;
  }
  ASSERT_GE(up.size(), 10u);
  const double measured = (up.back() - up.front()) / static_cast<double>(up.size() - 1);
  std::printf(
      "[measured] canopy pendulum in a vertical wind: period %.9f s, closed form %.9f s, relative error %.3e; "
      "amplitude first %.6e, last %.6e\n",
      measured, T, measured / T - 1.0, peak_first, peak_last);
  EXPECT_NEAR(measured / T, 1.0, 1e-9);
  EXPECT_NEAR(peak_last / peak_first, 1.0, 1e-4);
  // the apparent mass matters: without it (m g ℓ alone) the pendulum would not even be stable
  EXPECT_GT((mA - mN) * U * U, 5.0 * m * g * ell);
}

// A body held at rest in air whose speed ramps linearly: a 1 − cos gust at its inflection t0 + T/4, where
// w = A/2, ẇ = π A / T and ẅ = 0. With v = ω = 0, v_r = −w: the fluid's force is −d/dt(M_a v_r) = M_a ẇ and its
// moment −v_r × (M_a v_r) = −w × (M_a w); the inverse dynamics at q̈ = 0 is the wrench that holds the body,
// minus those. The euler VGC at q = 0 under a mount R0 has β = R0, so the rotational rows are R0ᵀ M.
TEST(ApparentMassRamp, BodyAtRestInARampingWind) {
  const double T = 2.0;
  const Vector3d A(6.0, -1.0, 2.5);
  const Matrix3d R0 = rotY(0.4) * rotZ(-0.3) * rotX(0.8);
  Matrix3d Mab;
  Mab << 9.0, 1.0, -0.5, 1.0, 4.0, 0.3, -0.5, 0.3, 6.0;
  Model m;
  m.gravity.setZero();
  m.wind.gusts.emplace_back(1.0, T, A);
  const int pos = addVirtualBody(m, "position", -1, VgcType::Cartesian);
  const int rot = addVirtualBody(m, "attitude", pos, VgcType::Euler, Vector3d::Zero(), R0);
  const int b = addBody(m, "body", rot, 3.0, Vector3d::Zero(), Vector3d(1.0, 1.5, 2.0).asDiagonal());
  m.bodies[b].added_mass = Mab;
  m.finalize();
  State s(m);
  s.t = 1.0 + 0.25 * T;
  s.q.head<3>() = Vector3d(0.0, 200.0, 0.0);
  Data d(m);
  evaluate(m, d, s, Solver::Articulated);
  const Eigen::VectorXd hold = computeInverseDynamics(m, d, Eigen::VectorXd::Zero(6));
  const Matrix3d Ma = R0 * Mab * R0.transpose();
  const Vector3d w = 0.5 * A, wdot = M_PI * A / T;
  const Vector3d F = Ma * wdot, M = -w.cross(Ma * w);
  EXPECT_TRUE(matricesNear(-hold.head<3>(), F, 1e-12)) << "force";
  EXPECT_TRUE(matricesNear(-hold.tail<3>(), R0.transpose() * M, 1e-12)) << "moment";
  EXPECT_GT(F.norm(), 10.0);
  EXPECT_GT(M.norm(), 1.0);
}

// The same force, free: a body at rest in still air picked up by a gust along a principal axis of M_a
// (no Munk moment there) moves with v = m_a w / (m + m_a) (from (m + m_a) v̇ = m_a ẇ, both starting at 0).
TEST(ApparentMassRamp, FreeBodyIsCarriedByAGust) {
  const double mass = 3.0, ma = 6.0, T = 1.5;
  const Vector3d A(0.0, 0.0, 5.0);
  Model m;
  m.gravity.setZero();
  m.wind.gusts.emplace_back(0.2, T, A);
  const int pos = addVirtualBody(m, "position", -1, VgcType::Cartesian);
  const int rot = addVirtualBody(m, "attitude", pos, VgcType::Euler);
  const int b = addBody(m, "body", rot, mass, Vector3d::Zero(), Vector3d(1.0, 1.5, 2.0).asDiagonal());
  m.bodies[b].added_mass = Vector3d(2.0, 9.0, ma).asDiagonal();
  m.finalize();
  State s(m);
  s.q.head<3>() = Vector3d(0.0, 300.0, 0.0);
  SimulationSettings set;
  set.step = 1e-3;
  Simulator sim(m, set, s);
  double worst = 0.0, vmax = 0.0;
  runSteps(sim, 2000, 10, [&](Simulator& sm, long) {
    const Vector3d v = sm.state().qd.head<3>();
    const Vector3d expected = ma / (mass + ma) * m.wind.gusts[0].at(sm.state().t);
    worst = std::max(worst, (v - expected).norm());
    vmax = std::max(vmax, v.norm());
  });
  std::printf("[measured] body carried by a gust: max |v - m_a w/(m + m_a)| = %.3e m/s (peak %.3f m/s)\n", worst, vmax);
  EXPECT_LT(worst, 1e-9 * vmax);
  EXPECT_NEAR(vmax, ma / (mass + ma) * A.norm(), 1e-6);
}

// The wind's rate along a path (WindField::rateAlong) against central differences of the wind itself.
TEST(WindRate, AnalyticRatesMatchDifferencesAlongThePath) {
  WindField f;
  f.profile = WindProfile({{0.0, 1.0, 0.0}, {100.0, 6.0, -2.0}, {300.0, 3.0, 4.0}});
  f.shear = PowerLawShear(Vector3d(5.0, 0.0, 1.0), 10.0, 1.0 / 7.0);
  f.gusts.emplace_back(0.5, 2.0, Vector3d(3.0, 1.0, -2.0));
  DrydenParameters dp;
  dp.wind_speed_20ft = 8.0;
  dp.airspeed = 15.0;
  dp.reference_height = 150.0;
  dp.duration = 4.0;
  dp.seed = 3;
  f.turbulence.emplace(dp);
  const Vector3d v(2.0, -7.0, 1.0);
  for (const auto& [t, y] : {std::pair{0.905, 180.0}, std::pair{1.735, 60.0}, std::pair{2.315, 250.0}}) {
    const Vector3d p(5.0, y, -3.0);
    // in the middle of a turbulence sample interval (δ = dt/2 does not reach a sample) and of a profile segment:
    // the wind is smooth along the path there, so a small central difference is its rate to O(ε²)
    const double eps = 1e-5;
    const Vector3d fd = (f.at(p + eps * v, t + eps, y + eps * v.y()) - f.at(p - eps * v, t - eps, y - eps * v.y())) / (2 * eps);
    EXPECT_TRUE(matricesNear(f.rateAlong(p, v, t, y), fd, 1e-6)) << "t = " << t;
  }
  EXPECT_TRUE(matricesNear(WindField{}.rateAlong(Vector3d(0, 10, 0), v, 1.0, 10.0), Vector3d::Zero(), 0.0));
}
