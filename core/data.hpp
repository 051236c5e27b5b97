// The workspace of one evaluation: every buffer the algorithms need, sized once by Data(const Model&)
// and reused each step (no allocation in the hot path). Split by concern.
//
// Names: R = H_{0,i}; p, v: origin position/velocity; w = ω; sigma, eta = σ, η (Eqs. 2, 4); all global.
#pragma once
#include <vector>

#include <Eigen/Dense>

#include "core/model.hpp"

namespace ppsim {

using Matrix3Xd = Eigen::Matrix<double, 3, Eigen::Dynamic>;

// Whether column c of a joint's S_J (below) is angular (from H^Ω, rows 0-2) rather than linear (from H^h,
// rows 3-5): Table 2's H^Ω and H^h have no non-zero column in common.
constexpr bool isAngularColumn(VgcType t, int c) { return t == VgcType::Euler || (t == VgcType::Cable && c != 1); }

struct KinematicsData {
  std::vector<Matrix3d> R;           // H_{0,i}
  std::vector<Vector3d> p, v, w;     // origin position [m], velocity [m/s], ω [rad/s]
  std::vector<Vector3d> sigma, eta;  // ω̇ = βq̈ + σ, v̇ = αq̈ + η at q̈ = 0 [rad/s^2], [m/s^2] (computeOriginKinematics)
  std::vector<Vector3d> r_a, r_h;    // R_p a_i and R_i h(q_i), global [m]
  std::vector<Matrix63d> S;          // motion subspace at the child origin, global (angular on top)
                                     // (computeOriginKinematics)
  std::vector<Matrix63d> S_J;        // the same at the joint point p_i − r_h: [R H^Ω; R H^h]; each column
                                     // is purely angular or purely linear (Table 2)
  std::vector<Vector6d> c;           // velocity-product acceleration of i relative to its parent's motion
                                     // (computeOriginKinematics)
  std::vector<Vector6d> c_J;         // the same at the joint point
  std::vector<double> cos_singular;  // cos γ (cable), cos ϑ (euler), 1 (cartesian): zero at the
                                     // coordinate singularity
  explicit KinematicsData(int n);
};

// α_i, β_i (3 × 3n) of Eqs. (1), (3): the explicit partial velocities used by the reference solver.
struct PartialsData {
  std::vector<Matrix3Xd> alpha, beta;
  explicit PartialsData(int n);
};

struct ForceData {
  std::vector<Vector6d> wrench;  // applied wrench about each virtual-body origin: (torque [N m], force [N]), global
  Eigen::VectorXd tau;           // generalized forces applied directly (Eq. 18), dim 3n
  std::vector<double> line_length, line_rate, line_tension;  // [m], [m/s], [N]
  // Per contact pair, in the order of forEachContactPair (core/contact.hpp): overlap δ (< 0: apart by −δ)
  // [m], its rate δ̇ [m/s], the push F ≥ 0 [N] (Eq. 24).
  std::vector<double> contact_depth, contact_rate, contact_force;
  double potential = 0.0;  // potential energy of gravity, elastic lines and contact [J]
  double power_nc = 0.0;   // power of non-conservative forces (damping, applied loads) [W]
  ForceData(int n, int nlines, int npairs = 0);
};

struct DynamicsData {
  // Reference path: λ q̈ = μ (Eqs. 9-12).
  Eigen::MatrixXd lambda;
  Eigen::VectorXd mu;
  Eigen::LLT<Eigen::MatrixXd> llt;
  // Fast path: articulated-body recursion (Featherstone RBDA ch. 7), run about the joint points
  // J_i = p_i − r_h where the motion subspace S_J is sparse.
  std::vector<Matrix6d> Ia;    // articulated inertia about J_i, global (a root's: only the columns its S_J reads)
  std::vector<Vector6d> pa;    // articulated bias wrench about J_i
  std::vector<Matrix63d> U;    // Ia S_J
  std::vector<Matrix3d> Dinv;  // (S_Jᵀ Ia S_J)⁻¹
  std::vector<Vector3d> u;     // τ − S_Jᵀ pa
  std::vector<Vector6d> A_J;   // spatial acceleration at J_i
  std::vector<Vector6d> A;     // spatial acceleration (ω̇, v̇ of origin), by computeInverseDynamics
  std::vector<Matrix6d> M_J;   // rigid + apparent inertia of the bodies on i, about J_i = p_i − r_h
  std::vector<Vector6d> bias;  // their velocity-product inertia wrench, about the origin (both by computeBodyInertias;
                               // evaluate() writes them into Ia, pa directly)
  Eigen::VectorXd qdd;         // result, dim 3n
  DynamicsData(int n);
};

// The mass properties of the real bodies as they are now: the model's values, changed by the parts whose
// mass varies (a deployment bag paying out, a canopy's apparent mass growing as it inflates). Reset from
// the model and updated at the start of every evaluation (updateBodyProperties in dynamics.hpp).
struct BodyData {
  std::vector<double> mass;                 // [kg]
  std::vector<Matrix3d> added_mass;         // translational apparent mass, virtual-body axes [kg]
  std::vector<Matrix3d> added_inertia;      // rotational apparent mass, virtual-body axes [kg m^2]
  std::vector<Vector6d> added_wrench;       // the apparent mass's velocity terms at the CoM, (M_v [N m], F_v [N]),
                                            // global (computeApparentMassTerms, core/apparent_mass.hpp)
  std::vector<double> contact_radius;       // radius of the contact sphere (Eq. 24) [m]; 0: none
  std::vector<double> contact_radius_rate;  // its time derivative [m/s] (an inflating canopy grows)
  explicit BodyData(const Model& m);
};

struct Data {
  BodyData body;
  std::vector<CanopyData> canopies;  // per model parachute: airspeed and inflation now (parachute.hpp)
  KinematicsData kin;
  PartialsData partials;
  ForceData forces;
  DynamicsData dyn;
  explicit Data(const Model& m);
};

}  // namespace ppsim
