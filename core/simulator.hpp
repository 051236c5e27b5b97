// One deterministic simulation: a model, its workspace, the state and an integrator.
// The integrated vector is x = (q, q̇, W_nc): W_nc is the work of non-conservative forces, carried
// along so that E_kin + E_pot − W_nc is a conserved quantity to check.
#pragma once
#include <chrono>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "core/data.hpp"
#include "core/dopri5.hpp"
#include "core/dynamics.hpp"
#include "core/integrator.hpp"
#include "core/model.hpp"
#include "core/state.hpp"

namespace ppsim {

struct SimulationSettings {
  double end_time = 1.0;           // [s]
  double step = 1e-4;              // [s]
  double output_interval = 0.01;   // [s], rounded to a whole number of steps
  std::string integrator = "rk4";  // "rk4" (fixed step `step`) or "dopri5" (adaptive, dense output)
  Solver solver = Solver::Articulated;
  double rtol = 1e-8;      // dopri5: relative tolerance per step
  double atol = 1e-10;     // dopri5: absolute tolerance per step [units of q, q̇]
  double max_step = 0.01;  // dopri5: largest step [s]
};

// A table of sampled signals: one row per output time, named columns with units.
struct Trajectory {
  std::vector<std::string> names, units;
  std::vector<double> values;  // row-major, rows × names.size()
  std::size_t rows() const { return names.empty() ? 0 : values.size() / names.size(); }
  double at(std::size_t row, std::size_t col) const { return values[row * names.size() + col]; }
  int column(const std::string& name) const;  // -1 if absent
};

// The columns `ppsim run` writes: t; per body position, velocity, quaternion, roll/pitch/yaw,
// angular velocity; per line length and tension; energies. Documented in docs/output.md.
void defineTrajectoryColumns(const Model& model, Trajectory& traj);
void appendTrajectoryRow(const Model& model, const Data& data, const State& state, double work_nc, Trajectory& traj);

// An event that fired: its name (from the config) and the instant, located inside the step [s].
// For an event whose trigger names a body, that body's mass-centre position and velocity at the instant
// (landing: the impact velocity and position); NaN otherwise.
struct KeyTime {
  std::string name;
  double time = 0.0;
  int body = -1;
  Vector3d position = Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());  // [m]
  Vector3d velocity = Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());  // [m/s]
};

class Simulator final : public OdeFunction {
 public:
  Simulator(const Model& model, const SimulationSettings& settings, const State& initial);

  // Advances by one step (rk4: h = settings.step; dopri5: one accepted adaptive step, never past
  // end_time), then handles the model's events: a time event ends a step on it; a motion event is
  // located inside the step, the state goes back to that instant, and the actions apply there.
  // Does nothing once an event ended the run (ended()). Throws SimulationError (with body, coordinate and time) if the state
  // stops being finite or a singularity is met.
  void step();
  // Runs to settings.end_time, recording every output_interval (and the first and last instants).
  void run(Trajectory* traj);

  const State& state() const { return state_; }
  // W_nc: the integrated work of the non-conservative forces, less the elastic energy the lines held when
  // events cut them (or they broke), which leaves the system at the cut. That part is kept apart from the
  // integrated vector, so a cut does not change the integration (its error norm includes W_nc).
  double nonconservativeWork() const { return x_[x_.size() - 1] - released_; }
  // Evaluates the current state (kinematics, forces, accelerations) and returns the workspace.
  const Data& evaluateNow();
  double totalEnergy();  // E_kin + E_pot of the current state [J]
  long acceptedSteps() const;
  long rejectedSteps() const;  // always 0 for rk4
  // A run that takes longer than this (wall clock, checked every few steps) fails with SimulationError.
  void setWallTimeLimit(double seconds);
  // The events that fired so far, in order (filled by the events of the model; empty without any).
  const std::vector<KeyTime>& keyTimes() const { return key_times_; }
  bool ended() const { return ended_; }  // an event with `end` fired

  void derivative(double t, const Eigen::VectorXd& x, Eigen::VectorXd& dxdt) override;

 private:
  void unpack(const Eigen::VectorXd& x, double t, State& s) const;
  void applySchedule();
  const Model& model_;
  SimulationSettings settings_;
  Data data_;
  State state_, scratch_;
  DiscreteState discrete_step_;  // the discrete state the current step was integrated with
  double released_ = 0.0;        // elastic energy of the lines cut so far [J] (nonconservativeWork)
  double released_step_ = 0.0;   // its value when the current step began
  Eigen::VectorXd x_;
  void checkFinite(double t) const;
  std::unique_ptr<Integrator> integrator_;  // fixed step
  std::unique_ptr<Dopri5> adaptive_;        // or adaptive
  Eigen::VectorXd dense_;
  long step_count_ = 0;
  long steps_since_clock_ = 0;
  long rk4_steps_ = 0;
  // Events.
  bool hasMotionEvents() const;
  double nextTimeEvent() const;
  void interpolate(double t, Eigen::VectorXd& out) const;
  double triggerAt(int e, double t);
  double locate(int e, double ga, double gb);
  void fire(int e);
  void fireReadyEvents(bool data_current);  // data_current: data_ already holds state_'s evaluation
  void handleEvents(bool motion);
  bool events_ready_ = false, ended_ = false, f_start_valid_ = false;
  double t_start_ = 0.0, t_end_ = 0.0;
  Eigen::VectorXd x_start_, f_start_, f_end_;
  std::vector<double> g_prev_, g_new_;
  double wall_limit_ = std::numeric_limits<double>::infinity();
  std::chrono::steady_clock::time_point wall_start_;
  std::vector<KeyTime> key_times_;
  std::vector<std::string> pending_names_;  // per event: its name, moved into its key time when it fires
  double t0_ = 0.0;
};

}  // namespace ppsim
