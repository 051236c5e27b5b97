// The velocity terms of the apparent mass (KANE.md "Apparent mass"; Lamb, Hydrodynamics §§117–124; Fossen's
// added-mass Coriolis matrix C_A). For a real body b on virtual body i with apparent mass, at its centre of
// mass P (global; M_a = R_i M_a,b R_iᵀ, J_a likewise from data.body), the air-relative velocity
// v_r = v_P − w(P, t) and ẇ the wind's rate along P's path (WindField::rateAlong), the fluid acts with
//   F_a = −M_a (α_P q̈ + η_P) + F_v,   F_v = M_a ẇ − (ω × (M_a v_r) − M_a (ω × v_r))
//   M_a = −J_a (β_i q̈ + σ_i) + M_v,   M_v = −ω × (J_a ω) − v_r × (M_a v_r)            (Munk moment)
// i.e. −d/dt(M_a v_r) and −d/dt(J_a ω) − v_r × (M_a v_r) with d/dt M_a = S(ω) M_a − M_a S(ω). The q̈ and
// η, σ parts are the inertia the solvers already carry (λ, and M_a η_P, J_a σ in μ); this file supplies
// (M_v, F_v). The growth of a filling canopy, −Ṁ_a,infl v_r, is the inflation thrust of applyParachutes;
// canopies have no rotational apparent mass, so there is no J̇_a,infl ω.
//
// Energy: computeKineticEnergy holds ½ v_Pᵀ M_a v_P + ½ ωᵀ J_a ω (the inertial v_P). With that the terms
// above do the work P_v = ½ v_Pᵀ (S(ω) M_a − M_a S(ω)) v_P + v_P·F_v + ω·M_v, which is zero in still air
// (Kirchhoff's first integrals: the energy and impulse of body and fluid are kept) and is the work of the
// moving air otherwise; computeApparentMassTerms adds it to power_nc so that E − W_nc stays E(0).
#pragma once
#include "core/data.hpp"
#include "core/model.hpp"
#include "core/state.hpp"

namespace ppsim {

// Fills data.body.added_wrench (M_v, F_v) at each body's centre of mass (global; zero for a body without
// apparent mass, which costs nothing more) and adds P_v to data.forces.power_nc. Needs the kinematics and
// the body properties now (updateBodyProperties); evaluate() runs it after computeForces.
void computeApparentMassTerms(const Model& model, Data& data, const State& state);

}  // namespace ppsim
