// One deterministic simulation: a model, its workspace, the state and an integrator.
// The integrated vector is x = (q, q̇, X, W_nc): X the fill distances of the parachutes that fill by
// distance (State::fill_distance, core/parachute.hpp; none in a model without such a canopy, so such a
// model integrates exactly what it did before the distance basis existed), W_nc the work of
// non-conservative forces, carried along so that E_kin + E_pot − W_nc is a conserved quantity to check.
#pragma once
#include <chrono>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "core/data.hpp"
#include "core/dynamics.hpp"
#include "core/integrator.hpp"
#include "core/model.hpp"
#include "core/state.hpp"

namespace ppsim {

struct SimulationSettings {
  double end_time = 1.0;           // [s]
  double step = 1e-4;              // [s]
  double output_interval = 0.01;   // [s], rounded to a whole number of steps
  std::string integrator = "rk4";  // "rk4" (fixed step `step`), "dopri5" or "cvode" (adaptive, dense output)
  Solver solver = Solver::Articulated;
  double rtol = 1e-8;   // dopri5: relative tolerance per step
  double atol = 1e-10;  // dopri5: absolute tolerance per step [units of q, q̇]
  // dopri5: largest step [s]. None by default: the error control alone sets the step, and the outputs come from
  // the dense output whatever the step (docs/config.md, "Integrators").
  double max_step = std::numeric_limits<double>::infinity();
  // How a motion trigger (altitude, line force, ...) is found inside a step (docs/config.md, "Event location"):
  // StepEnds: a sign change of g between the step's ends (a trigger crossed twice inside one step is not seen);
  // RateBound: also each step ends no later than where g, at the rate of its secant over the last step, would reach
  // zero (no extra evaluation); Sampled: also g on event_samples − 1 points of the interpolant inside each step.
  // Auto: RateBound for an adaptive integrator, StepEnds for rk4 (its fixed step is the resolution).
  enum class EventLocation { Auto, StepEnds, RateBound, Sampled };
  EventLocation event_location = EventLocation::Auto;
  int event_samples = 8;  // Sampled: pieces per step (≥ 2)
};

// dopri5's largest step [s]: settings.max_step where the config sets it; else, in a model with Dryden turbulence,
// the turbulence's sample interval (a step longer than it would step over the series' detail, which no error
// estimate sees between the stages); else none (+inf).
double findLargestStep(const Model& model, const SimulationSettings& settings);

// A table of sampled signals: one row per output time, named columns with units.
struct Trajectory {
  std::vector<std::string> names, units;
  std::vector<double> values;  // row-major, rows × names.size()
  std::size_t rows() const { return names.empty() ? 0 : values.size() / names.size(); }
  double at(std::size_t row, std::size_t col) const { return values[row * names.size() + col]; }
  int column(const std::string& name) const;  // -1 if absent
};

// The columns `ppsim run` writes: t; per body position, velocity, quaternion, roll/pitch/yaw,
// angular velocity; per line length and tension; energies; per parachute its drag area [m^2], reef stage
// (the reef stages cut so far) and phase (the CanopyPhase code: 0 packed, 1 inflating, 2 reefed, 3 inflated).
// Documented in docs/output.md.
void defineTrajectoryColumns(const Model& model, Trajectory& traj);
void appendTrajectoryRow(const Model& model, const Data& data, const State& state, double work_nc, Trajectory& traj);

// A line's largest tension over a run's output samples (the rows `run` records, first and last instants
// included) and the first sample that reached it: a study's peak_tension outputs, tracked while the run goes
// so that a run whose trajectory is not kept stores no rows. tension −1 and time NaN until a sample sees one.
struct LinePeak {
  std::string name;
  double tension = -1.0;                                   // [N]
  double time = std::numeric_limits<double>::quiet_NaN();  // [s]
};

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

  // One step, in this order: advance the integrator (rk4: h = settings.step on the grid t0 + k h; dopri5: one
  // accepted adaptive step, never past end_time), never past the next time trigger (an event's, or a
  // parachute's configured transition); locate the earliest motion trigger crossed inside the step on the
  // integrator's interpolant; rewind to it; fire every event that is ready there (and the configured
  // transitions); restart the integrator if that changed the dynamics.
  // Does nothing once an event ended the run (ended()). Throws SimulationError (with body, coordinate and time) if the state
  // stops being finite or a singularity is met.
  void step();
  // Runs to settings.end_time, recording every output_interval and the first and last instants (samples
  // false: the first and last instants only). A row's evaluation counts in otherEvaluations(). peaks (one
  // per line of the model, in its order; resized here): each line's LinePeak over the same instants as the
  // rows with samples, whether or not they are stored; with a model without lines it costs nothing.
  void run(Trajectory* traj, bool samples = true, std::vector<LinePeak>* peaks = nullptr);

  const State& state() const { return state_; }
  // W_nc: the integrated work of the non-conservative forces, less the elastic energy the lines held when
  // events cut them (or they broke), which leaves the system at the cut. That part is kept apart from the
  // integrated vector, so a cut does not change the integration (its error norm includes W_nc).
  double nonconservativeWork() const { return x_[workIndex()] - released_; }
  // Evaluates the current state (kinematics, forces, accelerations) and returns the workspace.
  const Data& evaluateNow();
  double totalEnergy();  // E_kin + E_pot of the current state [J]
  long acceptedSteps() const;
  long rejectedSteps() const;  // always 0 for rk4
  // What the run cost in evaluations of the model (docs/output.md, /status/rhs_evaluations): the right-hand
  // sides the integrator asked for (derivative()), and every other evaluation this class makes: the event functions
  // at the step's end, on the interpolant and at a firing, the output samples and evaluateNow().
  long rhsEvaluations() const { return rhs_evaluations_; }
  long otherEvaluations() const { return other_evaluations_; }
  // A run that takes longer than this (wall clock, checked every few steps) fails with SimulationError.
  void setWallTimeLimit(double seconds);
  // The events that fired so far, in order (filled by the events of the model; empty without any).
  const std::vector<KeyTime>& keyTimes() const { return key_times_; }
  bool ended() const { return ended_; }  // an event with `end` fired

  void derivative(double t, const Eigen::VectorXd& x, Eigen::VectorXd& dxdt) override;

 private:
  // The step's pieces, in the order step() runs them.
  double findNextTimeTrigger() const;  // +inf if none is left; an adaptive step also ends where a gust starts or ends
  bool hasMotionTriggers() const;      // an unfired event with a motion trigger
  void advance(double t_trigger);
  struct Crossing {
    int event = -1;  // -1: none
    double time = std::numeric_limits<double>::infinity();
  };
  Crossing locateEarliestCrossing();  // evaluates the step's end; g of each unfired motion event in g_end_
  // RateBound: the earliest time at which an unfired motion trigger's g, extrapolated from state_.t at the rate of its
  // secant over the last step, reaches zero (+inf if none is approaching zero).
  double findCrossingBound() const;
  // Sampled: the first rise through zero of event e's g on the interior samples of the last step (g_sample_).
  void sampleTriggers();
  void rewindTo(double t);
  void fireReadyEvents(bool data_current);  // data_current: data_ already holds state_'s evaluation
  void fire(int e);
  bool applyScheduledTransitions();  // the parachutes' configured transitions and the deployments' line stretch
  void checkWallTime();

  void unpack(const Eigen::VectorXd& x, double t, State& s) const;
  // Whether data_ holds the evaluation of state_ already: the last evaluation of the step just taken was the
  // integrator's right-hand side at a state equal to state_ in every field evaluate() reads (dopri5's last stage is
  // its step's end, bit for bit).
  bool dataHoldsStateEvaluation() const;
  static std::vector<int> findFillParachutes(const Model& model);  // the parachutes that fill by distance
  Eigen::Index workIndex() const { return x_.size() - 1; }         // W_nc's place in x
  double findTriggerAt(int e, double t);                           // g of event e at t on the interpolant
  // A state beyond any parachute system's (or not finite) is a SimulationError that names the coordinate, its
  // value and the last accepted time: checked on each accepted state, and on a trial state whose evaluation
  // threw (so the message names the divergence, not its symptom).
  void checkDivergence(double t, const Eigen::VectorXd& x) const;

  const Model& model_;
  SimulationSettings settings_;
  const bool on_grid_;  // rk4: the steps keep to the grid t0 + k h; dopri5 samples its interpolant
  Data data_;
  State state_, scratch_;             // the state; the one derivative() and the locator evaluate
  std::vector<int> fill_parachutes_;  // the parachutes whose X is in x, in order
  Eigen::VectorXd x_, dense_;         // (q, q̇, X, W_nc) of state_; an interpolated one
  std::unique_ptr<Integrator> integrator_;
  double t0_ = 0.0;
  long grid_index_ = 0;    // rk4: the grid point t0 + k h the state is on or last passed
  double released_ = 0.0;  // elastic energy of the lines cut so far [J] (nonconservativeWork)
  double last_within_bounds_ = std::numeric_limits<double>::quiet_NaN();  // the last accepted state's t (checkDivergence)
  // What the current step started from and was integrated with (run() samples inside the step with it).
  struct StepStart {
    DiscreteState discrete;
    double released = 0.0;
  } step_start_;
  // Per event: g of its trigger at the start of the step (NaN: fired, or not evaluated), and at its end.
  std::vector<double> g_start_, g_end_;
  // Per event: the secant rate of g over the last step [1/s] (RateBound; NaN: unknown); the first interior
  // sample bracket of a rise through zero (Sampled: time and g at both ends; NaN: none).
  std::vector<double> g_rate_;
  std::vector<double> bracket_a_, bracket_ga_, bracket_b_, bracket_gb_, g_prev_;
  SimulationSettings::EventLocation event_location_ = SimulationSettings::EventLocation::StepEnds;
  bool locator_evaluated_ = false;  // the last locateEarliestCrossing() evaluated states other than the step's end
  // Set by derivative(), cleared when advance() starts: data_ holds evaluate(scratch_) from this step's integration.
  bool rhs_evaluated_last_ = false;
  // The events ready at the initial instant fire in the first step (so the first trajectory row is the
  // initial state as configured); from then on at each step's end. False only before the first step.
  bool initial_events_fired_ = false;
  bool ended_ = false;  // an event with `end` or `next_stage` fired
  std::vector<KeyTime> key_times_;
  std::vector<std::string> pending_names_;  // per event: its name, moved into its key time when it fires
  double wall_limit_ = std::numeric_limits<double>::infinity();
  std::chrono::steady_clock::time_point wall_start_;
  long steps_since_clock_ = 0;
  long rhs_evaluations_ = 0, other_evaluations_ = 0;  // rhsEvaluations(), otherEvaluations()
};

}  // namespace ppsim
