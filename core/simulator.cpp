#include "core/simulator.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/deployment.hpp"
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
}

Simulator::Simulator(const Model& model, const SimulationSettings& settings, const State& initial)
    : model_(model), settings_(settings), data_(model), state_(initial), scratch_(initial), x_(2 * model.nq() + 1) {
  if (!(settings.step > 0.0)) throw std::invalid_argument("the step must be positive");
  const int nq = model.nq();
  x_.head(nq) = initial.q;
  x_.segment(nq, nq) = initial.qd;
  x_[2 * nq] = 0.0;
  t0_ = initial.t;
  // Every event fires at most once: its key time's slot and name are made here, so a firing allocates nothing.
  key_times_.reserve(model.events.size());
  for (const Event& ev : model.events) pending_names_.push_back(ev.name);
  g_prev_.assign(model.events.size(), std::nan(""));
  state_.discrete.event_time.resize(model.events.size(), std::nan(""));  // kept: what fired before (a stage)
  state_.discrete.line_cut.resize(model.lines.size(), 0);
  scratch_.discrete = state_.discrete;
  dense_ = Eigen::VectorXd::Zero(x_.size());
  x_start_ = f_start_ = f_end_ = dense_;
  if (settings.integrator == "dopri5") {
    Dopri5Options o;
    o.rtol = settings.rtol;
    o.atol = settings.atol;
    o.h_max = settings.max_step;
    adaptive_ = std::make_unique<Dopri5>(static_cast<int>(x_.size()), o);
  } else {
    integrator_ = makeIntegrator(settings.integrator, static_cast<int>(x_.size()));
  }
  applySchedule();
}

// The parachutes' scheduled transitions (inflation_start, disreef timers, inflation at a deployment's line
// stretch), until the events exist.
void Simulator::applySchedule() {
  const bool started = applyDeploymentSchedule(model_, data_, state_);
  const bool fired = applyCanopySchedule(model_, data_, state_) || started;
  if (!fired && scratch_.discrete.canopies.size() == state_.discrete.canopies.size()) return;
  scratch_.discrete = state_.discrete;  // the vectors keep their size: no allocation after the first
  if (fired && adaptive_) adaptive_->refreshLastStage(*this);
  if (fired) f_start_valid_ = false;  // rk4: the cached ẋ at the step start predates the transition
}

void Simulator::unpack(const Eigen::VectorXd& x, double t, State& s) const {
  const int nq = model_.nq();
  s.t = t;
  s.q = x.head(nq);
  s.qd = x.segment(nq, nq);
}

void Simulator::derivative(double t, const Eigen::VectorXd& x, Eigen::VectorXd& dxdt) {
  unpack(x, t, scratch_);
  evaluate(model_, data_, scratch_, settings_.solver);
  const int nq = model_.nq();
  dxdt.head(nq) = scratch_.qd;
  dxdt.segment(nq, nq) = data_.dyn.qdd;
  dxdt[2 * nq] = data_.forces.power_nc;
}

void Simulator::checkFinite(double t) const {
  if (x_.allFinite()) return;
  int bad = 0;
  for (int k = 0; k < x_.size(); ++k)
    if (!std::isfinite(x_[k])) {
      bad = k % model_.nq();
      break;
    }
  std::ostringstream os;
  os << "the state stopped being finite at t = " << t << " s, first in virtual body " << describeDof(model_, bad) << " (the step "
     << settings_.step << " s may be too large for the stiffest line)";
  throw SimulationError(os.str());
}

bool Simulator::hasMotionEvents() const {
  for (std::size_t e = 0; e < model_.events.size(); ++e)
    if (!isTimeTrigger(model_.events[e]) && !state_.discrete.hasFired(e)) return true;
  return false;
}

double Simulator::nextTimeEvent() const {
  double t = std::numeric_limits<double>::infinity();
  for (std::size_t e = 0; e < model_.events.size(); ++e)
    if (isTimeTrigger(model_.events[e]) && !state_.discrete.hasFired(e))
      t = std::min(t, findTriggerTime(model_, state_, static_cast<int>(e)));
  return t;
}

void Simulator::interpolate(double t, Eigen::VectorXd& out) const {
  if (adaptive_) {
    adaptive_->denseOutput(t, out);
    return;
  }
  // Cubic Hermite on (x, ẋ) at both ends of the RK4 step: error O(h⁴), ample for locating an event.
  const double h = t_end_ - t_start_, th = (t - t_start_) / h;
  const double h00 = (1 + 2 * th) * (1 - th) * (1 - th), h10 = th * (1 - th) * (1 - th);
  const double h01 = th * th * (3 - 2 * th), h11 = th * th * (th - 1);
  out = h00 * x_start_ + (h10 * h) * f_start_ + h01 * x_ + (h11 * h) * f_end_;
}

double Simulator::triggerAt(int e, double t) {
  interpolate(t, dense_);
  unpack(dense_, t, scratch_);
  evaluate(model_, data_, scratch_, settings_.solver);
  return findTriggerValue(model_, data_, scratch_, e);
}

double Simulator::locate(int e, double ga, double gb) {
  // Illinois (modified regula falsi) on [t_start, t_end], g(t_start) = ga < 0 ≤ gb = g(t_end): returns
  // a time on the far side of the crossing (g ≥ 0 there) within 1e-12 s (relative) of the root.
  double a = t_start_, b = t_end_;
  const double tol = 1e-12 * std::max(1.0, std::abs(b));
  int side = 0;
  for (int it = 0; it < 200 && b - a > tol; ++it) {
    double c = b - gb * (b - a) / (gb - ga);
    if (!(c > a && c < b)) c = 0.5 * (a + b);
    const double gc = triggerAt(e, c);
    if (gc >= 0.0) {
      b = c;
      gb = gc;
      if (side == 1) ga *= 0.5;
      side = 1;
    } else {
      a = c;
      ga = gc;
      if (side == -1) gb *= 0.5;
      side = -1;
    }
  }
  return b;
}

void Simulator::fire(int e) {
  const Event& ev = model_.events[static_cast<std::size_t>(e)];
  KeyTime kt{std::move(pending_names_[static_cast<std::size_t>(e)]), state_.t, -1, Vector3d::Constant(std::nan("")),
             Vector3d::Constant(std::nan(""))};
  evaluate(model_, data_, state_, settings_.solver);  // the state at the instant, for the record and the actions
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
  if (changesDynamics(ev)) {
    if (adaptive_) adaptive_->restart(adaptive_->nextStepSize());
    f_start_valid_ = false;
  }
  if (ev.end || !ev.next_stage.empty()) ended_ = true;
}

void Simulator::fireReadyEvents(bool data_current) {
  // Fires, at state_.t, every unfired event whose trigger is already met (g ≥ 0), until none is: an
  // event can make another ready (After with no delay). Then stores g of the rest for the next step.
  const std::size_t ne = model_.events.size();
  g_prev_.assign(ne, std::nan(""));
  for (bool again = true; again && !ended_;) {
    again = false;
    const bool motion = hasMotionEvents();
    if (motion && !data_current) evaluate(model_, data_, state_, settings_.solver);
    data_current = false;  // a firing changes the state's forces
    for (std::size_t e = 0; e < ne && !ended_; ++e) {
      if (state_.discrete.hasFired(e)) continue;
      const Event& ev = model_.events[e];
      const double g = isTimeTrigger(ev) ? state_.t - findTriggerTime(model_, state_, static_cast<int>(e))
                                         : findTriggerValue(model_, data_, state_, static_cast<int>(e));
      const double tol = isTimeTrigger(ev) ? -1e-12 * std::max(1.0, std::abs(state_.t)) : 0.0;
      if (g >= tol) {
        fire(static_cast<int>(e));
        again = true;
        break;  // re-evaluate: the firing may have changed the forces
      }
      g_prev_[e] = g;
    }
  }
}

void Simulator::step() {
  if (ended_) return;
  if (!events_ready_) {
    events_ready_ = true;
    if (!model_.events.empty()) fireReadyEvents(false);
    if (ended_) return;
  }
  const bool motion = hasMotionEvents();
  // rk4 steps on the grid t0 + k h and shortens a step only to end on a time event; dopri5 also stops
  // at end_time.
  const double t_event = nextTimeEvent();
  const double target = adaptive_ ? std::min(settings_.end_time, t_event) : t_event;
  double t = state_.t;
  discrete_step_ = state_.discrete;  // what this step integrates with (run() samples inside the step with it)
  released_step_ = released_;
  if (motion) {
    t_start_ = t;
    x_start_ = x_;
    if (!adaptive_ && !f_start_valid_) derivative(t, x_, f_start_);
  }
  if (adaptive_) {
    adaptive_->step(*this, t, x_, target);
  } else {
    const double h = settings_.step;
    const double grid = t0_ + static_cast<double>(step_count_ + 1) * h;
    if (target < grid - 1e-9 * h) {  // a shortened step that ends on a time event
      integrator_->step(*this, t, x_, target - t);
      t = target;
    } else {  // back on (or along) the grid t0 + k h: no drift from summing h
      integrator_->step(*this, t, x_, grid - t);
      ++step_count_;
      t = grid;
    }
    ++rk4_steps_;
  }
  checkFinite(t);
  unpack(x_, t, state_);
  if (!model_.events.empty()) handleEvents(motion);
  applySchedule();
  if (++steps_since_clock_ >= 64 && wall_limit_ < std::numeric_limits<double>::infinity()) {
    steps_since_clock_ = 0;
    const double used = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start_).count();
    if (used > wall_limit_)
      throw SimulationError("wall-time limit of " + std::to_string(wall_limit_) +
                            " s exceeded at t = " + std::to_string(state_.t) + " s");
  }
}

void Simulator::handleEvents(bool motion) {
  t_end_ = state_.t;
  int first = -1;
  double t_first = std::numeric_limits<double>::infinity();
  if (motion) {
    // The data at the step's end: dopri5's last stage (FSAL) was evaluated there already; rk4 needs ẋ there
    // for its interpolant anyway.
    if (adaptive_) {
      evaluate(model_, data_, state_, settings_.solver);
    } else {
      derivative(state_.t, x_, f_end_);
    }
    g_new_.assign(model_.events.size(), std::nan(""));
    for (std::size_t e = 0; e < model_.events.size(); ++e) {
      if (state_.discrete.hasFired(e) || isTimeTrigger(model_.events[e])) continue;
      g_new_[e] = findTriggerValue(model_, data_, state_, static_cast<int>(e));
    }
    for (std::size_t e = 0; e < model_.events.size(); ++e) {
      if (!(g_new_[e] >= 0.0) || !(g_prev_[e] < 0.0)) continue;
      const double te = locate(static_cast<int>(e), g_prev_[e], g_new_[e]);
      if (te < t_first) {
        t_first = te;
        first = static_cast<int>(e);
      }
    }
  }
  if (first >= 0 && t_first < t_end_) {
    // Back to the located instant: the rest of the step was computed without the event.
    interpolate(t_first, dense_);
    x_ = dense_;
    unpack(x_, t_first, state_);
    if (!adaptive_) {
      step_count_ = static_cast<long>(std::floor((t_first - t0_) / settings_.step + 1e-9));
      f_start_valid_ = false;
    } else {
      adaptive_->restart(adaptive_->nextStepSize());
    }
    fireReadyEvents(false);
    return;
  }
  if (!adaptive_ && motion) {
    f_start_.swap(f_end_);  // the end of this step is the start of the next
    f_start_valid_ = true;
  }
  fireReadyEvents(motion && first < 0);  // data_ holds this state (the g_new_ pass) unless locate() evaluated others
}

void Simulator::setWallTimeLimit(double seconds) {
  wall_limit_ = seconds;
  wall_start_ = std::chrono::steady_clock::now();
  steps_since_clock_ = 0;
}

const Data& Simulator::evaluateNow() {
  evaluate(model_, data_, state_, settings_.solver);
  return data_;
}

double Simulator::totalEnergy() {
  evaluateNow();
  return computeKineticEnergy(model_, data_) + data_.forces.potential;
}

void Simulator::run(Trajectory* traj) {
  if (traj) {
    if (traj->names.empty()) defineTrajectoryColumns(model_, *traj);
    evaluateNow();
    appendTrajectoryRow(model_, data_, state_, nonconservativeWork(), *traj);
  }
  double last_out = state_.t;
  if (adaptive_) {
    // Samples at t0 + k·output_interval from the dense output of each accepted step, and the last instant.
    const double dt = settings_.output_interval;
    const int nq = model_.nq();
    long next = 1;
    while (!ended_ && state_.t < settings_.end_time) {
      step();
      if (!traj) continue;
      for (double ts = t0_ + static_cast<double>(next) * dt; ts <= state_.t + 1e-9 * dt;
           ts = t0_ + static_cast<double>(++next) * dt) {
        const double tc = std::min(ts, state_.t);
        if (tc < adaptive_->lastStepStart()) continue;  // before a restart at an event: already sampled
        adaptive_->denseOutput(tc, dense_);
        unpack(dense_, tc, scratch_);
        // Before the step's end the discrete state is the one the step was integrated with: an event that
        // fired at the (located) end, e.g. a line that broke, does not reach back to earlier samples.
        const bool inside = tc < state_.t;
        if (inside) scratch_.discrete = discrete_step_;
        evaluate(model_, data_, scratch_, settings_.solver);
        appendTrajectoryRow(model_, data_, scratch_, dense_[2 * nq] - (inside ? released_step_ : released_), *traj);
        scratch_.discrete = state_.discrete;
        last_out = ts;
      }
    }
  } else {
    const double h = settings_.step;
    const long every = std::max(1L, std::lround(settings_.output_interval / h));
    while (!ended_ && state_.t < settings_.end_time - 1e-9 * h) {
      const long before = step_count_;
      step();
      const bool on_grid = std::abs(state_.t - (t0_ + static_cast<double>(step_count_) * h)) <= 1e-9 * h;
      if (traj && on_grid && step_count_ != before && step_count_ % every == 0) {
        evaluateNow();
        appendTrajectoryRow(model_, data_, state_, nonconservativeWork(), *traj);
        last_out = state_.t;
      }
    }
  }
  if (traj && last_out < state_.t - 1e-12 * std::max(1.0, std::abs(state_.t))) {
    evaluateNow();
    appendTrajectoryRow(model_, data_, state_, nonconservativeWork(), *traj);
  }
}

long Simulator::acceptedSteps() const { return adaptive_ ? adaptive_->acceptedSteps() : rk4_steps_; }
long Simulator::rejectedSteps() const { return adaptive_ ? adaptive_->rejectedSteps() : 0; }

}  // namespace ppsim
