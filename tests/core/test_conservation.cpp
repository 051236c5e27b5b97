// Conservation laws over whole simulations (STYLE §12): energy of undamped systems, the work-energy
// balance E(t) − W_nc(t) = E(0) with damping and applied loads, and momentum of a free-floating system.
#include <algorithm>
#include <cmath>
#include <cstdio>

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

// The requirements: energy drift over 10 s at h = 1e-4, and momentum of a free-floating system.
constexpr double kEnergyDriftTol = 1e-9;
constexpr double kMomentumTol = 1e-10;
// Work-energy balance: W_nc is integrated by the same RK4 as the state, so E − W_nc is conserved to the
// truncation error (≈ (ωh)^4 per unit time at ωh ≤ 3e-3) like the undamped energy.
constexpr double kWorkEnergyTol = 1e-9;

constexpr double kStep = 1e-4;        // [s], the paper's step
constexpr long kTenSeconds = 100000;  // steps of kStep
constexpr long kSampleEvery = 100;    // steps between energy samples

// ---- Elastic pendulum: a point mass on a cable VGC (d free) with a line along it (Eq. 18).
// Pivot at the origin; mount Rz(π) hangs the line down, so ϑ swings in the global XY plane.
struct ElasticPendulum {
  double m = 2.0, k = 400.0, l0 = 1.5;           // ω_line = sqrt(k/m) ≈ 14 rad/s
  double le() const { return l0 + m * kG / k; }  // static equilibrium length
  // Energy of the static equilibrium (datum at the pivot): −m g ℓe + ½ k (ℓe − ℓ0)².
  double equilibriumEnergy() const { return -m * kG * le() + 0.5 * k * std::pow(le() - l0, 2); }
  Model make(double damping) const {
    Model md;
    addVirtualBody(md, "bob", -1, VgcType::Cable, Vector3d::Zero(), rotZ(M_PI));
    addBody(md, "bob", 0, m, Vector3d::Zero(), Matrix3d::Zero());
    md.lines.push_back(makeCableLine("line", 0, k, damping, l0, true));
    md.finalize();
    return md;
  }
  State initial(const Model& md) const {
    State s(md);
    s.q = Eigen::Vector3d(0.15, le() + 0.01, 0.6);  // out of plane (γ) too, stretched 1 cm beyond ℓe
    s.qd = Eigen::Vector3d(0.2, 0.0, -0.3);
    return s;
  }
};

// ---- A 3-body chain: payload (rigid, cartesian + euler) — riser — confluence (point mass on a cable)
// — suspension line — canopy (rigid, on a cable). Lines along the cables (Eq. 18), two-sided so that
// the free fall (no tension at rest) never makes them slack. Under uniform gravity the motion about the
// system's CoM is that of a free system, so its "internal" energy (kinetic energy about the CoM plus
// elastic energy) is conserved by itself: a datum-free check.
struct Chain {
  Model make(double damping, bool with_load) const {
    Model m;
    const int pos = addVirtualBody(m, "payload_pos", -1, VgcType::Cartesian);
    const int rot = addVirtualBody(m, "payload_rot", pos, VgcType::Euler);
    addBody(m, "payload", rot, 100.0, Vector3d(0.03, -0.05, 0.02), Vector3d(10.0, 12.0, 8.0).asDiagonal());
    const int conf = addVirtualBody(m, "confluence", rot, VgcType::Cable, Vector3d(0.0, 0.5, 0.0));
    addBody(m, "fitting", conf, 2.0, Vector3d::Zero(), Matrix3d::Zero());
    const int can = addVirtualBody(m, "canopy", conf, VgcType::Cable);
    addBody(m, "canopy", can, 8.0, Vector3d(0.0, 0.8, 0.0), Vector3d(3.0, 5.0, 3.0).asDiagonal());
    m.lines.push_back(makeCableLine("riser", conf, 4000.0, damping, 1.0, false));
    m.lines.push_back(makeCableLine("suspension", can, 3000.0, damping, 4.0, false));
    if (with_load) {  // a constant body-frame force and torque on the payload: work counted in W_nc
      AppliedLoad ld;
      ld.name = "thrust";
      ld.vbody = rot;
      ld.point = Vector3d(0.2, -0.3, 0.1);
      ld.force = Vector3d(30.0, 50.0, -20.0);
      ld.torque = Vector3d(1.0, -2.0, 0.5);
      ld.body_frame = true;
      m.loads.push_back(ld);
    }
    m.finalize();
    return m;
  }
  State initial(const Model& m) const {
    InitialConditions ic = makeEmptyInitialConditions(m);
    auto& pl = ic.bodies[0];
    pl.given = true;
    pl.position = Vector3d(0.0, 1000.0, 0.0);
    pl.velocity = Vector3d(50.0, -5.0, 2.0);
    pl.has_attitude = true;
    pl.attitude = rotationFromEulerVgc(Vector3d(0.05, 0.3, -0.1));
    pl.has_rate = true;
    pl.body_rate = Vector3d(0.02, 0.05, -0.03);
    ic.vbodies[2].given = true;  // confluence: (γ, d, ϑ), stretched 2 cm
    ic.vbodies[2].q = Vector3d(0.1, 1.02, -0.15);
    ic.vbodies[2].qd = Vector3d(0.02, 0.0, 0.05);
    ic.vbodies[3].given = true;  // canopy, swinging in ϑ about the confluence
    ic.vbodies[3].q = Vector3d(-0.05, 3.97, 0.2);
    ic.vbodies[3].qd = Vector3d(0.01, 0.1, 0.05);
    return makeInitialState(m, ic);
  }
};

double totalMass(const Model& m) {
  double M = 0.0;
  for (const RealBody& b : m.bodies) M += b.mass;
  return M;
}

// Kinetic energy about the CoM plus elastic energy, summed directly from relative velocities and line
// stretches (no difference of the large datum-dependent totals, which would leave ~1e-10 J of round-off):
// Σ ½ m |v_P − v_cm|² + ½ ω·J ω + Σ ½ k (ℓ − ℓ0)² (two-sided lines).
double internalEnergy(const Model& m, const Data& d) {
  const Vector3d v_cm = computeLinearMomentum(m, d) / totalMass(m);
  double e = 0.0;
  for (const RealBody& b : m.bodies) {
    const Vector3d dv = findPointKinematics(d, b.vbody, b.com).v - v_cm;
    const Matrix3d& R = d.kin.R[b.vbody];
    const Vector3d& w = d.kin.w[b.vbody];
    e += 0.5 * b.mass * dv.squaredNorm() + 0.5 * w.dot(R * b.inertia * R.transpose() * w);
  }
  for (std::size_t l = 0; l < m.lines.size(); ++l)
    e += 0.5 * m.lines[l].stiffness * std::pow(d.forces.line_length[l] - m.lines[l].length, 2);
  return e;
}

}  // namespace

// ---------------------------------------------------------------------------------------------------------
// Energy of undamped systems: |E(t) − E(0)| / |E(0)| < 1e-9 over 10 s at h = 1e-4.

TEST(ConservationEnergy, UndampedElasticPendulumOverTenSeconds) {
  const ElasticPendulum ep;
  const Model m = ep.make(0.0);
  SimulationSettings set;
  set.step = kStep;
  Simulator sim(m, set, ep.initial(m));
  const double E0 = sim.totalEnergy();
  double drift = 0.0, min_tension = 1e300, ke_max = 0.0;
  runSteps(sim, kTenSeconds, kSampleEvery, [&](Simulator& s, long) {
    drift = std::max(drift, std::abs(s.totalEnergy() - E0));
    const Data& d = s.evaluateNow();
    min_tension = std::min(min_tension, d.forces.line_tension[0]);
    ke_max = std::max(ke_max, computeKineticEnergy(m, d));
  });
  // E0 − E_eq is the energy the motion carries, independent of the datum: the stricter scale here.
  const double E_motion = E0 - ep.equilibriumEnergy();
  std::printf(
      "[measured] elastic pendulum 10 s: max |E - E0| = %.3e J, / |E0| (%.3f J) = %.3e, / (E0 - E_eq) (%.3f J) = %.3e; "
      "min tension %.2f N, max KE %.3f J\n",
      drift, E0, drift / std::abs(E0), E_motion, drift / E_motion, min_tension, ke_max);
  EXPECT_NEAR(sim.state().t, 10.0, 1e-12);
  EXPECT_LT(drift, kEnergyDriftTol * std::abs(E0));
  EXPECT_LT(drift, kEnergyDriftTol * E_motion);
  EXPECT_GT(min_tension, 0.0);        // always taut: the smooth branch of the tension-only line
  EXPECT_GT(ke_max, 0.2 * E_motion);  // energy is really exchanged, not sitting still
}

TEST(ConservationEnergy, UndampedThreeBodyChainOverTenSeconds) {
  const Chain ch;
  const Model m = ch.make(0.0, false);
  SimulationSettings set;
  set.step = kStep;
  Simulator sim(m, set, ch.initial(m));
  const double E0 = sim.totalEnergy();
  const double Ei0 = internalEnergy(m, sim.evaluateNow());
  double drift = 0.0, drift_int = 0.0, min_cos = 1.0, ke_spread = 0.0;
  double ke_min = 1e300, ke_max = 0.0;
  runSteps(sim, kTenSeconds, kSampleEvery, [&](Simulator& s, long) {
    drift = std::max(drift, std::abs(s.totalEnergy() - E0));
    const Data& d = s.evaluateNow();
    drift_int = std::max(drift_int, std::abs(internalEnergy(m, d) - Ei0));
    const State& st = s.state();
    min_cos = std::min({min_cos, std::abs(std::cos(st.q[5])), std::abs(std::cos(st.q[6])), std::abs(std::cos(st.q[9]))});
    const double ke = computeKineticEnergy(m, d);
    ke_min = std::min(ke_min, ke);
    ke_max = std::max(ke_max, ke);
  });
  ke_spread = ke_max - ke_min;
  std::printf(
      "[measured] 3-body chain 10 s: max |E - E0| = %.3e J, / |E0| (%.4g J) = %.3e; internal energy %.4f J, "
      "max drift %.3e J (rel %.3e); KE varied by %.4g J; min |cos| of singular angles %.3f\n",
      drift, E0, drift / std::abs(E0), Ei0, drift_int, drift_int / Ei0, ke_spread, min_cos);
  EXPECT_LT(drift, kEnergyDriftTol * std::abs(E0));
  EXPECT_LT(drift_int, kEnergyDriftTol * Ei0);
  // Gravity did work: the CoM falls |v_y0| T + ½ g T² in T = 10 s, turning M g times that into E_kin.
  const double T = 10.0, vy0 = 5.0;
  EXPECT_GT(ke_spread, 0.99 * totalMass(m) * kG * (vy0 * T + 0.5 * kG * T * T));
  EXPECT_GT(min_cos, 0.5);  // clear of the euler and cable singularities throughout
}

// ---------------------------------------------------------------------------------------------------------
// Work-energy with damping and loads: E(t) − W_nc(t) = E(0), W_nc = ∫ P_nc dt carried by the Simulator.

TEST(ConservationWorkEnergy, DampedElasticPendulumBalancesDissipatedWork) {
  const ElasticPendulum ep;
  const Model m = ep.make(4.0);  // ζ = c / (2 sqrt(km)) ≈ 0.07 on the line
  SimulationSettings set;
  set.step = kStep;
  Simulator sim(m, set, ep.initial(m));
  const double E0 = sim.totalEnergy();
  double imbalance = 0.0, E_end = E0, W_end = 0.0;
  runSteps(sim, 20000, kSampleEvery, [&](Simulator& s, long) {
    E_end = s.totalEnergy();
    W_end = s.nonconservativeWork();
    imbalance = std::max(imbalance, std::abs(E_end - W_end - E0));
  });
  const double E_motion = E0 - ep.equilibriumEnergy();
  std::printf(
      "[measured] damped elastic pendulum 2 s: max |E - W_nc - E0| = %.3e J (rel to |E0| %.3e, to E0 - E_eq %.3e); "
      "E changed by %.4f J, W_nc = %.4f J\n",
      imbalance, imbalance / std::abs(E0), imbalance / E_motion, E_end - E0, W_end);
  EXPECT_LT(imbalance, kWorkEnergyTol * std::abs(E0));
  EXPECT_LT(imbalance, kWorkEnergyTol * E_motion);
  EXPECT_LT(E_end - E0, -0.01 * E_motion);  // the damper really took energy out (1e7 × the tolerance)
  EXPECT_LT(W_end, 0.0);                    // and a damper only dissipates
}

TEST(ConservationWorkEnergy, DampedChainWithAppliedLoadBalancesWork) {
  const Chain ch;
  const Model m = ch.make(20.0, true);
  SimulationSettings set;
  set.step = kStep;
  Simulator sim(m, set, ch.initial(m));
  const double E0 = sim.totalEnergy();
  double imbalance = 0.0, E_end = E0, W_end = 0.0, W_max = 0.0;
  runSteps(sim, 20000, kSampleEvery, [&](Simulator& s, long) {
    E_end = s.totalEnergy();
    W_end = s.nonconservativeWork();
    W_max = std::max(W_max, std::abs(W_end));
    imbalance = std::max(imbalance, std::abs(E_end - W_end - E0));
  });
  std::printf(
      "[measured] damped chain + load 2 s: max |E - W_nc - E0| = %.3e J (rel to |E0| %.3e, to max|W_nc| %.3e); "
      "E changed by %.4g J, W_nc = %.4g J\n",
      imbalance, imbalance / std::abs(E0), imbalance / W_max, E_end - E0, W_end);
  EXPECT_LT(imbalance, kWorkEnergyTol * std::abs(E0));
  EXPECT_LT(imbalance, kWorkEnergyTol * W_max);
  EXPECT_GT(std::abs(E_end - E0), 100.0);  // the load's work really changed E (≈ 60 N · 2 s · 50 m/s scale)
}

// ---------------------------------------------------------------------------------------------------------
// Momentum of a free-floating, spinning system without gravity: lines are internal forces.

namespace {

// Two trees (payload + canopy on a cable with a riser along it; a free rigid body) joined by two-point
// lines, spinning about global X with a drift velocity.
struct FreeFloater {
  Model model;
  State initial;
  FreeFloater() {
    Model& m = model;
    m.gravity.setZero();
    const int pos = addVirtualBody(m, "payload_pos", -1, VgcType::Cartesian);
    const int rot = addVirtualBody(m, "payload_rot", pos, VgcType::Euler);
    Matrix3d Jp;
    Jp << 10.0, 0.5, -0.3, 0.5, 12.0, 0.2, -0.3, 0.2, 8.0;
    addBody(m, "payload", rot, 100.0, Vector3d(0.05, 0.02, -0.03), Jp);
    // the riser leaves the payload's +X end along +X (mount Rz(−π/2) turns the joint's +Y to +X)
    const int can = addVirtualBody(m, "canopy", rot, VgcType::Cable, Vector3d(0.5, 0.0, 0.0), rotZ(-M_PI / 2));
    addBody(m, "canopy", can, 8.0, Vector3d(0.0, 0.4, 0.1), Vector3d(3.0, 5.0, 3.0).asDiagonal());
    const int fpos = addVirtualBody(m, "free_pos", -1, VgcType::Cartesian);
    const int frot = addVirtualBody(m, "free_rot", fpos, VgcType::Euler);
    addBody(m, "free", frot, 20.0, Vector3d(0.0, -0.1, 0.05), Vector3d(1.0, 1.5, 2.0).asDiagonal());
    m.lines.push_back(makeCableLine("riser", can, 2000.0, 5.0, 1.0, false));
    // two-sided tethers of zero free length
    m.lines.push_back(
        makePointLine("tether1", {rot, Vector3d(0.0, 0.3, 0.2)}, {frot, Vector3d(0.0, -0.1, 0.0)}, 500.0, 2.0, 0.0, false));
    m.lines.push_back(
        makePointLine("tether2", {can, Vector3d(0.0, 0.6, 0.0)}, {frot, Vector3d(0.1, 0.0, 0.0)}, 300.0, 0.0, 0.0, false));
    m.finalize();

    // A rigid spin ω about (nearly) global X plus a drift V: v = V + ω × (p − c) for every CoM.
    const Vector3d w(1.0, 0.1, 0.0), V(1.0, 0.5, -0.3), c(1.0, 0.5, 0.0);
    auto vel = [&](const Vector3d& p) { return Vector3d(V + w.cross(p - c)); };
    InitialConditions ic = makeEmptyInitialConditions(m);
    const Vector3d pp(0.0, 0.0, 0.0), pc(2.0, 0.05, 0.1), pf(1.2, 1.5, 0.5);
    ic.bodies[0] = {true, pp, vel(pp), true, Matrix3d::Identity(), true, w};
    ic.bodies[1].given = true;
    ic.bodies[1].position = pc;
    ic.bodies[1].velocity = vel(pc);
    const Matrix3d Rf = rotX(0.3);
    ic.bodies[2] = {true, pf, vel(pf), true, Rf, true, Rf.transpose() * w};
    initial = makeInitialState(m, ic);
    // Rest lengths 2 % short of the initial lengths: every line starts stretched.
    Data d(m);
    computeKinematics_BaseToTip(m, d, initial);
    for (Line& l : m.lines) {
      if (l.cable_vbody >= 0) {
        l.length = 0.98 * initial.q[3 * l.cable_vbody + 1];
        continue;
      }
      const Vector3d pa = findPointKinematics(d, l.a.vbody, l.a.point).p, pb = findPointKinematics(d, l.b.vbody, l.b.point).p;
      l.length = 0.98 * (pb - pa).norm();
    }
    m.finalize();
  }
};

}  // namespace

TEST(ConservationMomentum, FreeFloatingSpinningSystemKeepsLinearAndAngularMomentum) {
  const FreeFloater ff;
  const Model& m = ff.model;
  SimulationSettings set;
  set.step = kStep;
  Simulator sim(m, set, ff.initial);
  const Data& d0 = sim.evaluateNow();
  const Vector3d L0 = computeLinearMomentum(m, d0);
  const Vector3d H0 = computeAngularMomentum(m, d0, Vector3d::Zero());
  double errL = 0.0, errH = 0.0, max_tension = 0.0, min_cos = 1.0, turned = 0.0;
  runSteps(sim, 20000, 10, [&](Simulator& s, long) {
    const Data& d = s.evaluateNow();
    errL = std::max(errL, (computeLinearMomentum(m, d) - L0).norm());
    errH = std::max(errH, (computeAngularMomentum(m, d, Vector3d::Zero()) - H0).norm());
    for (double f : d.forces.line_tension) max_tension = std::max(max_tension, std::abs(f));
    const State& st = s.state();
    min_cos = std::min({min_cos, std::abs(std::cos(st.q[5])), std::abs(std::cos(st.q[6])), std::abs(std::cos(st.q[14]))});
    turned = st.q[3];  // payload roll γ
  });
  std::printf(
      "[measured] free floater 2 s: |L - L0| = %.3e (rel %.3e of %.3f kg m/s), |H - H0| = %.3e (rel %.3e of %.3f kg m^2/s); "
      "max |line force| %.1f N, payload rolled %.2f rad, min |cos| %.3f\n",
      errL, errL / L0.norm(), L0.norm(), errH, errH / H0.norm(), H0.norm(), max_tension, turned, min_cos);
  EXPECT_LT(errL, kMomentumTol * L0.norm());
  EXPECT_LT(errH, kMomentumTol * H0.norm());
  EXPECT_GT(max_tension, 10.0);  // the lines really pulled the bodies about
  EXPECT_GT(std::abs(turned), 1.0);
  EXPECT_GT(min_cos, 0.5);
}
