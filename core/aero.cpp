#include "core/aero.hpp"

#include <algorithm>
#include <sstream>
#include <stdexcept>

#include "core/data.hpp"
#include "core/errors.hpp"
#include "core/forces.hpp"
#include "core/kinematics.hpp"
#include "core/model.hpp"
#include "core/state.hpp"

namespace ppsim {

double CoefficientTable::at(double a) const {
  if (alpha.empty()) return 0.0;
  if (a <= alpha.front()) return value.front();
  if (a >= alpha.back()) return value.back();
  const std::size_t i = static_cast<std::size_t>(std::upper_bound(alpha.begin(), alpha.end(), a) - alpha.begin());
  const double w = (a - alpha[i - 1]) / (alpha[i] - alpha[i - 1]);  // alpha[i-1] <= a < alpha[i]
  return value[i - 1] + w * (value[i] - value[i - 1]);
}

double addTableLoad(const CoefficientTable& axial, const CoefficientTable& normal, const CoefficientTable& moment,
                    const Vector3d& e, const Vector3d& u, double qs, double length, Vector3d& f, Vector3d& m) {
  // F = q S (C_A e + C_N n), M = q S L C_m (n × e): the body-axis coefficient form (aero.hpp).
  const double ca = u.dot(e);
  const Vector3d perp = u - ca * e;
  const double sn = perp.norm();
  const double alpha = std::atan2(sn, ca);
  f += (qs * axial.at(alpha)) * e;
  if (sn > 1e-12) {
    const Vector3d n = perp / sn;
    f += (qs * normal.at(alpha)) * n;
    m += (qs * length * moment.at(alpha)) * n.cross(e);
  }
  return alpha;
}

void addRateDamping(double cmq, double clp, const Vector3d& e, const Vector3d& w, double qs, double length, double speed,
                    Vector3d& m) {
  // M = q S L (L / 2V) (C_mq ω⊥ + C_lp (ω·e) e): rate derivatives on the non-dimensional rate ωL/(2V).
  const double wa = w.dot(e);
  if (cmq != 0.0) m += (qs * length * cmq * length / (2.0 * speed)) * (w - wa * e);
  if (clp != 0.0) m += (qs * length * clp * length / (2.0 * speed)) * (wa * e);
}

double findAirDensity(const Model& model, const Vector3d& p, double t) {
  try {
    return model.atmosphere.densityAt(model.atmosphere.findAltitude(p.y()));
  } catch (const std::out_of_range& e) {
    std::ostringstream os;
    os << "at t = " << t << " s a body is at height " << p.y() << " m, outside the atmosphere model: " << e.what();
    throw SimulationError(os.str());
  }
}

void applyBodyDrag(const Model& model, Data& data, const State& state) {
  for (const BodyDrag& d : model.drags) {
    const PointKinematics pk = findPointKinematics(data, d.vbody, d.point);
    const double rho = findAirDensity(model, pk.p, state.t);
    const Vector3d vr = pk.v - model.wind.at(pk.p, state.t, pk.p.y());
    const Vector3d f = (-0.5 * rho * vr.norm() * d.drag_area) * vr;
    addPointForce(data, d.vbody, pk.r, f);
    data.forces.power_nc += f.dot(pk.v);
  }
}

void applyBodyAero(const Model& model, Data& data, const State& state) {
  for (const BodyAero& a : model.body_aero) {
    const PointKinematics pk = findPointKinematics(data, a.vbody, a.point);
    const Vector3d vr = pk.v - model.wind.at(pk.p, state.t, pk.p.y());
    const double speed = vr.norm();
    if (!(speed > 0.0)) continue;  // no airspeed, no load (the damping term is ∝ V too)
    const double qs = 0.5 * findAirDensity(model, pk.p, state.t) * speed * speed * a.reference_area;
    const Vector3d e = -(data.kin.R[a.vbody] * a.axis);  // α between the nose a and v_r: e = −a (aero.hpp)
    const Vector3d& w = data.kin.w[a.vbody];
    Vector3d f = Vector3d::Zero(), m = Vector3d::Zero();
    addTableLoad(a.axial, a.normal, a.moment, e, -vr / speed, qs, a.reference_length, f, m);
    addRateDamping(a.cmq, a.clp, e, w, qs, a.reference_length, speed, m);
    addPointForce(data, a.vbody, pk.r, f);
    addTorque(data, a.vbody, m);
    data.forces.power_nc += f.dot(pk.v) + m.dot(w);
  }
}

}  // namespace ppsim
