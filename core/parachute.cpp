#include "core/parachute.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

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

const char* inflationThrustName(InflationThrust t) {
  switch (t) {
    case InflationThrust::Momentum:
      return "momentum";
    case InflationThrust::Paper:
      return "paper";
  }
  return "?";
}

const char* fillBasisName(FillBasis b) { return b == FillBasis::Distance ? "distance" : "time"; }

const char* parachuteFailureName(ParachuteFailure f) {
  switch (f) {
    case ParachuteFailure::None:
      return "none";
    case ParachuteFailure::NoInflation:
      return "no_inflation";
    case ParachuteFailure::SkipReef:
      return "skip_reef";
    case ParachuteFailure::Partial:
      return "partial";
  }
  return "?";
}

double Parachute::findTargetDragArea(int segment) const {
  if (failure == ParachuteFailure::NoInflation) return start_drag_area;
  const double area = segment < static_cast<int>(reef.size()) ? reef[static_cast<std::size_t>(segment)].drag_area : drag_area;
  return failure == ParachuteFailure::Partial ? std::min(area, partial_fraction * drag_area) : area;
}

FillBasis Parachute::findSegmentBasis(int segment) const {
  if (segment < static_cast<int>(reef.size())) {
    const ReefStage& st = reef[static_cast<std::size_t>(segment)];
    if (st.fill_basis) return *st.fill_basis;
  }
  return fill_basis;
}

bool Parachute::fillsByDistance() const {
  if (initial_phase != CanopyPhase::Packed) return false;  // open from the start: no filling
  for (int s = 0; s < numSegments(); ++s)
    if (findSegmentBasis(s) == FillBasis::Distance) return true;
  return false;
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

CanopyInflation findCanopyInflation(const Parachute& p, const CanopyState& c, double t, double distance, double airspeed) {
  CanopyInflation out;
  if (c.phase == CanopyPhase::Packed) return out;
  if (p.failure == ParachuteFailure::NoInflation)
    return {CanopyPhase::Inflating, p.start_drag_area, 0.0};  // out of the bag, never fills
  const double target = p.findTargetDragArea(c.segment);
  const CanopyPhase settled = c.segment < p.numSegments() - 1 ? CanopyPhase::Reefed : CanopyPhase::Inflated;
  out.phase = settled;
  out.drag_area = target;
  const double peak = target + p.overshoot * (target - c.fill_from);
  if (c.fill_length > 0.0) {
    // Knacke's filling law in the filling distance s = (X − X_s)/(n D0) (parachute.hpp, "Filling by distance").
    const double s = std::max(0.0, (distance - c.fill_origin) / c.fill_length);
    if (s < 1.0) {
      const double sj1 = std::pow(s, p.fill_exponent - 1.0);  // s^(j−1), j >= 1
      out.phase = CanopyPhase::Inflating;
      out.drag_area = c.fill_from + (peak - c.fill_from) * sj1 * s;
      out.rate = (peak - c.fill_from) * p.fill_exponent * sj1 * airspeed / c.fill_length;
    } else if (p.overshoot > 0.0) {
      const double length = c.fill_speed * p.overshoot_decay;  // the decay distance v_s t_d
      const double decay = std::exp(-(distance - c.fill_origin - c.fill_length) / length);
      out.drag_area += (peak - target) * decay;
      out.rate = -(peak - target) * decay * airspeed / length;
    }
    return out;
  }
  if (!(c.fill_time > 0.0)) return out;
  // Knacke's filling law with the overshoot form of parachute.hpp.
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

// The phase and drag area now (the rate without the airspeed: only for a segment that fills by time).
CanopyInflation inflationNow(const Model& model, const State& state, int p) {
  return findCanopyInflation(parachuteAt(model, p), findCanopyState(model, state, p), state.t, findFillDistance(state, p), 0.0);
}

// |v_r| at the centre of pressure [m/s]; needs data.kin for `state`.
double findAirspeed(const Model& model, const Data& data, const State& state, const Parachute& par) {
  const PointKinematics cp = findPointKinematics(data, par.vbody, par.center_of_pressure);
  return (cp.v - model.wind.at(cp.p, state.t, cp.p.y())).norm();
}

// Segment s's filling, from the stage's own fill_time / fill_constant if it has one, else the parachute's,
// starting at X = distance with the given airspeed: by time, t_f (from a filling constant t_f = n D0 / v);
// by distance, L_f = n D0, X_s and v_s. Sets them in c.
void setSegmentFilling(const Parachute& par, int s, double airspeed, double distance, double t, CanopyState& c) {
  double tf = par.fill_time, n = par.fill_constant;
  if (s < static_cast<int>(par.reef.size())) {
    const ReefStage& st = par.reef[static_cast<std::size_t>(s)];
    if (st.fill_time > 0.0 || st.fill_constant > 0.0) tf = st.fill_time, n = st.fill_constant;
  }
  const bool by_distance = par.findSegmentBasis(s) == FillBasis::Distance;
  c.fill_time = 0.0;
  c.fill_length = 0.0;
  c.fill_origin = distance;
  c.fill_speed = airspeed;
  if (by_distance) {
    c.fill_length = n * par.nominal_diameter;  // a fill_time is finalizeParachutes' error with this basis
    if (!(par.overshoot > 0.0) || airspeed > 1e-9) return;
  } else if (tf > 0.0) {
    c.fill_time = tf;
    return;
  }
  if (!(airspeed > 1e-9)) {
    std::ostringstream os;
    os << "parachute '" << par.name << "' at t = " << t
       << " s: " << (by_distance ? "the overshoot's decay distance v·t_d" : "the filling time n·D0/v")
       << " is undefined at an airspeed of " << airspeed << " m/s";
    throw SimulationError(os.str());
  }
  c.fill_time = n * par.nominal_diameter / airspeed;
}

bool startInflationAt(const Model& model, const Data& data, State& state, int p, double t0) {
  CanopyState& c = state.discrete.canopies[static_cast<std::size_t>(p)];
  if (c.phase != CanopyPhase::Packed) return false;
  const Parachute& par = parachuteAt(model, p);
  const double v = findAirspeed(model, data, state, par);
  c.phase = CanopyPhase::Inflating;
  c.inflation_start = t0;
  c.start_airspeed = v;
  // A skipped reef fills the first segment straight to full, with the full stage's filling.
  c.segment = par.failure == ParachuteFailure::SkipReef ? par.numSegments() - 1 : 0;
  c.fill_start = t0;
  c.fill_from = par.start_drag_area;
  setSegmentFilling(par, c.segment, v, findFillDistance(state, p), t0, c);
  return true;
}

bool disreefAt(const Model& model, const Data& data, State& state, int p, double td) {
  CanopyState& c = state.discrete.canopies[static_cast<std::size_t>(p)];
  const Parachute& par = parachuteAt(model, p);
  if (c.phase == CanopyPhase::Packed || c.segment >= static_cast<int>(par.reef.size())) return false;
  if (par.failure == ParachuteFailure::NoInflation) return false;  // nothing to disreef: it never fills
  const double x = findFillDistance(state, p);
  const double v = findAirspeed(model, data, state, par);
  const double from = findCanopyInflation(par, c, td, x, v).drag_area;
  c.phase = CanopyPhase::Inflating;
  c.segment += 1;
  c.fill_start = td;
  c.fill_from = from;
  setSegmentFilling(par, c.segment, v, x, td, c);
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
  if (c.phase == CanopyPhase::Packed || par.failure == ParachuteFailure::NoInflation) return nan;
  if (c.segment == par.numSegments() - 1) return c.fill_time > 0.0 ? c.fill_start + c.fill_time : nan;
  // Still reefed: the last segment starts at the last disreef and fills with the parachute's own t_f.
  return par.fill_time > 0.0 ? c.inflation_start + par.reef.back().disreef_time + par.fill_time : nan;
}

bool isInflationCompleteByDistance(const Model& model, int p) {
  const Parachute& par = parachuteAt(model, p);
  return par.findSegmentBasis(par.numSegments() - 1) == FillBasis::Distance;
}

double findInflationCompleteValue(const Model& model, const State& state, int p) {
  const Parachute& par = parachuteAt(model, p);
  const CanopyState c = findCanopyState(model, state, p);
  if (c.phase == CanopyPhase::Packed || c.segment < par.numSegments() - 1 || !(c.fill_length > 0.0) ||
      par.failure == ParachuteFailure::NoInflation)
    return -1.0;
  return findFillProgress(c, findFillDistance(state, p)) - 1.0;
}

double findFillDistance(const State& state, int p) { return p < state.fill_distance.size() ? state.fill_distance[p] : 0.0; }

double findFillProgress(const CanopyState& c, double distance) {
  if (c.phase == CanopyPhase::Packed || !(c.fill_length > 0.0)) return std::numeric_limits<double>::quiet_NaN();
  return (distance - c.fill_origin) / c.fill_length;
}

double findFillEndTime(const Model& model, const State& state, int p) {
  const CanopyState c = findCanopyState(model, state, p);
  if (c.phase == CanopyPhase::Packed || !(c.fill_time > 0.0) || parachuteAt(model, p).failure == ParachuteFailure::NoInflation)
    return std::numeric_limits<double>::quiet_NaN();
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

double findPaperInflationThrust(const Parachute& p, const CanopyInflation& inf, double rho) {
  // Eq. (23): ṁ_A²/(ρ π R²) = 4π k_A² ρ (R Ṙ)², R Ṙ = (D_p²/8) φ̇ (parachute.hpp): no division by A.
  const double d2 = p.projected_diameter * p.projected_diameter;
  const double phidot = inf.rate / p.drag_area;
  return M_PI / 16.0 * p.added_mass_axial * p.added_mass_axial * rho * d2 * d2 * phidot * phidot;
}

bool startInflation(const Model& model, const Data& data, State& state, int p) {
  return startInflationAt(model, data, state, p, state.t);
}

bool disreef(const Model& model, const Data& data, State& state, int p) { return disreefAt(model, data, state, p, state.t); }

double findScheduledTransitionTime(const Model& model, const State& state, int p) {
  const Parachute& par = parachuteAt(model, p);
  const CanopyState& c = state.discrete.canopies[static_cast<std::size_t>(p)];
  const double none = std::numeric_limits<double>::infinity();
  if (c.phase == CanopyPhase::Packed) return std::isfinite(par.inflation_start) ? par.inflation_start : none;
  if (par.failure == ParachuteFailure::NoInflation) return none;  // its reefing lines hold nothing to release
  if (c.segment < static_cast<int>(par.reef.size()))
    return c.inflation_start + par.reef[static_cast<std::size_t>(c.segment)].disreef_time;
  return none;
}

bool applyScheduledTransition(const Model& model, const Data& data, State& state, int p) {
  const double at = findScheduledTransitionTime(model, state, p);
  if (!std::isfinite(at)) return false;
  return state.discrete.canopies[static_cast<std::size_t>(p)].phase == CanopyPhase::Packed
             ? startInflationAt(model, data, state, p, at)
             : disreefAt(model, data, state, p, at);
}

void updateCanopyInflation(const Model& model, Data& data, const State& state) {
  for (std::size_t i = 0; i < model.parachutes.size(); ++i) {
    const Parachute& par = model.parachutes[i];
    const int p = static_cast<int>(i);
    CanopyData& cd = data.canopies[i];
    const CanopyState c = findCanopyState(model, state, p);
    if (c.phase == CanopyPhase::Packed) {
      cd.inflation = CanopyInflation{};
      cd.airspeed = 0.0;
      cd.added_mass = CanopyAddedMass{};
      continue;
    }
    const PointKinematics cp = findPointKinematics(data, par.vbody, par.center_of_pressure);
    cd.cp_r = cp.r;
    cd.cp_p = cp.p;
    cd.cp_v = cp.v;
    cd.vr = cp.v - model.wind.at(cp.p, state.t, cp.p.y());
    cd.airspeed = cd.vr.norm();
    cd.inflation = findCanopyInflation(par, c, state.t, findFillDistance(state, p), cd.airspeed);
    if (par.added_mass_axial != 0.0 || par.added_mass_normal != 0.0) {
      const PointKinematics com = findPointKinematics(data, par.vbody, model.bodies[static_cast<std::size_t>(par.body)].com);
      cd.com_r = com.r;
      cd.com_p = com.p;
      cd.com_v = com.v;
      cd.com_density = findAirDensity(model, com.p, state.t);
      cd.added_mass = findCanopyAddedMass(par, cd.inflation, cd.com_density);
    }
  }
}

double findFillDistanceRate(const Model& model, const Data& data, int p) {
  const auto i = static_cast<std::size_t>(p);
  if (!model.parachutes[i].fillsByDistance()) return 0.0;
  return data.canopies[i].airspeed;  // 0 while packed
}

void addCanopyApparentMass(const Model& model, Data& data, const State&) {
  for (std::size_t i = 0; i < model.parachutes.size(); ++i) {
    const Parachute& par = model.parachutes[i];
    if (par.added_mass_axial == 0.0 && par.added_mass_normal == 0.0) continue;
    const CanopyData& cd = data.canopies[i];
    if (!(cd.inflation.drag_area > 0.0)) continue;
    data.body.added_mass[static_cast<std::size_t>(par.body)] +=
        makeAxialTensor(par.axis, cd.added_mass.axial, cd.added_mass.normal);
  }
}

void updateCanopyContactSpheres(const Model& model, Data& data, const State&) {
  for (std::size_t i = 0; i < model.parachutes.size(); ++i) {
    const Parachute& par = model.parachutes[i];
    const auto b = static_cast<std::size_t>(par.body);
    const double r0 = model.bodies[b].contact_radius;
    if (!(r0 > 0.0)) continue;  // no contact sphere
    const CanopyInflation& inf = data.canopies[i].inflation;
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
    const CanopyData& cd = data.canopies[i];  // updateCanopyInflation's
    const CanopyInflation& inf = cd.inflation;
    if (!(inf.drag_area > 0.0) && inf.rate == 0.0) continue;  // packed
    const int vb = par.vbody;
    const Matrix3d& R = k.R[vb];
    const Vector3d& w = k.w[vb];
    const Vector3d e = R * par.axis;
    // Aerodynamics at the centre of pressure on the wind-relative velocity.
    const PointKinematics cp{cd.cp_r, cd.cp_p, cd.cp_v};
    const Vector3d& vr = cd.vr;
    const double speed = cd.airspeed;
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
    // The inflation thrust at the centre of mass (momentum −Ṁ_a v_r, or Eq. (23) ṁ_A²/(ρA) e), and the
    // explicit rate of ½ vᵀ M_a v.
    if (inf.rate != 0.0 && (par.added_mass_axial != 0.0 || par.added_mass_normal != 0.0)) {
      const PointKinematics com{cd.com_r, cd.com_p, cd.com_v};
      const double rho = cd.com_density;
      const CanopyAddedMass& am = cd.added_mass;
      const Matrix3d mdot = R * makeAxialTensor(par.axis, am.axial_rate, am.normal_rate) * R.transpose();
      Vector3d f;
      if (par.inflation_thrust == InflationThrust::Paper) {
        f = findPaperInflationThrust(par, inf, rho) * e;
      } else {
        f = -(mdot * (com.v - model.wind.at(com.p, state.t, com.p.y())));
      }
      addPointForce(data, vb, com.r, f);
      data.forces.power_nc += f.dot(com.v) + 0.5 * com.v.dot(mdot * com.v);
    }
  }
}

namespace {

// The reef stages of pc (parachute k): drag areas increasing from start_drag_area and below drag_area,
// disreef times increasing from 0.
void checkReefStages(const Parachute& pc, int k) {
  double prev_area = pc.start_drag_area, prev_time = 0.0;
  for (std::size_t i = 0; i < pc.reef.size(); ++i) {
    const ReefStage& st = pc.reef[i];
    const std::string at = "reef[" + std::to_string(i) + "].";
    const auto bad = [&](const char* key, const std::string& expected, double found) {
      throw ModelError(ModelError::Part::Parachute, k, pc.name, at + key, expected, describeNumber(found));
    };
    if (!(st.drag_area > prev_area))
      bad("drag_area",
          "a drag area above " + std::string(i ? "the previous stage's " : "start_drag_area = ") + describeNumber(prev_area) +
              " m^2",
          st.drag_area);
    if (!(st.drag_area < pc.drag_area))
      bad("drag_area", "a drag area below the full canopy's " + describeNumber(pc.drag_area) + " m^2", st.drag_area);
    if (!(st.disreef_time > prev_time))
      bad("disreef_time", "a time after the previous stage's disreef_time = " + describeNumber(prev_time) + " s",
          st.disreef_time);
    prev_area = st.drag_area;
    prev_time = st.disreef_time;
  }
}

// Every segment that fills by distance has a filling constant (L_f = n D0) and no fill_time, its own or
// the parachute's that it inherits.
void checkDistanceFillings(const Parachute& pc, int k) {
  for (int s = 0; s < pc.numSegments(); ++s) {
    if (pc.findSegmentBasis(s) != FillBasis::Distance) continue;
    const bool stage = s < static_cast<int>(pc.reef.size());
    const ReefStage* st = stage ? &pc.reef[static_cast<std::size_t>(s)] : nullptr;
    const bool own = st && (st->fill_time > 0.0 || st->fill_constant > 0.0);
    const double tf = own ? st->fill_time : pc.fill_time;
    const double n = own ? st->fill_constant : pc.fill_constant;
    if (!(tf > 0.0) && n > 0.0) continue;
    const std::string at = stage ? "reef[" + std::to_string(s) + "]." : "";
    // The key to point at: the fill_time that is there, or (inherited from the parachute) the basis of the stage.
    const std::string key = own || !stage ? at + "fill_time" : at + "fill_basis";
    throw ModelError(ModelError::Part::Parachute, k, pc.name, key,
                     "fill_constant, not fill_time, with fill_basis = \"distance\" (the filling distance is n·D0)",
                     tf > 0.0
                         ? (own || !stage ? "" : "the parachute's ") + std::string("fill_time = ") + describeNumber(tf) + " s"
                         : "no fill_constant");
  }
}

// The failure mode: one of the four, partial_fraction in (0, 1]; a canopy that fails to open or to stay
// reefed starts packed, and skip_reef needs a reef stage to skip.
void checkFailureMode(const Parachute& pc, int k) {
  const auto fail = [&](const char* key, const std::string& expected, const std::string& found) {
    throw ModelError(ModelError::Part::Parachute, k, pc.name, key, expected, found);
  };
  if (pc.failure != ParachuteFailure::None && pc.failure != ParachuteFailure::NoInflation &&
      pc.failure != ParachuteFailure::SkipReef && pc.failure != ParachuteFailure::Partial)
    fail("failure", "one of \"none\" | \"no_inflation\" | \"skip_reef\" | \"partial\"", "another mode");
  if (!(pc.partial_fraction > 0.0 && pc.partial_fraction <= 1.0))
    fail("partial_fraction", "a fraction of the full drag area in (0, 1]", describeNumber(pc.partial_fraction));
  const bool packed_only = pc.failure == ParachuteFailure::NoInflation || pc.failure == ParachuteFailure::SkipReef;
  if (packed_only && pc.initial_phase != CanopyPhase::Packed)
    fail("failure",
         std::string("failure = \"") + parachuteFailureName(pc.failure) +
             "\" only with initial_phase = \"packed\" (it fails as it opens)",
         "initial_phase = \"inflated\"");
  if (pc.failure == ParachuteFailure::SkipReef && pc.reef.empty())
    fail("failure", "failure = \"skip_reef\" only on a canopy with reef stages ([[parachute.reef]])", "no reef stage");
}

}  // namespace

void finalizeParachutes(Model& model) {
  const double pi = M_PI;
  for (int k = 0; k < static_cast<int>(model.parachutes.size()); ++k) {
    Parachute& pc = model.parachutes[static_cast<std::size_t>(k)];
    const auto fail = [&](const std::string& key, const std::string& expected, const std::string& found, int element = -1) {
      throw ModelError(ModelError::Part::Parachute, k, pc.name, key, expected, found, element);
    };
    if (pc.body < 0 || pc.body >= static_cast<int>(model.bodies.size()))
      fail("body", "a body of the model", "index " + std::to_string(pc.body));
    for (int j = 0; j < k; ++j)
      if (model.parachutes[static_cast<std::size_t>(j)].body == pc.body)
        fail("body", "a body that is no other parachute's canopy",
             "\"" + model.bodies[static_cast<std::size_t>(pc.body)].name + "\", already the canopy of parachute[" +
                 std::to_string(j) + "]");
    pc.vbody = model.bodies[static_cast<std::size_t>(pc.body)].vbody;
    if (!pc.axis.allFinite() || !(pc.axis.norm() > 0.0)) fail("axis", "a non-zero vector", "the zero vector");
    pc.axis.normalize();
    if (!pc.center_of_pressure.allFinite()) fail("center_of_pressure", "a finite point [m]", "a non-finite one");
    for (const auto& [key, v] : {std::pair<const char*, double>{"nominal_diameter", pc.nominal_diameter},
                                 {"projected_diameter", pc.projected_diameter},
                                 {"reference_area", pc.reference_area},
                                 {"drag_area", pc.drag_area}})
      if (!(v > 0.0) || !std::isfinite(v)) fail(key, "a positive number", describeNumber(v));
    for (const auto& [key, t] : {std::pair<const char*, const CoefficientTable*>{"axial_coefficient", &pc.axial},
                                 {"normal_coefficient", &pc.normal},
                                 {"moment_coefficient", &pc.moment}}) {
      if (t->alpha.size() != t->value.size()) fail(key, "rows [alpha_deg, value]", "columns of different lengths");
      for (std::size_t r = 0; r < t->alpha.size(); ++r)
        if (!(t->alpha[r] >= 0.0 && t->alpha[r] <= pi) || (r > 0 && !(t->alpha[r] > t->alpha[r - 1])) ||
            !std::isfinite(t->value[r]))
          fail(key, "a row of an angle of attack in [0, 180] deg, above the previous row's, and a finite value",
               "one that is not", static_cast<int>(r));
    }
    if (pc.axial.empty() && !pc.normal.empty())
      fail("normal_coefficient", "normal_coefficient only together with axial_coefficient", "no axial table");
    if (pc.axial.empty() && !pc.moment.empty())
      fail("moment_coefficient", "moment_coefficient only together with axial_coefficient", "no axial table");
    if (!(pc.fill_exponent >= 1.0))
      fail("fill_exponent", "a number >= 1 (a finite rate of the apparent mass at the start)", describeNumber(pc.fill_exponent));
    for (const auto& [key, v] : {std::pair<const char*, double>{"overshoot", pc.overshoot},
                                 {"start_drag_area", pc.start_drag_area},
                                 {"added_mass_axial", pc.added_mass_axial},
                                 {"added_mass_normal", pc.added_mass_normal}})
      if (!(v >= 0.0)) fail(key, "a number >= 0", describeNumber(v));
    if (!std::isfinite(pc.cmq)) fail("cmq", "a finite number [1/rad]", describeNumber(pc.cmq));
    if (pc.inflation_thrust != InflationThrust::Momentum && pc.inflation_thrust != InflationThrust::Paper)
      fail("inflation_thrust", "one of \"momentum\" | \"paper\"", "another form");
    if (pc.overshoot > 0.0 && !(pc.overshoot_decay > 0.0))
      fail("overshoot_decay", "a positive number [s] with an overshoot", describeNumber(pc.overshoot_decay));
    if (pc.initial_phase != CanopyPhase::Packed && pc.initial_phase != CanopyPhase::Inflated)
      fail("initial_phase", "one of \"packed\" | \"inflated\"", "another phase");
    if (pc.initial_phase == CanopyPhase::Inflated && std::isfinite(pc.inflation_start))
      fail("inflation_start", "inflation_start only with initial_phase = \"packed\" (an inflated canopy does not fill)",
           describeNumber(pc.inflation_start));
    if (pc.initial_phase == CanopyPhase::Inflated && !pc.reef.empty())
      fail("reef", "reef only with initial_phase = \"packed\" (an inflated canopy does not fill)",
           std::to_string(pc.reef.size()) + " stage(s)");
    if (pc.initial_phase == CanopyPhase::Packed && !(pc.fill_time > 0.0) && !(pc.fill_constant > 0.0))
      fail("fill_time", "fill_time or fill_constant for a canopy that starts packed", "neither");
    checkReefStages(pc, k);
    if (pc.initial_phase == CanopyPhase::Packed) checkDistanceFillings(pc, k);
    checkFailureMode(pc, k);
    if (!(pc.start_drag_area < pc.drag_area))
      fail("start_drag_area", "a drag area below the full canopy's " + describeNumber(pc.drag_area) + " m^2",
           describeNumber(pc.start_drag_area));
  }
}

}  // namespace ppsim
