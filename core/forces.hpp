// Force elements (gravity, elastic lines, applied loads). Each adds point forces and torques into one
// accumulator, data.forces.wrench (about the virtual-body origins, global), or generalized forces into
// data.forces.tau, and adds its potential energy and non-conservative power.
#pragma once
#include "core/data.hpp"
#include "core/model.hpp"
#include "core/state.hpp"

namespace ppsim {

// Eqs. (5)-(6): a force F [N] at a point of virtual body i, r = R_i c from its origin [m], enters the
// generalized forces as α_Pᵀ F = α_iᵀ F + β_iᵀ (r × F); here it is accumulated as a wrench about the origin.
inline void addPointForce(Data& data, int vbody, const Vector3d& r, const Vector3d& force) {
  if (vbody < 0) return;  // the ground takes it
  // Added as the pairs (0, 1), (2, 3), (4, 5) that the solvers read back as packets (a packet load across two
  // narrower stores stalls store forwarding).
  const Vector3d n = r.cross(force);
  auto& w = data.forces.wrench[vbody];
  w.segment<2>(0) += Eigen::Vector2d(n.x(), n.y());
  w.segment<2>(2) += Eigen::Vector2d(n.z(), force.x());
  w.segment<2>(4) += Eigen::Vector2d(force.y(), force.z());
}
inline void addTorque(Data& data, int vbody, const Vector3d& torque) {
  if (vbody < 0) return;
  data.forces.wrench[vbody].head<3>() += torque;
}

// Resets the accumulators and applies every force element of the model. Needs the kinematics and the body
// properties of `state` (updateBodyProperties, core/dynamics.hpp: the canopies' cache Data::canopies, which
// the parachutes' force element reads; without it a canopy looks packed). evaluate() runs them in order.
void computeForces(const Model& model, Data& data, const State& state);
// What a trajectory row reads of the forces, as computeForces leaves it: the lines' lengths and tensions
// (Eqs. 13-18) and the potential energy (gravity, elastic lines, contacts), summed in computeForces' order, so
// bit-identical to its values. The aerodynamic, applied and deployment loads are left out, and with them the
// wrenches and power_nc: not for the equations of motion.
void computeOutputForces(const Model& model, Data& data, const State& state);

// Eq. (13) with the tension-only rule of the Line docs: tension [N] for length ℓ and rate ℓ̇.
double findLineTension(const Line& line, double length, double rate);
// The elastic part f_el(e) [N] at stretch e = ℓ − ℓ0 [m]: k·e, or the line's load–elongation table
// (linear between rows, the last segment extended beyond the last row; 0 for e ≤ 0).
double findLineElasticForce(const Line& line, double stretch);
// Its potential ∫_0^e f_el de [J]: ½ k e², or the integral of the table (0 for a table line at e ≤ 0).
double findLineElasticEnergy(const Line& line, double stretch);

// The elastic energy line l stores now [J] (its share of data.forces.potential, from computeForces'
// line_length): findLineElasticEnergy of its stretch while it is taut (or two-sided), 0 if slack or cut.
double findLineStoredEnergy(const Model& model, const Data& data, const State& state, int line);

// Whether line l's tension (data.forces.line_tension, from computeForces) has reached its breaking
// strength. Its implicit event "<line>.broke" cuts the line then (core/events.hpp, State::discrete.line_cut).
bool lineReachesBreaking(const Model& model, const Data& data, int line);
// breaking strength − tension [N]: positive while line l holds, zero when it breaks, a continuous
// function to locate that instant inside a step; +inf for a line without a breaking strength.
double findLineBreakingMargin(const Model& model, const Data& data, int line);

}  // namespace ppsim
