// The constant description of a parachute-payload system (paper §II.B): a tree of virtual bodies,
// the real bodies riding on them, and the force elements. Built once (from a config or in code),
// checked by finalize(), then shared read-only by every simulator and thread.
//
// Frames: global frame 0 has X along the release heading, Y up, Z = X × Y. Every virtual body i
// has its own frame; R_i = H_{0,i} turns its components into global ones.
#pragma once
#include <array>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "core/deployment.hpp"
#include "core/environment.hpp"
#include "core/errors.hpp"
#include "core/math.hpp"
#include "core/parachute.hpp"

namespace ppsim {

// Table 2, plus `cartesian` (x, y, z) for a translating root: H^Ω = 0, H^h = I (documented extension).
enum class VgcType { Cable, Euler, Cartesian };

const char* vgcTypeName(VgcType t);
// The names of the three components of a VGC type: cable (gamma, d, theta), euler (gamma, phi, theta),
// cartesian (x, y, z).
const std::array<const char*, 3>& vgcComponentNames(VgcType t);
// Whether component k of type t is an angle (rad) rather than a length (m).
bool vgcComponentIsAngle(VgcType t, int k);

struct VirtualBody {
  std::string name;
  int parent = -1;                     // L(i); -1 is the global frame 0. Always parent < own index.
  Vector3d attach = Vector3d::Zero();  // a_i: attachment point in the parent's frame [m]
  VgcType type = VgcType::Cartesian;
  std::array<bool, 3> locked{};           // a locked component keeps its initial value; its column is removed
  Matrix3d mount = Matrix3d::Identity();  // constant joint-frame rotation: R_i = R_p · mount · R_J(q_i); lets a
                                          // cable or euler VGC be aimed away from its singular directions
};

// A rigid body or point mass riding on one virtual body (the map matrices H_{b,h}).
// How `ppsim view` draws a body (docs/view.md); the dynamics never read it. Default: a canopy as its
// canopy, a body with inertia as the uniform box of that inertia and mass, a point mass or a deployment bag as a
// small sphere.
enum class BodyShapeKind { Default, Box, Sphere };
struct BodyShape {
  BodyShapeKind kind = BodyShapeKind::Default;
  Vector3d size = Vector3d::Zero();  // Box: edge lengths along the body axes [m]; Sphere: x() the radius [m]
};

struct RealBody {
  std::string name;
  int vbody = -1;
  double mass = 0.0;                          // [kg]
  Vector3d com = Vector3d::Zero();            // centre of mass in the virtual body's frame [m]
  Matrix3d inertia = Matrix3d::Zero();        // about the CoM, virtual-body axes [kg m^2]; zero: point mass
  Matrix3d added_mass = Matrix3d::Zero();     // translational apparent mass, virtual-body axes [kg]
  Matrix3d added_inertia = Matrix3d::Zero();  // rotational apparent mass, virtual-body axes [kg m^2]
  // Staged runs: a body new in this stage starts at the position and velocity of body `appears_at` of
  // the previous stage, plus `appear_offset` (global) [m]; empty: at its own configured state.
  std::string appears_at;
  Vector3d appear_offset = Vector3d::Zero();
  double contact_radius = 0.0;                 // radius of its contact sphere (Eq. 24) [m]; 0: none
  Vector3d contact_center = Vector3d::Zero();  // centre of that sphere in the virtual body's frame [m]
  BodyShape shape;                             // for the view only
};

// A point fixed in a virtual body (point in that body's frame), or in the ground (vbody = -1, global point).
struct Endpoint {
  int vbody = -1;
  Vector3d point = Vector3d::Zero();  // [m]
};

// A non-linear load–elongation curve of a line: tension force[i] [N] at elongation[i] = ℓ − ℓ0 [m],
// linear between rows and, beyond the last row, along the last segment. elongation[0] = 0 and
// force[0] = 0 (a line is slack below ℓ0), elongations increasing, forces non-decreasing.
// Its potential is the integral ∫_0^e f de (piecewise quadratic).
struct LoadElongationTable {
  std::vector<double> elongation;  // [m]
  std::vector<double> force;       // [N]
  bool empty() const { return elongation.empty(); }
};

// Elastic line (Eqs. 13, 28-31). Tension only unless tension_only = false (a two-sided spring, used for
// validation against spring-damper references). f = f_el(ℓ − ℓ0) + c·ℓ̇ while ℓ > ℓ0, clamped at 0 so a
// line never pushes: when damping would make f < 0 on a stretched line that shortens fast, f = 0.
// f_el(e) = k·e, or the load–elongation table when one is given (then k is unused; tension-only lines only).
struct Line {
  std::string name;
  Endpoint a, b;           // +f·u acts at a, −f·u at b, u from a to b
  double stiffness = 0.0;  // k [N/m]
  double damping = 0.0;    // c [N s/m]
  double length = 0.0;     // ℓ0, unstretched length [m]
  bool tension_only = true;
  int cable_vbody = -1;       // >= 0: the line runs along this cable VGC's d (Eq. 18); a, b are then
                              // its parent attachment and its origin
  LoadElongationTable table;  // non-empty: replaces k·(ℓ − ℓ0)
  double breaking_strength = std::numeric_limits<double>::infinity();  // [N]; the line breaks at this tension
};

// Penalty contact between canopies (Eqs. 24-26): the contact spheres (RealBody::contact_radius,
// contact_center) of every pair of `bodies` push apart with F = (K·δⁿ + D·δ̇)·u when they overlap by δ,
// never pulling. Two bodies make one pair; a group of more makes every pair.
struct Contact {
  std::string name;
  std::vector<int> bodies;  // real bodies, at least 2, distinct, each with a contact sphere
  double stiffness = 0.0;   // K [N/m^n]
  double damping = 0.0;     // D [N s/m]
  double exponent = 1.0;    // n [1], >= 1
};

// A constant force and torque on a virtual body: force applied at `point` (virtual-body frame).
struct AppliedLoad {
  std::string name;
  int vbody = 0;
  Vector3d point = Vector3d::Zero();   // [m]
  Vector3d force = Vector3d::Zero();   // [N]
  Vector3d torque = Vector3d::Zero();  // [N m]
  bool body_frame = false;             // force and torque in the virtual body's axes (else global)
};

// Aerodynamic drag of a body on its wind-relative velocity v_r = v_P − w(P): F = −½ ρ |v_r| v_r (C_D S),
// applied at the centre of pressure P (a point of the virtual body). The paper's assumption 1 (§II.A).
struct BodyDrag {
  std::string name;  // the body's name
  int vbody = 0;
  Vector3d point = Vector3d::Zero();  // centre of pressure, virtual-body frame [m]
  double drag_area = 0.0;             // C_D S [m^2]
};

// Aerodynamics of a payload from coefficient tables against the total angle of attack, with rate
// damping: the shared form of core/aero.hpp with e = −a. On the velocity v_r of `point` relative to the
// wind there (V = |v_r|, q = ½ ρ V², ρ at `point`), with the nose axis a (unit):
//   α = ∠(a, v_r) ∈ [0, π],   n = −v_r⊥/|v_r⊥|,  v_r⊥ = v_r − (v_r·a) a   (the crossflow direction)
//   F = q S (−C_A(α) a + C_N(α) n)                                     at `point`
//   M = q S L [C_m(α) (a × n) + (L / 2V) (C_mq ω⊥ + C_lp (ω·a) a)],    ω⊥ = ω − (ω·a) a
// So C_A > 0 is a drag at α = 0, C_m > 0 turns the nose away from v_r (static stability: dC_m/dα < 0),
// and C_mq < 0, C_lp < 0 damp the pitch/yaw and the roll rate. At α = 0 or π the normal force and the
// C_m moment are zero (n is undefined there).
struct BodyAero {
  std::string name;  // the body's name
  int vbody = 0;
  Vector3d point = Vector3d::Zero();       // moment reference point, virtual-body frame [m]
  Vector3d axis = Vector3d::UnitX();       // a: the nose, virtual-body frame (unit)
  double reference_area = 0.0;             // S [m^2]
  double reference_length = 0.0;           // L [m]
  CoefficientTable axial, normal, moment;  // C_A, C_N, C_m against α [1]; normal and moment may be empty (zero)
  double cmq = 0.0;                        // C_mq [1/rad], on ω⊥ L/(2V)
  double clp = 0.0;                        // C_lp [1/rad], on (ω·a) L/(2V)
};

// A named event (§IV: the script that changes the system during the drop). It fires once, when its
// trigger function g (core/events.hpp) rises through zero; the instant is located inside the step. Its
// firing is a key time; its actions change the discrete state (or end the run).
enum class TriggerKind {
  Time,               // t reaches `value` [s]
  After,              // `value` [s] after event `event` fired
  Altitude,           // body `body`'s mass centre descends to `value` [m] above the ground
  LineStretch,        // line `line` reaches its unstretched length (slack to taut)
  LineForce,          // line `line`'s tension rises to `value` [N]
  Speed,              // body `body`'s speed falls to (below) or rises to (!below) `value` [m/s]
  GroundContact,      // body `body`'s mass centre reaches `value` [m] above the ground (its clearance)
  InflationComplete,  // parachute `parachute` has filled to full (known once its last filling starts)
  LineBreak,          // line `line`'s tension reaches its breaking_strength: the implicit event "<line>.broke"
                      // (addLineBreakEvents, core/events.hpp), which cuts the line; never written in a config
};
struct Event {
  std::string name;
  TriggerKind trigger = TriggerKind::Time;
  double value = 0.0;
  int event = -1;      // After: the event it follows
  int body = -1;       // Altitude, Speed, GroundContact: a real body
  int line = -1;       // LineStretch, LineForce, LineBreak
  int parachute = -1;  // InflationComplete
  bool below = true;   // Speed: fires when the speed falls below value (else rises above it)
  // Actions.
  std::vector<int> cut_lines;        // lines that carry no force from the firing on
  std::vector<int> start_inflation;  // parachutes that start to inflate
  std::vector<int> disreef;          // parachutes whose next reefing line is cut
  bool end = false;                  // ends the run (e.g. landing)
  // false: the event never fires (a reefing cutter or a release that fails): no key time, no actions, and
  // the `after` events that follow it never fire either.
  bool enabled = true;
  std::string next_stage;  // switches to this stage (core/stages.hpp); ends this stage's run
};

struct Model {
  std::vector<VirtualBody> vbodies;
  std::vector<RealBody> bodies;
  std::vector<Line> lines;
  std::vector<AppliedLoad> loads;
  Vector3d gravity{0.0, -9.80665, 0.0};  // [m/s^2], global; the uniform field
  GravityModel gravity_model;            // Uniform (uses `gravity`) or InverseSquare μ/(R + h)^2 along −Y
  Atmosphere atmosphere;                 // air at altitude = atmosphere.ground_altitude + Y
  WindField wind;                        // air velocity, global [m/s], at height Y above the ground
  std::vector<BodyDrag> drags;
  std::vector<BodyAero> body_aero;  // payloads with coefficient tables ([body.aero])
  std::vector<Event> events;
  std::vector<Contact> contacts;
  std::vector<Parachute> parachutes;    // canopies: aerodynamics, inflation, apparent mass (parachute.hpp)
  std::vector<Deployment> deployments;  // bags paying out lines and canopy (deployment.hpp)

  // Derived by finalize().
  std::vector<std::vector<int>> bodies_on;  // real bodies riding on each virtual body
  std::vector<std::vector<int>> ancestors;  // ancestors of i including i, root first
  std::vector<int> cable_line_of;           // per vbody: index of its Eq.-18 line, or -1

  int numVirtualBodies() const { return static_cast<int>(vbodies.size()); }
  int nq() const { return 3 * numVirtualBodies(); }

  // Checks the invariants (parent < i, indices in range, masses >= 0, inertias symmetric PSD, the parts'
  // cross-references) and fills the derived tables; adds the implicit "<line>.broke" event of every line
  // with a breaking strength that has none yet (addLineBreakEvents). Throws ModelError naming the part, its
  // index and the config key of the offending value.
  void finalize();
  int findVirtualBody(const std::string& name) const;  // -1 if absent
  int findBody(const std::string& name) const;         // -1 if absent
  int findLine(const std::string& name) const;         // -1 if absent
  int findEvent(const std::string& name) const;        // -1 if absent
  int findContact(const std::string& name) const;      // -1 if absent
  int findParachute(const std::string& name) const;    // -1 if absent
  int findDeployment(const std::string& name) const;   // -1 if absent
};

// Limit of |cos| for the coordinate singularities: euler at cos ϑ = 0, cable at cos γ = 0.
inline constexpr double kSingularCos = 1e-3;

// The component that names a coordinate singularity of vb, given the cosine that vanishes there
// (cos ϑ for euler, cos γ for cable; Data::kin.cos_singular), or -1 if there is none:
// - euler (γ, φ, ϑ) at cos ϑ = 0 with ϑ free: ϑ (2);
// - cable (γ, d, ϑ) at cos γ = 0 with ϑ free: γ (0). H^Ω's ϑ column (0, sin γ, cos γ) is then the line's own
//   direction (0, 1, 0), so ϑ moves no point on the line (KANE.md, Table 2); locking γ does not help, as a γ
//   locked at ±90° keeps it there. Only a locked ϑ removes the column.
int findSingularComponent(const VirtualBody& vb, double cos_singular);

struct CoordinateSingularity {
  int vbody = -1;      // the virtual body
  int component = -1;  // its coordinate (findSingularComponent)
};
// The first virtual body (base to tip) whose coordinates q (dim 3n) [m, rad] are at a coordinate
// singularity (|cos| < kSingularCos), if any. The rule of the runtime check (evaluate) and of the loaders.
std::optional<CoordinateSingularity> findCoordinateSingularity(const Model& model, const Eigen::VectorXd& q);

// A number for messages, as the config would write it (10 significant digits).
std::string describeNumber(double v);

}  // namespace ppsim
