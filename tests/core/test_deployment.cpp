// Deployment (core/deployment.hpp, paper Eqs. 19-21): the thrust's sign and size against its closed form, the
// paid-out mass bookkeeping, an independent 1-D formulation of the deployment (bag and parent with m̄, integrated
// by its own RK4 here) against the full Kane model, the momentum of bag + paid-out line + parent against the
// impulse of the external forces, the closed-form line-stretch time and kinetic energy of both thrust modes, the
// work-energy balance, inflation at line stretch, and the [[deployment]] config section.
#include <cmath>
#include <functional>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/config/config.hpp"
#include "core/deployment.hpp"
#include "core/dynamics.hpp"
#include "core/kinematics.hpp"
#include "core/parachute.hpp"
#include "core/simulator.hpp"
#include "tests/support/builders.hpp"
#include "tests/support/compare.hpp"
#include "tests/support/files.hpp"

using namespace ppsim;
using ppsim::test::matricesNear;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

namespace {

constexpr double kGMars = 3.711;

// A parent ("lander", a point mass on a cartesian root) and a bag on a cable VGC from it, pointing up (+Y) at
// γ = ϑ = 0: the 1-D deployment of a bag ejected upward from a falling parent. Each test changes what it needs.
struct Case {
  double parent_mass = 800.0;  // kg
  double bag_mass = 60.0;      // kg, packed
  double mbar = 0.5;           // kg/m
  double d0 = 0.5;             // m, start_length
  double length = 20.0;        // m, line_length
  double canopy = 0.0;         // m, canopy_length
  double g = kGMars;           // m/s^2 along −Y
  double rho = 0.0;            // kg/m^3, constant air
  double bag_cds = 0.0;        // m^2
  double parent_cds = 0.0;     // m^2
  double resistance = 0.0;     // N
  DeploymentThrust mode = DeploymentThrust::Bag;
  bool ground = false;        // the cable hangs from the ground instead of the parent (no parent body)
  bool line = false;          // a tension-only line along the cable, length d0 + L
  double k = 2.0e5, c = 0.0;  // its stiffness [N/m] and damping [N s/m]
  Matrix3d mount = Matrix3d::Identity();
};

Model makeModel(const Case& cs) {
  Model m;
  int parent_vb = -1;
  if (!cs.ground) {
    parent_vb = test::addVirtualBody(m, "lander", -1, VgcType::Cartesian);
    test::addBody(m, "lander", parent_vb, cs.parent_mass, Vector3d::Zero(), Matrix3d::Zero());
  }
  const int cable = test::addVirtualBody(m, "bag", parent_vb, VgcType::Cable, Vector3d::Zero(), cs.mount);
  const int bag = test::addBody(m, "bag", cable, cs.bag_mass, Vector3d::Zero(), Matrix3d::Zero());
  m.gravity = Vector3d(0.0, -cs.g, 0.0);
  m.gravity_model.uniform = m.gravity;
  m.atmosphere.kind = Atmosphere::Kind::Constant;
  m.atmosphere.constant.density = cs.rho;
  if (cs.bag_cds > 0.0) m.drags.push_back(BodyDrag{"bag", cable, Vector3d::Zero(), cs.bag_cds});
  if (cs.parent_cds > 0.0 && !cs.ground) m.drags.push_back(BodyDrag{"lander", parent_vb, Vector3d::Zero(), cs.parent_cds});
  if (cs.line) m.lines.push_back(test::makeCableLine("riser", cable, cs.k, cs.c, cs.d0 + cs.length + cs.canopy, true));
  Deployment dp;
  dp.name = "bag";
  dp.bag = bag;
  dp.parent = cs.ground ? -1 : 0;
  dp.start_length = cs.d0;
  dp.line_length = cs.length;
  dp.canopy_length = cs.canopy;
  dp.mass_per_length = cs.mbar;
  dp.resistance = cs.resistance;
  dp.thrust_on = cs.mode;
  m.deployments.push_back(dp);
  m.finalize();
  return m;
}

// The parent at height y with vertical velocity vp; the bag d above it, paying out at u.
State makeState(const Model& m, bool ground, double y, double vp, double d, double u) {
  State s(m);
  const int c = ground ? 0 : 3;
  if (!ground) {
    s.q[1] = y;
    s.qd[1] = vp;
  }
  s.q[c + 1] = d;
  s.qd[c + 1] = u;
  return s;
}

double cableD(const Model& m, const State& s) { return s.q[3 * m.deployments[0].vbody + 1]; }
double cableRate(const Model& m, const State& s) { return s.qd[3 * m.deployments[0].vbody + 1]; }

void runUntil(Simulator& sim, double t_end, const std::function<void(Simulator&)>& each = {}) {
  while (sim.state().t < t_end - 1e-12 && !sim.ended()) {
    sim.step();
    if (each) each(sim);
  }
}

// Eq. (21) in the Kane model: a bag on a cable from the ground (an immovable parent) with no gravity gets
// d̈ = m̄ u² / m_b exactly (γ̇ = ϑ̇ = 0: no centripetal term), away from the attachment, for either sign of u;
// in "parent" mode the deployed line's tension cancels it. Both solvers agree.
TEST(Deployment, ThrustIsMbarUSquaredAlongTheLineAwayFromTheParent) {
  Case cs;
  cs.ground = true;
  cs.g = 0.0;
  // Aim the cable off the axes (30° roll, 40° pitch) so that "along the line" is not along a global axis.
  cs.mount = rotationFromEulerVgc(Vector3d(0.5236, 0.0, 0.6981));
  const Model m = makeModel(cs);
  Data data(m);
  for (const double u : {25.0, -7.0}) {
    const double d = 8.5;  // ℓ = 8 m out
    const State s = makeState(m, true, 0.0, 0.0, d, u);
    const double mb = cs.bag_mass - cs.mbar * (d - cs.d0);
    evaluate(m, data, s, Solver::Articulated);
    EXPECT_NEAR(findDeploymentThrust(m, s, 0), cs.mbar * u * u, 1e-12);
    EXPECT_NEAR(data.body.mass[0], mb, 1e-12);
    EXPECT_NEAR(data.dyn.qdd[1], cs.mbar * u * u / mb, 1e-12) << "u = " << u;
    // The force on the bag is m̄ u² e, e = the cable's +Y in global axes.
    const Vector3d e = data.kin.R[0].col(1);
    EXPECT_TRUE(matricesNear(data.forces.wrench[0].tail<3>(), Vector3d(cs.mbar * u * u * e), 1e-12));
    EXPECT_GT(e.cwiseAbs().minCoeff(), 0.1) << "the line should not be along a global axis";
    const Eigen::VectorXd qdd = data.dyn.qdd;
    evaluate(m, data, s, Solver::Reference);
    EXPECT_TRUE(matricesNear(data.dyn.qdd, qdd, test::kRoundoff));
  }
  // Outside the pay-out (before d0, after line stretch) there is no thrust and the mass is the packed / final one.
  for (const double d : {0.2, 25.0}) {
    const State s = makeState(m, true, 0.0, 0.0, d, 25.0);
    evaluate(m, data, s);
    EXPECT_EQ(findDeploymentThrust(m, s, 0), 0.0);
    EXPECT_NEAR(data.dyn.qdd[1], 0.0, 1e-12);
    EXPECT_NEAR(data.body.mass[0], d < cs.d0 ? cs.bag_mass : cs.bag_mass - cs.mbar * cs.length, 1e-12);
  }
  Case cp = cs;
  cp.mode = DeploymentThrust::Parent;
  const Model mp = makeModel(cp);
  Data dp(mp);
  evaluate(mp, dp, makeState(mp, true, 0.0, 0.0, 8.5, 25.0));
  EXPECT_NEAR(dp.dyn.qdd[1], 0.0, 1e-12) << "parent mode: the line's m̄u² cancels the thrust on the bag";
}

// "parent" mode with a parent body: the bag feels nothing, the parent is pulled toward it by m̄ u².
TEST(Deployment, ParentModePullsTheParentTowardTheBag) {
  Case cs;
  cs.g = 0.0;
  cs.mode = DeploymentThrust::Parent;
  const Model m = makeModel(cs);
  Data data(m);
  const double u = 30.0, d = 10.5;
  const State s = makeState(m, false, 100.0, 0.0, d, u);
  evaluate(m, data, s);
  const double lp = d - cs.d0, mp = cs.parent_mass + cs.mbar * lp;
  EXPECT_NEAR(data.body.mass[0], mp, 1e-12);
  EXPECT_NEAR(data.dyn.qdd[1], cs.mbar * u * u / mp, 1e-12);   // the parent's ÿ: up, toward the bag
  EXPECT_NEAR(data.dyn.qdd[1] + data.dyn.qdd[4], 0.0, 1e-12);  // the bag's ÿ = ÿ_p + d̈ = 0
}

// Paid-out mass conservation: bag + m̄ ℓ = m_0 and the parent carries m̄ ℓ, over a whole deployment past
// line stretch (the snatch included), so the total mass never changes.
TEST(Deployment, PaidOutMassMovesFromTheBagToTheParent) {
  Case cs;
  cs.line = true;
  cs.c = 200.0;
  const Model m = makeModel(cs);
  SimulationSettings set;
  set.step = 1e-4;
  set.end_time = 1.5;
  Simulator sim(m, set, makeState(m, false, 3000.0, -50.0, cs.d0, 40.0));
  double worst = 0.0, lmax = 0.0;
  runUntil(sim, set.end_time, [&](Simulator& s) {
    const Data& d = s.evaluateNow();
    const double l = findPaidOutLength(m, s.state(), 0);
    lmax = std::max(lmax, l);
    worst = std::max({worst, std::abs(d.body.mass[1] + cs.mbar * l - cs.bag_mass),
                      std::abs(d.body.mass[0] - cs.parent_mass - cs.mbar * l),
                      std::abs(d.body.mass[0] + d.body.mass[1] - cs.parent_mass - cs.bag_mass)});
  });
  std::printf("max mass bookkeeping error %.3g kg, max paid-out length %.6g m\n", worst, lmax);
  EXPECT_LT(worst, 1e-12);
  EXPECT_EQ(lmax, cs.length);  // it did reach line stretch
  EXPECT_NEAR(findBagMass(m, sim.state(), 0), cs.bag_mass - cs.mbar * cs.length, 1e-12);
}

// The 1-D deployment written out here, independent of the core: parent (y_p, v_p) of mass p + m̄ x, bag at
// y_p + d0 + x of mass m_0 − m̄ x, gravity, quadratic drag on each, the resistance F_f while ẋ > 0, the thrust
// m̄ ẋ² on the bag and ("parent" mode) the line's m̄ ẋ² on both.
struct OneD {
  Case cs;
  // z = (y_p, v_p, x, ẋ), x = d − d0
  Eigen::Vector4d rate(const Eigen::Vector4d& z) const {
    const double x = z[2], xd = z[3], vp = z[1], vb = vp + xd;
    const double mb = cs.bag_mass - cs.mbar * x, mp = cs.parent_mass + cs.mbar * x;
    const double thrust = cs.mbar * xd * xd;
    const double t = (cs.mode == DeploymentThrust::Parent ? thrust : 0.0) + (xd > 0.0 ? cs.resistance : 0.0);
    const double fb = -mb * cs.g - 0.5 * cs.rho * cs.bag_cds * std::abs(vb) * vb + thrust - t;
    const double fp = -mp * cs.g - 0.5 * cs.rho * cs.parent_cds * std::abs(vp) * vp + t;
    const double ab = fb / mb, ap = fp / mp;
    return Eigen::Vector4d(vp, ap, xd, ab - ap);
  }
  Eigen::Vector4d run(Eigen::Vector4d z, double t_end, double h) const {
    const long n = std::lround(t_end / h);
    for (long i = 0; i < n; ++i) {
      const Eigen::Vector4d k1 = rate(z), k2 = rate(z + 0.5 * h * k1), k3 = rate(z + 0.5 * h * k2), k4 = rate(z + h * k3);
      z += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    return z;
  }
};

TEST(Deployment, OneDimensionalFormulationAgreesWithKane) {
  for (const DeploymentThrust mode : {DeploymentThrust::Bag, DeploymentThrust::Parent}) {
    Case cs;
    cs.mode = mode;
    cs.rho = 0.012;       // Mars near the surface
    cs.bag_cds = 0.4;     // m^2
    cs.parent_cds = 6.0;  // m^2
    cs.resistance = 150.0;
    const Model m = makeModel(cs);
    const double y0 = 2000.0, vp0 = -80.0, u0 = 35.0, t_end = 0.4;
    SimulationSettings set;
    set.step = 1e-4;
    set.end_time = t_end;
    Simulator sim(m, set, makeState(m, false, y0, vp0, cs.d0, u0));
    runUntil(sim, t_end);
    const Eigen::Vector4d z = OneD{cs}.run(Eigen::Vector4d(y0, vp0, 0.0, u0), t_end, 1e-5);
    const State& s = sim.state();
    const Eigen::Vector4d kane(s.q[1], s.qd[1], cableD(m, s) - cs.d0, cableRate(m, s));
    std::printf("%s: Kane (%.10g, %.10g, %.10g, %.10g), 1-D ODE diff %.3g\n", deploymentThrustName(mode), kane[0], kane[1],
                kane[2], kane[3], (kane - z).cwiseAbs().maxCoeff());
    EXPECT_GT(z[2], 5.0);        // well into the pay-out
    EXPECT_LT(z[2], cs.length);  // not yet at line stretch
    EXPECT_TRUE(matricesNear(kane, z, 1e-8, false));
    EXPECT_NEAR(s.q[0], 0.0, 1e-12);  // nothing across the line
    EXPECT_NEAR(s.q[3], 0.0, 1e-12);
  }
}

// The variable-mass system (bag + paid-out line moving with the parent + parent): its momentum changes only by
// the impulse of the external forces (gravity on the constant total mass), in both modes, with the line along
// an oblique direction and the resistance on (an internal force).
TEST(Deployment, MomentumOfBagLineAndParentFollowsTheExternalImpulse) {
  for (const DeploymentThrust mode : {DeploymentThrust::Bag, DeploymentThrust::Parent}) {
    Case cs;
    cs.mode = mode;
    cs.g = 0.0;
    cs.resistance = 200.0;
    cs.mount = rotationFromEulerVgc(Vector3d(0.3, 0.0, -0.9));
    const Model m = makeModel(cs);
    SimulationSettings set;
    set.step = 1e-4;
    set.end_time = 0.5;
    State s0 = makeState(m, false, 500.0, 0.0, cs.d0 + 0.5, 35.0);
    s0.qd.head<3>() = Vector3d(12.0, -40.0, 3.0);  // the parent moves too
    Data d0(m);
    evaluate(m, d0, s0);
    const Vector3d p0 = computeLinearMomentum(m, d0);
    Simulator sim(m, set, s0);
    double worst = 0.0, change = 0.0;
    runUntil(sim, set.end_time, [&](Simulator& s) {
      const Vector3d p = computeLinearMomentum(m, s.evaluateNow());
      worst = std::max(worst, (p - p0).norm());
      change = std::max(change, std::abs(findPaidOutLength(m, s.state(), 0) - 0.5));
    });
    std::printf("%s: max |P - P0| = %.3g kg m/s, paid out %.4g m\n", deploymentThrustName(mode), worst, change + 0.5);
    EXPECT_GT(change, 10.0);
    EXPECT_LT(worst, 1e-8 * p0.norm());
    // With gravity the impulse is M g t, M = the constant total mass.
    Case cg = cs;
    cg.g = kGMars;
    const Model mg = makeModel(cg);
    Simulator sg(mg, set, s0);
    runUntil(sg, set.end_time);
    const Vector3d p = computeLinearMomentum(mg, sg.evaluateNow());
    const Vector3d impulse = (cs.parent_mass + cs.bag_mass) * mg.gravity * sg.state().t;
    EXPECT_TRUE(matricesNear(p, Vector3d(p0 + impulse), 1e-10));
  }
}

// The closed forms of deployment.hpp with no other force: "bag": (m_0 − m̄ ℓ) u = m_0 u0 in the parent's frame
// (the parent at rest stays at rest), t_s = (m_0 L − ½ m̄ L²)/(m_0 u0), and E_kin = ½ (m_0 u0)²/(m_0 − m̄ ℓ) grows;
// "parent": (p + m̄ ℓ) u = p u0 in the bag's frame, t_s = (p L + ½ m̄ L²)/(p u0), E_kin = ½ (p u0)²/(p + m̄ ℓ) falls.
// The line-stretch instant is the key time of a line_stretch event on the deployment line.
TEST(Deployment, LineStretchTimeAndKineticEnergyMatchTheClosedForms) {
  for (const DeploymentThrust mode : {DeploymentThrust::Bag, DeploymentThrust::Parent}) {
    for (const char* integrator : {"rk4", "dopri5"}) {
      Case cs;
      cs.mode = mode;
      cs.g = 0.0;
      cs.mbar = 1.2;  // pays out 24 of the 60 kg: a strong effect
      cs.line = true;
      Model m = makeModel(cs);
      Event ev;
      ev.name = "line_stretch";
      ev.trigger = TriggerKind::LineStretch;
      ev.line = 0;
      m.events.push_back(ev);
      m.finalize();
      const double u0 = 30.0, L = cs.length, p = cs.parent_mass, m0 = cs.bag_mass;
      // "bag": parent at rest, bag leaving at u0; "parent": bag at rest, parent leaving at −u0.
      const bool bag = mode == DeploymentThrust::Bag;
      const State s0 = makeState(m, false, 0.0, bag ? 0.0 : -u0, cs.d0, u0);
      SimulationSettings set;
      set.step = 1e-4;
      set.end_time = 2.0;
      set.integrator = integrator;
      set.rtol = 1e-11;
      set.atol = 1e-11;
      set.max_step = 1e-3;
      Simulator sim(m, set, s0);
      // The last step boundary before the stretch: there E_kin follows the closed form at the ℓ reached (after
      // it the rk4 interpolant to the located instant carries an O(Δa h) velocity error from the thrust's jump).
      double e_before = std::nan(""), l_before = std::nan("");
      while (sim.keyTimes().empty() && sim.state().t < set.end_time) {
        const Data& d = sim.evaluateNow();
        e_before = computeKineticEnergy(m, d);
        l_before = findPaidOutLength(m, sim.state(), 0);
        sim.step();
      }
      ASSERT_EQ(sim.keyTimes().size(), 1u);
      const double ts = sim.keyTimes()[0].time;
      const double ts_exact = bag ? (m0 * L - 0.5 * cs.mbar * L * L) / (m0 * u0) : (p * L + 0.5 * cs.mbar * L * L) / (p * u0);
      const auto energy = [&](double l) {
        return bag ? 0.5 * m0 * m0 * u0 * u0 / (m0 - cs.mbar * l) : 0.5 * p * p * u0 * u0 / (p + cs.mbar * l);
      };
      const double e0 = energy(0.0), e_exact = energy(l_before), e_full = energy(L);
      std::printf("%s %s: t_s = %.12g s (closed form %.12g), E_kin %.8g J at l = %.6g m (closed form %.8g), %.8g J at stretch\n",
                  deploymentThrustName(mode), integrator, ts, ts_exact, e_before, l_before, e_exact, e_full);
      EXPECT_NEAR(ts, ts_exact, 1e-9);
      EXPECT_GT(l_before, 0.99 * L);
      EXPECT_NEAR(e_before, e_exact, 1e-9 * e_exact);
      EXPECT_GT(std::abs(e_full - e0), 0.02 * e0);  // the energy really changes
      EXPECT_EQ(bag, e_full > e0);                  // up with "bag", down with "parent"
    }
  }
}

// Work-energy: E_kin + E_pot − W_nc = E(0) with gravity, drag and the resistance, in both modes (the
// mass-transfer terms of deployment.hpp in W_nc): with rk4 through the pay-out, and with dopri5 through pay-out,
// line stretch and the damped snatch (rk4 steps across the jumps of the thrust at stretch and of the line's
// damping force when it snaps taut leave an O(Δf h) error there; dopri5's error control shrinks its steps).
TEST(Deployment, WorkEnergyBalanceHoldsThroughPayoutAndSnatch) {
  for (const DeploymentThrust mode : {DeploymentThrust::Bag, DeploymentThrust::Parent}) {
    for (const char* integrator : {"rk4", "dopri5"}) {
      const bool rk4 = std::string(integrator) == "rk4";
      Case cs;
      cs.mode = mode;
      cs.rho = 0.012;
      cs.bag_cds = 0.4;
      cs.parent_cds = 6.0;
      cs.resistance = 100.0;
      cs.line = true;
      cs.c = 500.0;
      const Model m = makeModel(cs);
      SimulationSettings set;
      set.step = 1e-4;
      set.end_time = rk4 ? 0.35 : 1.2;
      set.integrator = integrator;
      set.rtol = 1e-11;
      set.atol = 1e-11;
      Simulator sim(m, set, makeState(m, false, 2000.0, -80.0, cs.d0, 40.0));
      const double e0 = sim.totalEnergy();
      double worst = 0.0, tmax = 0.0, wmax = 0.0;
      runUntil(sim, set.end_time, [&](Simulator& s) {
        worst = std::max(worst, std::abs(s.totalEnergy() - s.nonconservativeWork() - e0));
        tmax = std::max(tmax, s.evaluateNow().forces.line_tension[0]);
        wmax = std::max(wmax, std::abs(s.nonconservativeWork()));
      });
      std::printf("%s %s: max |E - W_nc - E0| = %.3g J of |W_nc| up to %.4g J, peak tension %.5g N, paid out %.4g m\n",
                  deploymentThrustName(mode), integrator, worst, wmax, tmax, findPaidOutLength(m, sim.state(), 0));
      if (rk4) {
        EXPECT_GT(findPaidOutLength(m, sim.state(), 0), 10.0);
      } else {
        EXPECT_GT(tmax, 1000.0);  // the snatch happened
      }
      EXPECT_GT(wmax, 1000.0);
      // rk4 on smooth dynamics: round-off and its O(h^4) error; dopri5 at rtol 1e-11 across the snatch's jumps.
      EXPECT_LT(worst, (rk4 ? 1e-9 : 1e-8) * wmax);
    }
  }
}

// `inflate`: the canopy's inflation starts at the line-stretch instant located by the event, and without the
// event at the end of the step that crossed it.
TEST(Deployment, InflationStartsAtLineStretch) {
  for (const bool with_event : {true, false}) {
    Case cs;
    cs.g = 0.0;
    cs.line = true;
    Model m = makeModel(cs);
    Parachute p;
    p.name = "main";
    p.body = 1;
    p.axis = Vector3d::UnitY();
    p.nominal_diameter = 14.0;
    p.projected_diameter = 9.5;
    p.reference_area = 154.0;
    p.drag_area = 60.0;
    p.fill_time = 0.5;
    m.parachutes.push_back(p);
    m.deployments[0].inflate = 0;
    if (with_event) {
      Event ev;
      ev.name = "line_stretch";
      ev.trigger = TriggerKind::LineStretch;
      ev.line = 0;
      m.events.push_back(ev);
    }
    m.finalize();
    SimulationSettings set;
    set.step = 1e-4;
    set.end_time = 1.0;
    const double u0 = 30.0;
    Simulator sim(m, set, makeState(m, false, 0.0, 0.0, cs.d0, u0));
    runUntil(sim, set.end_time);
    const CanopyState c = findCanopyState(m, sim.state(), 0);
    const double ts = (cs.bag_mass * cs.length - 0.5 * cs.mbar * cs.length * cs.length) / (cs.bag_mass * u0);
    ASSERT_NE(c.phase, CanopyPhase::Packed);
    std::printf("event %d: inflation start %.12g s, line stretch %.12g s\n", with_event, c.inflation_start, ts);
    if (with_event) {
      EXPECT_EQ(c.inflation_start, sim.keyTimes().at(0).time);
      EXPECT_NEAR(c.inflation_start, ts, 1e-9);
    } else {
      EXPECT_GE(c.inflation_start, ts);
      EXPECT_LE(c.inflation_start, ts + set.step + 1e-12);
    }
  }
}

// tests/configs/good/deployment_bag.toml, also run by tests/core/test_contact.cpp.
const std::string kConfig = test::slurp(std::string(PPSIM_SOURCE_DIR) + "/tests/configs/good/deployment_bag.toml");

TEST(DeploymentConfig, LoadsWithTheDocumentedDefaults) {
  const LoadedModel lm = loadModelString(kConfig, "deploy");
  ASSERT_EQ(lm.model.deployments.size(), 1u);
  const Deployment& dp = lm.model.deployments[0];
  EXPECT_EQ(dp.bag, lm.model.findBody("bag"));
  EXPECT_EQ(dp.parent, lm.model.findBody("lander"));  // default: the body above the cable
  EXPECT_EQ(dp.start_length, 0.5);                    // default: the cable's initial d
  EXPECT_EQ(dp.fullLength(), 20.0);
  EXPECT_EQ(dp.mass_per_length, 0.5);
  EXPECT_EQ(dp.resistance, 0.0);
  EXPECT_EQ(dp.thrust_on, DeploymentThrust::Bag);
  EXPECT_EQ(dp.inflate, 0);
  // The thrust and the mass work in the loaded model.
  Data data(lm.model);
  evaluate(lm.model, data, lm.initial_state);
  EXPECT_EQ(data.body.mass[1], 60.0);
  State s = lm.initial_state;
  s.q[4] = 10.5;
  evaluate(lm.model, data, s);
  EXPECT_NEAR(data.body.mass[1], 55.0, 1e-12);
  EXPECT_NEAR(data.body.mass[0], 805.0, 1e-12);
  EXPECT_NEAR(findDeploymentThrust(lm.model, s, 0), 0.5 * 35.0 * 35.0, 1e-12);
}

TEST(DeploymentConfig, GroundParentAndModeKeys) {
  std::string text = kConfig;
  text.replace(text.find("inflate = \"main\""), 16,
               "parent = \"ground\"\nthrust_on = \"parent\"\nresistance = 50.0\nstart_length = 0.25");
  text.replace(text.find("length = 20.5"), 13, "length = 20.25");
  const LoadedModel lm = loadModelString(text, "deploy");
  const Deployment& dp = lm.model.deployments[0];
  EXPECT_EQ(dp.parent, -1);
  EXPECT_EQ(dp.thrust_on, DeploymentThrust::Parent);
  EXPECT_EQ(dp.resistance, 50.0);
  EXPECT_EQ(dp.start_length, 0.25);
  EXPECT_EQ(dp.inflate, -1);
}

}  // namespace
