#include "core/model.hpp"

#include <cmath>
#include <iomanip>
#include <sstream>
#include <stdexcept>
#include <utility>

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

int findSingularComponent(const VirtualBody& vb, double cos_singular) {
  if (!(std::abs(cos_singular) < kSingularCos)) return -1;
  switch (vb.type) {
    case VgcType::Euler:
      return vb.locked[2] ? -1 : 2;
    case VgcType::Cable:
      return vb.locked[2] ? -1 : 0;
    case VgcType::Cartesian:
      return -1;
  }
  return -1;
}

std::optional<CoordinateSingularity> findCoordinateSingularity(const Model& model, const Eigen::VectorXd& q) {
  for (int i = 0; i < model.numVirtualBodies(); ++i) {
    const VirtualBody& vb = model.vbodies[i];
    if (vb.type == VgcType::Cartesian) continue;
    const double angle = vb.type == VgcType::Euler ? q[3 * i + 2] : q[3 * i];
    if (const int c = findSingularComponent(vb, std::cos(angle)); c >= 0) return CoordinateSingularity{i, c};
  }
  return std::nullopt;
}

std::string describeNumber(double v) {
  std::ostringstream os;
  os << std::setprecision(10) << v;
  return os.str();
}

namespace {

using Part = ModelError::Part;

bool symmetricPsd(const Matrix3d& m) {
  if (!m.allFinite() || (m - m.transpose()).norm() > 1e-9 * (1.0 + m.norm())) return false;
  Eigen::SelfAdjointEigenSolver<Matrix3d> es(m);
  return es.eigenvalues().minCoeff() >= -1e-12 * (1.0 + m.norm());
}

std::string quoted(const std::string& s) { return "\"" + s + "\""; }

// The names of the virtual bodies of type cable, quoted, for messages.
std::string cableNames(const Model& m) {
  std::string out;
  for (const VirtualBody& vb : m.vbodies)
    if (vb.type == VgcType::Cable) out += (out.empty() ? "" : ", ") + quoted(vb.name);
  return out;
}

// A coefficient table of body_aero (alpha in rad, shown in deg): as many values as angles, the angles
// increasing within [0, π], values finite.
void checkAeroTable(const CoefficientTable& t, const std::string& key, int body, const std::string& name) {
  if (t.alpha.size() != t.value.size())
    throw ModelError(Part::Body, body, name, "aero." + key,
                     "as many values as alpha_deg has rows (" + std::to_string(t.alpha.size()) + ")",
                     std::to_string(t.value.size()));
  const double deg = 180.0 / M_PI;
  for (std::size_t r = 0; r < t.alpha.size(); ++r) {
    const int e = static_cast<int>(r);
    if (!(t.alpha[r] >= 0.0 && t.alpha[r] <= M_PI))
      throw ModelError(Part::Body, body, name, "aero.alpha_deg", "an angle of attack in [0, 180] deg",
                       describeNumber(t.alpha[r] * deg), e);
    if (r > 0 && !(t.alpha[r] > t.alpha[r - 1]))
      throw ModelError(Part::Body, body, name, "aero.alpha_deg",
                       "an angle above the previous one (" + describeNumber(t.alpha[r - 1] * deg) + " deg)",
                       describeNumber(t.alpha[r] * deg), e);
    if (!std::isfinite(t.value[r]))
      throw ModelError(Part::Body, body, name, "aero." + key, "a finite number", describeNumber(t.value[r]), e);
  }
}

// The tree: parents before children (parent < i), finite attachments; fills ancestors.
void finalizeTree(Model& m) {
  const int n = m.numVirtualBodies();
  if (n == 0) throw ModelError(Part::Model, -1, "", "virtual_body", "at least one virtual body", "none");
  for (int i = 0; i < n; ++i) {
    const auto& vb = m.vbodies[i];
    if (vb.parent >= i || vb.parent < -1)
      throw ModelError(Part::VirtualBody, i, vb.name, "parent",
                       "a parent that comes before it (parent < " + std::to_string(i) + ")", std::to_string(vb.parent));
    if (!vb.attach.allFinite())
      throw ModelError(Part::VirtualBody, i, vb.name, "attach", "a finite vector [m]", "a non-finite one");
  }
  m.ancestors.assign(n, {});
  for (int i = 0; i < n; ++i) {
    const int p = m.vbodies[i].parent;
    if (p >= 0) m.ancestors[i] = m.ancestors[p];
    m.ancestors[i].push_back(i);
  }
}

// The real bodies: on a virtual body, mass >= 0, inertias and apparent mass symmetric PSD, contact
// spheres; fills bodies_on.
void finalizeBodies(Model& m) {
  const int n = m.numVirtualBodies();
  m.bodies_on.assign(n, {});
  for (int b = 0; b < static_cast<int>(m.bodies.size()); ++b) {
    const RealBody& rb = m.bodies[b];
    const auto bad = [&](const char* key, const std::string& expected, const std::string& found) {
      throw ModelError(Part::Body, b, rb.name, key, expected, found);
    };
    if (rb.vbody < 0 || rb.vbody >= n) bad("virtual_body", "a virtual body of the model", "index " + std::to_string(rb.vbody));
    if (!(rb.mass >= 0.0) || !std::isfinite(rb.mass)) bad("mass", "a number >= 0 [kg]", describeNumber(rb.mass));
    const std::string psd = "a symmetric positive semi-definite matrix";
    if (!symmetricPsd(rb.inertia)) bad("inertia", psd + " [kg m^2]", "one that is not");
    if (!symmetricPsd(rb.added_mass)) bad("added_mass", psd + " [kg]", "one that is not");
    if (!symmetricPsd(rb.added_inertia)) bad("added_inertia", psd + " [kg m^2]", "one that is not");
    if (!(rb.contact_radius >= 0.0) || !rb.contact_center.allFinite())
      throw ModelError(Part::Body, b, rb.name, "", "a contact sphere of radius >= 0 with a finite centre",
                       "radius " + describeNumber(rb.contact_radius));
    m.bodies_on[rb.vbody].push_back(b);
  }
}

// A load-elongation table: tension only, >= 2 rows from (0, 0), elongations increasing, forces non-decreasing.
void checkLineTable(const Line& ln, int l) {
  const auto& tb = ln.table;
  const auto bad = [&](const std::string& key, const std::string& expected, const std::string& found, int e = -1) {
    throw ModelError(Part::Line, l, ln.name, key, expected, found, e);
  };
  if (!ln.tension_only)
    bad("table", "a load-elongation table only on a tension-only line (tension_only = true)",
        "a table with tension_only = false");
  if (tb.elongation.size() < 2) bad("table.elongation", "at least 2 rows (the first at 0)", std::to_string(tb.elongation.size()));
  if (tb.force.size() != tb.elongation.size())
    bad("table.force", "as many forces as elongation values (" + std::to_string(tb.elongation.size()) + ")",
        std::to_string(tb.force.size()));
  if (tb.elongation[0] != 0.0)
    bad("table.elongation", "0 (the table starts at the unstretched length)", describeNumber(tb.elongation[0]), 0);
  if (tb.force[0] != 0.0) bad("table.force", "0 (no tension at the unstretched length)", describeNumber(tb.force[0]), 0);
  for (std::size_t r = 1; r < tb.elongation.size(); ++r) {
    const int e = static_cast<int>(r);
    if (!(tb.elongation[r] > tb.elongation[r - 1]) || !std::isfinite(tb.elongation[r]))
      bad("table.elongation", "a value above the previous one (" + describeNumber(tb.elongation[r - 1]) + ")",
          describeNumber(tb.elongation[r]), e);
    if (!(tb.force[r] >= tb.force[r - 1]) || !std::isfinite(tb.force[r]))
      bad("table.force", "a force no smaller than the previous one (" + describeNumber(tb.force[r - 1]) + " N)",
          describeNumber(tb.force[r]), e);
  }
}

// The lines: parameters >= 0, endpoints on the tree, a line along a cable VGC (Eq. 18) on a free d, one per
// cable; fills cable_line_of and the endpoints of those lines.
void finalizeLines(Model& m) {
  const int n = m.numVirtualBodies();
  m.cable_line_of.assign(n, -1);
  for (int l = 0; l < static_cast<int>(m.lines.size()); ++l) {
    Line& ln = m.lines[l];
    const auto bad = [&](const char* key, const std::string& expected, const std::string& found) {
      throw ModelError(Part::Line, l, ln.name, key, expected, found);
    };
    if (!(ln.stiffness >= 0.0)) bad("stiffness", "a number >= 0 [N/m]", describeNumber(ln.stiffness));
    if (!(ln.damping >= 0.0)) bad("damping", "a number >= 0 [N s/m]", describeNumber(ln.damping));
    if (!(ln.length >= 0.0)) bad("length", "a number >= 0 [m]", describeNumber(ln.length));
    if (ln.cable_vbody >= 0) {
      const std::string expected = "the name of a virtual body of type \"cable\" (" + cableNames(m) + ")";
      if (ln.cable_vbody >= n) bad("along", expected, "virtual body index " + std::to_string(ln.cable_vbody));
      const VirtualBody& cv = m.vbodies[ln.cable_vbody];
      if (cv.type != VgcType::Cable) bad("along", expected, quoted(cv.name) + ", of type " + quoted(vgcTypeName(cv.type)));
      if (cv.locked[1]) bad("along", "a cable virtual body whose d is free", quoted(cv.name) + ", whose d is locked");
      if (const int other = m.cable_line_of[ln.cable_vbody]; other >= 0)
        bad("along", "a cable virtual body that carries no other line",
            quoted(cv.name) + ", already carrying line[" + std::to_string(other) + "]");
      m.cable_line_of[ln.cable_vbody] = l;
      ln.a = {cv.parent, cv.attach};
      ln.b = {ln.cable_vbody, Vector3d::Zero()};
    }
    for (const auto& [key, e] : {std::pair<const char*, const Endpoint*>{"from", &ln.a}, {"to", &ln.b}})
      if (e->vbody < -1 || e->vbody >= n)
        bad(key, "an end on a virtual body of the model or the ground", "index " + std::to_string(e->vbody));
    if (!(ln.breaking_strength > 0.0)) bad("breaking_strength", "a positive number [N]", describeNumber(ln.breaking_strength));
    if (!ln.table.empty()) checkLineTable(ln, l);
  }
}

// The contacts (Eqs. 24-26): two or more distinct bodies with contact spheres, K > 0, D >= 0, n >= 1.
void checkContacts(const Model& m) {
  const int nb = static_cast<int>(m.bodies.size());
  for (int k = 0; k < static_cast<int>(m.contacts.size()); ++k) {
    const Contact& c = m.contacts[k];
    const auto bad = [&](const char* key, const std::string& expected, const std::string& found, int e = -1) {
      throw ModelError(Part::Contact, k, c.name, key, expected, found, e);
    };
    if (c.bodies.size() < 2) bad("bodies", "at least two bodies", std::to_string(c.bodies.size()));
    for (std::size_t a = 0; a < c.bodies.size(); ++a) {
      const int b = c.bodies[a], e = static_cast<int>(a);
      if (b < 0 || b >= nb) bad("bodies", "a body of the model", "index " + std::to_string(b), e);
      if (!(m.bodies[b].contact_radius > 0.0))
        bad("radius", "a contact sphere of radius > 0 on body " + quoted(m.bodies[b].name), "none", e);
      for (std::size_t a2 = 0; a2 < a; ++a2)
        if (c.bodies[a2] == b) bad("bodies", "a body not already in the contact", quoted(m.bodies[b].name) + ", listed twice", e);
    }
    if (!(c.stiffness > 0.0) || !std::isfinite(c.stiffness))
      bad("stiffness", "a positive number [N/m^n, K]", describeNumber(c.stiffness));
    if (!(c.damping >= 0.0) || !std::isfinite(c.damping)) bad("damping", "a number >= 0 [N s/m, D]", describeNumber(c.damping));
    if (!(c.exponent >= 1.0) || !std::isfinite(c.exponent)) bad("exponent", "a number >= 1 [1], n", describeNumber(c.exponent));
  }
}

// The applied loads and the payloads' aerodynamics ([body.aero]); normalizes the aero axes.
void finalizeLoadsAndAero(Model& m) {
  const int n = m.numVirtualBodies();
  for (int k = 0; k < static_cast<int>(m.loads.size()); ++k)
    if (m.loads[k].vbody < 0 || m.loads[k].vbody >= n)
      throw ModelError(Part::Load, k, m.loads[k].name, "body", "a body on a virtual body of the model",
                       "index " + std::to_string(m.loads[k].vbody));
  for (BodyAero& a : m.body_aero) {
    const int b = m.findBody(a.name);
    const auto bad = [&](const char* key, const std::string& expected, const std::string& found) {
      throw ModelError(Part::Body, b, a.name, key, expected, found);
    };
    if (a.vbody < 0 || a.vbody >= n) bad("virtual_body", "a virtual body of the model", "index " + std::to_string(a.vbody));
    if (!a.point.allFinite()) bad("aero.reference_point", "a finite point [m]", "a non-finite one");
    if (!a.axis.allFinite() || !(a.axis.norm() > 0.0)) bad("aero.axis", "a non-zero vector", "the zero vector");
    a.axis.normalize();
    if (!(a.reference_area > 0.0) || !std::isfinite(a.reference_area))
      bad("aero.reference_area", "a positive number [m^2, S]", describeNumber(a.reference_area));
    if (!(a.reference_length > 0.0) || !std::isfinite(a.reference_length))
      bad("aero.reference_length", "a positive number [m, L]", describeNumber(a.reference_length));
    if (a.axial.empty()) bad("aero.axial", "an array of numbers [1, one per alpha_deg row]", "none");
    checkAeroTable(a.axial, "axial", b, a.name);
    checkAeroTable(a.normal, "normal", b, a.name);
    checkAeroTable(a.moment, "moment", b, a.name);
    if (!std::isfinite(a.cmq)) bad("aero.cmq", "a finite number [1/rad]", describeNumber(a.cmq));
    if (!std::isfinite(a.clp)) bad("aero.clp", "a finite number [1/rad]", describeNumber(a.clp));
  }
}

// The config key of an event's value, by trigger.
const char* eventValueKey(TriggerKind k) {
  switch (k) {
    case TriggerKind::Time:
      return "time";
    case TriggerKind::After:
      return "delay";
    case TriggerKind::Altitude:
      return "altitude";
    case TriggerKind::LineForce:
      return "force";
    case TriggerKind::Speed:
      return "speed";
    case TriggerKind::GroundContact:
      return "height";
    case TriggerKind::LineStretch:
    case TriggerKind::InflationComplete:
    case TriggerKind::LineBreak:
      return "trigger";
  }
  return "trigger";
}

// The events: finite values, triggers and actions on parts of the model.
void checkEvents(const Model& m) {
  const int nb = static_cast<int>(m.bodies.size()), nl = static_cast<int>(m.lines.size());
  const int np = static_cast<int>(m.parachutes.size()), ne = static_cast<int>(m.events.size());
  for (int e = 0; e < ne; ++e) {
    const Event& ev = m.events[e];
    const auto bad = [&](const char* key, const std::string& expected, const std::string& found, int element = -1) {
      throw ModelError(Part::Event, e, ev.name, key, expected, found, element);
    };
    if (!std::isfinite(ev.value)) bad(eventValueKey(ev.trigger), "a finite number", describeNumber(ev.value));
    switch (ev.trigger) {
      case TriggerKind::After:
        if (ev.event < 0 || ev.event >= ne || ev.event == e)
          bad("after", "the name of another event", "index " + std::to_string(ev.event));
        break;
      case TriggerKind::Altitude:
      case TriggerKind::Speed:
      case TriggerKind::GroundContact:
        if (ev.body < 0 || ev.body >= nb) bad("body", "a body of the model", "index " + std::to_string(ev.body));
        break;
      case TriggerKind::LineStretch:
      case TriggerKind::LineForce:
        if (ev.line < 0 || ev.line >= nl) bad("line", "a line of the model", "index " + std::to_string(ev.line));
        break;
      case TriggerKind::LineBreak:
        if (ev.line < 0 || ev.line >= nl || !std::isfinite(m.lines[ev.line].breaking_strength))
          bad("trigger", "a break event of a line with a breaking strength", "index " + std::to_string(ev.line));
        break;
      case TriggerKind::InflationComplete:
        if (ev.parachute < 0 || ev.parachute >= np)
          bad("parachute", "a parachute of the model", "index " + std::to_string(ev.parachute));
        break;
      case TriggerKind::Time:
        break;
    }
    for (std::size_t k = 0; k < ev.cut_lines.size(); ++k)
      if (ev.cut_lines[k] < 0 || ev.cut_lines[k] >= nl)
        bad("cut", "a line of the model", "index " + std::to_string(ev.cut_lines[k]), static_cast<int>(k));
    for (const auto& [key, v] :
         {std::pair<const char*, const std::vector<int>*>{"start_inflation", &ev.start_inflation}, {"disreef", &ev.disreef}})
      for (std::size_t k = 0; k < v->size(); ++k)
        if ((*v)[k] < 0 || (*v)[k] >= np)
          bad(key, "a parachute of the model", "index " + std::to_string((*v)[k]), static_cast<int>(k));
  }
}

}  // namespace

void Model::finalize() {
  finalizeTree(*this);
  finalizeBodies(*this);
  finalizeLines(*this);
  checkContacts(*this);
  finalizeLoadsAndAero(*this);
  addLineBreakEvents(*this);
  checkEvents(*this);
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
