#include "core/stages.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>

#include "core/errors.hpp"
#include "core/initial.hpp"
#include "core/kinematics.hpp"
#include "core/parachute.hpp"

namespace ppsim {

std::vector<BodyState> findBodyStates(const Model& model, const Data& data) {
  std::vector<BodyState> out(model.bodies.size());
  for (std::size_t b = 0; b < model.bodies.size(); ++b) {
    const RealBody& rb = model.bodies[b];
    const PointKinematics pk = findPointKinematics(data, rb.vbody, rb.com);
    out[b] = {pk.p, pk.v, data.kin.R[rb.vbody], data.kin.w[rb.vbody]};
  }
  return out;
}

State mapStageState(const Model& from, const std::vector<BodyState>& from_states, const Model& to,
                    const InitialConditions& to_nominal, double t) {
  InitialConditions ic;
  ic.bodies.resize(to.bodies.size());
  ic.vbodies.resize(to.vbodies.size());
  for (std::size_t b = 0; b < to.bodies.size(); ++b) {
    const RealBody& rb = to.bodies[b];
    const int src = from.findBody(rb.name);
    BodyInitial& bi = ic.bodies[b];
    if (src < 0 && rb.appears_at.empty()) {  // new, at its own configured state
      if (b < to_nominal.bodies.size()) bi = to_nominal.bodies[b];
      continue;
    }
    const int at = src >= 0 ? src : from.findBody(rb.appears_at);
    if (at < 0)
      throw SimulationError("stage switch at t = " + std::to_string(t) + " s: body '" + rb.name + "' appears at '" +
                            rb.appears_at + "', which the previous stage does not have");
    const BodyState& s = from_states[static_cast<std::size_t>(at)];
    bi.given = true;
    bi.position = s.position + (src >= 0 ? Vector3d::Zero() : rb.appear_offset);
    bi.velocity = s.velocity;
    if (to.vbodies[static_cast<std::size_t>(rb.vbody)].type == VgcType::Euler) {
      bi.has_attitude = bi.has_rate = true;
      bi.attitude = s.attitude;
      bi.body_rate = s.attitude.transpose() * s.omega;
    }
  }
  // Virtual bodies with no body on them that have a configured q keep it (a carrier is derived).
  for (std::size_t i = 0; i < to.vbodies.size() && i < to_nominal.vbodies.size(); ++i)
    if (to.bodies_on[i].empty()) ic.vbodies[i] = to_nominal.vbodies[i];
  try {
    State st = makeInitialState(to, ic);
    st.t = t;
    return st;
  } catch (const ModelError& e) {
    const bool body = e.part == ModelError::Part::Body && e.index >= 0;
    const std::string who = body ? "body '" + to.bodies[static_cast<std::size_t>(e.index)].name + "'"
                                 : "virtual body '" + to.vbodies[static_cast<std::size_t>(e.index)].name + "'";
    throw SimulationError("stage switch at t = " + std::to_string(t) + " s: " + who + " cannot take its state in the new tree: " +
                          (body ? e.found : "expected " + e.expected + ", found " + e.found));
  }
}

namespace {

// Appends the rows of `part` to `all`, matching columns by name (new names are added, missing ones NaN).
void appendTrajectory(Trajectory& all, Trajectory& part) {  // part is consumed
  if (part.rows() == 0) return;
  if (all.names.empty()) {  // the first stage: its columns as they are, without a copy
    all = std::move(part);
    return;
  }
  std::vector<std::size_t> map(part.names.size());
  for (std::size_t c = 0; c < part.names.size(); ++c) {
    int k = all.column(part.names[c]);
    if (k < 0) {  // a new column: NaN in every row so far
      const std::size_t rows = all.rows(), old_cols = all.names.size();
      std::vector<double> v;
      v.reserve((old_cols + 1) * rows);
      for (std::size_t r = 0; r < rows; ++r) {
        v.insert(v.end(), all.values.begin() + static_cast<std::ptrdiff_t>(r * old_cols),
                 all.values.begin() + static_cast<std::ptrdiff_t>((r + 1) * old_cols));
        v.push_back(std::nan(""));
      }
      all.names.push_back(part.names[c]);
      all.units.push_back(part.units[c]);
      all.values.swap(v);
      k = static_cast<int>(all.names.size()) - 1;
    }
    map[c] = static_cast<std::size_t>(k);
  }
  const std::size_t nc = all.names.size();
  for (std::size_t r = 0; r < part.rows(); ++r) {
    const std::size_t base = all.values.size();
    all.values.resize(base + nc, std::nan(""));
    for (std::size_t c = 0; c < part.names.size(); ++c) all.values[base + map[c]] = part.at(r, c);
  }
}

}  // namespace

LoadedModel makeOutputView(const StagedModel& sm) {
  LoadedModel v = sm.stages.front();
  v.path = sm.path;
  v.text = sm.text;
  for (std::size_t k = 1; k < sm.stages.size(); ++k) {
    const Model& m = sm.stages[k].model;
    for (const RealBody& b : m.bodies)
      if (v.model.findBody(b.name) < 0) v.model.bodies.push_back(b);
    for (const Line& l : m.lines)
      if (v.model.findLine(l.name) < 0) v.model.lines.push_back(l);
    for (const Event& e : m.events)
      if (v.model.findEvent(e.name) < 0) v.model.events.push_back(e);
    for (const Parachute& p : m.parachutes)
      if (v.model.findParachute(p.name) < 0) {
        Parachute c = p;  // its body by name in the view; its virtual body is the stage's, none here
        c.body = v.model.findBody(m.bodies[static_cast<std::size_t>(p.body)].name);
        c.vbody = -1;
        v.model.parachutes.push_back(c);
      }
  }
  return v;
}

namespace {

// The lines of `model` whose implicit break event fired in `state`.
void collectBrokenLines(const Model& model, const State& state, std::vector<std::string>& broken) {
  for (std::size_t e = 0; e < model.events.size(); ++e) {
    const Event& ev = model.events[e];
    if (ev.trigger != TriggerKind::LineBreak || !state.discrete.hasFired(e)) continue;
    const std::string& name = model.lines[static_cast<std::size_t>(ev.line)].name;
    if (std::find(broken.begin(), broken.end(), name) == broken.end()) broken.push_back(name);
  }
}

// A line that broke stays broken: the next stage's lines of those names start cut.
void cutBrokenLines(const Model& model, const std::vector<std::string>& broken, State& state) {
  for (std::size_t l = 0; l < model.lines.size(); ++l) {
    if (std::find(broken.begin(), broken.end(), model.lines[l].name) == broken.end()) continue;
    state.discrete.line_cut.resize(model.lines.size(), 0);
    state.discrete.line_cut[l] = 1;
  }
}

}  // namespace

RunOutcome simulateStaged(const StagedModel& sm, const RunLimits& limits, Trajectory storage) {
  RunOutcome out;
  storage.names.clear();
  storage.units.clear();
  storage.values.clear();  // keeps its capacity: the first stage's rows go there (appendTrajectory moves them)
  const auto t0 = std::chrono::steady_clock::now();
  State state = sm.stages.front().initial_state;
  std::vector<std::string> broken;  // lines that broke in the stages so far (docs/config.md, [[stage]])
  std::size_t k = 0;
  for (;;) {
    const LoadedModel& lm = sm.stages[k];
    Simulator sim(lm.model, lm.settings, state);
    const double used = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    sim.setWallTimeLimit(limits.wall_time - used);
    Trajectory part = out.trajectory.names.empty() ? std::move(storage) : Trajectory{};
    std::vector<LinePeak> peaks;
    bool failed = false;
    try {
      sim.run(limits.record_trajectory ? &part : nullptr, limits.trajectory_samples, limits.line_peaks ? &peaks : nullptr);
    } catch (const SimulationError& e) {
      out.ok = false;
      out.reason = "stage '" + sm.names[k] + "': " + e.what();
      failed = true;
    }
    if (limits.record_trajectory) appendTrajectory(out.trajectory, part);  // consumes part
    mergeLinePeaks(peaks, out.line_peaks);
    out.key_times.insert(out.key_times.end(), sim.keyTimes().begin(), sim.keyTimes().end());
    out.end_time = sim.state().t;
    out.steps += sim.acceptedSteps();
    out.rejected += sim.rejectedSteps();
    out.rhs_evaluations += sim.rhsEvaluations();
    out.other_evaluations += sim.otherEvaluations();
    if (failed || !sim.ended() || sim.keyTimes().empty()) break;
    collectBrokenLines(lm.model, sim.state(), broken);
    const Event& last = lm.model.events[static_cast<std::size_t>(lm.model.findEvent(sim.keyTimes().back().name))];
    if (last.next_stage.empty()) break;
    std::size_t next = 0;
    while (next < sm.names.size() && sm.names[next] != last.next_stage) ++next;
    const Data& d = sim.evaluateNow();
    const std::vector<BodyState> bs = findBodyStates(lm.model, d);
    try {
      // A canopy's filling is per stage (its discrete state and air path are not carried): one still filling
      // here would restart, or jump to the next stage's declared phase, silently. Refuse that.
      for (std::size_t p = 0; p < lm.model.parachutes.size(); ++p) {
        const CanopyPhase ph = findCanopyPhase(lm.model, sim.state(), static_cast<int>(p));
        const std::string& pn = lm.model.parachutes[p].name;
        if ((ph == CanopyPhase::Inflating || ph == CanopyPhase::Reefed) && sm.stages[next].model.findParachute(pn) >= 0)
          throw SimulationError("stage switch to '" + sm.names[next] + "' at t = " + describeNumber(sim.state().t) +
                                " s: parachute '" + pn + "' is still " + canopyPhaseName(ph) +
                                (lm.model.parachutes[p].failure == ParachuteFailure::NoInflation
                                     ? " (failure = \"no_inflation\": it never fills)"
                                     : "") +
                                ", and a canopy's filling is not carried across stages (let it finish before the switch)");
      }
      state = mapStageState(lm.model, bs, sm.stages[next].model, sm.stages[next].initial, sim.state().t);
      cutBrokenLines(sm.stages[next].model, broken, state);
    } catch (const SimulationError& e) {
      out.ok = false;
      out.reason = e.what();
      break;
    }
    k = next;
  }
  out.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace ppsim
