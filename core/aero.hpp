// Aerodynamic force elements (paper assumption 1: the forces are gravity and aerodynamics), and the
// coefficient machinery that the payloads' [body.aero] and the canopies ([[parachute]], parachute.hpp)
// share.
//
// Shared form, for an axisymmetric body: the body-axis force and moment coefficients against the total
// angle of attack of a body of revolution (missile and re-entry practice; for a canopy, Knacke 1991),
// with the rate derivatives on the non-dimensional rate ωL/(2V) (Etkin's q̂ = q c/(2V); Etkin & Reid,
// Dynamics of Flight: Stability and Control). e is a unit axis, v_r the velocity of the
// reference point relative to the air, V = |v_r|, u = −v_r/V the airflow, α ∈ [0, π] the angle between
// e and u (cos α = u·e), n = (u − (u·e) e)/|…| the normal direction in the plane of e and u, k = n × e
// (a positive moment about k turns e away from u: raises α). With q = ½ ρ V², S the reference area, L
// the reference length:
//   F = q S (C_A(α) e + C_N(α) n)                                  (addTableLoad)
//   M = q S L C_m(α) k + q S L (L / 2V) (C_mq ω⊥ + C_lp (ω·e) e),   ω⊥ = ω − (ω·e) e   (+ addRateDamping)
// F acts at the reference point, M is a couple. At α = 0 or π, n is undefined and the normal force and
// the C_m moment are taken as zero.
//
// A canopy uses e = its axis (riser → canopy, along the airflow in a stable descent). A payload
// uses e = −a, a its nose axis: then α is the angle between the nose and v_r, C_A > 0 is a drag
// along −a, C_N > 0 pushes along the crossflow (n = −v_r⊥/|v_r⊥|, the way the air moves across
// the body), and C_m > 0 turns the nose away from v_r (stable: dC_m/dα < 0). See BodyAero (model.hpp).
#pragma once
#include <vector>

#include "core/math.hpp"

namespace ppsim {

struct Model;
struct Data;
struct State;

// A coefficient against the total angle of attack: linear between rows, the end values held beyond.
struct CoefficientTable {
  std::vector<double> alpha;  // [rad], strictly increasing, within [0, π]
  std::vector<double> value;  // [1]
  bool empty() const { return alpha.empty(); }
  double at(double a) const;  // 0 for an empty table
};

// The static part of the shared form: adds F = qs (C_A e + C_N n) to f and qs L C_m (n × e) to m, for
// the unit axis e and the unit airflow u; qs = q S [N], L [m]. An empty normal or moment table adds
// nothing. Returns α [rad].
double addTableLoad(const CoefficientTable& axial, const CoefficientTable& normal, const CoefficientTable& moment,
                    const Vector3d& e, const Vector3d& u, double qs, double length, Vector3d& f, Vector3d& m);
// The rate damping of the shared form: adds qs L (L / 2V) (C_mq ω⊥ + C_lp (ω·e) e) to m; ω [rad/s]
// global, V = speed > 0 [m/s], C_mq and C_lp [1/rad].
void addRateDamping(double cmq, double clp, const Vector3d& e, const Vector3d& w, double qs, double length, double speed,
                    Vector3d& m);

// Air density [kg/m^3] at global position p; throws SimulationError outside the atmosphere model.
double findAirDensity(const Model& model, const Vector3d& p, double t);

// Drag of every BodyDrag: F = −½ ρ |v_r| v_r (C_D S) at its centre of pressure, v_r relative to the wind.
void applyBodyDrag(const Model& model, Data& data, const State& state);

// Every BodyAero (model.hpp): the shared form above with e = −(its axis), at its reference point, on the
// velocity relative to the wind there, ρ there. Adds the power F·v_P + M·ω to power_nc.
void applyBodyAero(const Model& model, Data& data, const State& state);

}  // namespace ppsim
