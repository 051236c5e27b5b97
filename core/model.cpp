#include "core/model.hpp"

#include <cmath>
#include <stdexcept>

#include "core/events.hpp"

namespace ppsim {

const char* vgcTypeName(VgcType t) {
  switch (t) {
    case VgcType::Cable:
      return "cable";
    case VgcType::Euler:
      return "euler";
    case VgcType::Cartesian:
      return "cartesian";
  }
  return "?";
}

const std::array<const char*, 3>& vgcComponentNames(VgcType t) {
  static const std::array<const char*, 3> cable{"gamma", "d", "theta"};
  static const std::array<const char*, 3> euler{"gamma", "phi", "theta"};
  static const std::array<const char*, 3> cart{"x", "y", "z"};
  switch (t) {
    case VgcType::Cable:
      return cable;
    case VgcType::Euler:
      return euler;
    case VgcType::Cartesian:
      return cart;
  }
  return cart;
}

bool vgcComponentIsAngle(VgcType t, int k) {
  switch (t) {
    case VgcType::Cable:
      return k != 1;
    case VgcType::Euler:
      return true;
    case VgcType::Cartesian:
      return false;
  }
  return false;
}

namespace {
bool symmetricPsd(const Matrix3d& m) {
  if (!m.allFinite() || (m - m.transpose()).norm() > 1e-9 * (1.0 + m.norm())) return false;
  Eigen::SelfAdjointEigenSolver<Matrix3d> es(m);
  return es.eigenvalues().minCoeff() >= -1e-12 * (1.0 + m.norm());
}
// A coefficient table: as many values as angles, the angles increasing within [0, π], values finite.
bool validTable(const CoefficientTable& t) {
  if (t.alpha.size() != t.value.size()) return false;
  for (std::size_t r = 0; r < t.alpha.size(); ++r)
    if (!(t.alpha[r] >= 0.0 && t.alpha[r] <= M_PI) || (r > 0 && !(t.alpha[r] > t.alpha[r - 1])) || !std::isfinite(t.value[r]))
      return false;
  return true;
}
}  // namespace

void Model::finalize() {
  const int n = numVirtualBodies();
  if (n == 0) throw std::invalid_argument("the model has no virtual bodies");
  for (int i = 0; i < n; ++i) {
    const auto& vb = vbodies[i];
    if (vb.parent >= i || vb.parent < -1)
      throw std::invalid_argument("virtual body '" + vb.name + "': parent must come before it (parent < index)");
    if (!vb.attach.allFinite()) throw std::invalid_argument("virtual body '" + vb.name + "': attach is not finite");
  }
  ancestors.assign(n, {});
  for (int i = 0; i < n; ++i) {
    const int p = vbodies[i].parent;
    if (p >= 0) ancestors[i] = ancestors[p];
    ancestors[i].push_back(i);
  }
  bodies_on.assign(n, {});
  for (int b = 0; b < static_cast<int>(bodies.size()); ++b) {
    const auto& rb = bodies[b];
    if (rb.vbody < 0 || rb.vbody >= n) throw std::invalid_argument("body '" + rb.name + "': no such virtual body");
    if (!(rb.mass >= 0.0) || !std::isfinite(rb.mass)) throw std::invalid_argument("body '" + rb.name + "': mass must be >= 0");
    if (!symmetricPsd(rb.inertia))
      throw std::invalid_argument("body '" + rb.name + "': inertia must be symmetric positive semi-definite");
    if (!symmetricPsd(rb.added_mass) || !symmetricPsd(rb.added_inertia))
      throw std::invalid_argument("body '" + rb.name + "': apparent mass must be symmetric positive semi-definite");
    bodies_on[rb.vbody].push_back(b);
  }
  cable_line_of.assign(n, -1);
  for (int l = 0; l < static_cast<int>(lines.size()); ++l) {
    auto& ln = lines[l];
    if (!(ln.stiffness >= 0.0) || !(ln.damping >= 0.0) || !(ln.length >= 0.0))
      throw std::invalid_argument("line '" + ln.name + "': stiffness, damping and length must be >= 0");
    if (ln.cable_vbody >= 0) {
      if (ln.cable_vbody >= n || vbodies[ln.cable_vbody].type != VgcType::Cable)
        throw std::invalid_argument("line '" + ln.name + "': runs along a virtual body that is not a cable VGC");
      if (vbodies[ln.cable_vbody].locked[1])
        throw std::invalid_argument("line '" + ln.name + "': runs along a cable VGC whose d is locked");
      if (cable_line_of[ln.cable_vbody] >= 0)
        throw std::invalid_argument("line '" + ln.name + "': a cable VGC carries at most one line");
      cable_line_of[ln.cable_vbody] = l;
      ln.a = {vbodies[ln.cable_vbody].parent, vbodies[ln.cable_vbody].attach};
      ln.b = {ln.cable_vbody, Vector3d::Zero()};
    }
    for (const Endpoint* e : {&ln.a, &ln.b})
      if (e->vbody < -1 || e->vbody >= n) throw std::invalid_argument("line '" + ln.name + "': endpoint on no such virtual body");
    if (!(ln.breaking_strength > 0.0)) throw std::invalid_argument("line '" + ln.name + "': breaking strength must be > 0");
    const auto& tb = ln.table;
    if (!tb.empty()) {
      if (!ln.tension_only)
        throw std::invalid_argument("line '" + ln.name + "': a load-elongation table needs a tension-only line");
      if (tb.elongation.size() < 2 || tb.force.size() != tb.elongation.size())
        throw std::invalid_argument("line '" + ln.name + "': a load-elongation table needs >= 2 rows of (elongation, force)");
      if (tb.elongation[0] != 0.0 || tb.force[0] != 0.0)
        throw std::invalid_argument("line '" + ln.name + "': a load-elongation table starts at (0, 0)");
      for (std::size_t r = 1; r < tb.elongation.size(); ++r)
        if (!(tb.elongation[r] > tb.elongation[r - 1]) || !(tb.force[r] >= tb.force[r - 1]) || !std::isfinite(tb.elongation[r]) ||
            !std::isfinite(tb.force[r]))
          throw std::invalid_argument("line '" + ln.name +
                                      "': a load-elongation table needs increasing elongations, non-decreasing forces");
    }
  }
  for (const RealBody& rb : bodies)
    if (!(rb.contact_radius >= 0.0) || !rb.contact_center.allFinite())
      throw std::invalid_argument("body '" + rb.name + "': contact radius must be >= 0, its centre finite");
  for (const Contact& c : contacts) {
    if (c.bodies.size() < 2) throw std::invalid_argument("contact '" + c.name + "': needs at least two bodies");
    for (std::size_t a = 0; a < c.bodies.size(); ++a) {
      const int b = c.bodies[a];
      if (b < 0 || b >= static_cast<int>(bodies.size())) throw std::invalid_argument("contact '" + c.name + "': no such body");
      if (!(bodies[b].contact_radius > 0.0))
        throw std::invalid_argument("contact '" + c.name + "': body '" + bodies[b].name + "' has no contact sphere (radius > 0)");
      for (std::size_t a2 = 0; a2 < a; ++a2)
        if (c.bodies[a2] == b)
          throw std::invalid_argument("contact '" + c.name + "': body '" + bodies[b].name + "' listed twice");
    }
    if (!(c.stiffness > 0.0) || !(c.damping >= 0.0) || !(c.exponent >= 1.0) || !std::isfinite(c.stiffness) ||
        !std::isfinite(c.damping) || !std::isfinite(c.exponent))
      throw std::invalid_argument("contact '" + c.name + "': needs K > 0, D >= 0, n >= 1");
  }
  for (const auto& ld : loads)
    if (ld.vbody < 0 || ld.vbody >= n) throw std::invalid_argument("load '" + ld.name + "': no such virtual body");
  for (BodyAero& a : body_aero) {
    const auto bad = [&](const std::string& what) { throw std::invalid_argument("aero of body '" + a.name + "': " + what); };
    if (a.vbody < 0 || a.vbody >= n) bad("no such virtual body");
    if (!a.point.allFinite() || !a.axis.allFinite() || !(a.axis.norm() > 0.0)) bad("needs a finite point and a non-zero axis");
    a.axis.normalize();
    if (!(a.reference_area > 0.0) || !(a.reference_length > 0.0) || !std::isfinite(a.reference_area) ||
        !std::isfinite(a.reference_length))
      bad("reference area and length must be > 0");
    if (a.axial.empty()) bad("needs an axial coefficient table");
    for (const CoefficientTable* t : {&a.axial, &a.normal, &a.moment})
      if (!validTable(*t)) bad("a coefficient table needs as many values as angles, increasing within [0, pi], finite values");
    if (!std::isfinite(a.cmq) || !std::isfinite(a.clp)) bad("cmq and clp must be finite");
  }
  addLineBreakEvents(*this);
  const int nb = static_cast<int>(bodies.size()), nl = static_cast<int>(lines.size());
  for (int e = 0; e < static_cast<int>(events.size()); ++e) {
    const Event& ev = events[e];
    const auto bad = [&](const std::string& what) { throw std::invalid_argument("event '" + ev.name + "': " + what); };
    if (!std::isfinite(ev.value)) bad("value is not finite");
    switch (ev.trigger) {
      case TriggerKind::After:
        if (ev.event < 0 || ev.event >= static_cast<int>(events.size()) || ev.event == e) bad("follows no other event");
        break;
      case TriggerKind::Altitude:
      case TriggerKind::Speed:
      case TriggerKind::GroundContact:
        if (ev.body < 0 || ev.body >= nb) bad("no such body");
        break;
      case TriggerKind::LineStretch:
      case TriggerKind::LineForce:
        if (ev.line < 0 || ev.line >= nl) bad("no such line");
        break;
      case TriggerKind::LineBreak:
        if (ev.line < 0 || ev.line >= nl || !std::isfinite(lines[ev.line].breaking_strength))
          bad("breaks no line with a breaking strength");
        break;
      case TriggerKind::InflationComplete:
        if (ev.parachute < 0 || ev.parachute >= static_cast<int>(parachutes.size())) bad("no such parachute");
        break;
      case TriggerKind::Time:
        break;
    }
    for (int l : ev.cut_lines)
      if (l < 0 || l >= nl) bad("cuts no such line");
    for (const auto* v : {&ev.start_inflation, &ev.disreef})
      for (int p : *v)
        if (p < 0 || p >= static_cast<int>(parachutes.size())) bad("acts on no such parachute");
  }
  finalizeParachutes(*this);
  finalizeDeployments(*this);
}

int Model::findVirtualBody(const std::string& name) const {
  for (int i = 0; i < numVirtualBodies(); ++i)
    if (vbodies[i].name == name) return i;
  return -1;
}
int Model::findBody(const std::string& name) const {
  for (int i = 0; i < static_cast<int>(bodies.size()); ++i)
    if (bodies[i].name == name) return i;
  return -1;
}
int Model::findParachute(const std::string& name) const {
  for (int i = 0; i < static_cast<int>(parachutes.size()); ++i)
    if (parachutes[static_cast<std::size_t>(i)].name == name) return i;
  return -1;
}
int Model::findDeployment(const std::string& name) const {
  for (int i = 0; i < static_cast<int>(deployments.size()); ++i)
    if (deployments[static_cast<std::size_t>(i)].name == name) return i;
  return -1;
}
int Model::findLine(const std::string& name) const {
  for (int i = 0; i < static_cast<int>(lines.size()); ++i)
    if (lines[i].name == name) return i;
  return -1;
}
int Model::findContact(const std::string& name) const {
  for (int i = 0; i < static_cast<int>(contacts.size()); ++i)
    if (contacts[i].name == name) return i;
  return -1;
}

int Model::findEvent(const std::string& name) const {
  for (int i = 0; i < static_cast<int>(events.size()); ++i)
    if (events[i].name == name) return i;
  return -1;
}

}  // namespace ppsim
