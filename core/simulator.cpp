#include "core/simulator.hpp"

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cmath>
#include <sstream>

#include "core/adaptive.hpp"
#include "core/deployment.hpp"
#include "core/dopri5.hpp"
#include "core/errors.hpp"
#include "core/events.hpp"
#include "core/forces.hpp"
#include "core/kinematics.hpp"
#include "core/parachute.hpp"

namespace ppsim {

int Trajectory::column(const std::string& name) const {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return static_cast<int>(i);
  return -1;
}

void defineTrajectoryColumns(const Model& model, Trajectory& traj) {
  traj.names = {"t"};
  traj.units = {"s"};
  auto add = [&](const std::string& n, const char* u) {
    traj.names.push_back(n);
    traj.units.push_back(u);
  };
  for (const RealBody& b : model.bodies) {
    for (const char* c : {"x", "y", "z"}) add(b.name + "." + c, "m");
    for (const char* c : {"vx", "vy", "vz"}) add(b.name + "." + c, "m/s");
    for (const char* c : {"qw", "qx", "qy", "qz"}) add(b.name + "." + c, "1");
    for (const char* c : {"roll", "pitch", "yaw"}) add(b.name + "." + c, "rad");
    for (const char* c : {"wx", "wy", "wz"}) add(b.name + "." + c, "rad/s");
  }
  for (const Line& l : model.lines) {
    add(l.name + ".length", "m");
    add(l.name + ".tension", "N");
  }
  add("energy.kinetic", "J");
  add("energy.potential", "J");
  add("energy.work_nc", "J");
  for (const Parachute& p : model.parachutes) {
    add(p.name + ".drag_area", "m^2");
    add(p.name + ".reef_stage", "1");
    add(p.name + ".phase", "1");
  }
}

void appendTrajectoryRow(const Model& model, const Data& data, const State& state, double work_nc, Trajectory& traj) {
  auto& v = traj.values;
  v.push_back(state.t);
  for (const RealBody& b : model.bodies) {
    const PointKinematics pk = findPointKinematics(data, b.vbody, b.com);
    const Matrix3d& R = data.kin.R[b.vbody];
    Eigen::Quaterniond qt(R);
    if (qt.w() < 0) qt.coeffs() *= -1.0;
    const Vector3d e = eulerVgcFromRotation(R);  // (roll γ, yaw φ, pitch ϑ)
    const Vector3d& w = data.kin.w[b.vbody];
    v.insert(v.end(), {pk.p.x(), pk.p.y(), pk.p.z(), pk.v.x(), pk.v.y(), pk.v.z(), qt.w(), qt.x(), qt.y(), qt.z(), e[0], e[2],
                       e[1], w.x(), w.y(), w.z()});
  }
  for (std::size_t l = 0; l < model.lines.size(); ++l) {
    v.push_back(data.forces.line_length[l]);
    v.push_back(data.forces.line_tension[l]);
  }
  v.push_back(computeKineticEnergy(model, data));
  v.push_back(data.forces.potential);
  v.push_back(work_nc);
  for (std::size_t p = 0; p < model.parachutes.size(); ++p) {
    const CanopyInflation& inf = data.canopies[p].inflation;
    v.push_back(inf.drag_area);
    v.push_back(findCanopyState(model, state, static_cast<int>(p)).segment);
    v.push_back(static_cast<double>(static_cast<int>(inf.phase)));  // the CanopyPhase code (docs/output.md)
  }
}

double findLargestStep(const Model& model, const SimulationSettings& settings) {
  if (std::isfinite(settings.max_step) || !model.wind.turbulence) return settings.max_step;
  return model.wind.turbulence->params().sample_interval;
}

Simulator::Simulator(const Model& model, const SimulationSettings& settings, const State& initial)
    : model_(model),
      settings_(settings),
      on_grid_(!isAdaptiveIntegrator(settings.integrator)),
      data_(model),
      state_(initial),
      scratch_(initial),
      fill_parachutes_(findFillParachutes(model)),
      x_(2 * model.nq() + static_cast<int>(fill_parachutes_.size()) + 1) {
  if (!(settings.step > 0.0)) throw std::invalid_argument("the step must be positive");
  const int nq = model.nq();
  x_.head(nq) = initial.q;
  x_.segment(nq, nq) = initial.qd;
  // X of the distance-basis canopies: as given (0 where the initial state has none).
  for (std::size_t k = 0; k < fill_parachutes_.size(); ++k)
    x_[2 * nq + static_cast<int>(k)] = findFillDistance(initial, fill_parachutes_[k]);
  x_[workIndex()] = 0.0;
  for (State* s : {&state_, &scratch_}) {
    s->fill_distance = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(model.parachutes.size()));
    for (std::size_t p = 0; p < model.parachutes.size(); ++p)
      s->fill_distance[static_cast<Eigen::Index>(p)] = findFillDistance(initial, static_cast<int>(p));
  }
  dense_ = Eigen::VectorXd::Zero(x_.size());
  t0_ = initial.t;
  const int dim = static_cast<int>(x_.size());
  if (on_grid_) {
    integrator_ = makeIntegrator(settings.integrator, dim, settings.step);
  } else {
    SimulationSettings adaptive = settings;
    adaptive.max_step = findLargestStep(model, settings);  // the config's, or the turbulence's sample interval
    integrator_ = makeAdaptiveIntegrator(adaptive, dim);
  }
  // Every event fires at most once: its key time's slot and name are made here, so a firing allocates nothing.
  key_times_.reserve(model.events.size());
  for (const Event& ev : model.events) pending_names_.push_back(ev.name);
  g_start_.assign(model.events.size(), std::nan(""));
  g_end_ = g_start_;
  g_rate_ = g_start_;
  bracket_a_ = bracket_ga_ = bracket_b_ = bracket_gb_ = g_prev_ = g_start_;
  using EL = SimulationSettings::EventLocation;
  event_location_ = settings.event_location != EL::Auto ? settings.event_location : on_grid_ ? EL::StepEnds : EL::RateBound;
  if (event_location_ == EL::Sampled && settings.event_samples < 2)
    throw std::invalid_argument("event_samples: expected at least 2 pieces per step, found " +
                                std::to_string(settings.event_samples));
  // The discrete state, sized once: from here on every copy of it is a plain assignment.
  state_.discrete = DiscreteState(model, initial.discrete);
  applyScheduledTransitions();  // those configured at or before the initial instant are part of the initial state
  scratch_.discrete = state_.discrete;
  step_start_.discrete = state_.discrete;
}

std::vector<int> Simulator::findFillParachutes(const Model& model) {
  std::vector<int> out;
  for (std::size_t p = 0; p < model.parachutes.size(); ++p)
    if (model.parachutes[p].fillsByDistance()) out.push_back(static_cast<int>(p));
  return out;
}

void Simulator::unpack(const Eigen::VectorXd& x, double t, State& s) const {
  const int nq = model_.nq();
  s.t = t;
  s.q = x.head(nq);
  s.qd = x.segment(nq, nq);
  for (std::size_t k = 0; k < fill_parachutes_.size(); ++k)
    s.fill_distance[fill_parachutes_[k]] = x[2 * nq + static_cast<int>(k)];
}

namespace {
// Bounds no parachute system reaches: beyond them the integration has diverged (a step too large for a stiff
// line, a singular configuration), and saying so beats the symptom it would cause next (an altitude outside
// the atmosphere model, a "singular" joint inertia). Lengths [m], angles [rad], and their rates.
constexpr double kMaxLength = 1e6, kMaxAngle = 1e6, kMaxSpeed = 1e4, kMaxRate = 1e4;
}  // namespace

void Simulator::checkDivergence(double t, const Eigen::VectorXd& x) const {
  const int nq = model_.nq();
  int bad = -1;
  double limit = 0.0;
  for (int k = 0; k < 2 * nq && bad < 0; ++k) {
    const int dof = k % nq;
    const VgcType type = model_.vbodies[static_cast<std::size_t>(dof / 3)].type;
    const bool length = type == VgcType::Cartesian || (type == VgcType::Cable && dof % 3 == 1);
    limit = k < nq ? (length ? kMaxLength : kMaxAngle) : (length ? kMaxSpeed : kMaxRate);
    if (!(std::abs(x[k]) <= limit)) bad = k;
  }
  for (int k = 2 * nq; k < x.size() && bad < 0; ++k)
    if (!std::isfinite(x[k])) bad = k, limit = std::numeric_limits<double>::infinity();
  if (bad < 0 && std::isfinite(t)) return;
  std::ostringstream os;
  const double last = last_within_bounds_;
  os << "the integration diverged";
  if (std::isfinite(t)) os << " at t = " << t << " s";
  if (bad >= 0 && bad < 2 * nq) {
    os << ": " << (bad < nq ? "" : "the rate of ") << describeDof(model_, bad % nq) << " = " << x[bad];
    if (std::isfinite(x[bad])) os << ", beyond " << limit << " (no parachute system gets there)";
  } else if (bad >= 0) {
    os << ": " << (bad == workIndex() ? "the work of the non-conservative forces" : "a canopy's air path") << " = " << x[bad];
  } else {
    os << ": the time itself is not finite";
  }
  if (!std::isfinite(last))
    os << "; from the initial state on (a velocity or rate beyond any parachute system's?)";
  else
    os << "; the last accepted state, at t = " << last << " s, was within bounds (a step too large for the stiffest line, "
       << "or a force that blows up, e.g. a huge stiffness)";
  throw SimulationError(os.str());
}

void Simulator::derivative(double t, const Eigen::VectorXd& x, Eigen::VectorXd& dxdt) {
  unpack(x, t, scratch_);
  ++rhs_evaluations_;
  try {
    evaluate(model_, data_, scratch_, settings_.solver);
  } catch (const SimulationError&) {
    checkDivergence(t, x);  // a diverged state is named as such, not by the symptom it caused
    throw;
  }
  rhs_evaluated_last_ = true;
  const int nq = model_.nq();
  dxdt.head(nq) = scratch_.qd;
  dxdt.segment(nq, nq) = data_.dyn.qdd;
  for (std::size_t k = 0; k < fill_parachutes_.size(); ++k)
    dxdt[2 * nq + static_cast<int>(k)] = findFillDistanceRate(model_, data_, fill_parachutes_[k]);
  dxdt[workIndex()] = data_.forces.power_nc;
}

namespace {

// The same bits (NaN included: an instant not yet set equals itself).
bool sameBits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }
bool sameBits(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  if (a.size() != b.size()) return false;
  for (Eigen::Index i = 0; i < a.size(); ++i)
    if (!sameBits(a[i], b[i])) return false;
  return true;
}
// The structured bindings name every member: a member added to CanopyState, DiscreteState or State without a
// comparison here is a compile error (the number of names must equal the number of members). They bind by
// position: a reordering of two members of one type would compile, so the names here follow the declarations.
bool sameCanopy(const CanopyState& a, const CanopyState& b) {
  const auto& [phase, inflation_start, start_airspeed, segment, fill_start, fill_time, fill_from, fill_length, fill_origin,
               fill_speed] = a;
  return phase == b.phase && segment == b.segment && sameBits(inflation_start, b.inflation_start) &&
         sameBits(start_airspeed, b.start_airspeed) && sameBits(fill_start, b.fill_start) && sameBits(fill_time, b.fill_time) &&
         sameBits(fill_from, b.fill_from) && sameBits(fill_length, b.fill_length) && sameBits(fill_origin, b.fill_origin) &&
         sameBits(fill_speed, b.fill_speed);
}
// Every field of a State that evaluate() reads, bit for bit.
bool sameState(const State& a, const State& b) {
  const auto& [t, q, qd, fill_distance, discrete] = a;
  const auto& [line_cut, event_time, canopies, deployment_done] = discrete;
  const DiscreteState& db = b.discrete;
  if (!sameBits(t, b.t) || !sameBits(q, b.q) || !sameBits(qd, b.qd) || !sameBits(fill_distance, b.fill_distance) ||
      line_cut != db.line_cut || deployment_done != db.deployment_done || event_time.size() != db.event_time.size() ||
      canopies.size() != db.canopies.size())
    return false;
  for (std::size_t e = 0; e < event_time.size(); ++e)
    if (!sameBits(event_time[e], db.event_time[e])) return false;
  for (std::size_t p = 0; p < canopies.size(); ++p)
    if (!sameCanopy(canopies[p], db.canopies[p])) return false;
  return true;
}

// A time trigger is met within round-off of its instant.
double findTimeTolerance(double t) { return -1e-12 * std::max(1.0, std::abs(t)); }
}  // namespace

bool Simulator::dataHoldsStateEvaluation() const { return rhs_evaluated_last_ && sameState(scratch_, state_); }

void Simulator::step() {
  if (ended_) return;
  if (!initial_events_fired_) {
    initial_events_fired_ = true;
    fireReadyEvents(false);
    if (ended_) return;
  }
  const bool motion = hasMotionTriggers();
  step_start_.discrete = state_.discrete;  // the vectors keep their size: no allocation
  step_start_.released = released_;
  double t_limit = findNextTimeTrigger();
  if (motion && event_location_ == SimulationSettings::EventLocation::RateBound) t_limit = std::min(t_limit, findCrossingBound());
  advance(t_limit);
  const Crossing first = motion ? locateEarliestCrossing() : Crossing{};
  if (first.event >= 0 && first.time < state_.t) {
    rewindTo(first.time);  // the rest of the step was computed without the event
    fireReadyEvents(false);
  } else {
    fireReadyEvents(motion && !locator_evaluated_);  // data_ holds the step's end unless the locator evaluated others
  }
  checkWallTime();
}

bool Simulator::hasMotionTriggers() const {
  for (std::size_t e = 0; e < model_.events.size(); ++e)
    if (!isTimeTrigger(model_, model_.events[e]) && !state_.discrete.hasFired(e)) return true;
  return false;
}

double Simulator::findNextTimeTrigger() const {
  double t = std::numeric_limits<double>::infinity();
  for (std::size_t e = 0; e < model_.events.size(); ++e)
    if (isTimeTrigger(model_, model_.events[e]) && !state_.discrete.hasFired(e))
      t = std::min(t, findTriggerTime(model_, state_, static_cast<int>(e)));
  for (std::size_t p = 0; p < model_.parachutes.size(); ++p)
    t = std::min(t, findScheduledTransitionTime(model_, state_, static_cast<int>(p)));
  if (!on_grid_) {
    // A gust shorter than the step could fall between its stages unseen: the adaptive step ends where each gust
    // starts and where it ends, so the error control judges the steps across it.
    const double after = state_.t + 1e-12 * std::max(1.0, std::abs(state_.t));
    for (const OneMinusCosineGust& g : model_.wind.gusts)
      for (double tg : {g.start(), g.end()})
        if (tg > after) t = std::min(t, tg);
  }
  return t;
}

void Simulator::advance(double t_trigger) {
  rhs_evaluated_last_ = false;  // from here to the step's end only the integrator's derivative() evaluates
  double t = state_.t;
  if (on_grid_) {
    // rk4 steps on the grid t0 + k h (no drift from summing h) and shortens a step only to end on a trigger.
    const double h = settings_.step;
    const double grid = t0_ + static_cast<double>(grid_index_ + 1) * h;
    if (t_trigger < grid - 1e-9 * h) {
      integrator_->step(*this, t, x_, t_trigger);
    } else {
      integrator_->step(*this, t, x_, grid);
      ++grid_index_;
    }
  } else {
    integrator_->step(*this, t, x_, std::min(settings_.end_time, t_trigger));
  }
  checkDivergence(t, x_);  // the accepted state (a trial stage beyond the bounds may still be rejected)
  last_within_bounds_ = t;
  unpack(x_, t, state_);
}

double Simulator::findTriggerAt(int e, double t) {
  integrator_->interpolate(t, dense_);
  unpack(dense_, t, scratch_);
  ++other_evaluations_;
  evaluate(model_, data_, scratch_, settings_.solver);
  return findTriggerValue(model_, data_, scratch_, e);
}

double Simulator::findCrossingBound() const {
  // g < 0 rising at the rate r of its secant over the last step would reach zero in −g/r. For a g of constant
  // curvature over the step, the two crossings of an excursion above zero both lie beyond 2·(−g/r) (a concave g
  // peaks beyond twice the time its tangent needs, and the secant of a concave g is steeper than its tangent), so a
  // step of at most 1.5·(−g/r) holds at most one of them, which the sign change at its end shows (docs/config.md).
  // A floor of 1 µs keeps a g that grazes zero from shrinking the steps without end.
  constexpr double kReach = 1.5, kFloor = 1e-6;
  double bound = std::numeric_limits<double>::infinity();
  for (std::size_t e = 0; e < model_.events.size(); ++e) {
    const double g = g_start_[e], r = g_rate_[e];
    if (!(g < 0.0) || !(r > 0.0) || state_.discrete.hasFired(e)) continue;
    bound = std::min(bound, state_.t + std::max(kReach * (-g / r), kFloor * std::max(1.0, std::abs(state_.t))));
  }
  return bound;
}

void Simulator::sampleTriggers() {
  // g of every unfired motion event on the interior points a + k(b − a)/N of the step, k = 1 … N−1, one evaluation
  // of the interpolated state per point; the first piece over which g rises through zero is kept as its bracket.
  const std::size_t ne = model_.events.size();
  const double a = integrator_->lastStepStart(), b = integrator_->lastStepEnd();
  const int n = settings_.event_samples;
  for (std::size_t e = 0; e < ne; ++e) {
    g_prev_[e] = std::isnan(g_end_[e]) ? std::nan("") : g_start_[e];
    bracket_a_[e] = std::nan("");
  }
  double t_prev = a;
  for (int k = 1; k < n; ++k) {
    const double t = a + (b - a) * static_cast<double>(k) / static_cast<double>(n);
    integrator_->interpolate(t, dense_);
    unpack(dense_, t, scratch_);
    evaluate(model_, data_, scratch_, settings_.solver);
    ++other_evaluations_;
    for (std::size_t e = 0; e < ne; ++e) {
      if (std::isnan(g_end_[e]) || !std::isnan(bracket_a_[e])) continue;
      const double g = findTriggerValue(model_, data_, scratch_, static_cast<int>(e));
      if (g_prev_[e] < 0.0 && g >= 0.0) {
        bracket_a_[e] = t_prev, bracket_ga_[e] = g_prev_[e], bracket_b_[e] = t, bracket_gb_[e] = g;
      }
      g_prev_[e] = g;
    }
    t_prev = t;
  }
  for (std::size_t e = 0; e < ne; ++e)  // the last piece, to the step's end
    if (!std::isnan(g_end_[e]) && std::isnan(bracket_a_[e]) && g_prev_[e] < 0.0 && g_end_[e] >= 0.0)
      bracket_a_[e] = t_prev, bracket_ga_[e] = g_prev_[e], bracket_b_[e] = b, bracket_gb_[e] = g_end_[e];
}

Simulator::Crossing Simulator::locateEarliestCrossing() {
  if (!dataHoldsStateEvaluation()) {  // g at the step's end needs its forces
    evaluate(model_, data_, state_, settings_.solver);
    ++other_evaluations_;
  }
  const std::size_t ne = model_.events.size();
  for (std::size_t e = 0; e < ne; ++e)
    g_end_[e] = state_.discrete.hasFired(e) || isTimeTrigger(model_, model_.events[e])
                    ? std::nan("")
                    : findTriggerValue(model_, data_, state_, static_cast<int>(e));
  const double a = integrator_->lastStepStart(), b = integrator_->lastStepEnd();
  for (std::size_t e = 0; e < ne; ++e)  // RateBound's rate: the secant over this step
    g_rate_[e] = b > a ? (g_end_[e] - g_start_[e]) / (b - a) : std::nan("");
  const bool sampled = event_location_ == SimulationSettings::EventLocation::Sampled;
  if (sampled) sampleTriggers();  // data_ no longer holds the step's end (fireReadyEvents re-evaluates it)
  const double tol = 1e-12 * std::max(1.0, std::abs(b));
  Crossing first;
  for (std::size_t e = 0; e < ne; ++e) {
    double ta = a, ga = g_start_[e], tb = b, gb = g_end_[e];
    if (sampled) ta = bracket_a_[e], ga = bracket_ga_[e], tb = bracket_b_[e], gb = bracket_gb_[e];
    if (!(gb >= 0.0) || !(ga < 0.0)) continue;  // a rise through zero inside the step (or the bracket)
    const int ev = static_cast<int>(e);
    const double te = gb == 0.0 ? tb : locateCrossing([&](double t) { return findTriggerAt(ev, t); }, ta, ga, tb, gb, tol);
    if (te < first.time) first = {ev, te};
  }
  locator_evaluated_ = sampled || first.event >= 0;
  return first;
}

void Simulator::rewindTo(double t) {
  integrator_->interpolate(t, dense_);
  x_ = dense_;
  unpack(x_, t, state_);
  if (on_grid_) grid_index_ = static_cast<long>(std::floor((t - t0_) / settings_.step + 1e-9));
  integrator_->restart();
}

void Simulator::fireReadyEvents(bool data_current) {
  // Fires, at state_.t, every unfired event whose trigger is met (g ≥ 0), until none is: an event can make
  // another ready (After with no delay); then the configured transitions that are due. Leaves g of the
  // events left in g_start_, for the next step.
  const std::size_t ne = model_.events.size();
  std::fill(g_start_.begin(), g_start_.end(), std::nan(""));
  for (bool again = true; again && !ended_;) {
    again = false;
    if (hasMotionTriggers() && !data_current) {
      evaluate(model_, data_, state_, settings_.solver);
      ++other_evaluations_;
    }
    data_current = false;  // a firing changes the state's forces
    for (std::size_t e = 0; e < ne && !ended_; ++e) {
      if (state_.discrete.hasFired(e)) continue;
      const Event& ev = model_.events[e];
      const double g = isTimeTrigger(model_, ev) ? state_.t - findTriggerTime(model_, state_, static_cast<int>(e))
                                                 : findTriggerValue(model_, data_, state_, static_cast<int>(e));
      if (g >= (isTimeTrigger(model_, ev) ? findTimeTolerance(state_.t) : 0.0)) {
        fire(static_cast<int>(e));
        again = true;
        break;  // re-evaluate: the firing may have changed the forces
      }
      g_start_[e] = g;
    }
    if (!again && !ended_ && applyScheduledTransitions()) {
      scratch_.discrete = state_.discrete;
      integrator_->restart();
      again = true;
    }
  }
}

void Simulator::fire(int e) {
  const Event& ev = model_.events[static_cast<std::size_t>(e)];
  KeyTime kt{std::move(pending_names_[static_cast<std::size_t>(e)]), state_.t, -1, Vector3d::Constant(std::nan("")),
             Vector3d::Constant(std::nan(""))};
  evaluate(model_, data_, state_, settings_.solver);  // the state at the instant, for the record and the actions
  ++other_evaluations_;
  if (ev.body >= 0) {
    const RealBody& b = model_.bodies[static_cast<std::size_t>(ev.body)];
    const PointKinematics pk = findPointKinematics(data_, b.vbody, b.com);
    kt.body = ev.body;
    kt.position = pk.p;
    kt.velocity = pk.v;
  }
  key_times_.push_back(std::move(kt));
  // A line cut (or broken) while taut releases its elastic energy: W_nc takes it, so that
  // E_kin + E_pot − W_nc stays continuous across the cut (the energy leaves the modelled system).
  for (std::size_t k = 0; k < ev.cut_lines.size(); ++k)
    if (std::find(ev.cut_lines.begin(), ev.cut_lines.begin() + static_cast<std::ptrdiff_t>(k), ev.cut_lines[k]) ==
        ev.cut_lines.begin() + static_cast<std::ptrdiff_t>(k))  // each line once
      released_ += findLineStoredEnergy(model_, data_, state_, ev.cut_lines[k]);
  applyEvent(model_, data_, state_, e);
  scratch_.discrete = state_.discrete;
  if (changesDynamics(ev)) integrator_->restart();
  if (ev.end || !ev.next_stage.empty()) ended_ = true;
}

bool Simulator::applyScheduledTransitions() {
  // The deployments' line stretch (not located: at the end of the step that crossed it, or at a located
  // event's instant), then the parachutes' configured transitions that are due (time triggers).
  bool changed = applyLineStretches(model_, data_, state_), kinematics = false;
  for (std::size_t i = 0; i < model_.parachutes.size(); ++i) {
    const int p = static_cast<int>(i);
    while (state_.t - findScheduledTransitionTime(model_, state_, p) >= findTimeTolerance(state_.t)) {
      if (!kinematics) computeKinematics_BaseToTip(model_, data_, state_);  // the airspeed at the transition
      kinematics = true;
      if (!applyScheduledTransition(model_, data_, state_, p)) break;
      changed = true;
    }
    // The phase reached at the end of a filling is recorded (no change of forces).
    state_.discrete.canopies[i].phase = findCanopyPhase(model_, state_, p);
  }
  return changed;
}

void Simulator::checkWallTime() {
  if (++steps_since_clock_ < 64 || !(wall_limit_ < std::numeric_limits<double>::infinity())) return;
  steps_since_clock_ = 0;
  const double used = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start_).count();
  if (used > wall_limit_)
    throw SimulationError("wall-time limit of " + std::to_string(wall_limit_) + " s exceeded at t = " + std::to_string(state_.t) +
                          " s");
}

void Simulator::setWallTimeLimit(double seconds) {
  wall_limit_ = seconds;
  wall_start_ = std::chrono::steady_clock::now();
  steps_since_clock_ = 0;
}

const Data& Simulator::evaluateNow() {
  ++other_evaluations_;
  evaluate(model_, data_, state_, settings_.solver);
  return data_;
}

double Simulator::totalEnergy() {
  evaluateNow();
  return computeKineticEnergy(model_, data_) + data_.forces.potential;
}

void Simulator::run(Trajectory* traj, bool samples, std::vector<LinePeak>* peaks) {
  if (peaks) {
    peaks->assign(model_.lines.size(), LinePeak{});
    for (std::size_t l = 0; l < model_.lines.size(); ++l) (*peaks)[l].name = model_.lines[l].name;
    if (peaks->empty()) peaks = nullptr;  // no line: nothing to sample for
  }
  // A row needs the kinematics, the body properties (drag areas) and the forces it records (line tensions, the
  // potential energy), not the accelerations: a sample skips the aerodynamic loads and the rest of evaluate()
  // (the inertias and the solve). Nothing reads data_ as a whole evaluation between here and the next step's
  // derivatives (dataHoldsStateEvaluation holds only within step()).
  const auto evaluateRow = [&](const State& s) {
    ++other_evaluations_;
    computeKinematics_BaseToTip(model_, data_, s);
    updateBodyProperties(model_, data_, s);
    computeOutputForces(model_, data_, s);
    if (peaks)
      for (std::size_t l = 0; l < peaks->size(); ++l)
        if (data_.forces.line_tension[l] > (*peaks)[l].tension) {
          (*peaks)[l].tension = data_.forces.line_tension[l];  // the name was set once, above: no string copy here
          (*peaks)[l].time = s.t;
        }
  };
  if (traj) {
    if (traj->names.empty()) defineTrajectoryColumns(model_, *traj);
    // Room for the rows to the end time (an `end` event may stop it sooner), up to 8 MB, so that appending
    // does not reallocate and copy.
    const double expected = samples ? (settings_.end_time - state_.t) / settings_.output_interval + 3.0 : 2.0;
    const double values = std::min(expected * static_cast<double>(traj->names.size()), double{1 << 20});
    traj->values.reserve(traj->values.size() + static_cast<std::size_t>(values));
  }
  if (traj || peaks) evaluateRow(state_);
  if (traj) appendTrajectoryRow(model_, data_, state_, nonconservativeWork(), *traj);
  // Where the samples' rows go: the trajectory; without samples but with peaks, a one-row buffer (the latest
  // sample: the last instant's row when the last sample is it, as with samples); null: no samples.
  Trajectory latest;
  Trajectory* const rows = samples ? traj : (peaks && traj ? &latest : nullptr);
  const bool sampling = samples ? traj != nullptr : peaks != nullptr;  // the instants of the rows, stored or not
  const auto addRow = [&](const State& s, double work_nc) {
    if (rows == &latest) latest.values.clear();
    appendTrajectoryRow(model_, data_, s, work_nc, *rows);
  };
  double last_out = state_.t;
  if (!on_grid_) {
    // Samples at t0 + k·output_interval from the interpolant of each accepted step, and the last instant.
    const double dt = settings_.output_interval;
    long next = 1;
    while (!ended_ && state_.t < settings_.end_time) {
      step();
      if (!sampling) continue;
      for (double ts = t0_ + static_cast<double>(next) * dt; ts <= state_.t + 1e-9 * dt;
           ts = t0_ + static_cast<double>(++next) * dt) {
        const double tc = std::min(ts, state_.t);
        if (tc < integrator_->lastStepStart()) continue;  // before a restart at an event: already sampled
        integrator_->interpolate(tc, dense_);
        unpack(dense_, tc, scratch_);
        // Before the step's end the discrete state is the one the step was integrated with: an event that
        // fired at the (located) end, e.g. a line that broke, does not reach back to earlier samples.
        const bool inside = tc < state_.t;
        if (inside) scratch_.discrete = step_start_.discrete;
        evaluateRow(scratch_);
        if (rows) addRow(scratch_, dense_[workIndex()] - (inside ? step_start_.released : released_));
        scratch_.discrete = state_.discrete;
        last_out = ts;
      }
    }
  } else {
    const double h = settings_.step;
    const long every = std::max(1L, std::lround(settings_.output_interval / h));
    while (!ended_ && state_.t < settings_.end_time - 1e-9 * h) {
      const long before = grid_index_;
      step();
      const bool on_grid = std::abs(state_.t - (t0_ + static_cast<double>(grid_index_) * h)) <= 1e-9 * h;
      if (sampling && on_grid && grid_index_ != before && grid_index_ % every == 0) {
        evaluateRow(state_);
        if (rows) addRow(state_, nonconservativeWork());
        last_out = state_.t;
      }
    }
  }
  // The last instant: a row unless the last sample was it (then that sample's row, stored or in `latest`).
  if ((traj || sampling) && last_out < state_.t - 1e-12 * std::max(1.0, std::abs(state_.t))) {
    evaluateRow(state_);
    if (traj) appendTrajectoryRow(model_, data_, state_, nonconservativeWork(), *traj);
  } else if (traj && rows == &latest && !latest.values.empty()) {
    traj->values.insert(traj->values.end(), latest.values.begin(), latest.values.end());
  }
}

long Simulator::acceptedSteps() const { return integrator_->acceptedSteps(); }
long Simulator::rejectedSteps() const { return integrator_->rejectedSteps(); }

}  // namespace ppsim
