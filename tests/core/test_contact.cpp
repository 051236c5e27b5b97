// Canopy contact (core/contact.hpp, paper §III.B, Eqs. 24-26): the penalty law and its clamp; the
// generalized force against the gradient of the contact potential (finite differences, on two free
// bodies and on two canopies sharing a payload); a collision of two free spinning bodies in space
// (linear and angular momentum, the work-energy balance, work ≤ 0); a head-on collision of two point
// masses against the closed-form solution of the 1-D penalty model (n = 1: a damped oscillator up to
// the instant the force would pull); the example config; the sphere of an inflating canopy (its
// radius and rate against the Knacke curve in closed form, no push while packed, and momentum and the
// work-energy balance while a growing sphere pushes its neighbour away).
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>

#include <gtest/gtest.h>

#include "core/config/config.hpp"
#include "core/contact.hpp"
#include "core/data.hpp"
#include "core/dynamics.hpp"
#include "core/errors.hpp"
#include "core/forces.hpp"
#include "core/initial.hpp"
#include "core/kinematics.hpp"
#include "core/model.hpp"
#include "core/parachute.hpp"
#include "core/simulator.hpp"
#include "core/stages.hpp"
#include "tests/support/builders.hpp"
#include "tests/support/compare.hpp"
#include "tests/support/files.hpp"
#include "tests/support/models.hpp"

using namespace ppsim;
using namespace ppsim::test;

namespace {

const std::string kSourceDir = PPSIM_SOURCE_DIR;

// Adds a free rigid body (cartesian + euler virtual bodies, Fig. 3b) with a contact sphere and returns
// the index of its real body.
int addFreeSphere(Model& m, const std::string& name, double mass, const Matrix3d& inertia, double radius,
                  const Vector3d& center) {
  const int pos = addVirtualBody(m, name + "_pos", -1, VgcType::Cartesian);
  const int rot = addVirtualBody(m, name + "_rot", pos, VgcType::Euler);
  const int b = addBody(m, name, rot, mass, Vector3d::Zero(), inertia);
  m.bodies[b].contact_radius = radius;
  m.bodies[b].contact_center = center;
  return b;
}

Contact makeContact(const std::string& name, std::vector<int> bodies, double K, double D, double n) {
  Contact c;
  c.name = name;
  c.bodies = std::move(bodies);
  c.stiffness = K;
  c.damping = D;
  c.exponent = n;
  return c;
}

// Generalized forces of the applied wrenches and τ (Eqs. 5-6): Q = Σ_i α_iᵀ F_i + β_iᵀ T_i + τ.
Eigen::VectorXd generalizedForces(const Model& m, Data& d) {
  computePartials_BaseToTip(m, d);
  Eigen::VectorXd Q = d.forces.tau;
  for (int i = 0; i < m.numVirtualBodies(); ++i) {
    const Vector6d& w = d.forces.wrench[i];
    Q += d.partials.alpha[i].transpose() * w.tail<3>() + d.partials.beta[i].transpose() * w.head<3>();
  }
  return Q;
}

double potentialAt(const Model& m, Data& d, const State& s) {
  computeKinematics_BaseToTip(m, d, s);
  computeForces(m, d, s);
  return d.forces.potential;
}

// ---- The law itself.

TEST(ContactLaw, FollowsEq24AndNeverPulls) {
  const Contact c = makeContact("c", {0, 1}, 2.0e3, 40.0, 1.5);
  const double depth = 0.04, k_part = 2.0e3 * std::pow(depth, 1.5);  // 16 N
  EXPECT_DOUBLE_EQ(findContactForce(c, depth, 0.1), k_part + 40.0 * 0.1);
  EXPECT_DOUBLE_EQ(findContactForce(c, depth, -0.1), k_part - 4.0);
  EXPECT_EQ(findContactForce(c, depth, -k_part / 40.0 - 1e-6), 0.0);  // separating faster than the spring pushes
  EXPECT_EQ(findContactForce(c, -1e-9, 5.0), 0.0);                    // apart
  EXPECT_DOUBLE_EQ(findContactForce(c, 0.0, 0.5), 20.0);              // at touch, approaching: D·δ̇
  EXPECT_DOUBLE_EQ(findContactPotential(c, depth), 2.0e3 * std::pow(depth, 2.5) / 2.5);
  EXPECT_EQ(findContactPotential(c, -0.1), 0.0);
}

// Two overlapping spheres separating fast: the damping part would pull, the clamp leaves no force at all.
TEST(ContactLaw, SeparatingSpheresFeelNoPull) {
  Model m;
  m.gravity.setZero();
  const int a = addFreeSphere(m, "a", 2.0, Matrix3d::Identity(), 1.0, Vector3d::Zero());
  const int b = addFreeSphere(m, "b", 3.0, Matrix3d::Identity(), 1.5, Vector3d::Zero());
  m.contacts.push_back(makeContact("ab", {a, b}, 1.0e3, 100.0, 1.0));
  m.finalize();
  State s(m);
  s.q.segment<3>(6) = Vector3d(2.4, 0.0, 0.0);  // b's origin: overlap δ = 0.1 m
  Data d(m);
  s.qd.segment<3>(6) = Vector3d(0.5, 0.0, 0.0);  // separating at 0.5 m/s: K δ + D δ̇ = 100 − 50 > 0
  computeKinematics_BaseToTip(m, d, s);
  computeForces(m, d, s);
  EXPECT_NEAR(d.forces.contact_depth[0], 0.1, 1e-12);
  EXPECT_NEAR(d.forces.contact_force[0], 50.0, 1e-9);
  EXPECT_NEAR(d.forces.wrench[3].tail<3>().x(), 50.0, 1e-9);  // b is pushed along +X
  EXPECT_NEAR(d.forces.wrench[1].tail<3>().x(), -50.0, 1e-9);
  s.qd.segment<3>(6) = Vector3d(1.5, 0.0, 0.0);  // 100 − 150 < 0: clamped
  computeKinematics_BaseToTip(m, d, s);
  computeForces(m, d, s);
  EXPECT_EQ(d.forces.contact_force[0], 0.0);
  for (const Vector6d& w : d.forces.wrench) EXPECT_EQ(w.norm(), 0.0);
  EXPECT_LT(d.forces.power_nc, 0.0);  // the elastic energy released is dissipated: K δ δ̇ < 0
  EXPECT_NEAR(d.forces.power_nc, 1.0e3 * 0.1 * -1.5, 1e-9);
}

TEST(ContactLaw, AGroupChecksEveryPair) {
  Model m;
  std::vector<int> g;
  for (int i = 0; i < 4; ++i)
    g.push_back(addFreeSphere(m, "c" + std::to_string(i), 1.0, Matrix3d::Identity(), 1.0, Vector3d::Zero()));
  m.contacts.push_back(makeContact("cluster", g, 1.0e3, 0.0, 1.0));
  m.contacts.push_back(makeContact("pair", {g[0], g[3]}, 1.0e3, 0.0, 1.0));
  m.finalize();
  EXPECT_EQ(countContactPairs(m), 6 + 1);
  Data d(m);
  EXPECT_EQ(d.forces.contact_force.size(), 7u);
  State s(m);
  for (int i = 0; i < 4; ++i) s.q[6 * i] = 1.9 * i;  // neighbours overlap by 0.1 m, others are apart
  computeKinematics_BaseToTip(m, d, s);
  computeForces(m, d, s);
  // Pairs in order (0,1) (0,2) (0,3) (1,2) (1,3) (2,3), then the pair contact (0,3).
  const double expected_depth[7] = {0.1, -1.8, -3.7, 0.1, -1.8, 0.1, -3.7};
  for (int k = 0; k < 7; ++k) EXPECT_NEAR(d.forces.contact_depth[k], expected_depth[k], 1e-12) << "pair " << k;
  EXPECT_NEAR(d.forces.potential, 3 * 0.5 * 1.0e3 * 0.01, 1e-9);
}

// ---- Eq. (26) against the potential: with D = 0 the contact force is conservative, Q = −∂V/∂q.

// Central differences of V with step h: truncation h²·V'''/6 ~ 1e-12 relative, round-off
// ε·V/h ~ 1e-10 relative to |Q|.
constexpr double kFdStep = 1e-6;
constexpr double kFdTol = 1e-6;

void expectGradientMatches(const Model& m, const State& s, Data& d) {
  computeKinematics_BaseToTip(m, d, s);
  computeForces(m, d, s);
  ASSERT_GT(d.forces.contact_force[0], 0.0) << "the test state must have the spheres overlapping";
  const Eigen::VectorXd Q = generalizedForces(m, d);
  Eigen::VectorXd grad(m.nq());
  for (int k = 0; k < m.nq(); ++k) {
    State sp = s, sm = s;
    sp.q[k] += kFdStep;
    sm.q[k] -= kFdStep;
    grad[k] = (potentialAt(m, d, sp) - potentialAt(m, d, sm)) / (2.0 * kFdStep);
  }
  EXPECT_GT(Q.cwiseAbs().maxCoeff(), 1.0);
  EXPECT_TRUE(matricesNear(Q, Eigen::VectorXd(-grad), kFdTol));
  std::printf("contact FD: max |Q + dV/dq| = %.3g of max |Q| = %.4g\n", (Q + grad).cwiseAbs().maxCoeff(),
              Q.cwiseAbs().maxCoeff());
}

TEST(ContactFd, GeneralizedForceOfTwoFreeBodiesIsMinusTheGradient) {
  Model m;
  m.gravity.setZero();
  const int a = addFreeSphere(m, "a", 2.0, Vector3d(0.3, 0.4, 0.5).asDiagonal(), 1.2, Vector3d(0.3, -0.2, 0.1));
  const int b = addFreeSphere(m, "b", 3.0, Vector3d(0.5, 0.4, 0.6).asDiagonal(), 0.9, Vector3d(-0.1, 0.25, 0.2));
  m.contacts.push_back(makeContact("ab", {a, b}, 5.0e3, 0.0, 1.5));
  m.finalize();
  State s(m);
  s.q << 0.1, -0.2, 0.05, 0.3, -0.4, 0.2, 1.9, 0.3, -0.2, -0.25, 0.6, -0.35;
  Data d(m);
  expectGradientMatches(m, s, d);
  // The radius an inflation model sets in Data is the one that counts.
  d.body.contact_radius[a] = 1.4;
  computeKinematics_BaseToTip(m, d, s);
  computeForces(m, d, s);
  const double depth_model = d.forces.contact_depth[0];
  EXPECT_GT(depth_model, 0.0);
  Data d0(m);
  computeKinematics_BaseToTip(m, d0, s);
  computeForces(m, d0, s);
  EXPECT_NEAR(depth_model - d0.forces.contact_depth[0], 0.2, 1e-12);
  expectGradientMatches(m, s, d);
}

// Two canopies on cable VGCs hanging from one free payload: the pair shares the payload's coordinates
// (the paper's r ∈ L_i case of Eq. 26), where the equal and opposite forces leave a net moment only
// through the different lever arms.
TEST(ContactFd, GeneralizedForceOfTwoCanopiesOnOnePayloadIsMinusTheGradient) {
  Model m;
  m.gravity.setZero();
  const int pos = addVirtualBody(m, "payload_pos", -1, VgcType::Cartesian);
  const int rot = addVirtualBody(m, "payload_rot", pos, VgcType::Euler);
  addBody(m, "payload", rot, 50.0, Vector3d(0.05, -0.1, 0.0), Vector3d(5.0, 6.0, 4.0).asDiagonal());
  const int r1 = addVirtualBody(m, "riser_1", rot, VgcType::Cable, Vector3d(0.3, 0.5, 0.0));
  const int r2 = addVirtualBody(m, "riser_2", rot, VgcType::Cable, Vector3d(-0.3, 0.5, 0.1));
  const int c1 = addBody(m, "canopy_1", r1, 4.0, Vector3d(0.0, 0.5, 0.0), Vector3d(2.0, 3.0, 2.0).asDiagonal());
  const int c2 = addBody(m, "canopy_2", r2, 5.0, Vector3d(0.0, 0.6, 0.0), Vector3d(2.5, 3.5, 2.5).asDiagonal());
  m.bodies[c1].contact_radius = 2.0;
  m.bodies[c1].contact_center = Vector3d(0.1, 1.0, 0.0);
  m.bodies[c2].contact_radius = 2.5;
  m.bodies[c2].contact_center = Vector3d(0.0, 1.2, -0.1);
  m.contacts.push_back(makeContact("cluster", {c1, c2}, 3.0e3, 0.0, 1.0));
  m.finalize();
  State s(m);
  s.q << 0.2, -0.1, 0.3, 0.1, 0.2, -0.15, 0.05, 8.0, 0.25, -0.1, 7.5, -0.2;
  Data d(m);
  expectGradientMatches(m, s, d);
}

// ---- A collision of two free spinning bodies in space: momentum and energy.

struct FreeCollision {
  double damping = 0.0;
  Model make() const {
    Model m;
    m.gravity.setZero();
    const int a = addFreeSphere(m, "a", 4.0, Vector3d(0.8, 1.0, 1.2).asDiagonal(), 1.0, Vector3d(0.2, 0.1, -0.1));
    const int b = addFreeSphere(m, "b", 6.0, Vector3d(1.5, 1.1, 1.3).asDiagonal(), 1.3, Vector3d(-0.15, 0.2, 0.1));
    m.contacts.push_back(makeContact("ab", {a, b}, 2.0e4, damping, 1.5));
    m.finalize();
    return m;
  }
  State initial(const Model& m) const {
    InitialConditions ic = makeEmptyInitialConditions(m);
    auto set = [&](int i, const Vector3d& p, const Vector3d& v, const Vector3d& att, const Vector3d& rate) {
      ic.bodies[i].given = true;
      ic.bodies[i].position = p;
      ic.bodies[i].velocity = v;
      ic.bodies[i].has_attitude = true;
      ic.bodies[i].attitude = rotationFromEulerVgc(att);
      ic.bodies[i].has_rate = true;
      ic.bodies[i].body_rate = rate;
    };
    // Apart by about 0.5 m, closing at 2 m/s, off-centre so that the collision also spins them.
    set(0, Vector3d(-1.6, 0.0, 0.0), Vector3d(1.2, 0.1, 0.0), Vector3d(0.1, -0.2, 0.05), Vector3d(0.3, -0.2, 0.4));
    set(1, Vector3d(1.6, 0.5, 0.2), Vector3d(-0.8, -0.05, 0.05), Vector3d(-0.1, 0.1, 0.2), Vector3d(-0.1, 0.5, 0.2));
    return makeInitialState(m, ic);
  }
};

struct CollisionRecord {
  Vector3d p0, p1, h0, h1;     // linear and angular momentum (about the origin) at the start, end
  double e0 = 0.0, e1 = 0.0;   // kinetic energy at the start, end
  double balance_drift = 0.0;  // max |E_kin + E_pot − W_nc − E(0)|
  double max_force = 0.0, max_depth = 0.0;
  double work_nc = 0.0;
  bool apart_at_end = false;
};

CollisionRecord runCollision(const Model& m, const State& s0, double step, double duration) {
  SimulationSettings set;
  set.step = step;
  set.end_time = duration;
  Simulator sim(m, set, s0);
  CollisionRecord r;
  const long n = std::lround(duration / step);
  double e_ref = 0.0;
  runSteps(sim, n, 1, [&](Simulator& si, long k) {
    const Data& d = si.evaluateNow();
    const double ek = computeKineticEnergy(m, d);
    const double balance = ek + d.forces.potential - si.nonconservativeWork();
    if (k == 0) {
      r.p0 = computeLinearMomentum(m, d);
      r.h0 = computeAngularMomentum(m, d, Vector3d::Zero());
      r.e0 = ek;
      e_ref = balance;
    }
    r.balance_drift = std::max(r.balance_drift, std::abs(balance - e_ref));
    r.max_force = std::max(r.max_force, d.forces.contact_force[0]);
    r.max_depth = std::max(r.max_depth, d.forces.contact_depth[0]);
    if (k == n) {
      r.p1 = computeLinearMomentum(m, d);
      r.h1 = computeAngularMomentum(m, d, Vector3d::Zero());
      r.e1 = ek;
      r.work_nc = si.nonconservativeWork();
      r.apart_at_end = d.forces.contact_depth[0] < 0.0;
    }
  });
  return r;
}

// The step resolves the contact's frequency sqrt(K n δ^(n-1)/μ) ≈ 100 rad/s with ωh = 1e-3.
constexpr double kCollisionStep = 1e-5;
constexpr double kCollisionTime = 0.6;  // [s]: approach, contact (~0.05 s) and separation
// Equal and opposite forces on one line of action: the momenta change by round-off only (linear)
// and by RK4's truncation error in the non-linear map from state to angular momentum.
constexpr double kLinearMomentumTol = 1e-12;  // relative to |p| ≈ 10 kg m/s
constexpr double kAngularMomentumTol = 1e-9;  // relative to |h|
// E_kin + E_pot − W_nc: RK4 keeps it to its truncation error where the force is smooth. The steps that
// cross the touch are not: with D = 0, K·δ^1.5 is only C¹ there (its second derivative is singular), and
// measured drift is 6e-10 J of 5 J; with D > 0 the damping force jumps from 0 to D·δ̇ inside a step,
// leaving ~ h²F²/m ≈ 5e-8 J.
constexpr double kBalanceTolElastic = 2e-9;  // [J], D = 0
constexpr double kBalanceTolDamped = 2e-7;   // [J], D > 0

class ContactCollision : public ::testing::TestWithParam<double> {};

TEST_P(ContactCollision, MomentumIsConservedAndTheEnergyBalanceCloses) {
  FreeCollision fc;
  fc.damping = GetParam();
  const Model m = fc.make();
  const CollisionRecord r = runCollision(m, fc.initial(m), kCollisionStep, kCollisionTime);
  ASSERT_GT(r.max_force, 100.0) << "the bodies must collide";
  EXPECT_GT(r.max_depth, 0.01);
  EXPECT_TRUE(r.apart_at_end);
  EXPECT_TRUE(matricesNear(r.p1, r.p0, kLinearMomentumTol));
  EXPECT_TRUE(matricesNear(r.h1, r.h0, kAngularMomentumTol));
  const double tol = fc.damping > 0.0 ? kBalanceTolDamped : kBalanceTolElastic;
  EXPECT_LT(r.balance_drift, tol);
  RecordProperty("balance_drift_J", std::to_string(r.balance_drift));
  // Work over the whole collision: ≤ 0, and all of the kinetic energy lost (the spheres are apart).
  if (fc.damping > 0.0) {
    EXPECT_LT(r.work_nc, -1e-3 * r.e0);
    EXPECT_NEAR(r.e1 - r.e0, r.work_nc, tol);
  } else {
    EXPECT_NEAR(r.work_nc, 0.0, 1e-12);
    EXPECT_NEAR(r.e1, r.e0, tol);
  }
  std::printf("D = %g: |dp| = %.3g, |dh| = %.3g, balance drift = %.3g J, W_nc = %.6g J of E_kin %.6g J\n", fc.damping,
              (r.p1 - r.p0).norm(), (r.h1 - r.h0).norm(), r.balance_drift, r.work_nc, r.e0);
}

INSTANTIATE_TEST_SUITE_P(Damping, ContactCollision, ::testing::Values(0.0, 150.0),
                         [](const ::testing::TestParamInfo<double>& p) { return p.param > 0.0 ? "Damped" : "Elastic"; });

// ---- Head-on collision of two point masses against the 1-D penalty model, n = 1.
//
// Closing speed v0 at touch (t = 0), reduced mass μ = m1 m2/(m1 + m2). While F > 0 the overlap obeys
// μ δ̈ = −(K δ + D δ̇): δ = (v0/ω_d) e^{−a t} sin ω_d t, a = D/(2μ), ω_d = sqrt(K/μ − a²). F = K δ + D δ̇
// reaches 0 (and stays there: the clamp) at ω_d t_s = π − atan(D ω_d/(K − D a)); from then on the spheres
// drift apart at the relative speed −δ̇(t_s) = e·v0. With D = 0, t_s = π/ω0: half the period.
struct HeadOn {
  double m1 = 2.0, m2 = 2.0, K = 1.0e4, D = 0.0, v0 = 1.5;
  double mu() const { return m1 * m2 / (m1 + m2); }
  double a() const { return D / (2.0 * mu()); }
  double wd() const { return std::sqrt(K / mu() - a() * a()); }
  double depth(double t) const { return v0 / wd() * std::exp(-a() * t) * std::sin(wd() * t); }
  double rate(double t) const { return v0 * std::exp(-a() * t) * (std::cos(wd() * t) - a() / wd() * std::sin(wd() * t)); }
  double separation() const { return (M_PI - std::atan2(D * wd(), K - D * a())) / wd(); }
  double restitution() const { return -rate(separation()) / v0; }
};

class ContactHeadOn : public ::testing::TestWithParam<double> {};

TEST_P(ContactHeadOn, MatchesTheDampedOscillatorUntilTheForceVanishes) {
  HeadOn h;
  h.D = GetParam();
  Model m;
  m.gravity.setZero();
  const int pa = addVirtualBody(m, "a", -1, VgcType::Cartesian);
  const int pb = addVirtualBody(m, "b", -1, VgcType::Cartesian);
  const int a = addBody(m, "a", pa, h.m1, Vector3d::Zero(), Matrix3d::Zero());
  const int b = addBody(m, "b", pb, h.m2, Vector3d::Zero(), Matrix3d::Zero());
  m.bodies[a].contact_radius = 0.6;
  m.bodies[b].contact_radius = 0.4;
  m.contacts.push_back(makeContact("ab", {a, b}, h.K, h.D, 1.0));
  m.finalize();
  State s(m);
  s.q.segment<3>(3) = Vector3d(1.0, 0.0, 0.0);  // touching
  s.qd.segment<3>(0) = Vector3d(0.5 * h.v0, 0.0, 0.0);
  s.qd.segment<3>(3) = Vector3d(-0.5 * h.v0, 0.0, 0.0);

  const double step = 1e-5;  // ω0 h = 7e-4
  SimulationSettings set;
  set.step = step;
  set.end_time = 1.0;
  Simulator sim(m, set, s);
  const double t_s = h.separation(), e = h.restitution();
  double max_err = 0.0, t_sep = -1.0, t_apart = -1.0, prev_force = 0.0;
  bool clamped_while_overlapping = false;
  const long n = std::lround(1.5 * t_s / step) + 200;
  runSteps(sim, n, 1, [&](Simulator& si, long) {
    const Data& d = si.evaluateNow();
    const double t = si.state().t, depth = d.forces.contact_depth[0], f = d.forces.contact_force[0];
    EXPECT_GE(f, 0.0);
    if (t <= t_s) max_err = std::max(max_err, std::abs(depth - h.depth(t)));
    if (prev_force > 0.0 && f == 0.0 && t_sep < 0.0) t_sep = t;  // the first sample without force after contact
    if (f == 0.0 && depth > 0.0) clamped_while_overlapping = true;
    if (depth < 0.0 && t_apart < 0.0) t_apart = t;
    prev_force = f;
  });
  const double peak = h.v0 / h.wd();  // scale of δ
  const double v_rel = sim.state().qd[3] - sim.state().qd[0];
  // The clamp's kink (F continuous, Ḟ not) and the exit cost RK4 its order there: ~ h² relative.
  EXPECT_LT(max_err / peak, 1e-7);
  EXPECT_NEAR(t_sep, t_s, step);  // within the step that crosses it
  EXPECT_NEAR(v_rel / h.v0, e, 1e-7);
  // The kinetic energy lost is the work of the damping, ½ μ v0² (1 − e²).
  EXPECT_NEAR(sim.nonconservativeWork(), -0.5 * h.mu() * h.v0 * h.v0 * (1.0 - e * e), 1e-7);
  if (h.D == 0.0) {
    EXPECT_NEAR(t_s, M_PI * std::sqrt(h.mu() / h.K), 1e-15);  // half the period of the undamped oscillator
    EXPECT_NEAR(e, 1.0, 1e-12);
    EXPECT_NEAR(t_apart, t_s, 2.0 * step);
  } else {
    EXPECT_LT(e, 0.9);
    EXPECT_TRUE(clamped_while_overlapping) << "with D > 0 the spheres still overlap when the force vanishes";
    EXPECT_GT(t_apart, t_s);
  }
  std::printf("D = %g: t_s %.9f (analytic %.9f), e %.9f (analytic %.9f), max |delta error| %.3g of %.3g m\n", h.D, t_sep, t_s,
              v_rel / h.v0, e, max_err, peak);
}

INSTANTIATE_TEST_SUITE_P(Damping, ContactHeadOn, ::testing::Values(0.0, 20.0, 80.0),
                         [](const ::testing::TestParamInfo<double>& p) {
                           return "D" + std::to_string(static_cast<int>(p.param));
                         });

// ---- The example config: two canopies on risers from one payload, pushed together.

TEST(ContactExample, TwoCanopiesCollideAndTheEnergyBalanceCloses) {
  const LoadedModel lm = loadModelFile(kSourceDir + "/configs/examples/two_canopy_contact.toml");
  const Model& m = lm.model;
  ASSERT_EQ(m.contacts.size(), 1u);
  SimulationSettings set = lm.settings;
  set.end_time = std::min(set.end_time, 1.5);
  Simulator sim(m, set, lm.initial_state);
  double max_force = 0.0, e_ref = 0.0, drift = 0.0;
  const long n = std::lround(set.end_time / set.step);
  runSteps(sim, n, 10, [&](Simulator& si, long k) {
    const Data& d = si.evaluateNow();
    const double bal = computeKineticEnergy(m, d) + d.forces.potential - si.nonconservativeWork();
    if (k == 0) e_ref = bal;
    drift = std::max(drift, std::abs(bal - e_ref));
    max_force = std::max(max_force, d.forces.contact_force[0]);
  });
  EXPECT_GT(max_force, 10.0) << "the canopies must touch";
  EXPECT_LT(drift, 1e-6 * std::abs(e_ref) + 1e-3);
  std::printf("example: max contact force %.4g N, energy balance drift %.3g J\n", max_force, drift);
}

// ---- The sphere of an inflating canopy (updateCanopyContactSpheres): r = r0 sqrt(A / A_full).

// Two point masses on cartesian roots, 2.5 m apart along X, in still air of density rho, no gravity;
// a is the canopy of a packed parachute (fill_time 0.5 s, j = 2, from A = 0) with a sphere of r0 = 2 m,
// b a plain body with a sphere of 1 m.
struct GrowingSphere {
  double r0 = 2.0, rb = 1.0, gap = 2.5, t_f = 0.5, K = 2.0e3, D = 0.0, n = 1.5, rho = 1.225;
  Model make() const {
    Model m;
    m.gravity.setZero();
    m.gravity_model.uniform = Vector3d::Zero();
    m.atmosphere.kind = Atmosphere::Kind::Constant;
    m.atmosphere.constant.density = rho;
    const int pa = addVirtualBody(m, "a", -1, VgcType::Cartesian);
    const int pb = addVirtualBody(m, "b", -1, VgcType::Cartesian);
    const int a = addBody(m, "a", pa, 3.0, Vector3d::Zero(), Matrix3d::Zero());
    const int b = addBody(m, "b", pb, 5.0, Vector3d::Zero(), Matrix3d::Zero());
    m.bodies[a].contact_radius = r0;
    m.bodies[b].contact_radius = rb;
    m.contacts.push_back(makeContact("ab", {a, b}, K, D, n));
    Parachute p;
    p.name = "canopy";
    p.body = a;
    p.nominal_diameter = 4.0;
    p.projected_diameter = 2.7;
    p.reference_area = M_PI * 4.0;
    p.drag_area = 10.0;
    p.fill_time = t_f;
    p.fill_exponent = 2.0;
    p.inflation_start = 0.0;
    m.parachutes.push_back(p);
    m.finalize();
    return m;
  }
  State initial(const Model& m) const {
    State s(m);
    s.q.segment<3>(3) = Vector3d(gap, 0.0, 0.0);
    return s;
  }
};

TEST(ContactInflating, TheSphereOfACanopyGrowsWithItsDragArea) {
  GrowingSphere g;
  const Model m = g.make();
  State s = g.initial(m);
  s.q.segment<3>(3) = Vector3d(1.0, 0.0, 0.0);  // the configured spheres (2 m, 1 m) would overlap by 2 m
  Data d(m);
  evaluate(m, d, s);
  // Packed: no sphere, so no push, however deep the configured spheres would overlap.
  EXPECT_EQ(d.body.contact_radius[0], 0.0);
  EXPECT_EQ(d.body.contact_radius_rate[0], 0.0);
  EXPECT_EQ(d.body.contact_radius[1], g.rb);  // not a canopy: the configured radius
  EXPECT_NEAR(d.forces.contact_depth[0], -1.0 + g.rb, 1e-15);
  EXPECT_EQ(d.forces.contact_force[0], 0.0);
  // Inflating from A = 0 with j = 2: A = A_full τ², so r = r0 τ grows at r0 / t_f (closed form), then stays r0.
  ASSERT_TRUE(startInflation(m, d, s, 0));
  double worst = 0.0;
  for (double tau : {0.1, 0.25, 0.5, 0.8, 1.0, 1.5}) {
    s.t = tau * g.t_f;
    evaluate(m, d, s);
    const double r = g.r0 * std::min(tau, 1.0), rdot = tau < 1.0 ? g.r0 / g.t_f : 0.0;
    EXPECT_NEAR(d.body.contact_radius[0], r, 1e-12) << "tau = " << tau;
    EXPECT_NEAR(d.body.contact_radius_rate[0], rdot, 1e-12) << "tau = " << tau;
    EXPECT_NEAR(d.body.contact_radius[0], g.r0 / (0.5 * 2.7) * findCanopyRadius(m, s, 0), 1e-12);  // the projected-radius law
    EXPECT_NEAR(d.forces.contact_depth[0], r + g.rb - 1.0, 1e-12);
    worst = std::max(worst, std::abs(d.body.contact_radius[0] - r));
  }
  // The rate against a central difference of the radius in time (the state otherwise fixed).
  s.t = 0.3 * g.t_f;
  const double h = 1e-6;
  auto radiusAt = [&](double t) {
    State st = s;
    st.t = t;
    evaluate(m, d, st);
    return d.body.contact_radius[0];
  };
  const double fd = (radiusAt(s.t + h) - radiusAt(s.t - h)) / (2.0 * h);
  evaluate(m, d, s);
  EXPECT_NEAR(d.body.contact_radius_rate[0], fd, 1e-6);
  std::printf("growing sphere: max |r - r0 tau| = %.3g m; rate %.9f vs central difference %.9f m/s\n", worst,
              d.body.contact_radius_rate[0], fd);
}

class ContactInflatingRun : public ::testing::TestWithParam<double> {};

// The canopy's sphere grows into its neighbour's and pushes both apart. The push is internal, so the
// linear momentum stays zero (drag acts only on the canopy, in air of negligible density here); the
// energy the two bodies gain is the work of the growth, which the contact books as non-conservative
// (f_el ṙ), so E_kin + E_pot − W_nc stays at its initial 0. The spheres touch at t = 0.375 s (r = 1.5 m);
// the run stops just before the filling ends at t_f = 0.5 s, where ṙ jumps to 0 (a kink RK4 would cross).
TEST_P(ContactInflatingRun, MomentumAndTheEnergyBalanceHoldWhileTheSpherePushes) {
  GrowingSphere g;
  g.D = GetParam();
  g.rho = 1e-12;
  const Model m = g.make();
  SimulationSettings set;
  set.step = 1e-4;
  set.end_time = 0.49;
  Simulator sim(m, set, g.initial(m));
  double drift = 0.0, max_force = 0.0, max_p = 0.0;
  runSteps(sim, std::lround(set.end_time / set.step), 1, [&](Simulator& si, long) {
    const Data& d = si.evaluateNow();
    drift = std::max(drift, std::abs(computeKineticEnergy(m, d) + d.forces.potential - si.nonconservativeWork()));
    max_force = std::max(max_force, d.forces.contact_force[0]);
    max_p = std::max(max_p, computeLinearMomentum(m, d).norm());
  });
  const Data& d = sim.evaluateNow();
  const double ek = computeKineticEnergy(m, d);
  ASSERT_GT(max_force, 10.0) << "the growing sphere must reach its neighbour";
  EXPECT_GT(ek, 1.0) << "the growth does work on the bodies";
  EXPECT_LT(max_p, 1e-9);
  // The damping force jumps from 0 to D·δ̇ inside the step that crosses the touch: ~h² there.
  EXPECT_LT(drift, (g.D > 0.0 ? 1e-5 : 1e-9) * ek);
  EXPECT_GT(sim.nonconservativeWork(), 0.0);
  std::printf("D = %g: max contact force %.4g N, E_kin at the end %.6g J, W_nc %.6g J, balance drift %.3g J, max |p| %.3g\n", g.D,
              max_force, ek, sim.nonconservativeWork(), drift, max_p);
}

INSTANTIATE_TEST_SUITE_P(Damping, ContactInflatingRun, ::testing::Values(0.0, 50.0),
                         [](const ::testing::TestParamInfo<double>& p) { return p.param > 0.0 ? "Damped" : "Elastic"; });

}  // namespace

// ---- What a trajectory row reads of the forces (computeOutputForces, core/forces.hpp).

// The Fig. 14b tree with taut and slack lines, contact spheres on the four mains (one cluster group), gravity and
// drag on every canopy: the lines' lengths and tensions and the potential energy of computeOutputForces are those
// of computeForces to the bit, on random states, with contacts and taut lines among them.
TEST(OutputForces, RowsReadTheForcesOfComputeForcesToTheBit) {
  Model m = makeFig14bTree();
  std::vector<int> mains;
  for (int k = 0; k < 4; ++k) {
    const int b = m.findBody("canopy" + std::to_string(k + 1));
    ASSERT_GE(b, 0);
    m.bodies[b].contact_radius = 6.0;
    m.bodies[b].contact_center = Vector3d(0.0, 3.0, 0.0);
    mains.push_back(b);
    BodyDrag d;
    d.name = m.bodies[b].name;
    d.vbody = m.bodies[b].vbody;
    d.point = Vector3d(0.0, 3.0, 0.0);
    d.drag_area = 300.0;
    m.drags.push_back(d);
  }
  m.contacts.push_back(makeContact("cluster", mains, 3.0e3, 40.0, 1.5));
  m.finalize();
  Data full(m), rows(m);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> stretch(0.97, 1.03);
  int taut = 0, touching = 0;
  for (unsigned seed = 1; seed <= 40; ++seed) {
    State s = makeRandomState(m, seed);
    for (int i = 2; i < m.numVirtualBodies(); ++i) s.q[3 * i + 1] = 10.0 * stretch(rng);  // d about the lines' l0
    for (Data* d : {&full, &rows}) {
      computeKinematics_BaseToTip(m, *d, s);
      updateBodyProperties(m, *d, s);
    }
    computeForces(m, full, s);
    computeOutputForces(m, rows, s);
    for (std::size_t l = 0; l < m.lines.size(); ++l) {
      EXPECT_EQ(rows.forces.line_length[l], full.forces.line_length[l]) << "seed " << seed << " line " << l;
      EXPECT_EQ(rows.forces.line_tension[l], full.forces.line_tension[l]) << "seed " << seed << " line " << l;
      taut += full.forces.line_tension[l] > 0.0;
    }
    EXPECT_EQ(rows.forces.potential, full.forces.potential) << "seed " << seed;
    // The contact's share of the potential: the full potential less gravity's and the lines'.
    Model mc = m;
    mc.contacts.clear();
    Data dc(mc);
    computeKinematics_BaseToTip(mc, dc, s);
    updateBodyProperties(mc, dc, s);
    computeForces(mc, dc, s);
    touching += full.forces.potential != dc.forces.potential;
  }
  EXPECT_GT(taut, 20) << "too few taut lines: the test would not see the lines";
  EXPECT_GT(touching, 3) << "too few states with canopies in contact: the test would not see the contacts";
}

namespace {

// The bits of a double (NaN included).
bool sameDouble(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }

// Steps `lm`'s model from its initial state to its end time (at most `max_steps` steps) and, at every step's end,
// compares what a trajectory row reads of the forces (the lines' lengths and tensions, the potential energy) from
// computeOutputForces with computeForces' (after the same kinematics and body properties), to the bit. Returns the
// number of states compared (up to a SimulationError, which ends the run).
int compareAlongRun(const Model& m, const SimulationSettings& settings, const State& initial, const std::string& what,
                    int max_steps = 4000) {
  Simulator sim(m, settings, initial);
  Data full(m), rows(m);
  int states = 0;
  for (int k = 0; k < max_steps && !sim.ended() && sim.state().t < settings.end_time; ++k) {
    try {
      sim.step();
    } catch (const SimulationError&) {  // a later stage from its own initial state, a failure the model cannot fly
      break;                            // through: the states so far are compared
    }
    const State& s = sim.state();
    for (Data* d : {&full, &rows}) {
      computeKinematics_BaseToTip(m, *d, s);
      updateBodyProperties(m, *d, s);
    }
    computeForces(m, full, s);
    computeOutputForces(m, rows, s);
    ++states;
    for (std::size_t l = 0; l < m.lines.size(); ++l) {
      EXPECT_TRUE(sameDouble(rows.forces.line_length[l], full.forces.line_length[l])) << what << " t " << s.t << " line " << l;
      EXPECT_TRUE(sameDouble(rows.forces.line_tension[l], full.forces.line_tension[l])) << what << " t " << s.t << " line " << l;
    }
    EXPECT_TRUE(sameDouble(rows.forces.potential, full.forces.potential)) << what << " t " << s.t;
    if (::testing::Test::HasFailure()) break;  // one state's report is enough
  }
  return states;
}

}  // namespace

// Every model kind along its own run (not only random states): deployments paying out, parachutes inflating,
// reefed and disreefed, with each failure mode, body aerodynamics, applied loads, canopy contact, the stages of a
// staged model. A row's forces are computeForces' at each step's end, to the bit.
TEST(OutputForces, RowsReadTheForcesOfComputeForcesAlongRunsOfEveryModelKind) {
  const std::string dir = kSourceDir + "/configs/";
  int states = 0;
  // The shipped models, every stage of each (a plain model file is one stage), from the stage's own initial state.
  for (const char* f :
       {"hcads.toml", "examples/parachute_drop.toml", "examples/single_canopy_descent.toml", "examples/sling_swing.toml",
        "examples/two_canopy_contact.toml", "examples/staged_release.toml", "validation/case_b_opening.toml"}) {
    const StagedModel sm = loadStagedModelFile(dir + f);
    for (std::size_t k = 0; k < sm.stages.size(); ++k)
      states += compareAlongRun(sm.stages[k].model, sm.stages[k].settings, sm.stages[k].initial_state,
                                std::string(f) + ", stage " + std::to_string(k));
  }
  {  // HCADS with each failure mode on every parachute
    const StagedModel sm = loadStagedModelFile(dir + "hcads.toml");
    for (ParachuteFailure fm : {ParachuteFailure::NoInflation, ParachuteFailure::SkipReef, ParachuteFailure::Partial})
      for (std::size_t k = 0; k < sm.stages.size(); ++k) {
        Model m = sm.stages[k].model;
        for (Parachute& p : m.parachutes) {
          p.failure = fm;
          p.partial_fraction = 0.6;
        }
        states += compareAlongRun(m, sm.stages[k].settings, sm.stages[k].initial_state,
                                  std::string("hcads, failure ") + parachuteFailureName(fm) + ", stage " + std::to_string(k));
      }
  }
  {  // a deployment bag paying out its line, then the canopy it inflates (tests/configs/good/deployment_bag.toml, as in
     // tests/core/test_deployment.cpp)
    // The file's [[deployment]] is its last table: the line appended gives it a pay-out resistance.
    const LoadedModel lm =
        loadModelString(slurp(kSourceDir + "/tests/configs/good/deployment_bag.toml") + "resistance = 50.0\n", "deploy");
    ASSERT_EQ(lm.model.deployments.size(), 1u);
    states += compareAlongRun(lm.model, lm.settings, lm.initial_state, "deployment");
  }
  {  // body aerodynamics (tests/configs/good/body_aero_payload.toml, as in tests/core/test_body_aero.cpp) and two applied loads,
     // on a body hanging from a line
    LoadedModel lm = loadModelFile(kSourceDir + "/tests/configs/good/body_aero_payload.toml");
    ASSERT_EQ(lm.model.body_aero.size(), 1u);
    AppliedLoad thrust;
    thrust.name = "thrust";
    thrust.vbody = 1;
    thrust.point = Vector3d(0.0, 0.3, 0.0);
    thrust.force = Vector3d(0.0, 900.0, 50.0);
    thrust.torque = Vector3d(5.0, 0.0, -3.0);
    thrust.body_frame = true;
    lm.model.loads.push_back(thrust);
    AppliedLoad wind = thrust;
    wind.name = "wind";
    wind.body_frame = false;
    wind.force = Vector3d(-200.0, 0.0, 0.0);
    lm.model.loads.push_back(wind);
    states += compareAlongRun(lm.model, lm.settings, lm.initial_state, "body aero and loads");
  }
  EXPECT_GT(states, 2000) << "too few states compared: the runs did not run";
}
