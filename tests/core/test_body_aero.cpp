// Payload aerodynamics ([body.aero], BodyAero in core/model.hpp): coefficient tables against the total
// angle of attack, with pitch/yaw and roll damping, on the wind-relative velocity of the reference point.
//   1. the force and moment at a set of (α, φ, V, ρ) against the tables, evaluated here in body axes;
//   2. the generalized force equals the Cartesian load through the partial velocities (found here by
//      finite differences of the kinematics in q̇), and a free flight against a Newton–Euler integration
//      written here;
//   3. closed-form pitch dynamics on a pivot in a uniform stream: period and log decrement;
//   4. wind: a body at rest in a wind W feels what it feels moving at −W in still air.
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/aero.hpp"
#include "core/config/config.hpp"
#include "core/dynamics.hpp"
#include "core/forces.hpp"
#include "core/kinematics.hpp"
#include "core/simulator.hpp"
#include "tests/support/builders.hpp"
#include "tests/support/files.hpp"

using namespace ppsim;
using namespace ppsim::test;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

// The aerodynamic data of the tests, in the config's own units (degrees, columns).
struct AeroSpec {
  double S = 0.8, L = 1.5;
  Vector3d axis_b = Vector3d(1.0, 0.2, -0.1).normalized();  // the nose, body axes
  Vector3d point_b = Vector3d(-0.3, 0.1, 0.05);             // reference point, from the CoM
  std::vector<double> alpha_deg{0.0, 10.0, 30.0, 90.0, 150.0, 180.0};
  std::vector<double> ca{0.9, 0.95, 1.1, 0.4, -0.6, -0.8};
  std::vector<double> cn{0.0, 0.3, 0.9, 1.4, 0.8, 0.0};
  std::vector<double> cm{0.0, -0.08, -0.2, -0.1, 0.05, 0.0};
  double cmq = -12.0, clp = -0.4;
};

// Linear interpolation in the columns, end values held: written here, not core's CoefficientTable.
double lookUp(const std::vector<double>& alpha_deg, const std::vector<double>& v, double alpha_rad) {
  const double a = alpha_rad / kDeg;
  if (a <= alpha_deg.front()) return v.front();
  for (std::size_t i = 1; i < alpha_deg.size(); ++i)
    if (a <= alpha_deg[i]) return v[i - 1] + (v[i] - v[i - 1]) * (a - alpha_deg[i - 1]) / (alpha_deg[i] - alpha_deg[i - 1]);
  return v.back();
}

CoefficientTable column(const AeroSpec& s, const std::vector<double>& v) {
  CoefficientTable t;
  for (double a : s.alpha_deg) t.alpha.push_back(a * kDeg);
  t.value = v;
  return t;
}

BodyAero makeAero(const AeroSpec& s, int vbody, const Vector3d& com) {
  BodyAero a;
  a.name = "payload";
  a.vbody = vbody;
  a.point = com + s.point_b;
  a.axis = s.axis_b;
  a.reference_area = s.S;
  a.reference_length = s.L;
  a.axial = column(s, s.ca);
  a.normal = column(s, s.cn);
  a.moment = column(s, s.cm);
  a.cmq = s.cmq;
  a.clp = s.clp;
  return a;
}

struct Load {
  Vector3d force, moment;  // body axes; the moment is a couple (about the reference point)
};

// The documented law (docs/config.md, "[body.aero]") in body axes: α = ∠(a, v_r), n = −v_r⊥/|v_r⊥|,
// F = q S (−C_A a + C_N n), M = q S L [C_m (a × n) + (L/2V)(C_mq ω⊥ + C_lp (ω·a) a)].
Load expectedLoad(const AeroSpec& s, const Vector3d& vr_b, const Vector3d& w_b, double rho) {
  const Vector3d& a = s.axis_b;
  const double V = vr_b.norm(), q = 0.5 * rho * V * V;
  const Vector3d cross = vr_b - vr_b.dot(a) * a;
  const double alpha = std::atan2(cross.norm(), vr_b.dot(a));  // well conditioned at 0 and π (acos is not)
  Load out;
  out.force = -q * s.S * lookUp(s.alpha_deg, s.ca, alpha) * a;
  out.moment.setZero();
  if (cross.norm() > 1e-9 * V) {
    const Vector3d n = -cross.normalized();
    out.force += q * s.S * lookUp(s.alpha_deg, s.cn, alpha) * n;
    out.moment += q * s.S * s.L * lookUp(s.alpha_deg, s.cm, alpha) * a.cross(n);
  }
  const Vector3d w_axis = w_b.dot(a) * a;
  out.moment += q * s.S * s.L * s.L / (2.0 * V) * (s.cmq * (w_b - w_axis) + s.clp * w_axis);
  return out;
}

// A 6-DOF payload: a cartesian carrier and an euler child whose origin is not the CoM.
struct Payload {
  Model m;
  AeroSpec spec;
  Vector3d com{0.2, -0.05, 0.1};
  double mass = 120.0;
  Matrix3d inertia;
  Payload(double rho, const Vector3d& wind, const Vector3d& gravity) {
    inertia << 40.0, 2.0, -1.0, 2.0, 55.0, 0.5, -1.0, 0.5, 50.0;
    addVirtualBody(m, "position", -1, VgcType::Cartesian);
    addVirtualBody(m, "rotation", 0, VgcType::Euler, Vector3d::Zero(), rotZ(0.1));
    addBody(m, "payload", 1, mass, com, inertia);
    m.body_aero.push_back(makeAero(spec, 1, com));
    m.gravity = gravity;
    m.gravity_model.uniform = gravity;
    m.atmosphere.kind = Atmosphere::Kind::Constant;
    m.atmosphere.constant.density = rho;
    m.wind.constant = wind;
    m.finalize();
  }
  State initial(const Vector3d& p, const Vector3d& v, const Matrix3d& R, const Vector3d& w_b) const {
    InitialConditions ic = makeEmptyInitialConditions(m);
    BodyInitial& b = ic.bodies[0];
    b.given = b.has_attitude = b.has_rate = true;
    b.position = p;
    b.velocity = v;
    b.attitude = R;
    b.body_rate = w_b;
    return makeInitialState(m, ic);
  }
};

double tableScale(const AeroSpec& s, double rho, double V) { return 0.5 * rho * V * V * s.S * std::max(1.0, s.L); }

}  // namespace

// ---- 1. Force and moment against the tables.

TEST(BodyAero, ForceAndMomentFollowTheTablesAtEveryAngleSpeedAndDensity) {
  const Vector3d wind(4.0, 0.0, -2.5);
  struct Case {
    double alpha_deg, phi_deg, V, rho;
  };
  const std::vector<Case> cases{{0.0, 0.0, 40.0, 1.225},   {5.0, 30.0, 40.0, 1.225},  {10.0, 200.0, 12.0, 0.4},
                                {22.5, 95.0, 120.0, 1.0},  {30.0, -40.0, 60.0, 0.02}, {61.0, 10.0, 25.0, 1.225},
                                {90.0, 180.0, 80.0, 0.7},  {123.0, 270.0, 8.0, 1.3},  {150.0, 45.0, 33.0, 0.9},
                                {171.0, 300.0, 50.0, 1.1}, {180.0, 0.0, 30.0, 1.225}};
  // Two unit vectors across the nose, body axes.
  const AeroSpec spec;
  const Vector3d b1 = spec.axis_b.cross(Vector3d::UnitZ()).normalized(), b2 = spec.axis_b.cross(b1);
  double worst = 0.0;
  for (const Case& c : cases) {
    Payload pl(c.rho, wind, Vector3d::Zero());
    const Model& m = pl.m;
    Data d(m);
    State s(m);
    s.q.segment<3>(0) = Vector3d(10.0, 500.0, -3.0);
    s.q.segment<3>(3) = Vector3d(0.3, -0.7, 0.4);   // some attitude
    s.qd.segment<3>(3) = Vector3d(0.5, -0.8, 0.3);  // some rate
    // The reference point must move at R v_rb + wind: the origin velocity makes up what ω × r leaves.
    const double al = c.alpha_deg * kDeg, ph = c.phi_deg * kDeg;
    const Vector3d vr_b = c.V * (std::cos(al) * spec.axis_b + std::sin(al) * (std::cos(ph) * b1 + std::sin(ph) * b2));
    computeKinematics_BaseToTip(m, d, s);
    const Matrix3d R = d.kin.R[1];
    const Vector3d v_rot = findPointKinematics(d, 1, m.body_aero[0].point).v;
    s.qd.segment<3>(0) = R * vr_b + wind - v_rot;
    computeKinematics_BaseToTip(m, d, s);
    computeForces(m, d, s);
    const PointKinematics P = findPointKinematics(d, 1, m.body_aero[0].point);
    ASSERT_LT((R.transpose() * (P.v - wind) - vr_b).norm(), 1e-12 * c.V);
    const Load e = expectedLoad(spec, vr_b, R.transpose() * d.kin.w[1], c.rho);
    const Vector3d F = R * e.force, M = R * e.moment + P.r.cross(R * e.force);  // about the euler origin
    const double scale = tableScale(spec, c.rho, c.V);
    const double err = std::max((d.forces.wrench[1].tail<3>() - F).norm(), (d.forces.wrench[1].head<3>() - M).norm()) / scale;
    EXPECT_LT(err, 1e-13) << "alpha " << c.alpha_deg << " deg, V " << c.V;
    EXPECT_EQ(d.forces.wrench[0].norm(), 0.0);  // nothing on the carrier: no body rides it
    // Power of the load: F·v_P + M·ω.
    EXPECT_NEAR(d.forces.power_nc, F.dot(P.v) + (R * e.moment).dot(d.kin.w[1]), 1e-12 * scale * (c.V + 1.0));
    worst = std::max(worst, err);
  }
  std::printf("[ body aero ] %zu cases (alpha 0..180 deg, V 8..120 m/s, rho 0.02..1.3): worst |dF|,|dM| / qSL = %.2e\n",
              cases.size(), worst);
}

TEST(BodyAero, AtZeroAirspeedThereIsNoLoad) {
  Payload pl(1.225, Vector3d(3.0, 0.0, 1.0), Vector3d::Zero());
  Data d(pl.m);
  const State s = pl.initial(Vector3d(0.0, 100.0, 0.0), Vector3d(3.0, 0.0, 1.0), Matrix3d::Identity(), Vector3d::Zero());
  // The CoM moves with the wind and the body does not turn: the reference point is at rest in the air.
  computeKinematics_BaseToTip(pl.m, d, s);
  computeForces(pl.m, d, s);
  EXPECT_EQ(d.forces.wrench[1].norm(), 0.0);
}

// ---- 2. Generalized force: the Cartesian load through the partial velocities.

TEST(BodyAero, GeneralizedForceIsTheLoadThroughThePartialVelocities) {
  // A carrier (cartesian, with its own mass) → a riser (cable) → a swivel (euler, mounted) with the payload.
  // Q_code = μ(with aero) − μ(without) at one state (Eqs. 9–12: μ holds Q and the inertia terms, which do
  // not depend on the aerodynamics). Q_k = F·∂v_P/∂q̇_k + M·∂ω/∂q̇_k with the partials from finite
  // differences of the kinematics in q̇ (exact: the velocities are linear in q̇).
  const AeroSpec spec;
  const Vector3d com(0.1, 0.6, -0.2), wind(5.0, 0.0, 3.0);
  const double rho = 0.9;
  Model m;
  addVirtualBody(m, "carrier", -1, VgcType::Cartesian);
  addVirtualBody(m, "riser", 0, VgcType::Cable, Vector3d(0.3, -0.5, 0.0), rotX(kPi));
  addVirtualBody(m, "swivel", 1, VgcType::Euler, Vector3d(0.0, 0.4, 0.1), rotZ(0.2));
  addBody(m, "carrier", 0, 300.0, Vector3d::Zero(), Vector3d(80.0, 90.0, 70.0).asDiagonal());
  Matrix3d J;
  J << 40.0, 2.0, -1.0, 2.0, 55.0, 0.5, -1.0, 0.5, 50.0;
  addBody(m, "payload", 2, 120.0, com, J);
  m.gravity.setZero();
  m.gravity_model.uniform.setZero();
  m.atmosphere.kind = Atmosphere::Kind::Constant;
  m.atmosphere.constant.density = rho;
  m.wind.constant = wind;
  Model bare = m;
  m.body_aero.push_back(makeAero(spec, 2, com));
  m.finalize();
  bare.finalize();
  State s(m);
  s.q << 3.0, 800.0, -2.0, 0.35, 6.0, -0.25, 0.2, -0.6, 0.3;
  s.qd << 30.0, -12.0, 4.0, 0.4, 1.5, -0.7, 0.9, -0.3, 0.6;
  Data d(m), db(bare);
  evaluate(m, d, s, Solver::Reference);
  evaluate(bare, db, s, Solver::Reference);
  const Eigen::VectorXd q_code = d.dyn.mu - db.dyn.mu;

  const Vector3d point = m.body_aero[0].point;
  const PointKinematics P = findPointKinematics(d, 2, point);
  const Matrix3d R = d.kin.R[2];
  const Load e = expectedLoad(spec, R.transpose() * (P.v - wind), R.transpose() * d.kin.w[2], rho);
  const Vector3d F = R * e.force, M = R * e.moment;
  Eigen::VectorXd q_fd(m.nq());
  Data dp(m);
  for (int k = 0; k < m.nq(); ++k) {
    State sp = s;
    sp.qd[k] += 1.0;
    computeKinematics_BaseToTip(m, dp, sp);
    const Vector3d dv = findPointKinematics(dp, 2, point).v - P.v, dw = dp.kin.w[2] - d.kin.w[2];
    q_fd[k] = F.dot(dv) + M.dot(dw);
  }
  const double err = (q_code - q_fd).cwiseAbs().maxCoeff() / q_fd.cwiseAbs().maxCoeff();
  std::printf("[ body aero ] generalized force of 9 coordinates: max |Q_code - Q_fd| / max |Q| = %.2e\n", err);
  EXPECT_LT(err, 1e-12);
}

namespace {

// A rigid body under gravity and the aerodynamic load, Newton–Euler about the CoM, quaternion attitude,
// classic RK4: written here, sharing nothing with the core but the documented law (expectedLoad).
struct RigidBody {
  Vector3d p, v, w_b;  // CoM [m], [m/s] global; ω in body axes [rad/s]
  Eigen::Quaterniond q;
};

void flyNewtonEuler(RigidBody& x, double mass, const Matrix3d& J, const AeroSpec& s, double rho, const Vector3d& wind,
                    const Vector3d& g, double h, int steps) {
  const Matrix3d Jinv = J.inverse();
  using Vec13 = Eigen::Matrix<double, 13, 1>;
  const auto pack = [](const RigidBody& b) {
    Vec13 y;
    y << b.p, b.v, b.q.w(), b.q.x(), b.q.y(), b.q.z(), b.w_b;
    return y;
  };
  const auto rate = [&](const Vec13& y) {
    const Vector3d v = y.segment<3>(3), w = y.segment<3>(10);
    const Eigen::Quaterniond q(y[6], y[7], y[8], y[9]);
    const Matrix3d R = q.normalized().toRotationMatrix();
    const Vector3d vr_b = R.transpose() * (v - wind) + w.cross(s.point_b);  // reference point, body axes
    const Load l = expectedLoad(s, vr_b, w, rho);
    const Vector3d torque = l.moment + s.point_b.cross(l.force);
    const Eigen::Quaterniond qd = q * Eigen::Quaterniond(0.0, w.x(), w.y(), w.z());
    Vec13 dy;
    dy << v, g + R * l.force / mass, 0.5 * qd.w(), 0.5 * qd.x(), 0.5 * qd.y(), 0.5 * qd.z(), Jinv * (torque - w.cross(J * w));
    return dy;
  };
  Vec13 y = pack(x);
  for (int k = 0; k < steps; ++k) {
    const Vec13 k1 = rate(y), k2 = rate(y + 0.5 * h * k1), k3 = rate(y + 0.5 * h * k2), k4 = rate(y + h * k3);
    y += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    y.segment<4>(6).normalize();
  }
  x.p = y.segment<3>(0);
  x.v = y.segment<3>(3);
  x.q = Eigen::Quaterniond(y[6], y[7], y[8], y[9]);
  x.w_b = y.segment<3>(10);
}

}  // namespace

TEST(BodyAero, FreeFlightAgreesWithANewtonEulerIntegration) {
  // 2 s of free flight from 45 m/s at 12° angle of attack with a body rate, in a wind, under gravity: the
  // body pitches and rolls under the tables and the damping. ppsim (Kane, cartesian + euler) and the
  // Newton–Euler integration above, both RK4 at 1 ms.
  const double rho = 1.1, h = 1e-3;
  const Vector3d wind(3.0, 0.0, -2.0), g(0.0, -9.80665, 0.0);
  Payload pl(rho, wind, g);
  const Matrix3d R0 = rotationFromEulerVgc(Vector3d(0.1, 0.05, -0.15));
  const Vector3d w0(0.4, -0.3, 0.5);
  const Vector3d v0 = R0 * (45.0 * Vector3d(std::cos(12.0 * kDeg), -std::sin(12.0 * kDeg), 0.0)) + wind;
  const State s0 = pl.initial(Vector3d(0.0, 2000.0, 0.0), v0, R0, w0);
  SimulationSettings set;
  set.step = h;
  set.end_time = 2.0;
  Simulator sim(pl.m, set, s0);
  sim.run(nullptr);
  const Data& d = sim.evaluateNow();
  const PointKinematics c = findPointKinematics(d, 1, pl.com);
  const Matrix3d R = d.kin.R[1];

  RigidBody ne{Vector3d(0.0, 2000.0, 0.0), v0, w0, Eigen::Quaterniond(R0)};
  flyNewtonEuler(ne, pl.mass, pl.inertia, pl.spec, rho, wind, g, h, 2000);
  const Matrix3d Rn = ne.q.normalized().toRotationMatrix();
  const double dp = (c.p - ne.p).norm(), dv = (c.v - ne.v).norm(), dR = (R - Rn).norm(),
               dw = (R.transpose() * d.kin.w[1] - ne.w_b).norm();
  const double turned = std::acos(std::clamp(((R0.transpose() * R).trace() - 1.0) / 2.0, -1.0, 1.0));
  std::printf("[ body aero ] free flight 2 s (turned %.1f deg): |dp| = %.2e m, |dv| = %.2e m/s, |dR| = %.2e, |dw| = %.2e rad/s\n",
              turned / kDeg, dp, dv, dR, dw);
  EXPECT_GT(turned, 10.0 * kDeg);  // the aerodynamics did turn it
  EXPECT_LT(dp, 1e-9);             // two RK4 integrations at 1 ms of different coordinates: O(h⁴) apart
  EXPECT_LT(dv, 1e-10);
  EXPECT_LT(dR, 1e-10);
  EXPECT_LT(dw, 1e-10);
}

// ---- 3. Closed-form pitch dynamics on a pivot in a uniform stream.

namespace {

// A body on a pivot at the ground origin (euler VGC, roll and yaw locked: θ = pitch about Z), its CoM at
// the pivot, no gravity, in a wind (−V, 0, 0): at θ = 0 it points its nose (+X) into the stream. The
// reference point is `d` along the nose from the pivot. Linear tables C_N = C_Nα α, C_m = C_mα α.
struct Pivot {
  double V = 20.0, rho = 1.2, S = 0.5, L = 1.0, I = 2.0;
  double cn_alpha = 0.0, cm_alpha = -0.5, cmq = -0.4, d = 0.0;

  Model model() const {
    Model m;
    addVirtualBody(m, "pivot", -1, VgcType::Euler, Vector3d::Zero(), Matrix3d::Identity(), {true, true, false});
    addBody(m, "body", 0, 10.0, Vector3d::Zero(), Vector3d(1.0, 1.5, I).asDiagonal());
    BodyAero a;
    a.name = "body";
    a.vbody = 0;
    a.point = Vector3d(d, 0.0, 0.0);
    a.reference_area = S;
    a.reference_length = L;
    a.axial.alpha = a.normal.alpha = a.moment.alpha = {0.0, kPi};
    a.axial.value = {0.6, 0.6};  // along the nose through the reference point: no moment about the pivot
    a.normal.value = {0.0, cn_alpha * kPi};
    a.moment.value = {0.0, cm_alpha * kPi};
    a.cmq = cmq;
    m.body_aero.push_back(a);
    m.gravity.setZero();
    m.gravity_model.uniform.setZero();
    m.atmosphere.kind = Atmosphere::Kind::Constant;
    m.atmosphere.constant.density = rho;
    m.wind.constant = Vector3d(-V, 0.0, 0.0);
    m.finalize();
    return m;
  }
  // The linear model I θ̈ + C θ̇ + K θ = 0 (see the tests): K, C.
  double stiffness() const { return -0.5 * rho * V * V * S * (d * cn_alpha + L * cm_alpha); }
  double damping() const { return 0.5 * rho * V * V * S * ((d * cn_alpha + L * cm_alpha) * d / V - L * L / (2.0 * V) * cmq); }
};

struct Oscillation {
  double omega_d = 0.0;  // damped angular frequency [rad/s]
  double sigma = 0.0;    // decay rate of the envelope [1/s]
  int crossings = 0;
};

// Runs the pivot from θ0 at rest with RK4 at step h for `duration`, and measures the zero crossings of θ:
// for I θ̈ + C θ̇ + K θ = 0 they are exactly half a damped period apart, and |θ̇| there decays as e^{−σ t}.
Oscillation measure(const Pivot& pv, double theta0, double h, double duration) {
  const Model m = pv.model();
  State s(m);
  s.q[2] = theta0;
  SimulationSettings set;
  set.step = h;
  set.end_time = duration;
  Simulator sim(m, set, s);
  std::vector<double> tz, rz;  // crossing times and |θ̇| there
  double t_a = 0.0, th_a = theta0, w_a = 0.0;
  while (sim.state().t < duration - 0.5 * h) {
    sim.step();
    const double t_b = sim.state().t, th_b = sim.state().q[2], w_b = sim.state().qd[2];
    if ((th_a > 0.0) != (th_b > 0.0)) {
      const double f = th_a / (th_a - th_b);  // linear in the step: error ~ h² θ''/θ' ≈ h² 2σ, negligible at this h
      tz.push_back(t_a + f * (t_b - t_a));
      rz.push_back(std::abs(w_a + f * (w_b - w_a)));
    }
    t_a = t_b, th_a = th_b, w_a = w_b;
  }
  Oscillation o;
  o.crossings = static_cast<int>(tz.size());
  if (tz.size() < 3) return o;
  const double span = tz.back() - tz.front();
  o.omega_d = kPi * static_cast<double>(tz.size() - 1) / span;
  o.sigma = std::log(rz.front() / rz.back()) / span;
  return o;
}

}  // namespace

TEST(BodyAero, PivotInAStreamOscillatesAtTheClosedFormFrequencyAndDamping) {
  // Reference point at the pivot: v_r = (V, 0, 0) there whatever θ and θ̇, α = |θ| exactly, and the moment
  // q S L C_mα α k with k = a × n = ±Z turns the nose back: I θ̈ = q S L (C_mα θ + C_mq (L/2V) θ̇) holds for
  // any |θ| < π, so the amplitude may be large (0.3 rad) and only the integrator (RK4, h = 1e-4: (ωh)⁴ ≈ 1e-13)
  // and the linear interpolation of the crossings (its errors, ≈ h²σ/4 in time and (ωh)²/8 in |θ̇|, are the
  // same at every crossing and cancel in the differences and ratios) separate the run, to 1e-9, from
  //   ω_n = sqrt(−C_mα q S L / I),  σ = ζ ω_n = −C_mq q S L² / (4 V I),  ω_d = sqrt(ω_n² − σ²),
  //   log decrement δ = σ T_d = 2π ζ / sqrt(1 − ζ²).
  Pivot pv;
  pv.cn_alpha = 1.7;  // the normal force acts at the pivot: no effect
  const double qSL = 0.5 * pv.rho * pv.V * pv.V * pv.S * pv.L;
  const double wn = std::sqrt(-pv.cm_alpha * qSL / pv.I), sigma = -pv.cmq * qSL * pv.L / (4.0 * pv.V * pv.I);
  const double wd = std::sqrt(wn * wn - sigma * sigma), zeta = sigma / wn;
  const double delta = 2.0 * kPi * zeta / std::sqrt(1.0 - zeta * zeta);
  ASSERT_NEAR(pv.stiffness(), -pv.cm_alpha * qSL, 1e-12);  // the general K, C reduce to these at d = 0
  ASSERT_NEAR(pv.damping(), 2.0 * pv.I * sigma, 1e-12);
  const Oscillation o = measure(pv, 0.3, 1e-4, 6.0);
  ASSERT_GE(o.crossings, 8);
  const double delta_sim = o.sigma * 2.0 * kPi / o.omega_d;
  std::printf(
      "[ body aero ] pivot, C_m(α): omega_d %.9f vs %.9f rad/s (rel %.1e), zeta %.6f, log decrement %.9f vs %.9f (rel %.1e)\n",
      o.omega_d, wd, std::abs(o.omega_d / wd - 1.0), zeta, delta_sim, delta, std::abs(delta_sim / delta - 1.0));
  EXPECT_NEAR(o.omega_d / wd, 1.0, 1e-9);
  EXPECT_NEAR(delta_sim / delta, 1.0, 1e-9);
}

TEST(BodyAero, WeathercockOnAPivotMatchesTheLinearizedClosedFormToTheSmallAngleError) {
  // Reference point d = −0.5 m behind the pivot, C_N = C_Nα α, C_m = C_mα α, C_mq. The point moves with
  // the body: v_r = (V, 0, 0) + θ̇ d (−sin θ, cos θ, 0), so (exactly) α_s = atan2(V sin θ − θ̇ d, V cos θ)
  // and q = ½ρ(V² cos²θ + (V sin θ − θ̇ d)²); the normal force's moment about the pivot is d q S C_N and
  // the pitch moment q S L (C_m + C_mq ω L/(2V_r)). Linearized (α_s ≈ θ − θ̇ d/V, q ≈ ½ρV²):
  //   I θ̈ + C θ̇ + K θ = 0,  K = −q S (d C_Nα + L C_mα),  C = q S ((d C_Nα + L C_mα) d/V − C_mq L²/(2V)),
  // the rate term being the classical damping of a tail surface (the angle it sees changes by θ̇ d/V).
  // Neglected: on the stiffness, terms O(θ0²) relative (α_s is exact at θ̇ = 0, so they come with (ωd/V)²
  // ≈ 0.06); on the damping, q's factor 1 − 2 θ θ̇ d/V gives a nonlinear damping O(θ0² K|d|/(V C)) relative
  // (K|d|/(VC) = 0.85 here). With θ0 = 0.02 rad both bounds are ≈ θ0² = 4e-4: the tolerances on ω_d and σ.
  // That it is this error and no other: halving θ0 must shrink both errors about fourfold (below 0.35×).
  Pivot pv;
  pv.d = -0.5;
  pv.cn_alpha = 3.0;
  pv.cm_alpha = -0.2;
  pv.cmq = -0.3;
  const double wn2 = pv.stiffness() / pv.I, sigma = pv.damping() / (2.0 * pv.I);
  const double wd = std::sqrt(wn2 - sigma * sigma);
  ASSERT_GT(wn2, 0.0);
  ASSERT_GT(sigma, 0.0);
  const Oscillation big = measure(pv, 0.02, 1e-4, 5.0), small = measure(pv, 0.01, 1e-4, 5.0);
  ASSERT_GE(big.crossings, 6);
  const double ew_big = std::abs(big.omega_d / wd - 1.0), es_big = std::abs(big.sigma / sigma - 1.0);
  const double ew_small = std::abs(small.omega_d / wd - 1.0), es_small = std::abs(small.sigma / sigma - 1.0);
  std::printf(
      "[ body aero ] weathercock: omega_d %.7f vs %.7f rad/s, sigma %.7f vs %.7f 1/s; rel. errors at theta0 = 0.02: "
      "%.1e, %.1e; at 0.01: %.1e, %.1e\n",
      big.omega_d, wd, big.sigma, sigma, ew_big, es_big, ew_small, es_small);
  const double theta0_sq = 0.02 * 0.02;
  EXPECT_LT(ew_big, theta0_sq);
  EXPECT_LT(es_big, theta0_sq);
  EXPECT_LT(ew_small, 0.35 * ew_big);
  EXPECT_LT(es_small, 0.35 * es_big);
}

// ---- 4. The wind-relative velocity.

TEST(BodyAero, AtRestInAWindIsMovingAgainstItInStillAir) {
  // Galilean invariance of the load: at rest in a wind W (with a body rate) = moving at −W in still air.
  // The forces agree to rounding, and so do the motions: x_B(t) = x_A(t) − W t, v_B = v_A − W, same attitude.
  const Vector3d W(9.0, 0.0, -4.0), g(0.0, -9.80665, 0.0);
  Payload a(1.0, W, g), b(1.0, Vector3d::Zero(), g);
  const Matrix3d R0 = rotationFromEulerVgc(Vector3d(0.2, -0.4, 0.3));
  const Vector3d w0(0.3, 0.7, -0.5), p0(0.0, 1500.0, 0.0);
  const State sa = a.initial(p0, Vector3d::Zero(), R0, w0), sb = b.initial(p0, -W, R0, w0);
  Data da(a.m), db(b.m);
  computeKinematics_BaseToTip(a.m, da, sa);
  computeKinematics_BaseToTip(b.m, db, sb);
  computeForces(a.m, da, sa);
  computeForces(b.m, db, sb);
  const double scale = db.forces.wrench[1].norm();
  EXPECT_GT(scale, 100.0);
  EXPECT_LT((da.forces.wrench[1] - db.forces.wrench[1]).norm(), 1e-14 * scale);

  SimulationSettings set;
  set.step = 1e-3;
  set.end_time = 1.5;
  Simulator ra(a.m, set, sa), rb(b.m, set, sb);
  ra.run(nullptr);
  rb.run(nullptr);
  const Data& ea = ra.evaluateNow();
  const PointKinematics ca = findPointKinematics(ea, 1, a.com);
  const Matrix3d Ra = ea.kin.R[1];
  const Data& eb = rb.evaluateNow();
  const PointKinematics cb = findPointKinematics(eb, 1, b.com);
  const double dp = (ca.p - W * 1.5 - cb.p).norm(), dv = (ca.v - W - cb.v).norm(), dR = (Ra - eb.kin.R[1]).norm();
  std::printf("[ body aero ] wind vs still air after 1.5 s: |dp| = %.1e m, |dv| = %.1e m/s, |dR| = %.1e\n", dp, dv, dR);
  EXPECT_LT(dp, 1e-9);
  EXPECT_LT(dv, 1e-10);
  EXPECT_LT(dR, 1e-11);
}

// ---- The config section.

TEST(BodyAeroConfig, LoadsTheTableAndAppliesItLikeTheCodeBuiltOne) {
  const std::string cfg = slurp(std::string(PPSIM_SOURCE_DIR) + "/tests/configs/good/body_aero_payload.toml");
  const LoadedModel lm = loadModelString(cfg, "aero");
  ASSERT_EQ(lm.model.body_aero.size(), 1u);
  EXPECT_TRUE(lm.model.drags.empty());
  const BodyAero& a = lm.model.body_aero[0];
  const AeroSpec spec;
  EXPECT_LT((a.axis - spec.axis_b).norm(), 1e-15);                                  // normalized
  EXPECT_LT((a.point - (Vector3d(0.2, -0.05, 0.1) + spec.point_b)).norm(), 1e-15);  // from the CoM
  EXPECT_EQ(a.reference_area, 0.8);
  EXPECT_EQ(a.reference_length, 1.5);
  EXPECT_EQ(a.cmq, -12.0);
  EXPECT_EQ(a.clp, -0.4);
  ASSERT_EQ(a.moment.alpha.size(), 6u);
  EXPECT_DOUBLE_EQ(a.moment.alpha[3], kPi / 2.0);  // degrees in the file, radians inside
  EXPECT_EQ(a.normal.value[3], 1.4);
  // The same load as the documented law at the loaded state.
  Data d(lm.model);
  computeKinematics_BaseToTip(lm.model, d, lm.initial_state);
  computeForces(lm.model, d, lm.initial_state);
  const Matrix3d R = d.kin.R[1];
  const PointKinematics P = findPointKinematics(d, 1, a.point);
  const Load e = expectedLoad(spec, R.transpose() * P.v, R.transpose() * d.kin.w[1], 1.1);
  const Vector3d g = lm.model.gravity * 120.0;
  const PointKinematics c = findPointKinematics(d, 1, Vector3d(0.2, -0.05, 0.1));
  EXPECT_LT((d.forces.wrench[1].tail<3>() - R * e.force - g).norm(), 1e-10);
  EXPECT_LT((d.forces.wrench[1].head<3>() - R * e.moment - P.r.cross(R * e.force) - c.r.cross(g)).norm(), 1e-10);
}
