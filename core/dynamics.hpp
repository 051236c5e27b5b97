// Kane's equation λ q̈ = μ (Eqs. 9-12), two ways: the paper's explicit assembly and Cholesky solve
// (the reference), and an O(n) articulated-body recursion over the tree (the fast path). Both use the
// same kinematics and force accumulators; tests hold them equal.
#pragma once
#include <string>

#include "core/data.hpp"
#include "core/model.hpp"
#include "core/state.hpp"

namespace ppsim {

enum class Solver { Articulated, Reference };

// The mass properties of the real bodies now (data.body): the model's values, plus each canopy's apparent
// mass for its inflation state (addCanopyApparentMass), and the canopies' contact spheres, which grow with
// their drag area (updateCanopyContactSpheres). Needs the kinematics (the air density where the
// canopy is); no other kinematic quantity depends on it, so evaluate() runs it right after them.
void updateBodyProperties(const Model& model, Data& data, const State& state);

// Fills data.dyn.M_J and data.dyn.bias: the rigid + apparent inertia of the real bodies on each virtual
// body about its joint point J_i = p_i − r_h (6 × 6, global, angular first) and their velocity-product
// inertia wrench about its origin p_i, less the apparent mass's velocity terms (data.body.added_wrench).
void computeBodyInertias(const Model& model, Data& data);

// Eqs. (9)-(12): λ = Σ α_Pᵀ(mI + M_a)α_P + βᵀ(J + J_a)β and μ, with unit rows for locked components; μ
// takes the apparent mass's velocity terms (M_v, F_v) at P through β_iᵀ and α_Pᵀ (KANE.md).
// Needs kinematics, partials, forces and the apparent-mass terms (computeApparentMassTerms).
void computeMassMatrixAndBias_Reference(const Model& model, Data& data);

// Solves λ q̈ = μ by Cholesky into data.dyn.qdd. Throws SimulationError if λ is not positive definite.
void solveAccelerations_Reference(const Model& model, Data& data, double t);

// Articulated-body recursion (RBDA ch. 7) into data.dyn.qdd. Needs kinematics, forces, body inertias (a model of one
// cartesian root: the apparent-mass terms instead, as it sums its translational inertia from the bodies itself).
// Throws SimulationError naming the body and coordinate where a joint inertia is singular.
void computeAccelerations_Articulated(const Model& model, Data& data, double t);

// Throws SimulationError if a VGC is at a coordinate singularity (findCoordinateSingularity, core/model.hpp).
void checkCoordinateSingularities(const Model& model, const State& state);

// One evaluation, in the only order there is: kinematics → singularity check (from the cosines the
// kinematics computed) → body properties → forces → apparent-mass velocity terms → inertias →
// accelerations. The result is data.dyn.qdd. The articulated path computes the inertias straight into the
// recursion's I^A and p^A (data.dyn.M_J and bias are not written); a model of one cartesian root skips them (its
// special case sums the translational inertia it needs itself), and so does the reference path, which never reads
// them (computeInverseDynamics computes them itself).
void evaluate(const Model& model, Data& data, const State& state, Solver solver = Solver::Articulated);

// Inverse dynamics (recursive Newton-Euler): the generalized forces Φᵀ(M A + b − W) − τ that the
// given q̈ requires, i.e. λ q̈ − μ. Needs kinematics, forces and the apparent-mass terms; computes the inertias
// (computeBodyInertias) and writes data.dyn.A.
Eigen::VectorXd computeInverseDynamics(const Model& model, Data& data, const Eigen::VectorXd& qdd);

// Mechanical energy and momentum of the real bodies (needs kinematics; potential needs forces).
double computeKineticEnergy(const Model& model, const Data& data);                             // [J], apparent mass included
Vector3d computeLinearMomentum(const Model& model, const Data& data);                          // [kg m/s], rigid mass only
Vector3d computeAngularMomentum(const Model& model, const Data& data, const Vector3d& about);  // [kg m^2/s]

// Name of DOF k as "body.component", for messages.
std::string describeDof(const Model& model, int k);

}  // namespace ppsim
