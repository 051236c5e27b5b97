#include "core/forces.hpp"

#include <algorithm>

#include "core/aero.hpp"
#include "core/contact.hpp"
#include "core/deployment.hpp"
#include "core/kinematics.hpp"
#include "core/parachute.hpp"

namespace ppsim {

double findLineElasticForce(const Line& line, double stretch) {
  const LoadElongationTable& t = line.table;
  if (t.empty()) return line.stiffness * stretch;
  if (!(stretch > 0.0)) return 0.0;
  std::size_t r = 1;  // the segment [r − 1, r] holding the stretch, or the last one
  while (r + 1 < t.elongation.size() && stretch > t.elongation[r]) ++r;
  const double slope = (t.force[r] - t.force[r - 1]) / (t.elongation[r] - t.elongation[r - 1]);
  return t.force[r - 1] + slope * (stretch - t.elongation[r - 1]);
}

double findLineElasticEnergy(const Line& line, double stretch) {
  const LoadElongationTable& t = line.table;
  if (t.empty()) return 0.5 * line.stiffness * stretch * stretch;
  if (!(stretch > 0.0)) return 0.0;
  double e = 0.0;
  std::size_t r = 1;
  for (; r + 1 < t.elongation.size() && stretch > t.elongation[r]; ++r)  // whole segments: trapezoids
    e += 0.5 * (t.force[r] + t.force[r - 1]) * (t.elongation[r] - t.elongation[r - 1]);
  const double slope = (t.force[r] - t.force[r - 1]) / (t.elongation[r] - t.elongation[r - 1]);
  const double de = stretch - t.elongation[r - 1];
  return e + t.force[r - 1] * de + 0.5 * slope * de * de;
}

double findLineTension(const Line& line, double length, double rate) {
  const double f = findLineElasticForce(line, length - line.length) + line.damping * rate;  // Eq. (13)
  if (!line.tension_only) return f;
  if (length <= line.length) return 0.0;  // slack
  return std::max(f, 0.0);                // a line never pushes
}

bool lineReachesBreaking(const Model& model, const Data& data, int line) {
  return data.forces.line_tension[static_cast<std::size_t>(line)] >=
         model.lines[static_cast<std::size_t>(line)].breaking_strength;
}

double findLineStoredEnergy(const Model& model, const Data& data, const State& state, int line) {
  const auto l = static_cast<std::size_t>(line);
  const Line& ln = model.lines[l];
  const double len = data.forces.line_length[l];
  if (state.discrete.isLineCut(l) || !(!ln.tension_only || len > ln.length)) return 0.0;
  return findLineElasticEnergy(ln, len - ln.length);
}

double findLineBreakingMargin(const Model& model, const Data& data, int line) {
  return model.lines[static_cast<std::size_t>(line)].breaking_strength - data.forces.line_tension[static_cast<std::size_t>(line)];
}

namespace {

void applyGravity(const Model& model, Data& data) {
  const auto& k = data.kin;
  const bool inverse_square = model.gravity_model.kind == GravityModel::Kind::InverseSquare;
  double potential = data.forces.potential;  // summed here: addPointForce's stores may alias it
  for (std::size_t i = 0; i < model.bodies.size(); ++i) {
    const RealBody& b = model.bodies[i];
    const double mass = data.body.mass[i];
    const bool at_origin = b.com.x() == 0.0 && b.com.y() == 0.0 && b.com.z() == 0.0;
    const Vector3d r = at_origin ? Vector3d::Zero() : Vector3d(k.R[b.vbody] * b.com);
    const Vector3d p = k.p[b.vbody] + r;
    if (inverse_square) {  // μ/(R + h)^2 along −Y, potential −μ m/(R + h)
      const double rr = model.gravity_model.radius + model.atmosphere.findAltitude(p.y());
      addPointForce(data, b.vbody, r, mass * model.gravity_model.at(p, model.atmosphere.findAltitude(p.y())));
      potential -= model.gravity_model.mu * mass / rr;
    } else {
      const Vector3d f = mass * model.gravity;
      addPointForce(data, b.vbody, r, f);
      potential -= f.dot(p);
    }
  }
  data.forces.potential = potential;
}

void applyLine(const Model& model, Data& data, const State& state, int l) {
  const Line& line = model.lines[l];
  auto& fd = data.forces;
  const bool cut = state.discrete.isLineCut(static_cast<std::size_t>(l));
  double len = 0.0, rate = 0.0, f = 0.0;
  if (line.cable_vbody >= 0) {
    len = state.q[3 * line.cable_vbody + 1];
    rate = state.qd[3 * line.cable_vbody + 1];
    if (!cut) {
      f = findLineTension(line, len, rate);
      fd.tau[3 * line.cable_vbody + 1] -= f;  // Eq. (18): only d feels −f
    }
  } else {
    const PointKinematics a = findPointKinematics(data, line.a.vbody, line.a.point);
    const PointKinematics b = findPointKinematics(data, line.b.vbody, line.b.point);
    const Vector3d d = b.p - a.p;
    len = d.norm();
    const Vector3d u = len > 0.0 ? Vector3d(d / len) : Vector3d::Zero();
    rate = u.dot(b.v - a.v);
    if (!cut) {
      f = findLineTension(line, len, rate);
      addPointForce(data, line.a.vbody, a.r, f * u);  // Eqs. (28)-(31): the line pulls its ends together
      addPointForce(data, line.b.vbody, b.r, -f * u);
    }
  }
  fd.line_length[l] = len;
  fd.line_rate[l] = rate;
  fd.line_tension[l] = f;
  if (cut) return;  // a cut line stores no energy and does no work
  const bool elastic = !line.tension_only || len > line.length;
  const double stretch = len - line.length;
  const double f_el = elastic ? findLineElasticForce(line, stretch) : 0.0;
  if (elastic) fd.potential += findLineElasticEnergy(line, stretch);
  fd.power_nc += (f_el - f) * rate;
}

void applyLoad(Data& data, const AppliedLoad& load) {
  const auto& k = data.kin;
  const Matrix3d& R = k.R[load.vbody];
  const Vector3d f = load.body_frame ? Vector3d(R * load.force) : load.force;
  const Vector3d t = load.body_frame ? Vector3d(R * load.torque) : load.torque;
  const PointKinematics pk = findPointKinematics(data, load.vbody, load.point);
  addPointForce(data, load.vbody, pk.r, f);
  addTorque(data, load.vbody, t);
  data.forces.power_nc += f.dot(pk.v) + t.dot(k.w[load.vbody]);
}

// The accumulators zeroed, then gravity and the lines: the first force elements of both passes below.
void applyGravityAndLines(const Model& model, Data& data, const State& state) {
  auto& fd = data.forces;
  for (auto& w : fd.wrench) w.setZero();
  fd.tau.setZero();
  fd.potential = 0.0;
  fd.power_nc = 0.0;
  applyGravity(model, data);
  for (int l = 0; l < static_cast<int>(model.lines.size()); ++l) applyLine(model, data, state, l);
}

}  // namespace

void computeForces(const Model& model, Data& data, const State& state) {
  applyGravityAndLines(model, data, state);
  for (const AppliedLoad& load : model.loads) applyLoad(data, load);
  applyBodyDrag(model, data, state);
  applyBodyAero(model, data, state);
  applyContacts(model, data, state);
  applyParachutes(model, data, state);
  applyDeployments(model, data, state);
}

void computeOutputForces(const Model& model, Data& data, const State& state) {
  applyGravityAndLines(model, data, state);
  applyContacts(model, data, state);  // its potential, after the lines' as in computeForces
}

}  // namespace ppsim
