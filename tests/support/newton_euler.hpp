// Independent reference formulation for tests: a small Newton–Euler simulator
// in Cartesian coordinates (bodies connected by elastic lines), integrated
// with classic fixed-step RK4.  It deliberately shares no code with ppsim core
// so that it can serve as an oracle.  Depends only on Eigen 3.4.
//
// Units: SI throughout (m, kg, s, N, N m, rad).
//
// Frames:
//   * Global frame: X forward, Y up, Z = X x Y (right-handed, inertial).
//   * Body frame: origin at the body's centre of mass (CoM), axes fixed in the
//     body.  The attitude quaternion q maps body-frame vectors to the global
//     frame: x_global = q * x_body (i.e. R = q.toRotationMatrix()).
//
// Equations of motion for each free body:
//   Newton–Euler equations (Euler's rigid-body equations), rotation in body axes:
//     m dv/dt        = sum F                      (global frame)
//     J_B dw_B/dt    = M_B - w_B x (J_B w_B)      (body frame, about the CoM)
//     dp/dt          = v
//     dq/dt          = 0.5 * q ⊗ (0, w_B)
// A body whose inertia tensor is exactly zero is a point mass: its rotation is
// not integrated (q and w_B keep their initial values, torques are ignored).
//
// Added mass (Fossen, Handbook of Marine Craft Hydrodynamics and Motion Control, 2011, §6.3 and §10.3):
// a rigid body with a 6 x 6 added-mass matrix M_A (body axes, about its CoM, linear first: nu = [v_B; w_B])
// in a current of global velocity w(p, t) obeys, in body axes,
//     (M_RB + M_A) dnu/dt + C_RB(nu) nu + C_A(nu_r) nu_r - M_A dnu_c/dt = tau
//   M_RB = diag(m I, J_B),  C_RB(nu) nu = [m w_B x v_B;  w_B x (J_B w_B)],
//   nu_c = [R^T w; 0],  nu_r = nu - nu_c,  dnu_c/dt = [R^T dw/dt - w_B x (R^T w); 0]
//   C_A(nu_r) = [[0, -S(A11 nu_r1 + A12 nu_r2)], [-S(A11 nu_r1 + A12 nu_r2), -S(A21 nu_r1 + A22 nu_r2)]]
// (dw/dt the current's rate along the body's path; nu_c's rotational part is zero: the current does not
// rotate). tau holds the external force and torque in body axes.
#pragma once

#include <Eigen/Dense>

#include <functional>
#include <vector>

namespace ppsim::ref {

/// Index used in LineEnd::body to denote the ground (a fixed global point).
inline constexpr int kGround = -1;

/// A body.  All vectors are expressed in the frame stated next to them.
struct Body {
  double mass = 1.0;                                             ///< [kg], > 0 unless fixed
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();             ///< J_B about CoM, body frame [kg m^2]; zero => point mass
  Eigen::Vector3d position = Eigen::Vector3d::Zero();            ///< p: CoM position, global [m]
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();            ///< v: CoM velocity, global [m/s]
  Eigen::Quaterniond attitude = Eigen::Quaterniond::Identity();  ///< q: body -> global (normalised on add)
  Eigen::Vector3d omega = Eigen::Vector3d::Zero();               ///< w_B: angular velocity, body frame [rad/s]
  Eigen::Vector3d external_force = Eigen::Vector3d::Zero();      ///< constant force at CoM, global [N]
  Eigen::Vector3d external_torque = Eigen::Vector3d::Zero();     ///< constant torque, global [N m]
  bool fixed = false;  ///< fixed bodies never move; their velocities are treated as zero
  /// M_A: Fossen's added-mass matrix, body axes about the CoM, linear first [kg, kg m, kg m^2];
  /// zero: none. Only for rigid (non-point-mass) bodies.
  Eigen::Matrix<double, 6, 6> added_mass = Eigen::Matrix<double, 6, 6>::Zero();

  /// True if the inertia tensor is exactly zero (rotation not integrated).
  bool isPointMass() const { return inertia.isZero(0.0); }
};

/// One end of a line.
struct LineEnd {
  int body = kGround;  ///< body index, or kGround (-1)
  /// If body >= 0: attachment point in that body's frame, relative to its CoM [m].
  /// If body == kGround: fixed attachment point in the global frame [m].
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
};

/// Elastic link (spring-damper) between two points.
/// With d = pB - pA, l = |d|, u = d / l, ldot = u . (vB - vA) (point velocities
/// v + w x r), the force magnitude is f = k (l - L0) + c ldot.
///   tension_only: f = 0 if l <= L0, else max(f, 0).
///   two-sided:    f as is (may be negative = push).
/// Force +f u acts at A's point and -f u at B's point (a stretched line pulls
/// the ends together); it also produces torques about each body's CoM.
struct Line {
  LineEnd a;
  LineEnd b;
  double stiffness = 0.0;    ///< k  [N/m]
  double damping = 0.0;      ///< c  [N s/m]
  double free_length = 0.0;  ///< L0 [m]
  bool tension_only = true;
};

/// Multibody system integrated with fixed-step classic RK4.
class System {
 public:
  System() = default;

  /// Adds a body and returns its index.  Throws std::invalid_argument if a
  /// non-fixed body has mass <= 0, or if a non-zero inertia is not symmetric
  /// positive definite.  The quaternion is normalised.
  int addBody(const Body& body);

  /// Adds a line and returns its index.  Throws std::out_of_range for a bad
  /// body index and std::invalid_argument for negative k, c or L0.
  int addLine(const Line& line);

  /// The current (wind) the added mass moves in: velocity w(p, t) [m/s] and its rate along a path through
  /// p with velocity v, dw/dt = dw/dt|_p + (grad w) v [m/s^2], both global. Default: still air.
  using WindFunction = std::function<Eigen::Vector3d(const Eigen::Vector3d& p, double t)>;
  using WindRateFunction = std::function<Eigen::Vector3d(const Eigen::Vector3d& p, const Eigen::Vector3d& v, double t)>;
  void setWind(WindFunction wind, WindRateFunction rate) {
    wind_ = std::move(wind);
    wind_rate_ = std::move(rate);
  }

  /// Gravity acceleration vector, global [m/s^2]; default (0, -9.80665, 0).
  void setGravity(const Eigen::Vector3d& g) { gravity_ = g; }
  const Eigen::Vector3d& gravity() const { return gravity_; }

  /// One classic RK4 step of size h [s]; quaternions renormalised afterwards.
  void step(double h);

  /// Integrates from time() to t_end using n = ceil((t_end - time()) / h)
  /// equal steps (each of size <= h, == h when the span is a multiple of h).
  /// Does nothing if t_end <= time().  Afterwards time() == t_end exactly.
  void advance(double t_end, double h);

  /// Simulated time [s] (starts at 0).
  double time() const { return time_; }

  int bodyCount() const { return static_cast<int>(bodies_.size()); }
  int lineCount() const { return static_cast<int>(lines_.size()); }
  const Body& body(int i) const;  ///< current state of body i (throws std::out_of_range)
  const Line& line(int i) const;  ///< line definition (throws std::out_of_range)

  /// Global position [m] / velocity [m/s] of a body-frame point r (relative to CoM).
  Eigen::Vector3d pointPosition(int body, const Eigen::Vector3d& r_body) const;
  Eigen::Vector3d pointVelocity(int body, const Eigen::Vector3d& r_body) const;

  /// Sum over free bodies of 0.5 m |v|^2 + 0.5 w_B . (J_B w_B)  [J].
  double kineticEnergy() const;
  /// Gravity (-m g . p over free bodies) plus elastic energy of the lines
  /// (0.5 k (l - L0)^2 when l > L0, or always if two-sided)  [J].
  double potentialEnergy() const;
  double totalEnergy() const { return kineticEnergy() + potentialEnergy(); }

  /// Sum over free bodies of m v, global [kg m/s].
  Eigen::Vector3d linearMomentum() const;
  /// Angular momentum about a fixed global point `about`, global frame
  /// [kg m^2/s]: sum over free bodies of m (p - about) x v + R J_B w_B.
  Eigen::Vector3d angularMomentum(const Eigen::Vector3d& about) const;

  /// Current line force magnitude f [N] (positive = tension), as defined in Line.
  double lineTension(int i) const;
  /// Current line length l [m].
  double lineLength(int i) const;

 private:
  // Integrated state of one body (also used for its time derivative).
  struct State {
    Eigen::Vector3d p;
    Eigen::Vector3d v;
    Eigen::Vector4d q;  // quaternion coefficients (x, y, z, w)
    Eigen::Vector3d w;  // body frame
  };
  // Kinematics and force of one line evaluated on a given state.
  struct LineEval {
    Eigen::Vector3d rA, rB;  // lever arms from CoM to attachment, global (zero for ground)
    Eigen::Vector3d u;       // unit vector A -> B
    double length = 0.0;
    double length_rate = 0.0;
    double force = 0.0;  // f (positive = tension)
  };

  // R[i]: body i's rotation body -> global on state s (rotations()); computed once per derivative.
  LineEval evalLine(const Line& line, const std::vector<State>& s, const std::vector<Eigen::Matrix3d>& R) const;
  LineEval evalLine(const Line& line, const std::vector<State>& s) const;
  static void rotations(const std::vector<State>& s, std::vector<Eigen::Matrix3d>& R);
  void derivative(const std::vector<State>& s, std::vector<State>& ds);
  // Fossen's body-axes equation (file comment) for a body with added mass; force, torque global.
  void addedMassDerivative(const Body& b, const State& s, const Eigen::Matrix3d& R, const Eigen::Vector3d& force,
                           const Eigen::Vector3d& torque, State& d) const;
  void loadState(std::vector<State>& s) const;
  void ensureScratch();

  std::vector<Body> bodies_;
  std::vector<Eigen::Matrix3d> inv_inertia_;  // zero for point masses
  std::vector<Line> lines_;
  Eigen::Vector3d gravity_{0.0, -9.80665, 0.0};
  WindFunction wind_;
  WindRateFunction wind_rate_;
  double time_ = 0.0;
  double stage_time_ = 0.0;  // the time of the state being differentiated (RK4 stage)

  // RK4 scratch buffers (resized only when the body count changes).
  std::vector<State> y0_, ytmp_, k1_, k2_, k3_, k4_;
  std::vector<Eigen::Vector3d> force_, torque_;  // global, torque about CoM
  std::vector<Eigen::Matrix3d> rot_;             // body -> global of the state being differentiated
};

}  // namespace ppsim::ref
