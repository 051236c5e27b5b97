// Two formulations agree (STYLE.md §12): the same parachute-payload system integrated by the Kane engine
// (virtual-body tree, generalized coordinates) and by the independent Cartesian Newton-Euler simulator of
// tests/support/newton_euler.hpp (every body free, lines as forces, quaternions), from the same global
// initial positions, velocities, attitudes and body rates.
//
// The system: a rigid payload hung by four bridles from its top corners (offset from its CoM) to a
// confluence point mass, two risers from the confluence to two canopies, a cross-connector between the
// canopies, gravity, and a constant "drag" force at each canopy CoM (up: half the total weight, so the
// lines stay taut; outward: so the cross-connector is taut). The payload spins about its vertical axis.
//
// Modelling correspondence. A Newton-Euler body joined only by elastic lines is free in 6 DOF (3 for a
// point mass). The Kane model reproduces that exactly when
//   (a) every rigid body rides on a cartesian + euler pair and every point mass on a cartesian VGC, all
//       lines two-point lines (the canopies are rigid here), or
//   (b) point masses ride on cable VGCs (γ, d, ϑ: three coordinates of position relative to the parent
//       attachment, no inertia to spin about the line) with the line along the cable (Eq. 18) — the
//       confluence on bridle 1, the canopies (point masses here) on their risers — and the other lines as
//       two-point lines.
// A *rigid* canopy on a cable VGC is not in the comparison: the VGC keeps its axis along the line, a
// constraint a Newton-Euler model with elastic lines only cannot represent.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/data.hpp"
#include "core/initial.hpp"
#include "core/kinematics.hpp"
#include "core/model.hpp"
#include "core/simulator.hpp"
#include "tests/support/builders.hpp"
#include "tests/support/newton_euler.hpp"

using namespace ppsim;
using namespace ppsim::test;

namespace {

// The requirement: every real body's CoM agrees within 1e-6 m over the run. Both integrators are
// RK4 at the same h; the stiffest mode, the 5 kg confluence between four bridles and two risers
// (k ≈ 2.6e5 N/m), has ω ≈ 230 rad/s, ωh ≈ 0.023, and RK4's phase error over 5 s, t·ω·(ωh)⁴/120 ≈ 3e-6 rad
// on mm amplitudes, is ~3e-9 m; the slow rotations contribute less. So 1e-6 m leaves a wide margin.
constexpr double kPositionTol = 1e-6;  // [m]
// Attitudes of the rigid bodies, compared as a side check: the same error budget over a ~1 m lever.
constexpr double kAttitudeTol = 1e-6;  // [rad]
constexpr double kEndTime = 5.0;       // [s]
constexpr double kStep = 1e-4;         // [s], the paper's step
constexpr int kSampleEvery = 100;      // compare every 0.01 s

const double kG = 9.80665;  // standard gravity [m/s^2], the default of both simulators

// The physical description both models are built from. Points are in body axes relative to the CoM.
struct BodySpec {
  std::string name;
  double mass = 0.0;                          // [kg]
  Matrix3d inertia = Matrix3d::Zero();        // about the CoM, body axes; zero: point mass [kg m^2]
  Vector3d kane_origin = Vector3d::Zero();    // where the Kane virtual body's origin sits (rigid only)
  Vector3d position = Vector3d::Zero();       // CoM, global [m]
  Vector3d velocity = Vector3d::Zero();       // CoM, global [m/s]
  Matrix3d attitude = Matrix3d::Identity();   // body → global
  Vector3d body_rate = Vector3d::Zero();      // body axes [rad/s]
  Vector3d force = Vector3d::Zero();          // constant force at the CoM, global [N]
  Matrix3d added_mass = Matrix3d::Zero();     // apparent mass at the CoM, body axes [kg]
  Matrix3d added_inertia = Matrix3d::Zero();  // rotational apparent mass, body axes [kg m^2]
  bool isPointMass() const { return inertia.isZero(0.0); }
};

struct LinkSpec {
  std::string name;
  int a = -1, b = -1;                                     // bodies
  Vector3d ra = Vector3d::Zero(), rb = Vector3d::Zero();  // attachment points, body axes, from the CoM [m]
  double stiffness = 0.0, damping = 0.0;                  // [N/m], [N s/m]
  double initial_stretch = 0.0;                           // ℓ(0) − ℓ0 [m]
  bool along_cable = false;                               // (b): b is a point mass riding on a cable VGC along this line
};

struct Scenario {
  std::vector<BodySpec> bodies;
  std::vector<LinkSpec> links;
  bool wind = false;  // the test wind below (a linear shear and a gust) instead of still air
};

// The test wind: a linear shear w = w0 + s·Y (a two-row profile for ppsim, heights 0 and 2000 m, so the
// bodies near Y = 1000 m stay between the rows) plus a 1 − cos gust (A/2)(1 − cos 2π(t − t0)/T); for the
// Newton–Euler side written out with its rate along a path, dw/dt = s v_Y + (π A/T) sin 2π(t − t0)/T.
const Vector3d kShearW0(-8.0, 0.0, 4.0);                 // [m/s] at Y = 0
const Vector3d kShearSlope(0.01, 0.0, -0.005);           // [1/s]
const Vector3d kGustAmplitude(3.0, 0.5, -2.0);           // A [m/s]
constexpr double kGustStart = 0.5, kGustDuration = 1.5;  // t0, T [s]

Vector3d testWind(const Vector3d& p, double t) {
  const double s = (t - kGustStart) / kGustDuration;
  const Vector3d gust = s < 0.0 || s > 1.0 ? Vector3d::Zero() : Vector3d(0.5 * (1.0 - std::cos(2.0 * M_PI * s)) * kGustAmplitude);
  return kShearW0 + kShearSlope * p.y() + gust;
}
Vector3d testWindRate(const Vector3d& /*p*/, const Vector3d& v, double t) {
  const double s = (t - kGustStart) / kGustDuration;
  const Vector3d gust =
      s < 0.0 || s > 1.0 ? Vector3d::Zero() : Vector3d(M_PI / kGustDuration * std::sin(2.0 * M_PI * s) * kGustAmplitude);
  return kShearSlope * v.y() + gust;
}

Vector3d attachmentPosition(const BodySpec& b, const Vector3d& r) { return b.position + b.attitude * r; }

double freeLength(const Scenario& sc, const LinkSpec& l) {
  const double len0 = (attachmentPosition(sc.bodies[l.b], l.rb) - attachmentPosition(sc.bodies[l.a], l.ra)).norm();
  return len0 - l.initial_stretch;
}

// The parachute-payload system of the file comment. Initial stretches are the static tensions of a
// hand-made force balance divided by k, so the lines start near equilibrium and oscillate from there.
Scenario makeScenario(bool canopies_rigid, bool cables) {
  Scenario sc;
  const double m_payload = 200.0, m_conf = 5.0, m_canopy = 15.0;
  const double weight = (m_payload + m_conf + 2.0 * m_canopy) * kG;
  const Vector3d v0(3.0, -1.0, 0.5);  // common velocity of the descent [m/s]

  BodySpec payload;
  payload.name = "payload";
  payload.mass = m_payload;
  const Matrix3d Q = rotX(0.2) * rotZ(0.1);  // principal axes off the body axes: products of inertia
  payload.inertia = Q * Vector3d(40.0, 50.0, 30.0).asDiagonal() * Q.transpose();
  payload.kane_origin = Vector3d(-0.05, 0.08, -0.03);  // the virtual body's origin is not the CoM
  payload.position = Vector3d::Zero();
  payload.velocity = v0;
  payload.attitude = rotY(0.5) * rotZ(0.02) * rotX(-0.015);
  payload.body_rate = Vector3d(0.02, 0.8, -0.03);  // spin about its vertical axis
  sc.bodies.push_back(payload);

  BodySpec conf;
  conf.name = "confluence";
  conf.mass = m_conf;
  conf.position = Vector3d(0.05, 4.0, -0.02);
  conf.velocity = v0 + Vector3d(0.1, 0.0, -0.05);
  sc.bodies.push_back(conf);

  const Vector3d skirt(0.0, -1.5, 0.0);  // riser attachment on a rigid canopy, below its CoM
  for (int side = 0; side < 2; ++side) {
    const double s = side == 0 ? -1.0 : 1.0;  // left canopy at −X, right at +X
    BodySpec c;
    c.name = side == 0 ? "canopy_left" : "canopy_right";
    c.mass = m_canopy;
    if (canopies_rigid) {
      c.inertia = Vector3d(18.0, 30.0, 22.0).asDiagonal();
      c.kane_origin = skirt;
      c.attitude = rotZ(-s * 0.30) * rotX(side == 0 ? 0.04 : -0.02);  // body Y roughly along its riser
      c.body_rate = side == 0 ? Vector3d(0.1, 0.5, -0.2) : Vector3d(-0.15, -0.4, 0.1);
    }
    c.position = conf.position + Vector3d(s * 2.5, 8.0, side == 0 ? 0.3 : -0.2);
    c.velocity = v0 + (side == 0 ? Vector3d(0.2, 0.1, -0.3) : Vector3d(-0.1, 0.0, 0.25));
    c.force = Vector3d(s * 500.0, 0.5 * weight, 0.0);  // drag: carries half the weight, spreads the canopies
    sc.bodies.push_back(c);
  }

  // Bridles: four corners of the payload's top face to the confluence; each carries ~ m_payload g / 4.
  const double k_bridle = 5e4, k_riser = 3e4, k_cross = 2e4;
  int corner = 0;
  for (double x : {0.6, -0.6})
    for (double z : {0.4, -0.4}) {
      LinkSpec l;
      l.name = "bridle" + std::to_string(++corner);
      l.a = 0;
      l.ra = Vector3d(x, 0.5, z);
      l.b = 1;
      l.stiffness = k_bridle;
      l.damping = 100.0;
      l.initial_stretch = 500.0 / k_bridle;
      l.along_cable = cables && corner == 1;
      sc.links.push_back(l);
    }
  for (int side = 0; side < 2; ++side) {
    LinkSpec l;
    l.name = side == 0 ? "riser_left" : "riser_right";
    l.a = 1;
    l.b = 2 + side;
    l.rb = canopies_rigid ? skirt : Vector3d::Zero();
    l.stiffness = k_riser;
    l.damping = 80.0;
    l.initial_stretch = 1050.0 / k_riser;
    l.along_cable = cables;
    sc.links.push_back(l);
  }
  LinkSpec cross;
  cross.name = "cross_connector";
  cross.a = 2;
  cross.b = 3;
  cross.ra = canopies_rigid ? Vector3d(0.8, 0.0, 0.0) : Vector3d::Zero();
  cross.rb = canopies_rigid ? Vector3d(-0.8, 0.0, 0.0) : Vector3d::Zero();
  cross.stiffness = k_cross;
  cross.damping = 50.0;
  cross.initial_stretch = 190.0 / k_cross;
  sc.links.push_back(cross);
  return sc;
}

ref::System makeNewtonEuler(const Scenario& sc) {
  ref::System sys;
  for (const BodySpec& b : sc.bodies) {
    ref::Body rb;
    rb.mass = b.mass;
    rb.inertia = b.inertia;
    rb.position = b.position;
    rb.velocity = b.velocity;
    rb.attitude = Eigen::Quaterniond(b.attitude);
    rb.omega = b.body_rate;
    rb.external_force = b.force;
    rb.added_mass.topLeftCorner<3, 3>() = b.added_mass;
    rb.added_mass.bottomRightCorner<3, 3>() = b.added_inertia;
    sys.addBody(rb);
  }
  if (sc.wind) sys.setWind(testWind, testWindRate);
  for (const LinkSpec& l : sc.links) {
    ref::Line rl;
    rl.a = {l.a, l.ra};
    rl.b = {l.b, l.rb};
    rl.stiffness = l.stiffness;
    rl.damping = l.damping;
    rl.free_length = freeLength(sc, l);
    rl.tension_only = true;
    sys.addLine(rl);
  }
  return sys;
}

struct KaneSystem {
  Model model;
  State initial;
};

// Rigid body: cartesian root + euler child (origin at kane_origin, axes = body axes); point mass: a cable
// VGC if a line marked along_cable ends at its CoM, else a cartesian root. Real body b of the model is
// body b of the scenario.
KaneSystem makeKane(const Scenario& sc) {
  KaneSystem ks;
  Model& m = ks.model;
  const int nb = static_cast<int>(sc.bodies.size());
  std::vector<int> carrier(nb, -1);
  std::vector<Vector3d> com(nb, Vector3d::Zero());  // CoM in the carrier's frame
  for (int b = 0; b < nb; ++b) {
    const BodySpec& bs = sc.bodies[b];
    if (!bs.isPointMass()) {
      const int pos = addVirtualBody(m, bs.name + "_pos", -1, VgcType::Cartesian);
      carrier[b] = addVirtualBody(m, bs.name + "_rot", pos, VgcType::Euler);
      com[b] = -bs.kane_origin;
    } else {
      int parent = -1;
      Vector3d attach = Vector3d::Zero();
      for (const LinkSpec& l : sc.links)
        if (l.along_cable && l.b == b) {
          EXPECT_EQ(l.rb.norm(), 0.0) << l.name << ": a cable VGC line ends at the child's origin";
          EXPECT_LT(l.a, b) << l.name << ": the parent must come first";
          parent = carrier[l.a];
          attach = l.ra + com[l.a];
        }
      carrier[b] = addVirtualBody(m, bs.name, parent, parent >= 0 ? VgcType::Cable : VgcType::Cartesian, attach);
    }
    const int body = addBody(m, bs.name, carrier[b], bs.mass, com[b], bs.inertia);
    m.bodies[body].added_mass = bs.added_mass;  // the carrier's axes are the body axes
    m.bodies[body].added_inertia = bs.added_inertia;
    if (!bs.force.isZero(0.0)) {
      AppliedLoad load;
      load.name = bs.name + "_drag";
      load.vbody = carrier[b];
      load.point = com[b];
      load.force = bs.force;
      m.loads.push_back(load);
    }
  }
  for (const LinkSpec& l : sc.links) {
    const double l0 = freeLength(sc, l);
    m.lines.push_back(l.along_cable ? makeCableLine(l.name, carrier[l.b], l.stiffness, l.damping, l0, true)
                                    : makePointLine(l.name, {carrier[l.a], Vector3d(l.ra + com[l.a])},
                                                    {carrier[l.b], Vector3d(l.rb + com[l.b])}, l.stiffness, l.damping, l0, true));
  }
  if (sc.wind) {
    const Vector3d top = kShearW0 + 2000.0 * kShearSlope;
    m.wind.profile = WindProfile({{0.0, kShearW0.x(), kShearW0.z()}, {2000.0, top.x(), top.z()}});
    m.wind.gusts.emplace_back(kGustStart, kGustDuration, kGustAmplitude);
  }
  m.finalize();

  InitialConditions ic = makeEmptyInitialConditions(m);
  for (int b = 0; b < nb; ++b) {
    const BodySpec& bs = sc.bodies[b];
    BodyInitial& bi = ic.bodies[b];
    bi.given = true;
    bi.position = bs.position;
    bi.velocity = bs.velocity;
    if (!bs.isPointMass()) {
      bi.has_attitude = bi.has_rate = true;
      bi.attitude = bs.attitude;
      bi.body_rate = bs.body_rate;
    }
  }
  ks.initial = makeInitialState(m, ic);
  return ks;
}

double rotationAngle(const Matrix3d& R) { return Eigen::AngleAxisd(R).angle(); }

struct Comparison {
  double max_position_diff = 0.0;                // [m], over all bodies and samples
  double max_attitude_diff = 0.0;                // [rad], rigid bodies
  std::vector<double> min_tension, max_tension;  // [N], per line over the samples (NE)
  double max_relative_motion = 0.0;              // [m]: how far the bodies moved relative to the payload's CoM
  double payload_turn = 0.0;                     // [rad]: rotation of the payload from its initial attitude at the end
  std::string worst;
};

Comparison runBoth(const Scenario& sc, double end_time = kEndTime) {
  const KaneSystem ks = makeKane(sc);
  ref::System ne = makeNewtonEuler(sc);
  SimulationSettings set;
  set.step = kStep;
  set.end_time = end_time;
  Simulator sim(ks.model, set, ks.initial);
  const int nb = static_cast<int>(sc.bodies.size());
  Comparison cmp;
  const long nsteps = std::lround(end_time / kStep);
  for (long s = 0; s <= nsteps; ++s) {
    if (s > 0) {
      sim.step();
      ne.step(kStep);
    }
    if (s % kSampleEvery != 0) continue;
    const Data& d = sim.evaluateNow();
    for (int b = 0; b < nb; ++b) {
      const RealBody& rb = ks.model.bodies[b];
      const Vector3d pk = findPointKinematics(d, rb.vbody, rb.com).p;
      const double dp = (pk - ne.body(b).position).norm();
      if (dp > cmp.max_position_diff) {
        cmp.max_position_diff = dp;
        cmp.worst = rb.name + " at t = " + std::to_string(sim.state().t);
      }
      if (!sc.bodies[b].isPointMass())
        cmp.max_attitude_diff = std::max(cmp.max_attitude_diff,
                                         rotationAngle(d.kin.R[rb.vbody] * ne.body(b).attitude.toRotationMatrix().transpose()));
      cmp.max_relative_motion =
          std::max(cmp.max_relative_motion,
                   ((ne.body(b).position - ne.body(0).position) - (sc.bodies[b].position - sc.bodies[0].position)).norm());
    }
    cmp.min_tension.resize(sc.links.size(), 1e300);
    cmp.max_tension.resize(sc.links.size(), 0.0);
    for (int l = 0; l < ne.lineCount(); ++l) {
      cmp.min_tension[l] = std::min(cmp.min_tension[l], ne.lineTension(l));
      cmp.max_tension[l] = std::max(cmp.max_tension[l], ne.lineTension(l));
    }
  }
  EXPECT_NEAR(sim.state().t, ne.time(), 1e-9);
  cmp.payload_turn = rotationAngle(ne.body(0).attitude.toRotationMatrix() * sc.bodies[0].attitude.transpose());
  return cmp;
}

void report(const char* what, const Scenario& sc, const Comparison& c) {
  std::printf(
      "[ ne ] %s: max |Δp_CoM| = %.3g m (tol %.1g, worst %s), max attitude diff = %.3g rad, "
      "relative motion %.3f m, payload turn %.2f rad\n",
      what, c.max_position_diff, kPositionTol, c.worst.c_str(), c.max_attitude_diff, c.max_relative_motion, c.payload_turn);
  for (std::size_t l = 0; l < sc.links.size(); ++l)
    std::printf("[ ne ]   %-16s tension %7.1f .. %7.1f N\n", sc.links[l].name.c_str(), c.min_tension[l], c.max_tension[l]);
}

// The run must exercise what it claims to: lines taut throughout (so the tension-only kink never acts
// and both models follow a smooth solution), elastic oscillation, relative motion, and the spin.
void expectNonTrivial(const Comparison& c) {
  for (std::size_t l = 0; l < c.min_tension.size(); ++l) {
    EXPECT_GT(c.min_tension[l], 0.0) << "line " << l << " went slack";
    // the elastic modes are excited: every line's tension swings by more than 10 % of its peak
    EXPECT_GT(c.max_tension[l] - c.min_tension[l], 0.1 * c.max_tension[l]) << "line " << l << " hardly oscillates";
  }
  EXPECT_GT(c.max_relative_motion, 0.1) << "the bodies hardly move relative to each other";
  EXPECT_GT(c.payload_turn, 1.0) << "the payload did not spin";
}

}  // namespace

// makeInitialState turns the global initial conditions the Newton-Euler model is given into q, q̇ that
// reproduce them: CoM positions and velocities, and attitudes and angular velocities of the rigid bodies.
TEST(NewtonEuler, InitialStatesMatchTheGlobalInitialConditions) {
  for (bool tree_form : {false, true}) {
    const Scenario sc = makeScenario(!tree_form, tree_form);
    const KaneSystem ks = makeKane(sc);
    Data d(ks.model);
    computeKinematics_BaseToTip(ks.model, d, ks.initial);
    for (std::size_t b = 0; b < sc.bodies.size(); ++b) {
      const BodySpec& bs = sc.bodies[b];
      const RealBody& rb = ks.model.bodies[b];
      const PointKinematics pk = findPointKinematics(d, rb.vbody, rb.com);
      // makeInitialState solves for q in closed form and for q̇ by least squares: round-off only
      EXPECT_LT((pk.p - bs.position).norm(), 1e-12) << bs.name;
      EXPECT_LT((pk.v - bs.velocity).norm(), 1e-12) << bs.name;
      if (!bs.isPointMass()) {
        EXPECT_LT((d.kin.R[rb.vbody] - bs.attitude).norm(), 1e-12) << bs.name;
        EXPECT_LT((d.kin.w[rb.vbody] - bs.attitude * bs.body_rate).norm(), 1e-12) << bs.name;
      }
    }
  }
}

// (a) Every body free: payload and canopies rigid (cartesian + euler), confluence a point mass (cartesian),
// all seven lines two-point lines with offset attachments.
TEST(NewtonEuler, FreeRigidBodiesOnElasticLinesAgree) {
  const Scenario sc = makeScenario(/*canopies_rigid=*/true, /*cables=*/false);
  const Comparison c = runBoth(sc);
  report("(a) free bodies", sc, c);
  EXPECT_LT(c.max_position_diff, kPositionTol) << "worst: " << c.worst;
  EXPECT_LT(c.max_attitude_diff, kAttitudeTol);
  expectNonTrivial(c);
}

// (b) The tree form: the confluence rides on a cable VGC along bridle 1 from a payload corner (the other
// bridles are two-point lines), the canopies are point masses on cable VGCs along their risers (Eq. 18),
// and the cross-connector joins two cable-carried bodies.
TEST(NewtonEuler, PointMassesOnCableVgcsAgree) {
  const Scenario sc = makeScenario(/*canopies_rigid=*/false, /*cables=*/true);
  const KaneSystem ks = makeKane(sc);
  int ncable = 0;
  for (const auto& vb : ks.model.vbodies) ncable += vb.type == VgcType::Cable;
  ASSERT_EQ(ncable, 3);
  ASSERT_EQ(ks.model.numVirtualBodies(), 5);  // payload (2) + confluence + two canopies
  const Comparison c = runBoth(sc);
  report("(b) cable VGCs", sc, c);
  EXPECT_LT(c.max_position_diff, kPositionTol) << "worst: " << c.worst;
  EXPECT_LT(c.max_attitude_diff, kAttitudeTol);
  expectNonTrivial(c);
}

// The bar is tight enough to catch a wrong rotational model: 1 % more inertia in one rigid body moves the
// CoMs by far more than kPositionTol within the first kSensitivityTime of the same run (both runs
// Newton-Euler, so this needs no Kane; the span is short to keep the sanitizer build fast).
constexpr double kSensitivityTime = 1.0;  // [s]

TEST(NewtonEuler, ComparisonIsSensitiveToRotationalInertia) {
  for (bool canopies_rigid : {true, false}) {
    const Scenario sc = makeScenario(canopies_rigid, !canopies_rigid);
    Scenario perturbed = sc;
    BodySpec& b = perturbed.bodies[canopies_rigid ? 2 : 0];  // a canopy in (a), the payload in (b)
    b.inertia *= 1.01;
    ref::System base = makeNewtonEuler(sc), other = makeNewtonEuler(perturbed);
    base.advance(kSensitivityTime, kStep);
    other.advance(kSensitivityTime, kStep);
    double diff = 0.0;
    for (int i = 0; i < base.bodyCount(); ++i) diff = std::max(diff, (base.body(i).position - other.body(i).position).norm());
    std::printf("[ ne ] 1%% inertia change on %s: max |Δp_CoM| = %.3g m after %.1f s\n", b.name.c_str(), diff, kSensitivityTime);
    EXPECT_GT(diff, 100.0 * kPositionTol) << b.name;
  }
}

// ---------------------------------------------------------------------------------------------------------
// Apparent mass: Fossen's form in the Newton–Euler reference (M_A ν̇_r + C_A(ν_r) ν_r, body axes) against
// ppsim's λ and μ terms (KANE.md "Apparent mass").

namespace {

// A canopy–riser–payload pendulum: a rigid canopy with anisotropic apparent mass (and rotational apparent
// mass) held up by a constant force at its CoM equal to the total weight, a rigid payload with anisotropic
// apparent mass of its own hanging on one elastic riser from its top to the canopy's skirt, both every-way
// free (cartesian + euler). The payload starts swinging sideways; the canopy turns with the riser.
Scenario makeApparentMassPendulum(bool wind) {
  Scenario sc;
  sc.wind = wind;
  const double m_payload = 60.0, m_canopy = 15.0, k_riser = 3e4;
  const Vector3d v0(3.0, -1.0, 0.5);
  BodySpec payload;
  payload.name = "payload";
  payload.mass = m_payload;
  const Matrix3d Q = rotX(0.2) * rotZ(0.1);
  payload.inertia = Q * Vector3d(12.0, 15.0, 9.0).asDiagonal() * Q.transpose();
  payload.kane_origin = Vector3d(-0.05, 0.08, -0.03);
  payload.position = Vector3d(0.0, 1000.0, 0.0);
  payload.velocity = v0 + Vector3d(0.8, 0.0, -0.5);
  payload.attitude = rotY(0.5) * rotZ(0.02) * rotX(-0.015);
  payload.body_rate = Vector3d(0.05, 0.6, -0.04);
  payload.added_mass = Vector3d(5.0, 2.0, 8.0).asDiagonal();
  sc.bodies.push_back(payload);
  BodySpec canopy;
  canopy.name = "canopy";
  canopy.mass = m_canopy;
  canopy.inertia = Vector3d(18.0, 30.0, 22.0).asDiagonal();
  canopy.kane_origin = Vector3d(0.0, -1.5, 0.0);  // the skirt
  canopy.position = payload.position + Vector3d(0.3, 8.0, -0.2);
  canopy.velocity = v0 + Vector3d(-0.2, 0.1, 0.3);
  canopy.attitude = rotZ(-0.04) * rotX(0.03);  // body Y (its axis) roughly along the riser
  canopy.body_rate = Vector3d(0.1, 0.4, -0.2);
  canopy.force = Vector3d(0.0, (m_payload + m_canopy) * kG, 0.0);
  canopy.added_mass = Vector3d(15.0, 40.0, 20.0).asDiagonal();
  canopy.added_inertia = Vector3d(6.0, 3.0, 8.0).asDiagonal();
  sc.bodies.push_back(canopy);
  LinkSpec riser;
  riser.name = "riser";
  riser.a = 0;
  riser.ra = Vector3d(0.0, 0.5, 0.0);
  riser.b = 1;
  riser.rb = Vector3d(0.0, -1.5, 0.0);
  riser.stiffness = k_riser;
  riser.damping = 50.0;
  riser.initial_stretch = m_payload * kG / k_riser;
  sc.links.push_back(riser);
  return sc;
}

constexpr double kApparentMassTime = 3.0;  // [s]

}  // namespace

TEST(NewtonEuler, ApparentMassPendulumAgreesWithFossensFormInStillAirAndWind) {
  for (bool wind : {false, true}) {
    const Scenario sc = makeApparentMassPendulum(wind);
    const Comparison c = runBoth(sc, kApparentMassTime);
    report(wind ? "apparent mass, shear + gust" : "apparent mass, still air", sc, c);
    EXPECT_LT(c.max_position_diff, kPositionTol) << "worst: " << c.worst;
    EXPECT_LT(c.max_attitude_diff, kAttitudeTol);
    EXPECT_GT(c.min_tension[0], 0.0) << "the riser went slack";
    EXPECT_GT(c.max_relative_motion, 0.1) << "the payload hardly swung";
  }
}

// The comparison sees the apparent mass and the wind: a 1 % change of the canopy's apparent mass, or the
// wind, moves the bodies by far more than the tolerance within the same time.
TEST(NewtonEuler, ApparentMassComparisonIsSensitive) {
  const Scenario base = makeApparentMassPendulum(true);
  Scenario heavier = base, still = base;
  heavier.bodies[1].added_mass *= 1.01;
  still.wind = false;
  ref::System a = makeNewtonEuler(base), b = makeNewtonEuler(heavier), c = makeNewtonEuler(still);
  for (ref::System* s : {&a, &b, &c}) s->advance(kApparentMassTime, kStep);
  double d_mass = 0.0, d_wind = 0.0;
  for (int i = 0; i < a.bodyCount(); ++i) {
    d_mass = std::max(d_mass, (a.body(i).position - b.body(i).position).norm());
    d_wind = std::max(d_wind, (a.body(i).position - c.body(i).position).norm());
  }
  std::printf("[ ne ] 1%% apparent-mass change: max |dp| = %.3g m; wind vs still air: %.3g m\n", d_mass, d_wind);
  EXPECT_GT(d_mass, 100.0 * kPositionTol);
  EXPECT_GT(d_wind, 100.0 * kPositionTol);
}
