// Small fixed-size helpers: skew matrices and elementary rotations.
// Frames: a rotation R "turns body components into parent/global ones" (v_N = R v_B).
#pragma once
#include <Eigen/Dense>

namespace ppsim {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix63d = Eigen::Matrix<double, 6, 3>;

// S(v): S(v) x = v × x.
inline Matrix3d skew(const Vector3d& v) {
  Matrix3d s;
  s << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return s;
}

inline Matrix3d rotX(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Matrix3d r;
  r << 1, 0, 0, 0, c, -s, 0, s, c;
  return r;
}
inline Matrix3d rotY(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Matrix3d r;
  r << c, 0, s, 0, 1, 0, -s, 0, c;
  return r;
}
inline Matrix3d rotZ(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Matrix3d r;
  r << c, -s, 0, s, c, 0, 0, 0, 1;
  return r;
}

// Attitude as (roll γ about X, pitch ϑ about Z, yaw φ about Y): R = Ry(yaw)·Rz(pitch)·Rx(roll),
// the same sequence as the euler VGC (Table 2). Returns (roll, yaw, pitch) in VGC order (γ, φ, ϑ).
Vector3d eulerVgcFromRotation(const Matrix3d& r);
inline Matrix3d rotationFromEulerVgc(const Vector3d& gpt) { return rotY(gpt[1]) * rotZ(gpt[2]) * rotX(gpt[0]); }

}  // namespace ppsim
