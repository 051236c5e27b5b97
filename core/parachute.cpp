#include "core/parachute.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "core/aero.hpp"
#include "core/data.hpp"
#include "core/errors.hpp"
#include "core/forces.hpp"
#include "core/kinematics.hpp"
#include "core/model.hpp"
#include "core/state.hpp"

namespace ppsim {

const char* canopyPhaseName(CanopyPhase p) {
  switch (p) {
    case CanopyPhase::Packed:
      return "packed";
    case CanopyPhase::Inflating:
      return "inflating";
    case CanopyPhase::Reefed:
      return "reefed";
    case CanopyPhase::Inflated:
      return "inflated";
  }
  return "?";
}

double Parachute::findTargetDragArea(int segment) const {
  return segment < static_cast<int>(reef.size()) ? reef[static_cast<std::size_t>(segment)].drag_area : drag_area;
}

CanopyState makeInitialCanopyState(const Parachute& p) {
  CanopyState c;
  if (p.initial_phase == CanopyPhase::Inflated) {  // open from the start: no filling, no reefing
    c.phase = CanopyPhase::Inflated;
    c.segment = p.numSegments() - 1;
    c.fill_from = p.drag_area;
  }
  return c;
}

CanopyInflation findCanopyInflation(const Parachute& p, const CanopyState& c, double t) {
  CanopyInflation out;
  if (c.phase == CanopyPhase::Packed) return out;
  const double target = p.findTargetDragArea(c.segment);
  const CanopyPhase settled = c.segment < p.numSegments() - 1 ? CanopyPhase::Reefed : CanopyPhase::Inflated;
  out.phase = settled;
  out.drag_area = target;
  if (!(c.fill_time > 0.0)) return out;
  // Knacke's filling law with the overshoot form of parachute.hpp.
  const double peak = target + p.overshoot * (target - c.fill_from);
  const double tau = std::max(0.0, (t - c.fill_start) / c.fill_time);
  if (tau < 1.0) {
    const double tj1 = std::pow(tau, p.fill_exponent - 1.0);  // τ^(j−1), j >= 1
    out.phase = CanopyPhase::Inflating;
    out.drag_area = c.fill_from + (peak - c.fill_from) * tj1 * tau;
    out.rate = (peak - c.fill_from) * p.fill_exponent * tj1 / c.fill_time;
  } else if (p.overshoot > 0.0) {
    const double decay = std::exp(-(t - c.fill_start - c.fill_time) / p.overshoot_decay);
    out.drag_area += (peak - target) * decay;
    out.rate = -(peak - target) * decay / p.overshoot_decay;
  }
  return out;
}

CanopyState findCanopyState(const Model& model, const State& state, int p) {
  const auto& cs = state.discrete.canopies;
  const std::size_t i = static_cast<std::size_t>(p);
  return i < cs.size() ? cs[i] : makeInitialCanopyState(model.parachutes[i]);
}

namespace {

const Parachute& parachuteAt(const Model& model, int p) { return model.parachutes[static_cast<std::size_t>(p)]; }

CanopyInflation inflationNow(const Model& model, const State& state, int p) {
  return findCanopyInflation(parachuteAt(model, p), findCanopyState(model, state, p), state.t);
}

// |v_r| at the centre of pressure [m/s]; needs data.kin for `state`.
double findAirspeed(const Model& model, const Data& data, const State& state, const Parachute& par) {
  const PointKinematics cp = findPointKinematics(data, par.vbody, par.center_of_pressure);
  return (cp.v - model.wind.at(cp.p, state.t, cp.p.y())).norm();
}

// t_f of segment s: the stage's own fill_time / fill_constant if it has one, else the parachute's;
// from a filling constant t_f = n D0 / v.
double findSegmentFillTime(const Parachute& par, int s, double airspeed, double t) {
  double tf = par.fill_time, n = par.fill_constant;
  if (s < static_cast<int>(par.reef.size())) {
    const ReefStage& st = par.reef[static_cast<std::size_t>(s)];
    if (st.fill_time > 0.0 || st.fill_constant > 0.0) tf = st.fill_time, n = st.fill_constant;
  }
  if (tf > 0.0) return tf;
  if (!(airspeed > 1e-9)) {
    std::ostringstream os;
    os << "parachute '" << par.name << "' at t = " << t << " s: the filling time n·D0/v is undefined at an airspeed of "
       << airspeed << " m/s";
    throw SimulationError(os.str());
  }
  return n * par.nominal_diameter / airspeed;
}

void sizeCanopies(const Model& model, State& state) {
  auto& cs = state.discrete.canopies;
  for (std::size_t i = cs.size(); i < model.parachutes.size(); ++i) cs.push_back(makeInitialCanopyState(model.parachutes[i]));
}

bool startInflationAt(const Model& model, const Data& data, State& state, int p, double t0) {
  sizeCanopies(model, state);
  CanopyState& c = state.discrete.canopies[static_cast<std::size_t>(p)];
  if (c.phase != CanopyPhase::Packed) return false;
  const Parachute& par = parachuteAt(model, p);
  const double v = findAirspeed(model, data, state, par);
  c.phase = CanopyPhase::Inflating;
  c.inflation_start = t0;
  c.start_airspeed = v;
  c.segment = 0;
  c.fill_start = t0;
  c.fill_from = par.start_drag_area;
  c.fill_time = findSegmentFillTime(par, 0, v, t0);
  return true;
}

bool disreefAt(const Model& model, const Data& data, State& state, int p, double td) {
  sizeCanopies(model, state);
  CanopyState& c = state.discrete.canopies[static_cast<std::size_t>(p)];
  const Parachute& par = parachuteAt(model, p);
  if (c.phase == CanopyPhase::Packed || c.segment >= static_cast<int>(par.reef.size())) return false;
  const double from = findCanopyInflation(par, c, td).drag_area;
  const double v = findAirspeed(model, data, state, par);
  c.phase = CanopyPhase::Inflating;
  c.segment += 1;
  c.fill_start = td;
  c.fill_from = from;
  c.fill_time = findSegmentFillTime(par, c.segment, v, td);
  return true;
}

}  // namespace

CanopyPhase findCanopyPhase(const Model& model, const State& state, int p) { return inflationNow(model, state, p).phase; }

double findDragArea(const Model& model, const State& state, int p) { return inflationNow(model, state, p).drag_area; }

double findCanopyRadius(const Model& model, const State& state, int p) {
  const Parachute& par = parachuteAt(model, p);
  return 0.5 * par.projected_diameter * std::sqrt(std::max(0.0, findDragArea(model, state, p)) / par.drag_area);
}

double findInflationCompleteTime(const Model& model, const State& state, int p) {
  const Parachute& par = parachuteAt(model, p);
  const CanopyState c = findCanopyState(model, state, p);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (c.phase == CanopyPhase::Packed) return nan;
  if (c.segment == par.numSegments() - 1) return c.fill_time > 0.0 ? c.fill_start + c.fill_time : nan;
  // Still reefed: the last segment starts at the last disreef and fills with the parachute's own t_f.
  return par.fill_time > 0.0 ? c.inflation_start + par.reef.back().disreef_time + par.fill_time : nan;
}

double findFillEndTime(const Model& model, const State& state, int p) {
  const CanopyState c = findCanopyState(model, state, p);
  if (c.phase == CanopyPhase::Packed || !(c.fill_time > 0.0)) return std::numeric_limits<double>::quiet_NaN();
  return c.fill_start + c.fill_time;
}

CanopyAddedMass findCanopyAddedMass(const Parachute& p, const CanopyInflation& inf, double rho) {
  // m = k ρ V, V = (2/3) π R³ = (π/12) D_p³ φ^(3/2), φ = A / A_full.
  CanopyAddedMass out;
  const double phi = std::max(0.0, inf.drag_area) / p.drag_area;
  const double rv_full = rho * M_PI / 12.0 * p.projected_diameter * p.projected_diameter * p.projected_diameter;
  const double sq = std::sqrt(phi);
  const double m = rv_full * phi * sq;                              // ρ V
  const double mdot = rv_full * 1.5 * sq * inf.rate / p.drag_area;  // ρ dV/dt
  out.axial = p.added_mass_axial * m;
  out.normal = p.added_mass_normal * m;
  out.axial_rate = p.added_mass_axial * mdot;
  out.normal_rate = p.added_mass_normal * mdot;
  return out;
}

Matrix3d makeAxialTensor(const Vector3d& axis, double axial, double normal) {
  Matrix3d m = (axial - normal) * axis * axis.transpose();
  m.diagonal().array() += normal;
  return m;
}

bool startInflation(const Model& model, const Data& data, State& state, int p) {
  return startInflationAt(model, data, state, p, state.t);
}

bool disreef(const Model& model, const Data& data, State& state, int p) { return disreefAt(model, data, state, p, state.t); }

bool applyCanopySchedule(const Model& model, Data& data, State& state) {
  if (model.parachutes.empty()) return false;
  sizeCanopies(model, state);
  bool fired = false, kinematics = false;
  auto due = [&](double at) { return at <= state.t + 1e-9 * std::max(1.0, std::abs(at)); };
  auto needKinematics = [&] {
    if (!kinematics) computeKinematics_BaseToTip(model, data, state);
    kinematics = true;
  };
  for (std::size_t i = 0; i < model.parachutes.size(); ++i) {
    const Parachute& par = model.parachutes[i];
    const int p = static_cast<int>(i);
    CanopyState& c = state.discrete.canopies[i];
    if (c.phase == CanopyPhase::Packed && std::isfinite(par.inflation_start) && due(par.inflation_start)) {
      needKinematics();
      if (startInflationAt(model, data, state, p, par.inflation_start)) fired = true;
    }
    while (c.phase != CanopyPhase::Packed && c.segment < static_cast<int>(par.reef.size()) &&
           due(c.inflation_start + par.reef[static_cast<std::size_t>(c.segment)].disreef_time)) {
      needKinematics();
      if (disreefAt(model, data, state, p, c.inflation_start + par.reef[static_cast<std::size_t>(c.segment)].disreef_time))
        fired = true;
    }
    c.phase = findCanopyInflation(par, c, state.t).phase;  // the end of a filling: no change of forces
  }
  return fired;
}

void addCanopyApparentMass(const Model& model, Data& data, const State& state) {
  for (std::size_t i = 0; i < model.parachutes.size(); ++i) {
    const Parachute& par = model.parachutes[i];
    if (par.added_mass_axial == 0.0 && par.added_mass_normal == 0.0) continue;
    const CanopyInflation inf = inflationNow(model, state, static_cast<int>(i));
    if (!(inf.drag_area > 0.0)) continue;
    const PointKinematics com = findPointKinematics(data, par.vbody, model.bodies[static_cast<std::size_t>(par.body)].com);
    const CanopyAddedMass am = findCanopyAddedMass(par, inf, findAirDensity(model, com.p, state.t));
    data.body.added_mass[static_cast<std::size_t>(par.body)] += makeAxialTensor(par.axis, am.axial, am.normal);
  }
}

void updateCanopyContactSpheres(const Model& model, Data& data, const State& state) {
  for (std::size_t i = 0; i < model.parachutes.size(); ++i) {
    const Parachute& par = model.parachutes[i];
    const auto b = static_cast<std::size_t>(par.body);
    const double r0 = model.bodies[b].contact_radius;
    if (!(r0 > 0.0)) continue;  // no contact sphere
    const CanopyInflation inf = inflationNow(model, state, static_cast<int>(i));
    const double phi = std::max(0.0, inf.drag_area) / par.drag_area;
    const double sq = std::sqrt(phi);
    data.body.contact_radius[b] = r0 * sq;
    data.body.contact_radius_rate[b] = sq > 0.0 ? 0.5 * r0 * inf.rate / (par.drag_area * sq) : 0.0;
  }
}

void applyParachutes(const Model& model, Data& data, const State& state) {
  const auto& k = data.kin;
  for (std::size_t i = 0; i < model.parachutes.size(); ++i) {
    const Parachute& par = model.parachutes[i];
    const CanopyInflation inf = inflationNow(model, state, static_cast<int>(i));
    if (!(inf.drag_area > 0.0) && inf.rate == 0.0) continue;  // packed
    const int vb = par.vbody;
    const Matrix3d& R = k.R[vb];
    const Vector3d& w = k.w[vb];
    const Vector3d e = R * par.axis;
    // Aerodynamics at the centre of pressure on the wind-relative velocity.
    const PointKinematics cp = findPointKinematics(data, vb, par.center_of_pressure);
    const Vector3d vr = cp.v - model.wind.at(cp.p, state.t, cp.p.y());
    const double speed = vr.norm();
    if (speed > 0.0 && inf.drag_area > 0.0) {
      const double qbar = 0.5 * findAirDensity(model, cp.p, state.t) * speed * speed;
      const double s = inf.drag_area / par.drag_area;
      const Vector3d u = -vr / speed;
      Vector3d f = Vector3d::Zero(), m = Vector3d::Zero();
      const double qs = qbar * par.reference_area * s;
      if (par.axial.empty()) {
        f = (qbar * inf.drag_area) * u;
      } else {  // the shared coefficient form (aero.hpp) on S0 s and D0
        addTableLoad(par.axial, par.normal, par.moment, e, u, qs, par.nominal_diameter, f, m);
      }
      addRateDamping(par.cmq, 0.0, e, w, qs, par.nominal_diameter, speed, m);
      addPointForce(data, vb, cp.r, f);
      addTorque(data, vb, m);
      data.forces.power_nc += f.dot(cp.v) + m.dot(w);
    }
    // Eq. (23): the inflation thrust −Ṁ_a v_r at the centre of mass, and the explicit rate of ½ vᵀ M_a v.
    if (inf.rate != 0.0 && (par.added_mass_axial != 0.0 || par.added_mass_normal != 0.0)) {
      const PointKinematics com = findPointKinematics(data, vb, model.bodies[static_cast<std::size_t>(par.body)].com);
      const CanopyAddedMass am = findCanopyAddedMass(par, inf, findAirDensity(model, com.p, state.t));
      const Matrix3d mdot = R * makeAxialTensor(par.axis, am.axial_rate, am.normal_rate) * R.transpose();
      const Vector3d vr_c = com.v - model.wind.at(com.p, state.t, com.p.y());
      const Vector3d f = -(mdot * vr_c);
      addPointForce(data, vb, com.r, f);
      data.forces.power_nc += f.dot(com.v) + 0.5 * com.v.dot(mdot * com.v);
    }
  }
}

void finalizeParachutes(Model& model) {
  const double pi = M_PI;
  for (Parachute& pc : model.parachutes) {
    auto fail = [&](const std::string& why) { throw std::invalid_argument("parachute '" + pc.name + "': " + why); };
    if (pc.body < 0 || pc.body >= static_cast<int>(model.bodies.size())) fail("no such body");
    for (const Parachute& other : model.parachutes)
      if (&other != &pc && other.body == pc.body) fail("its body is the canopy of another parachute too");
    pc.vbody = model.bodies[static_cast<std::size_t>(pc.body)].vbody;
    if (!pc.axis.allFinite() || !(pc.axis.norm() > 0.0)) fail("the axis must be a non-zero vector");
    pc.axis.normalize();
    if (!pc.center_of_pressure.allFinite()) fail("the centre of pressure is not finite");
    for (double v : {pc.nominal_diameter, pc.projected_diameter, pc.reference_area, pc.drag_area})
      if (!(v > 0.0) || !std::isfinite(v)) fail("diameters, reference area and drag area must be > 0");
    for (const CoefficientTable* t : {&pc.axial, &pc.normal, &pc.moment}) {
      if (t->alpha.size() != t->value.size()) fail("a coefficient table has columns of different lengths");
      for (std::size_t r = 0; r < t->alpha.size(); ++r)
        if (!(t->alpha[r] >= 0.0 && t->alpha[r] <= pi) || (r > 0 && !(t->alpha[r] > t->alpha[r - 1])) ||
            !std::isfinite(t->value[r]))
          fail("a coefficient table needs angles increasing within [0, pi] and finite values");
    }
    if (pc.axial.empty() && (!pc.normal.empty() || !pc.moment.empty())) fail("normal and moment tables need an axial table");
    if (!(pc.fill_exponent >= 1.0) || !(pc.overshoot >= 0.0) || !(pc.start_drag_area >= 0.0) || !(pc.added_mass_axial >= 0.0) ||
        !(pc.added_mass_normal >= 0.0) || !std::isfinite(pc.cmq))
      fail("fill_exponent >= 1, overshoot, start_drag_area and the apparent-mass coefficients >= 0, cmq finite");
    if (pc.overshoot > 0.0 && !(pc.overshoot_decay > 0.0)) fail("an overshoot needs overshoot_decay > 0");
    if (pc.initial_phase != CanopyPhase::Packed && pc.initial_phase != CanopyPhase::Inflated)
      fail("the initial phase is packed or inflated");
    if (pc.initial_phase == CanopyPhase::Inflated && (std::isfinite(pc.inflation_start) || !pc.reef.empty()))
      fail("a canopy that starts inflated has no inflation_start and no reef stages");
    if (pc.initial_phase == CanopyPhase::Packed && !(pc.fill_time > 0.0) && !(pc.fill_constant > 0.0))
      fail("a packed canopy needs fill_time or fill_constant");
    double prev_area = pc.start_drag_area, prev_time = 0.0;
    for (const ReefStage& st : pc.reef) {
      if (!(st.drag_area > prev_area) || !(st.drag_area < pc.drag_area))
        fail("reef drag areas must increase from start_drag_area and stay below drag_area");
      if (!(st.disreef_time > prev_time)) fail("disreef times must be > 0 and increasing");
      prev_area = st.drag_area;
      prev_time = st.disreef_time;
    }
    if (!(pc.drag_area > prev_area)) fail("start_drag_area must be below drag_area");
  }
}

}  // namespace ppsim
