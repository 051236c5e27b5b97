#include "core/events.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "core/forces.hpp"
#include "core/kinematics.hpp"
#include "core/parachute.hpp"

namespace ppsim {

bool isTimeTrigger(const Model& model, const Event& ev) {
  if (!ev.enabled) return true;  // a disabled event is a time trigger at +inf: it never fires
  if (ev.trigger == TriggerKind::InflationComplete) return !isInflationCompleteByDistance(model, ev.parachute);
  return ev.trigger == TriggerKind::Time || ev.trigger == TriggerKind::After;
}

double findTriggerTime(const Model& model, const State& state, int e) {
  const Event& ev = model.events[static_cast<std::size_t>(e)];
  if (!ev.enabled) return std::numeric_limits<double>::infinity();
  switch (ev.trigger) {
    case TriggerKind::Time:
      return ev.value;
    case TriggerKind::After:
      return state.discrete.hasFired(static_cast<std::size_t>(ev.event))
                 ? state.discrete.event_time[static_cast<std::size_t>(ev.event)] + ev.value
                 : std::numeric_limits<double>::infinity();
    case TriggerKind::InflationComplete: {
      if (isInflationCompleteByDistance(model, ev.parachute))
        throw std::logic_error("findTriggerTime: event '" + ev.name + "' completes a filling by distance (a motion trigger)");
      const double t = findInflationCompleteTime(model, state, ev.parachute);
      return std::isnan(t) ? std::numeric_limits<double>::infinity() : t;
    }
    default:
      throw std::logic_error("findTriggerTime: event '" + ev.name + "' has a motion trigger");
  }
}

double findTriggerValue(const Model& model, const Data& data, const State& state, int e) {
  const Event& ev = model.events[static_cast<std::size_t>(e)];
  const auto centre = [&]() {
    const RealBody& b = model.bodies[static_cast<std::size_t>(ev.body)];
    return findPointKinematics(data, b.vbody, b.com);
  };
  if (!ev.enabled) return -std::numeric_limits<double>::infinity();
  switch (ev.trigger) {
    case TriggerKind::InflationComplete:
      if (isInflationCompleteByDistance(model, ev.parachute)) return findInflationCompleteValue(model, state, ev.parachute);
      return state.t - findTriggerTime(model, state, e);
    case TriggerKind::Time:
    case TriggerKind::After:
      return state.t - findTriggerTime(model, state, e);
    case TriggerKind::Altitude:
    case TriggerKind::GroundContact:
      return ev.value - centre().p.y();
    case TriggerKind::Speed: {
      const double s = centre().v.norm();
      return ev.below ? ev.value - s : s - ev.value;
    }
    case TriggerKind::LineStretch: {
      const auto l = static_cast<std::size_t>(ev.line);
      return data.forces.line_length[l] - model.lines[l].length;
    }
    case TriggerKind::LineForce:
      return data.forces.line_tension[static_cast<std::size_t>(ev.line)] - ev.value;
    case TriggerKind::LineBreak:
      return -findLineBreakingMargin(model, data, ev.line);  // tension − breaking strength
  }
  return 0.0;
}

void applyEvent(const Model& model, const Data& data, State& state, int e) {
  DiscreteState& d = state.discrete;
  d.event_time[static_cast<std::size_t>(e)] = state.t;
  const Event& ev = model.events[static_cast<std::size_t>(e)];
  for (int l : ev.cut_lines) d.line_cut[static_cast<std::size_t>(l)] = 1;
  for (int p : ev.start_inflation) startInflation(model, data, state, p);
  for (int p : ev.disreef) disreef(model, data, state, p);
}

bool changesDynamics(const Event& ev) { return !ev.cut_lines.empty() || !ev.start_inflation.empty() || !ev.disreef.empty(); }

const char* triggerName(TriggerKind k) {
  switch (k) {
    case TriggerKind::Time:
      return "time";
    case TriggerKind::After:
      return "after";
    case TriggerKind::Altitude:
      return "altitude";
    case TriggerKind::LineStretch:
      return "line_stretch";
    case TriggerKind::LineForce:
      return "line_force";
    case TriggerKind::Speed:
      return "speed";
    case TriggerKind::GroundContact:
      return "ground_contact";
    case TriggerKind::InflationComplete:
      return "inflation_complete";
    case TriggerKind::LineBreak:
      return "line_break";
  }
  return "?";
}

std::string lineBreakEventName(const Line& line) { return line.name + kLineBreakSuffix; }

void addLineBreakEvents(Model& model) {
  for (std::size_t l = 0; l < model.lines.size(); ++l) {
    const Line& line = model.lines[l];
    if (!std::isfinite(line.breaking_strength)) continue;
    bool present = false;
    for (const Event& ev : model.events) present |= ev.trigger == TriggerKind::LineBreak && ev.line == static_cast<int>(l);
    if (present) continue;
    Event ev;
    ev.name = lineBreakEventName(line);
    if (model.findEvent(ev.name) >= 0)
      throw std::invalid_argument("event '" + ev.name + "': the name is that of line '" + line.name + "''s break event");
    ev.trigger = TriggerKind::LineBreak;
    ev.line = static_cast<int>(l);
    ev.cut_lines = {static_cast<int>(l)};
    model.events.push_back(ev);
  }
}

}  // namespace ppsim
