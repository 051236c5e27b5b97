// Deployment of a packed parachute from its bag (paper §III.A, Eqs. 19-21): the bag leaves its parent and
// pays out lines and canopy of mass per unit length m̄, so the bag is a body of variable mass.
//
// Coordinate. The bag is a real body riding a cable VGC (γ, d, ϑ) whose parent is the parent's side of the
// system; d, the distance from the parent's attachment point to the bag, is the pay-out coordinate:
//   ℓ = clamp(d − d0, 0, L),   L = line_length + canopy_length,   u = ḋ while 0 < d − d0 < L (else 0)
// with d0 = start_length, the d at which nothing is paid out (what is already out at d0 is not in the bag).
//
// Masses. m_b = m_0 − m̄ ℓ for the bag (m_0: the [[body]]'s mass, bag + lines + canopy packed). At line stretch
// (ℓ = L) it is m_0 − m̄ L > 0: what stays at the body (the canopy and its bag). The paid-out line lies at rest
// relative to the parent (the paper's picture: the lines come out of the bag and stretch from the parent),
// so its mass m̄ ℓ moves with the parent: it is added to the parent body's mass at its centre of mass (a
// cable from the ground: it leaves the system). The total mass is constant. Inertia tensors are not changed.
//
// Thrust, Eqs. (19)-(21), from Meshchersky's equation for a body that loses mass, m v̇ = F + ṁ (w − v), w the
// velocity of the part that left. The bag loses ṁ_b = −m̄ u; the part it leaves stays with the parent, w = v_p,
// and v_b − v_p = u e + (the cable's swing across e), e = R · (0, 1, 0) of the cable (unit, attachment → bag).
// Along the line:
//   F_r = ṁ_b ((w − v_b)·e) e = (−m̄ u)(−u) e = m̄ u² e                                                  (Eq. 21)
// a push away from the parent, of size m̄ u² for either sign of u (a bag moving back would take line in at the
// parent's velocity: ṁ_b > 0 and w − v_b = −u e give the same m̄ u² e). As in the paper (u = "the speed
// difference between the parachute and payload" along the deployment direction) the part of v_b − v_p across
// the line is neglected: the thrust acts along the line. It acts at the bag's centre of mass and enters Kane's
// equation through that point's partial velocities (Eq. 20); the inertia forces use the current mass (Ge and
// Cheng's form of Kane's equation for variable mass, F* = −m a), which is what λ does with data.body.mass.
//
// Where the left-behind element is slowed to the parent's speed (`thrust_on`):
//   "bag"    (the paper's, the default): the bag does it, and gets the thrust above; the parent feels nothing.
//   "parent": the deployed line does it: the line at the bag's mouth carries the tension m̄ u², which cancels
//             the thrust on the bag and pulls the parent toward the bag with m̄ u² (the same as Meshchersky's
//             equation for the parent gaining the mass m̄ u at the bag's velocity). Applied as a tension m̄ u²
//             along d (Eq. 18), on top of the thrust.
// Both conserve linear momentum (bag + paid-out line + parent). They differ in energy: in one dimension the
// mechanical energy changes at +½ m̄ u³ with "bag" (the bag gains m̄ u³ of kinetic energy, the element loses
// ½ m̄ u³ relative to the parent: the bag acts like a rocket) and at −½ m̄ u³ with "parent" (each element is
// caught inelastically). A bag cannot push its line out, so "parent" is the energy-consistent choice; "bag" is
// the paper's. In the parent's frame the closed forms are (no other force; p the parent's mass, u0 = u(0)):
//   "bag":    (m_0 − m̄ ℓ) u = m_0 u0,   t(ℓ) = (m_0 ℓ − ½ m̄ ℓ²)/(m_0 u0)
//   "parent": (p + m̄ ℓ) u = p u0,      t(ℓ) = (p ℓ + ½ m̄ ℓ²)/(p u0)      (in the bag's frame)
//
// Resistance (optional): a constant force F_f resisting pay-out (stow loops, friction, break ties) while u > 0,
// applied as a tension F_f along d: −F_f e on the bag, +F_f e on the parent.
//
// Energy. E_kin = Σ ½ m |v|² and E_pot = Σ m φ(p) (φ: gravity's potential per unit mass) depend on the masses,
// so besides the power of the thrust and the tensions the deployment adds Σ_i ṁ_i (½ |v_i|² + φ(p_i)) over the
// bag and the parent (ṁ = ∓ m̄ u) to power_nc: E_kin + E_pot − W_nc stays E(0).
//
// Line stretch. At ℓ = L the pay-out ends: the masses are constant from then on and the thrust is zero. A
// tension-only [[line]] along the same cable with length d0 + L is slack while paying out and then carries the
// snatch load; an event `line_stretch` on it records (and locates) the instant. `inflate` names the parachute
// (the bag's canopy) whose inflation starts at line stretch (applyDeploymentSchedule, between steps).
// Until line stretch the model is reversible in d (a bag that moves back takes its line in; it is meant for a bag
// moving away). Line stretch is final: from the end of the step that reaches it (the located instant of a
// line_stretch event), State::discrete.deployment_done holds the pay-out over, so the masses stay the final ones
// and there is no thrust even when the bag rebounds in the snatch.
#pragma once
#include <string>

namespace ppsim {

struct Model;
struct Data;
struct State;

enum class DeploymentThrust { Bag, Parent };
const char* deploymentThrustName(DeploymentThrust t);

struct Deployment {
  std::string name;
  int bag = -1;                  // the real body paying out (its mass varies); rides the cable VGC `vbody`
  int parent = -1;               // the real body that takes the paid-out mass; -1: the ground
  int vbody = -1;                // the bag's cable VGC (set by finalizeDeployments)
  double start_length = 0.0;     // d0 [m]
  double line_length = 0.0;      // lines and riser paid out before the canopy [m]
  double canopy_length = 0.0;    // canopy paid out after them [m]
  double mass_per_length = 0.0;  // m̄ [kg/m], the same over the lines and the canopy
  double resistance = 0.0;       // F_f [N], resists pay-out while u > 0
  DeploymentThrust thrust_on = DeploymentThrust::Bag;
  int inflate = -1;  // parachute whose inflation starts at line stretch; -1: none

  double fullLength() const { return line_length + canopy_length; }  // L [m]
};

// ℓ = clamp(d − d0, 0, L) [m] of deployment k (L once it is done).
double findPaidOutLength(const Model& model, const State& state, int k);
// u = ḋ while paying out (0 < d − d0 < L and not done), else 0 [m/s].
double findPayoutRate(const Model& model, const State& state, int k);
// Eq. (21): m̄ u² [N] along e while paying out, else 0.
double findDeploymentThrust(const Model& model, const State& state, int k);
// The bag's mass m_0 − m̄ ℓ [kg].
double findBagMass(const Model& model, const State& state, int k);
// Whether the pay-out has ended (done, or d − d0 ≥ L).
bool hasReachedLineStretch(const Model& model, const State& state, int k);

// Sets the bag's mass and adds the paid-out mass to the parent (called by updateBodyProperties after the
// model's values are restored). Needs nothing but the state.
void applyDeploymentMasses(const Model& model, Data& data, const State& state);

// The force element: the thrust (Eq. 21) at each bag's centre of mass, the tensions along d ("parent" mode,
// resistance), and their power with the mass-transfer terms (see above). Needs data.kin and data.body.
void applyDeployments(const Model& model, Data& data, const State& state);

// Between steps: marks each deployment whose line has stretched as done and starts the inflation of its
// `inflate` parachute (at the located instant when a line_stretch event brought the state there, otherwise at
// the end of the step that crossed it). Sizes state.discrete.deployment_done on first use. Computes data.kin
// for `state` when an inflation starts. Returns whether the discrete state changed.
bool applyDeploymentSchedule(const Model& model, Data& data, State& state);

// Model::finalize's checks of model.deployments (std::invalid_argument naming the deployment); sets vbody.
void finalizeDeployments(Model& model);

}  // namespace ppsim
