#include "core/apparent_mass.hpp"

#include "core/tensor.hpp"

namespace ppsim {

void computeApparentMassTerms(const Model& model, Data& data, const State& state) {
  const auto& k = data.kin;
  auto& bd = data.body;
  for (std::size_t b = 0; b < model.bodies.size(); ++b) {
    Vector6d& aw = bd.added_wrench[b];
    aw.setZero();
    const bool translational = !isZeroTensor(bd.added_mass[b]), rotational = !isZeroTensor(bd.added_inertia[b]);
    if (!translational && !rotational) continue;
    const RealBody& rb = model.bodies[b];
    const Matrix3d& R = k.R[rb.vbody];
    const Vector3d& w = k.w[rb.vbody];
    Vector3d F = Vector3d::Zero(), M = Vector3d::Zero();
    double power = 0.0;
    if (translational) {
      const Vector3d r = R * rb.com;
      const Vector3d p = k.p[rb.vbody] + r;
      const Vector3d v = k.v[rb.vbody] + w.cross(r);
      const Matrix3d Ma = rotateTensor(R, bd.added_mass[b]);
      const Vector3d vr = v - model.wind.at(p, state.t, p.y());
      const Vector3d wdot = model.wind.rateAlong(p, v, state.t, p.y());
      const Vector3d Pf = Ma * vr;                       // the fluid's impulse M_a v_r
      F = Ma * wdot - (w.cross(Pf) - Ma * w.cross(vr));  // −d/dt(M_a v_r) less −M_a v̇_P
      M = -vr.cross(Pf);                                 // the Munk moment
      power = -(Ma * v).dot(w.cross(v));                 // ½ vᵀ(S(ω) M_a − M_a S(ω)) v
      power += v.dot(F);
    }
    if (rotational) M -= w.cross(rotateTensor(R, bd.added_inertia[b]) * w);  // −ω × (J_a ω)
    power += w.dot(M);
    aw.head<3>() = M;
    aw.tail<3>() = F;
    data.forces.power_nc += power;
  }
}

}  // namespace ppsim
