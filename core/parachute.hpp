// Parachute canopies (paper §III.A): aerodynamics on the wind-relative velocity at the centre of pressure,
// the inflation law with reefing, the apparent (added) mass of the canopy, and the inflation thrust of
// Eqs. (22)-(23). The canopy is a real body of the model; its parachute adds forces (applyParachutes, a
// force element) and apparent mass (addCanopyApparentMass, which enters λ through data.body, not a force).
//
// Frames: `axis` and `center_of_pressure` are in the frame of the canopy body's virtual body. The axis e
// points from the riser attachment to the canopy (for a canopy riding a cable VGC: the cable's +Y). In a
// stable descent e is opposite to the canopy's wind-relative velocity v_r.
//
// Angle of attack: u = −v_r/|v_r| is the direction the air moves relative to the canopy; the total angle
// of attack α ∈ [0, π] is the angle between e and u (cos α = u·e). n = (u − (u·e) e)/|…| is the normal
// direction (in the plane of e and u), k = n × e the axis about which a positive moment turns e away
// from u (raises α). With q = ½ ρ |v_r|², S0 the reference area, D0 the nominal diameter and
// s = A(t)/A_full the inflation ratio (current over full drag area):
//   with coefficient tables:  F = q S0 s (C_A(α) e + C_N(α) n),  M = q S0 D0 s C_m(α) k
//   without tables:           F = q A(t) u                        (drag along the flow, no moment)
//   damping (both):           M += q S0 D0 s C_mq (D0 / (2 |v_r|)) ω⊥,  ω⊥ = ω − (ω·e) e
// F acts at the centre of pressure, M is a couple about it. A drag-only canopy is C_A = C_D cos α,
// C_N = C_D sin α. At α = 0 or π, n is undefined and the normal force and C_m moment are taken as zero.
//
// Inflation (Knacke, Parachute Recovery Systems Design Manual, NWC TP 6575, 1991, opening-force analysis:
// drag area against time as a power of the dimensionless filling time, t_f from a filling constant). A canopy is packed (no drag,
// no apparent mass) until inflation starts at t0 (startInflation). It then fills in segments: the first fills from
// start_drag_area to the first reef stage's drag area (or to full if there is no reefing); each disreef
// starts the next segment, from the drag area at that instant to the next stage's (the last to full).
// A segment from A_a to A_b that starts at t_s with filling time t_f:
//   τ = (t − t_s)/t_f,  A_pk = A_b + ε (A_b − A_a)            (ε = overshoot, 0 by default)
//   τ ≤ 1:  A = A_a + (A_pk − A_a) τ^j                        (j = fill_exponent ≥ 1)
//   τ > 1:  A = A_b + (A_pk − A_b) exp(−(t − t_s − t_f)/t_d)  (t_d = overshoot_decay; A = A_b if ε = 0)
// So the drag area peaks at A_pk at the end of filling and relaxes to the stage's value (this project's
// choice of overshoot form: a rise to the peak with Knacke's power law, then an exponential decay).
// t_f is given (fill_time) or follows from a filling constant n as t_f = n D0 / v, v = the canopy's
// airspeed |v_r| at the centre of pressure when the segment starts (inflation start or disreef).
//
// Filling by distance (fill_basis = "distance", per parachute, each reef stage inheriting it unless it sets
// its own): Knacke's basis for t_f = n D0 / v is that a canopy fills while it moves a fixed distance
// through the air, L_f = n D0 (NWC TP 6575, opening-force analysis: the filling distance is constant).
// So the progress is measured in air path length, not in time. Each distance-basis parachute p has the
// continuous state X_p = ∫ |v_r(cp)| dt, the air path length of its centre of pressure since its
// inflation started (State::fill_distance, integrated with q and q̇; 0 and constant while packed). A
// segment that starts at X_s with airspeed v_s there and L_f = n D0 (the segment's fill_constant):
//   s = (X − X_s)/L_f,  A_pk as above
//   s ≤ 1:  A = A_a + (A_pk − A_a) s^j,                      dA/dt = (A_pk − A_a) j s^(j−1) |v_r| / L_f
//   s > 1:  A = A_b + (A_pk − A_b) exp(−(X − X_s − L_f)/(v_s t_d)), dA/dt = −(A − A_b) |v_r| / (v_s t_d)
// The overshoot relaxes over the distance v_s t_d (the distance t_d lasts at the segment's starting
// airspeed). At a constant airspeed v, X − X_s = v (t − t_s), so both pieces are the time law with
// t_f = n D0 / v exactly. The stage is full at s = 1; `inflation_complete` of such a canopy is a motion
// trigger, g = s − 1 of the last segment (−1 before it starts), located inside the step. A fill_time with
// the distance basis is a model error (the basis needs a filling distance).
//
// Apparent mass (paper Eq. 8 note: "the additional mass matrix must be taken into account"): the air
// the canopy carries along, m = k ρ V for a coefficient k and the volume V enclosed by the canopy. This
// project takes V as the hemisphere on the current projected radius R, V = (2/3) π R³, with
// R = (D_p/2) sqrt(A/A_full) (the projected area, and so R², grows with the drag area: a constant drag
// coefficient on the projected area). The form k ρ V is that of the added-mass inflation models (e.g.
// Lingard, RAE TR 79141, 1979); the hemisphere is this project's assumption (a real canopy is flatter,
// which the coefficient absorbs). k_A (axial, along e) and k_N (normal) are inputs, not derived here. For
// scale, in potential flow (Lamb, Hydrodynamics) a sphere of radius R carries ½ ρ (4/3)π R³ = 1 · ρ V
// (k = 1), a disc of radius R moving broadside (8/3) ρ R³ = (4/π) ρ V (k ≈ 1.27), edgewise 0. In the
// canopy body's virtual-body axes
//   M_a = m_N I + (m_A − m_N) e eᵀ,   m_A = k_A ρ V,  m_N = k_N ρ V,
// at the body's centre of mass (RealBody::added_mass semantics), ρ at that point. The rotational apparent
// mass is not modelled (the body's own added_inertia is kept). With start_drag_area > 0 the apparent mass
// of that area appears at inflation start at once, without an impulse (E_kin steps up by ½ vᵀ M_a v);
// with the default 0 it grows from zero.
//
// Inflation thrust, Eqs. (19), (22)-(23), in one of two forms (`inflation_thrust`), at the canopy's centre
// of mass, ρ there, Ṁ_a from the growth of V alone (the change of ρ with altitude is neglected):
//   Momentum (the default): the canopy and the air it carries have the momentum (m I + M_a) v_r relative
//     to the air; captured air starts at rest in the air mass, so d/dt((m I + M_a) v_r) = F gives the force
//     F_r = −Ṁ_a v_r on the canopy (all of Ṁ_a: axial and normal). It opposes v_r while the canopy grows
//     (it slows the canopy relative to the air) and vanishes at zero airspeed; the momentum of canopy and
//     carried air is conserved under it. This is Eq. (19), ṁ u, with u the velocity of the captured air
//     relative to the canopy, −v_r.
//   Paper: Eqs. (22)-(23) as written, F_r = ṁ_f u e, u = ṁ_f/(ρA), so F_r = (ṁ_f²/(ρA)) e along the opening
//     axis e = R·axis (the paper's F^r = (0, F^r, 0)ᵀ in the canopy's frame, Y its opening direction). The
//     air enters through the mouth toward the apex, +e relative to the canopy: the reaction on the canopy is
//     +e, which for a canopy descending canopy-up (e up, v_r down) opposes v_r like the momentum form. While
//     the drag area falls (the overshoot's decay) the air leaves through the mouth, −e, and the thrust is
//     still +e (ṁ_f u > 0 for either sign; the momentum form then points along v_r). ṁ_f is ṁ_A, the rate of
//     the axial apparent mass: the paper's "change in the additional mass", and the thrust is along e, so
//     the component of Ṁ_a along e (eᵀ Ṁ_a e = ṁ_A) is the one that acts; the normal growth ṁ_N gives no
//     force in this form. A is the canopy's current mouth (projected) area π R², R = (D_p/2) sqrt(A/A_full),
//     the R of the apparent mass and of the contact sphere. With m_A = k_A ρ (2/3) π R³:
//       ṁ_A = 2 k_A ρ π R² Ṙ,  u = ṁ_A/(ρ π R²) = 2 k_A Ṙ,  F = ṁ_A u = 4 π k_A² ρ (R Ṙ)² = (π/16) k_A² ρ D_p⁴ φ̇²,
//     φ = A/A_full, R Ṙ = (D_p²/8) φ̇. So u is the speed of the canopy's edge (times 2 k_A), not the airspeed:
//     F_paper / |F_momentum| = u / |v_r| = 2 k_A Ṙ / |v_r| for a canopy moving along −e. The last form is the
//     one computed: it is finite at the first instant of a filling from A = 0 (R = 0, where ṁ_A²/A is 0/0):
//     φ̇ is finite for j ≥ 1, so the limit is too (nonzero for j = 1, zero for j > 1). The paper form does
//     not depend on the velocity: a canopy filling at rest in still air is pushed along +e.
// Energy (both forms): E_kin = ½ vᵀ(mI + M_a)v depends on t through M_a, so the parachute adds ½ vᵀṀ_a v to
// power_nc besides the thrust's power F·v; E_kin + E_pot − W_nc then stays E(0) (with the momentum form the
// capture is inelastic: W_nc < 0).
//
// The packed → inflating → reefed → inflated state of each canopy is discrete state (CanopyState in
// State::discrete). Transitions are made by startInflation and disreef (the event system's actions);
// between them the phase and drag area are functions of time (and of X for the distance basis: a
// transition records X_s, so no continuous state is reset at an event). A parachute's `inflation_start` and its reef
// stages' `disreef_time` are configured transitions: time triggers (findScheduledTransitionTime) that the
// Simulator ends a step on and fires like an event's, without a key time (applyScheduledTransition).
#pragma once
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "core/aero.hpp"
#include "core/math.hpp"

namespace ppsim {

struct Model;
struct Data;
struct State;

// What a filling's progress is measured in (see "Filling by distance" above).
enum class FillBasis { Time, Distance };
const char* fillBasisName(FillBasis b);

struct ReefStage {
  double drag_area = 0.0;      // C_D S of the canopy in this reefed stage [m^2]
  double disreef_time = 0.0;   // the reefing line is cut this long after inflation start [s]
  double fill_time = 0.0;      // > 0: t_f of the segment that fills to this stage [s]; 0: use fill_constant
  double fill_constant = 0.0;  // > 0: n for that segment (t_f = n D0 / v, or L_f = n D0); both 0: the parachute's own
  std::optional<FillBasis> fill_basis = std::nullopt;  // that segment's basis; none: the parachute's
};

// The values are the codes of the trajectories' <parachute>.phase (docs/output.md).
enum class CanopyPhase { Packed = 0, Inflating = 1, Reefed = 2, Inflated = 3 };
const char* canopyPhaseName(CanopyPhase p);

// A failure mode of one canopy (docs/config.md, "Failure modes"), switched on per parachute, e.g. by a
// categorical dispersion of `failure`:
//   NoInflation: the canopy leaves its bag (its inflation starts: t0, the airspeed, the key times of the
//     deployment) but never fills: its drag area stays at start_drag_area (the deployed bag's, a streamer's)
//     for the rest of the run, in the phase Inflating; its reef stages never disreef and its
//     inflation_complete never fires.
//   SkipReef: the reefing line fails at line stretch: the first segment fills straight to the full drag
//     area with the full stage's filling (the parachute's own fill_time / fill_constant / fill_basis), as if
//     every reef stage had been cut at t0; the stages' disreef times and disreef events then do nothing.
//   Partial: the canopy reaches only partial_fraction f of its full drag area: every segment fills to
//     min(its drag area, f A_full) (a stage above f A_full is capped).
enum class ParachuteFailure { None, NoInflation, SkipReef, Partial };
const char* parachuteFailureName(ParachuteFailure f);  // "none", "no_inflation", "skip_reef", "partial"

// The form of the inflation thrust (see above): −Ṁ_a v_r, or the paper's ṁ_A²/(ρA) along e.
enum class InflationThrust { Momentum, Paper };
const char* inflationThrustName(InflationThrust t);  // "momentum", "paper"

struct Parachute {
  std::string name;
  int body = -1;                                   // the real body that is the canopy
  int vbody = -1;                                  // its virtual body (set by Model::finalize)
  Vector3d axis = Vector3d::UnitY();               // e: riser attachment → canopy, virtual-body frame (unit)
  Vector3d center_of_pressure = Vector3d::Zero();  // virtual-body frame [m]
  double nominal_diameter = 0.0;                   // D0 [m]
  double projected_diameter = 0.0;                 // D_p of the fully inflated canopy [m]
  double reference_area = 0.0;                     // S0 [m^2] of the coefficient tables and C_mq
  double drag_area = 0.0;                          // A_full: full C_D S [m^2]
  CoefficientTable axial, normal, moment;          // C_A(α), C_N(α), C_m(α) on S0 (and D0); none: pure drag
  double cmq = 0.0;                                // C_mq [1/rad] on S0, D0 and ω D0/(2V)
  // Inflation.
  CanopyPhase initial_phase = CanopyPhase::Packed;                    // Packed or Inflated
  double inflation_start = std::numeric_limits<double>::quiet_NaN();  // scheduled t0 [s]; NaN: none
  double start_drag_area = 0.0;                                       // A at t0 [m^2]
  double fill_time = 0.0;                                             // > 0: t_f [s] of the segment to full (and the default)
  double fill_constant = 0.0;                                         // > 0: n, t_f = n D0 / v (L_f = n D0)
  FillBasis fill_basis = FillBasis::Time;                             // of the segment to full and the default
  double fill_exponent = 1.0;                                         // j >= 1
  double overshoot = 0.0;                                             // ε >= 0
  double overshoot_decay = 0.0;                                       // t_d > 0 [s] when ε > 0
  std::vector<ReefStage> reef;                                        // in order; drag areas increasing, below drag_area
  // Apparent mass coefficients on ρ V (see above).
  double added_mass_axial = 0.0;   // k_A
  double added_mass_normal = 0.0;  // k_N
  InflationThrust inflation_thrust = InflationThrust::Momentum;
  ParachuteFailure failure = ParachuteFailure::None;
  double partial_fraction = 1.0;  // f in (0, 1]: the fraction of drag_area a Partial canopy reaches

  int numSegments() const { return static_cast<int>(reef.size()) + 1; }
  // The drag area that segment s fills to: reef[s].drag_area, or drag_area for the last; start_drag_area
  // for a NoInflation canopy, at most partial_fraction · drag_area for a Partial one.
  double findTargetDragArea(int segment) const;
  // The basis of segment s's filling: reef[s].fill_basis if set, else fill_basis (the last segment's).
  FillBasis findSegmentBasis(int segment) const;
  // Whether any segment fills by distance (then the parachute has an integrated X).
  bool fillsByDistance() const;
};

// The discrete state of one canopy: what the last transition recorded.
struct CanopyState {
  CanopyPhase phase = CanopyPhase::Packed;  // as of the last transition (findCanopyPhase resolves the time)
  double inflation_start = std::numeric_limits<double>::quiet_NaN();  // t0 [s]
  double start_airspeed = 0.0;                                        // |v_r| at the centre of pressure at t0 [m/s]
  int segment = 0;          // the filling segment: 0 … reef.size() (= the reef stages disreefed so far)
  double fill_start = 0.0;  // t_s of that segment [s]
  double fill_time = 0.0;   // its t_f [s]; 0 for a canopy that starts inflated or fills by distance
  double fill_from = 0.0;   // its A_a [m^2]
  // A segment that fills by distance (fill_length > 0; then fill_time = 0):
  double fill_length = 0.0;  // L_f = n D0 [m]
  double fill_origin = 0.0;  // X_s: the canopy's fill distance X at the segment's start [m]
  double fill_speed = 0.0;   // v_s: |v_r| at the centre of pressure there [m/s] (the overshoot's decay distance v_s t_d)
};

// The phase, drag area and its rate at time t, from the canopy's discrete state.
struct CanopyInflation {
  CanopyPhase phase = CanopyPhase::Packed;
  double drag_area = 0.0;  // A [m^2]
  double rate = 0.0;       // dA/dt [m^2/s]
};

CanopyState makeInitialCanopyState(const Parachute& p);
// At time t, fill distance X [m] and airspeed |v_r| at the centre of pressure [m/s] (the last two matter
// only for a segment that fills by distance; the airspeed only for the rate).
CanopyInflation findCanopyInflation(const Parachute& p, const CanopyState& c, double t, double distance, double airspeed);
// The time law alone (a segment that fills by time, or a settled canopy): X and |v_r| taken as 0.
inline CanopyInflation findCanopyInflation(const Parachute& p, const CanopyState& c, double t) {
  return findCanopyInflation(p, c, t, 0.0, 0.0);
}
// The progress s = (X − X_s)/L_f of the current segment when it fills by distance; NaN otherwise.
double findFillProgress(const CanopyState& c, double distance);

struct CanopyAddedMass {
  double axial = 0.0, normal = 0.0;            // m_A, m_N
  double axial_rate = 0.0, normal_rate = 0.0;  // ṁ_A, ṁ_N
};

// What one evaluation knows of each canopy (Data::canopies, set by updateCanopyInflation at the start of
// updateBodyProperties from the kinematics): the centre of pressure's motion and the inflation there, so
// that the apparent mass, the contact sphere, the force element and the fill distance's rate use one
// computation of the airspeed. Packed: inflation packed, airspeed 0, the rest not computed.
struct CanopyData {
  CanopyInflation inflation;
  Vector3d cp_r = Vector3d::Zero();  // R c_p, from the virtual body's origin [m]
  Vector3d cp_p = Vector3d::Zero();  // global position [m]
  Vector3d cp_v = Vector3d::Zero();  // global velocity [m/s]
  Vector3d vr = Vector3d::Zero();    // v_r = cp_v − w(cp_p) [m/s]
  double airspeed = 0.0;             // |v_r| [m/s]; dX/dt of a distance-basis canopy that is not packed
  // A canopy with apparent mass: its centre of mass, the density there and m_A, m_N with their rates, for
  // the apparent mass (addCanopyApparentMass) and the inflation thrust (applyParachutes) alike.
  Vector3d com_r = Vector3d::Zero(), com_p = Vector3d::Zero(), com_v = Vector3d::Zero();  // as cp_*
  double com_density = 0.0;                                                               // ρ at com_p [kg/m^3]
  CanopyAddedMass added_mass;
};
// Sets data.canopies for `state` (called by updateBodyProperties). Needs data.kin.
void updateCanopyInflation(const Model& model, Data& data, const State& state);
// dX_p/dt: the airspeed of a distance-basis canopy once unpacked, else 0. Needs updateCanopyInflation.
double findFillDistanceRate(const Model& model, const Data& data, int p);

// The canopy's discrete state in `state`: state.discrete.canopies[p], or its configured initial state
// when that vector is shorter (a State built by hand).
CanopyState findCanopyState(const Model& model, const State& state, int p);
CanopyPhase findCanopyPhase(const Model& model, const State& state, int p);
double findDragArea(const Model& model, const State& state, int p);  // A(t) [m^2]
// Current projected radius R = (D_p/2) sqrt(A/A_full) [m] (0 while packed), for the contact model.
double findCanopyRadius(const Model& model, const State& state, int p);
// The instant filling to full ends: t_s + t_f of the last segment once it has started; while reefed,
// t0 + the last disreef_time + its t_f when that t_f is given directly; otherwise (packed, a filling
// constant whose airspeed is not known yet, or a last segment that fills by distance) NaN.
double findInflationCompleteTime(const Model& model, const State& state, int p);
// Whether the inflation_complete of parachute p is a motion trigger: its last segment fills by distance.
bool isInflationCompleteByDistance(const Model& model, int p);
// That trigger's g: s − 1 of the last segment once it has started, −1 before (packed or reefed).
double findInflationCompleteValue(const Model& model, const State& state, int p);
// X_p of `state` [m]: state.fill_distance[p], 0 when that vector is shorter (a State built by hand).
double findFillDistance(const State& state, int p);
// The end of the current segment's filling, t_s + t_f (NaN while packed or for an initially open canopy).
double findFillEndTime(const Model& model, const State& state, int p);

// Apparent-mass coefficients now: m_A, m_N [kg] and their rates [kg/s] for density rho [kg/m^3].
CanopyAddedMass findCanopyAddedMass(const Parachute& p, const CanopyInflation& inf, double rho);
// M = m_N I + (m_A − m_N) e eᵀ in the virtual-body frame (also for the rates).
Matrix3d makeAxialTensor(const Vector3d& axis, double axial, double normal);
// Eq. (23), the paper form's magnitude ṁ_A²/(ρA) [N] with A the mouth area, in the form that is finite at
// A = 0: (π/16) k_A² ρ D_p⁴ (Ȧ/A_full)².
double findPaperInflationThrust(const Parachute& p, const CanopyInflation& inf, double rho);

// Transitions (the event system's actions). Need data.kin computed for `state` (the airspeed at the
// centre of pressure). startInflation records t0 = state.t and the airspeed and fixes the first t_f (or
// L_f, X_s and v_s for a segment that fills by distance); it
// returns false (and changes nothing) unless the canopy is packed. disreef starts the next segment at
// state.t from the current drag area; false if there is no reef stage left or the canopy is packed.
// Throw SimulationError if a filling constant meets an airspeed of zero (t_f undefined; by distance: only
// with an overshoot, whose decay distance v_s t_d is then zero).
bool startInflation(const Model& model, const Data& data, State& state, int p);
bool disreef(const Model& model, const Data& data, State& state, int p);

// The instant of canopy p's next configured transition: its inflation_start while packed, then each reef
// stage's inflation start + disreef_time; +inf when none is left.
double findScheduledTransitionTime(const Model& model, const State& state, int p);
// Makes that transition (inflation start or disreef), recorded at its configured instant. Needs data.kin of
// `state` (the airspeed). Returns whether the canopy changed (false if none was left).
bool applyScheduledTransition(const Model& model, const Data& data, State& state, int p);

// The contact sphere (Eq. 24) of a canopy grows with it: a parachute whose body has a configured contact
// radius r0 (RealBody::contact_radius, that of the fully inflated canopy) gets r = r0 sqrt(A/A_full), the
// law of the projected radius, and ṙ = r0 Ȧ / (2 sqrt(A A_full)); r = ṙ = 0 while packed (A = 0). Sets
// data.body.contact_radius and contact_radius_rate (called by updateBodyProperties). Needs
// updateCanopyInflation.
void updateCanopyContactSpheres(const Model& model, Data& data, const State& state);

// Adds every canopy's apparent mass to data.body.added_mass (called by updateBodyProperties after the
// model's values are restored). Needs data.kin (the density at the canopy's centre of mass) and
// updateCanopyInflation.
void addCanopyApparentMass(const Model& model, Data& data, const State& state);

// The force element: aerodynamic force and moment at the centre of pressure, and the inflation thrust
// (in the parachute's form) at the canopy's centre of mass, with their power (see the energy note above).
// Needs data.kin and updateCanopyInflation (updateBodyProperties).
void applyParachutes(const Model& model, Data& data, const State& state);

// Model::finalize's checks of model.parachutes (ModelError naming the parachute and the key); sets vbody
// and normalizes the axis.
void finalizeParachutes(Model& model);

}  // namespace ppsim
