// Initial conditions given as global positions, velocities, attitudes and body rates of the real
// bodies, converted into q and q̇ of the virtual bodies (base to tip). Stage switches will use the
// same mapping.
#pragma once
#include <stdexcept>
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

// Thrown when the requested state cannot be represented; names the body (real, or virtual if body < 0).
class InitialStateError : public std::runtime_error {
 public:
  InitialStateError(int body_, int vbody_, const std::string& what) : std::runtime_error(what), body(body_), vbody(vbody_) {}
  int body, vbody;
};

State makeInitialState(const Model& model, const InitialConditions& ic);

}  // namespace ppsim
