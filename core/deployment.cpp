#include "core/deployment.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/data.hpp"
#include "core/forces.hpp"
#include "core/kinematics.hpp"
#include "core/model.hpp"
#include "core/parachute.hpp"
#include "core/state.hpp"

namespace ppsim {

const char* deploymentThrustName(DeploymentThrust t) {
  switch (t) {
    case DeploymentThrust::Bag:
      return "bag";
    case DeploymentThrust::Parent:
      return "parent";
  }
  return "?";
}

namespace {

const Deployment& deploymentAt(const Model& model, int k) { return model.deployments[static_cast<std::size_t>(k)]; }

double cableLength(const Deployment& dp, const State& state) { return state.q[3 * dp.vbody + 1]; }

bool isDone(const State& state, int k) { return state.discrete.isDeploymentDone(static_cast<std::size_t>(k)); }

// 0 < d − d0 < L, and at d − d0 = 0 when the bag is leaving (u > 0: the pay-out starts there, so a run that
// starts at d0 has the thrust from its first instant).
bool isPayingOut(const Deployment& dp, const State& state, int k) {
  const double x = cableLength(dp, state) - dp.start_length;
  const bool started = x > 0.0 || (x == 0.0 && state.qd[3 * dp.vbody + 1] > 0.0);
  return !isDone(state, k) && started && x < dp.fullLength();
}

// Gravity's potential per unit mass at p (the one applyGravity uses): −g·p, or −μ/(R + h).
double findGravityPotential(const Model& model, const Vector3d& p) {
  if (model.gravity_model.kind == GravityModel::Kind::InverseSquare)
    return -model.gravity_model.mu / (model.gravity_model.radius + model.atmosphere.findAltitude(p.y()));
  return -model.gravity.dot(p);
}

}  // namespace

double findPaidOutLength(const Model& model, const State& state, int k) {
  const Deployment& dp = deploymentAt(model, k);
  if (isDone(state, k)) return dp.fullLength();
  return std::clamp(cableLength(dp, state) - dp.start_length, 0.0, dp.fullLength());
}

double findPayoutRate(const Model& model, const State& state, int k) {
  const Deployment& dp = deploymentAt(model, k);
  return isPayingOut(dp, state, k) ? state.qd[3 * dp.vbody + 1] : 0.0;
}

double findDeploymentThrust(const Model& model, const State& state, int k) {
  const double u = findPayoutRate(model, state, k);
  return deploymentAt(model, k).mass_per_length * u * u;  // Eq. (21)
}

double findBagMass(const Model& model, const State& state, int k) {
  const Deployment& dp = deploymentAt(model, k);
  return model.bodies[static_cast<std::size_t>(dp.bag)].mass - dp.mass_per_length * findPaidOutLength(model, state, k);
}

bool hasReachedLineStretch(const Model& model, const State& state, int k) {
  const Deployment& dp = deploymentAt(model, k);
  const double full = dp.fullLength();
  return isDone(state, k) || cableLength(dp, state) - dp.start_length >= full - 1e-9 * std::max(1.0, dp.start_length + full);
}

void applyDeploymentMasses(const Model& model, Data& data, const State& state) {
  for (std::size_t k = 0; k < model.deployments.size(); ++k) {
    const Deployment& dp = model.deployments[k];
    const double out = dp.mass_per_length * findPaidOutLength(model, state, static_cast<int>(k));
    data.body.mass[static_cast<std::size_t>(dp.bag)] = model.bodies[static_cast<std::size_t>(dp.bag)].mass - out;
    if (dp.parent >= 0) data.body.mass[static_cast<std::size_t>(dp.parent)] += out;  // it moves with the parent
  }
}

void applyDeployments(const Model& model, Data& data, const State& state) {
  const auto& k = data.kin;
  for (std::size_t n = 0; n < model.deployments.size(); ++n) {
    const Deployment& dp = model.deployments[n];
    if (!isPayingOut(dp, state, static_cast<int>(n))) continue;
    const int vb = dp.vbody;
    const double u = state.qd[3 * vb + 1];
    const double mbar = dp.mass_per_length;
    const Vector3d e = k.R[static_cast<std::size_t>(vb)].col(1);  // the cable's +Y: attachment → bag
    // Eqs. (19)-(21): the thrust m̄ u² e at the bag's centre of mass, into the generalized forces by Eq. (20).
    const RealBody& bag = model.bodies[static_cast<std::size_t>(dp.bag)];
    const PointKinematics b = findPointKinematics(data, vb, bag.com);
    const Vector3d thrust = (mbar * u * u) * e;
    addPointForce(data, vb, b.r, thrust);
    // Tensions along d (Eq. 18): the deployed line's m̄ u² ("parent") and the resistance.
    const double tension = (dp.thrust_on == DeploymentThrust::Parent ? mbar * u * u : 0.0) + (u > 0.0 ? dp.resistance : 0.0);
    data.forces.tau[3 * vb + 1] -= tension;
    // Power, with the energy the transferred mass m̄ u carries from the bag's centre of mass to the parent's.
    double power = thrust.dot(b.v) - tension * u - mbar * u * (0.5 * b.v.squaredNorm() + findGravityPotential(model, b.p));
    if (dp.parent >= 0) {
      const RealBody& par = model.bodies[static_cast<std::size_t>(dp.parent)];
      const PointKinematics p = findPointKinematics(data, par.vbody, par.com);
      power += mbar * u * (0.5 * p.v.squaredNorm() + findGravityPotential(model, p.p));
    }
    data.forces.power_nc += power;
  }
}

bool applyDeploymentSchedule(const Model& model, Data& data, State& state) {
  if (model.deployments.empty()) return false;
  auto& done = state.discrete.deployment_done;
  bool fired = done.size() != model.deployments.size(), kinematics = false;
  if (fired) done.resize(model.deployments.size(), 0);  // once, before the first step
  for (std::size_t k = 0; k < model.deployments.size(); ++k) {
    const Deployment& dp = model.deployments[k];
    if (done[k] || !hasReachedLineStretch(model, state, static_cast<int>(k))) continue;
    done[k] = 1;  // line stretch: the pay-out is over for good
    fired = true;
    if (dp.inflate < 0 || findCanopyPhase(model, state, dp.inflate) != CanopyPhase::Packed) continue;
    if (!kinematics) computeKinematics_BaseToTip(model, data, state);
    kinematics = true;
    (void)startInflation(model, data, state, dp.inflate);
  }
  return fired;
}

void finalizeDeployments(Model& model) {
  const int nb = static_cast<int>(model.bodies.size());
  for (std::size_t k = 0; k < model.deployments.size(); ++k) {
    Deployment& dp = model.deployments[k];
    auto fail = [&](const std::string& why) { throw std::invalid_argument("deployment '" + dp.name + "': " + why); };
    if (dp.bag < 0 || dp.bag >= nb) fail("no such bag body");
    for (std::size_t j = 0; j < k; ++j)
      if (model.deployments[j].bag == dp.bag) fail("its bag is the bag of another deployment too");
    dp.vbody = model.bodies[static_cast<std::size_t>(dp.bag)].vbody;
    const VirtualBody& cable = model.vbodies[static_cast<std::size_t>(dp.vbody)];
    if (cable.type != VgcType::Cable) fail("its bag must ride a cable VGC (d is the pay-out coordinate)");
    if (cable.locked[1]) fail("the bag's cable VGC has its d locked");
    if (dp.parent != -1) {
      if (dp.parent < 0 || dp.parent >= nb) fail("no such parent body");
      const auto& anc = model.ancestors[static_cast<std::size_t>(dp.vbody)];
      const int pv = model.bodies[static_cast<std::size_t>(dp.parent)].vbody;
      if (pv == dp.vbody || std::find(anc.begin(), anc.end(), pv) == anc.end())
        fail("the parent must ride a virtual body above the bag's cable");
    }
    for (double v : {dp.start_length, dp.line_length, dp.canopy_length, dp.mass_per_length, dp.resistance})
      if (!std::isfinite(v) || v < 0.0) fail("lengths, mass per length and resistance must be finite and >= 0");
    if (!(dp.line_length > 0.0) || !(dp.mass_per_length > 0.0)) fail("line_length and mass_per_length must be > 0");
    if (!(model.bodies[static_cast<std::size_t>(dp.bag)].mass > dp.mass_per_length * dp.fullLength()))
      fail("the bag's mass must exceed the mass it pays out, m̄ (line_length + canopy_length)");
    if (dp.inflate != -1) {
      if (dp.inflate < 0 || dp.inflate >= static_cast<int>(model.parachutes.size())) fail("inflates no such parachute");
      const Parachute& pc = model.parachutes[static_cast<std::size_t>(dp.inflate)];
      if (pc.body != dp.bag) fail("the parachute it inflates must be the bag's canopy");
      if (pc.initial_phase != CanopyPhase::Packed || std::isfinite(pc.inflation_start))
        fail("the parachute it inflates must start packed, without inflation_start");
    }
    const int line = model.cable_line_of[static_cast<std::size_t>(dp.vbody)];
    if (line >= 0) {
      const double full = dp.start_length + dp.fullLength();
      if (std::abs(model.lines[static_cast<std::size_t>(line)].length - full) > 1e-9 * std::max(1.0, full))
        fail("the line along its cable must have the length start_length + line_length + canopy_length");
    }
  }
}

}  // namespace ppsim
