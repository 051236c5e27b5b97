// Stages (§IV): the drop as a sequence of models, each with its own virtual-body tree and force
// elements ("a script file … creates the connection during each stage"). An event with `next_stage`
// ends a stage; the global positions, velocities, attitudes and rates of the real bodies at that
// instant become the initial conditions of the next stage's tree (by body name), so the motion is
// continuous across the switch. Bodies new in a stage appear at a body of the previous one.
#pragma once
#include <string>
#include <vector>

#include "core/data.hpp"
#include "core/loaded_model.hpp"
#include "core/phases.hpp"
#include "core/run.hpp"

namespace ppsim {

// The global motion of one real body.
struct BodyState {
  Vector3d position = Vector3d::Zero();      // CoM [m]
  Vector3d velocity = Vector3d::Zero();      // CoM [m/s]
  Matrix3d attitude = Matrix3d::Identity();  // body → global
  Vector3d omega = Vector3d::Zero();         // angular velocity, global [rad/s]
};

// Needs the kinematics of the state in `data`.
std::vector<BodyState> findBodyStates(const Model& model, const Data& data);

// The state of `to` at time t whose real bodies move as `from_states` of `from` say (matched by name;
// a body of `to` absent from `from` takes its appears_at body's position and velocity plus its offset,
// or keeps its own configured state `to_nominal` if it has no appears_at). Attitude and rate are carried
// for bodies whose virtual body has them free (euler VGCs); bodies on cable VGCs take them from the
// line. Throws SimulationError naming the body if the state cannot be represented in the new tree.
State mapStageState(const Model& from, const std::vector<BodyState>& from_states, const Model& to,
                    const InitialConditions& to_nominal, double t);

struct StagedModel {
  std::vector<std::string> names;   // stage names
  std::vector<LoadedModel> stages;  // stage 0 first; each complete (settings shared)
  std::vector<Phase> phases;        // [[phase]]: durations between key times (core/phases.hpp)
  std::string path, text;
};

// For writers and summaries only (not to simulate): the first stage with the bodies, lines, events and
// parachutes of the later stages appended (each name once), the file's path and text, so a staged run's output lists
// every part.
LoadedModel makeOutputView(const StagedModel& sm);

// Runs stage after stage; key times of all stages in one list (a stage switch is the key time of the
// event that made it); the trajectory has the union of the stages' columns (NaN where a stage lacks
// one). Ends at end_time, at an `end` event, or when a stage ends without switching. A line that broke
// (its "<line>.broke" fired) starts cut in every later stage that has a line of that name; the rest of
// the discrete state (cut lines, fired events) is per stage.
// storage: a trajectory whose memory the outcome's trajectory reuses (its rows and names are dropped, its
// capacity kept), so that a caller running many models (a study's worker) allocates the rows once, not per run.
RunOutcome simulateStaged(const StagedModel& sm, const RunLimits& limits = {}, Trajectory storage = {});

}  // namespace ppsim
