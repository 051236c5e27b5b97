// Initial conditions given as global positions, velocities, attitudes and body rates of the real
// bodies, converted into q and q̇ of the virtual bodies (base to tip). Stage switches will use the
// same mapping.
#pragma once
#include <string>
#include <vector>

#include "core/model.hpp"
#include "core/state.hpp"

namespace ppsim {

struct BodyInitial {
  bool given = false;
  Vector3d position = Vector3d::Zero();  // CoM, global [m]
  Vector3d velocity = Vector3d::Zero();  // CoM, global [m/s]
  bool has_attitude = false;
  Matrix3d attitude = Matrix3d::Identity();  // body → global
  bool has_rate = false;
  Vector3d body_rate = Vector3d::Zero();  // angular velocity in body axes [rad/s]
};

struct VirtualBodyInitial {
  bool given = false;
  Vector3d q = Vector3d::Zero();   // [rad] / [m]
  Vector3d qd = Vector3d::Zero();  // [rad/s] / [m/s]
};

struct InitialConditions {
  std::vector<BodyInitial> bodies;          // one per real body
  std::vector<VirtualBodyInitial> vbodies;  // one per virtual body
};

// The state of the initial conditions (base to tip). Throws ModelError (core/errors.hpp) when it cannot be
// represented: part Body with the key of the offending value (position, velocity, attitude_deg,
// body_rate_deg), or part VirtualBody with no key when a virtual body has no initial state at all.
State makeInitialState(const Model& model, const InitialConditions& ic);

}  // namespace ppsim
