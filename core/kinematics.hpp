// Kinematics of the virtual-body tree, Eqs. (1)-(4), in the recursive form of KANE.md.
#pragma once
#include "core/data.hpp"
#include "core/model.hpp"
#include "core/state.hpp"

namespace ppsim {

// Table 2 for one virtual body: joint rotation R_J (parent → child), offset h (child frame), H^Ω, H^h
// and dH^Ω/dt, with the columns of locked components zeroed.
struct JointTerms {
  Matrix3d RJ, HO, Hh, dHO;
  Vector3d h;
};
JointTerms computeJointTerms(const VirtualBody& vb, const Vector3d& q, const Vector3d& qd);

// Fills data.kin: R, p, v, ω, r_a, r_h, S_J, c_J and the singular cosines for every virtual body (base to tip):
// what the fast path reads.
void computeKinematics_BaseToTip(const Model& model, Data& data, const State& state);

// Fills data.kin's quantities at each virtual body's origin from those at its joint point: S, c and σ, η
// (Eqs. 2, 4 at q̈ = 0). Only the reference path, inverse dynamics and tests read them, so the fast path does
// not compute them. Needs computeKinematics_BaseToTip first.
void computeOriginKinematics(const Model& model, Data& data);

// Fills data.partials: α_i, β_i (Eqs. 1, 3), 3 × 3n each, non-zero only in ancestor columns, and, first,
// computeOriginKinematics. Needs computeKinematics_BaseToTip first.
void computePartials_BaseToTip(const Model& model, Data& data);

// Position, velocity and velocity-product acceleration of a point fixed in virtual body i
// (c in i's frame), or of a ground point (i = -1, c global).
struct PointKinematics {
  Vector3d r;  // R_i c, from the origin of i [m]
  Vector3d p;  // global position [m]
  Vector3d v;  // global velocity [m/s]
};
PointKinematics findPointKinematics(const Data& data, int vbody, const Vector3d& c);

}  // namespace ppsim
