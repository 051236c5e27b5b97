// Validation against references nobody on this project wrote, run from the configs in configs/validation/:
//  - the paper's example A (§V.A, Table 3) against an independent event-located Cartesian solution made here;
//  - MSC ADAMS results shipped by Project Chrono (elastic, rigid and compound pendulums);
//  - NASA NESC 6-DOF check case 2 (torque-free tumbling brick), against the tools NASA compared.
// The external data are read from PPSIM_TEST_DATA_DIR (= tests/data/validation, the files these tests use, copied
// byte for byte); see adams/README.md and nesc/README.md there for their provenance, and configs/validation/README.md
// for the modelling choices. A data file that cannot be read is a fatal failure naming it, and the test returns.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "core/config/config.hpp"
#include "core/data.hpp"
#include "core/dynamics.hpp"
#include "core/errors.hpp"
#include "core/kinematics.hpp"
#include "core/simulator.hpp"

using namespace ppsim;

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kG0 = 9.80665;  // standard gravity [m/s^2], the value of every ADAMS deck (ACCGRAV)

std::string configPath(const std::string& name) { return std::string(PPSIM_SOURCE_DIR) + "/configs/validation/" + name; }
std::string dataPath(const std::string& rel) { return std::string(PPSIM_TEST_DATA_DIR) + "/" + rel; }

// A fatal failure of the running test, naming the data file. The readers below return an empty table after it, and
// every test that reads one returns (`if (HasFatalFailure()) return;`) before indexing it.
void failData(const std::string& rel, const std::string& why) { FAIL() << "validation data " << dataPath(rel) << ": " << why; }

// A table of numbers with named columns.
struct Table {
  std::vector<std::string> names;
  std::vector<std::vector<double>> rows;
  int column(const std::string& n) const {
    for (std::size_t i = 0; i < names.size(); ++i)
      if (names[i] == n) return static_cast<int>(i);
    return -1;
  }
  double at(std::size_t row, const std::string& n) const { return rows[row][static_cast<std::size_t>(column(n))]; }
};

// ADAMS request output as Chrono ships it: '#' comment lines, a header line, then whitespace-separated rows.
// A table it returns has at least one row and the Time column plus three (Quat files: four).
Table readAdams(const std::string& rel) {
  std::ifstream in(dataPath(rel));
  if (!in.good()) {
    failData(rel, "cannot open");
    return {};
  }
  Table t;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    if (t.names.empty()) {
      for (std::string w; ls >> w;) t.names.push_back(w);
      continue;
    }
    std::vector<double> r;
    for (double v; ls >> v;) r.push_back(v);
    if (r.size() == t.names.size()) t.rows.push_back(r);
  }
  if (t.names.size() < 4 || t.rows.empty()) {
    failData(rel, "no ADAMS header of four or more columns, or no rows: " + std::to_string(t.names.size()) + " columns, " +
                      std::to_string(t.rows.size()) + " rows");
    return {};
  }
  return t;
}

// A CSV file with a header row (the NESC check-case files).
// A table it returns has at least one row; the callers check the columns they use.
Table readCsv(const std::string& rel) {
  std::ifstream in(dataPath(rel));
  if (!in.good()) {
    failData(rel, "cannot open");
    return {};
  }
  Table t;
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::istringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) cells.push_back(c);
    if (t.names.empty()) {
      t.names = cells;
      continue;
    }
    std::vector<double> r;
    for (const auto& c : cells) r.push_back(std::stod(c));
    if (r.size() == t.names.size()) t.rows.push_back(r);
  }
  if (t.names.empty() || t.rows.empty()) {
    failData(rel, "no header or no rows");
    return {};
  }
  return t;
}

// ---------------------------------------------------------------------------------------------------
// Paper example A: the independent reference.
//
// A point mass m at p (global), a tension-only line of rest length L from the fixed centre O = 0:
//   ℓ = |p|, u = p/ℓ, ℓ̇ = u·v, T = k(ℓ − L) + c ℓ̇ (Eq. 13), m p̈ = m g − T u while taut; m p̈ = m g while not.
// "Taut" means ℓ > L and T > 0. The force jumps by c ℓ̇ when a slack line snaps taut, which costs a
// fixed-step integrator its order; here each mode is integrated smoothly by RK4 and the switching
// instants are located by bisection to ~1e-13 s, so the solution keeps fourth-order accuracy throughout.
struct PointMassLine {
  double m, k, c, L;
  Vector3d g;
};

struct ParticleState {
  Vector3d p, v;
};

double lineForce(const PointMassLine& s, const ParticleState& y) {
  const double l = y.p.norm();
  return s.k * (l - s.L) + s.c * y.p.dot(y.v) / l;
}

bool isTaut(const PointMassLine& s, const ParticleState& y) { return y.p.norm() > s.L && lineForce(s, y) > 0.0; }

// The switching function of a mode: it changes sign when the mode ends.
double switching(const PointMassLine& s, const ParticleState& y, bool taut) {
  if (taut) return lineForce(s, y);                             // taut → slack when T reaches 0
  return -std::min(s.k * (y.p.norm() - s.L), lineForce(s, y));  // slack → taut when ℓ > L and T > 0
}

ParticleState rate(const PointMassLine& s, const ParticleState& y, bool taut) {
  Vector3d a = s.g;
  if (taut) a -= lineForce(s, y) / s.m * y.p.normalized();
  return {y.v, a};
}

ParticleState rk4(const PointMassLine& s, const ParticleState& y, bool taut, double h) {
  auto add = [](const ParticleState& a, const ParticleState& d, double f) { return ParticleState{a.p + f * d.p, a.v + f * d.v}; };
  const ParticleState k1 = rate(s, y, taut);
  const ParticleState k2 = rate(s, add(y, k1, h / 2), taut);
  const ParticleState k3 = rate(s, add(y, k2, h / 2), taut);
  const ParticleState k4 = rate(s, add(y, k3, h), taut);
  return {y.p + h / 6 * (k1.p + 2 * k2.p + 2 * k3.p + k4.p), y.v + h / 6 * (k1.v + 2 * k2.v + 2 * k3.v + k4.v)};
}

struct ReferenceRun {
  std::vector<ParticleState> samples;              // at t = j * interval
  int snatches = 0;                                // slack → taut transitions after t = 0
  std::vector<double> snatch_times, snatch_rates;  // their instants [s] and ℓ̇ there [m/s]
  double min_length = std::numeric_limits<double>::infinity();
};

ReferenceRun solveExampleA(const PointMassLine& s, ParticleState y, double end_time, double interval, double h) {
  ReferenceRun out;
  // At t = 0 the line is exactly at its rest length with ℓ̇ = 0 (T = 0, slack by the rule): the first step finds
  // the switch to taut at once (not counted as a snatch).
  bool taut = isTaut(s, y);
  const long nsamples = std::lround(end_time / interval);
  out.samples.push_back(y);
  double t = 0.0;
  for (long j = 1; j <= nsamples; ++j) {
    const double t_end = static_cast<double>(j) * interval;
    while (t < t_end - 1e-15) {
      const double dt = std::min(h, t_end - t);
      ParticleState next = rk4(s, y, taut, dt);
      if (switching(s, next, taut) > 0.0) {
        y = next;
        t += dt;
      } else {  // the mode ends inside this step: bisect for the instant, go there, switch
        double lo = 0.0, hi = dt;
        for (int it = 0; it < 60 && hi - lo > 1e-14; ++it) {
          const double mid = 0.5 * (lo + hi);
          (switching(s, rk4(s, y, taut, mid), taut) > 0.0 ? lo : hi) = mid;
        }
        y = rk4(s, y, taut, hi);
        t += hi;
        taut = !taut;
        if (taut && t > 1e-6) {
          ++out.snatches;
          out.snatch_times.push_back(t);
          out.snatch_rates.push_back(y.p.dot(y.v) / y.p.norm());
        }
      }
      out.min_length = std::min(out.min_length, y.p.norm());
    }
    out.samples.push_back(y);
  }
  return out;
}

struct ExampleACase {
  const char* file;
  double speed;  // the initial speed the config is meant to have [m/s]
  bool slack;    // whether the line is meant to go slack and snap taut again
};

// Example A's tolerance has two parts.
// Smooth motion: RK4 at the paper's h = 1e-4 s with ω = √(k/m) = 21 rad/s (h ω = 2e-3) has a global error of
// order T ω (h ω)^4 ~ 3e-9 m over 10 s; the reference's own round-off is ~2e-9 m (below). 1e-7 m.
constexpr double kExampleASmoothTol = 1e-7;
// Snatches: when a slack line snaps taut its force jumps by c ℓ̇ inside one step, which fixed-step RK4 (no event
// location, as in the paper) resolves only to the step: it may leave a velocity error up to (c ℓ̇ / m) h, which
// then moves the mass by at most that times the time left. The bound Σ_snatches (c ℓ̇ / m) h (T − t) is computed
// from the reference's snatches.
double snatchErrorBound(const PointMassLine& s, const ReferenceRun& ref, double h, double end_time) {
  double b = 0.0;
  for (std::size_t e = 0; e < ref.snatch_times.size(); ++e)
    b += s.c * ref.snatch_rates[e] / s.m * h * (end_time - ref.snatch_times[e]);
  return b;
}
// The reference against itself at h_ref and h_ref / 2: its error must be far below what it checks. Its floor is
// round-off: ~1e6 steps adding increments to |p| ~ 10 m, 1e6 · 1.1e-16 · 10 m ~ 1e-9 m.
constexpr double kReferenceSelfTol = 1e-8;

class PaperExampleA : public ::testing::TestWithParam<ExampleACase> {};

TEST_P(PaperExampleA, MatchesEventLocatedCartesianSolution) {
  const ExampleACase cs = GetParam();
  const LoadedModel lm = loadModelFile(configPath(cs.file));
  // The config is Table 3: L = 10 m, k = 4500 N/m, c = 45 N s/m, m = 10 kg, one line along one cable VGC.
  ASSERT_EQ(lm.model.bodies.size(), 1u);
  ASSERT_EQ(lm.model.lines.size(), 1u);
  const Line& line = lm.model.lines[0];
  EXPECT_EQ(lm.model.bodies[0].mass, 10.0);
  EXPECT_EQ(line.length, 10.0);
  EXPECT_EQ(line.stiffness, 4500.0);
  EXPECT_EQ(line.damping, 45.0);
  EXPECT_TRUE(line.tension_only);
  EXPECT_EQ(line.cable_vbody, lm.model.bodies[0].vbody);  // Eq. (18): the line along the mass's cable VGC
  EXPECT_EQ(lm.settings.step, 1e-4);                      // the paper's RK4 step (§V)

  Simulator sim(lm.model, lm.settings, lm.initial_state);
  Trajectory traj;
  sim.run(&traj);
  const int cx = traj.column("A.x"), cvx = traj.column("A.vx");
  ASSERT_GE(cx, 0);
  ASSERT_GE(cvx, 0);
  auto position = [&](std::size_t j) { return Vector3d(traj.at(j, cx), traj.at(j, cx + 1), traj.at(j, cx + 2)); };
  auto velocity = [&](std::size_t j) { return Vector3d(traj.at(j, cvx), traj.at(j, cvx + 1), traj.at(j, cvx + 2)); };
  const ParticleState y0{position(0), velocity(0)};
  // The assumed initial state (README): at the end of the unstretched line, moving perpendicular to it.
  EXPECT_NEAR(y0.p.norm(), line.length, 1e-12);
  EXPECT_NEAR(y0.v.norm(), cs.speed, 1e-12);
  EXPECT_NEAR(y0.p.dot(y0.v), 0.0, 1e-9);

  const PointMassLine sys{10.0, 4500.0, 45.0, 10.0, lm.model.gravity};
  const double interval = lm.settings.output_interval, h = lm.settings.step, T = lm.settings.end_time;
  const double h_ref = h / 5.0;  // the reference is fourth order everywhere: h_ref = 2e-5 s gives h ω = 4e-4
  const ReferenceRun ref = solveExampleA(sys, y0, T, interval, h_ref);
  const ReferenceRun ref2 = solveExampleA(sys, y0, T, interval, h_ref / 2.0);
  ASSERT_EQ(traj.rows(), ref.samples.size());

  double ref_self = 0.0, err_p = 0.0, err_v = 0.0;
  for (std::size_t j = 0; j < ref.samples.size(); ++j) {
    EXPECT_NEAR(traj.at(j, 0), static_cast<double>(j) * interval, 1e-9);
    ref_self = std::max(ref_self, (ref.samples[j].p - ref2.samples[j].p).norm());
    err_p = std::max(err_p, (position(j) - ref.samples[j].p).norm());
    err_v = std::max(err_v, (velocity(j) - ref.samples[j].v).norm());
  }
  // A case meant to test slack must have it, and the smooth case must not, or the tolerance means nothing.
  EXPECT_EQ(ref.snatches > 0, cs.slack) << ref.snatches << " snatches";
  const double tol = kExampleASmoothTol + snatchErrorBound(sys, ref, h, T);
  std::cout << "[ example A ] " << cs.file << ": max |dp| = " << err_p << " m (tolerance " << tol << " m), max |dv| = " << err_v
            << " m/s; reference self-check " << ref_self << " m; " << ref.snatches << " snatches; min line length "
            << ref.min_length << " m\n";
  EXPECT_LT(ref_self, kReferenceSelfTol);
  EXPECT_LT(err_p, tol);
}

INSTANTIATE_TEST_SUITE_P(Table3, PaperExampleA,
                         ::testing::Values(ExampleACase{"case_a_v5.toml", 5.0, true}, ExampleACase{"case_a_v10.toml", 10.0, true},
                                           ExampleACase{"case_a_v20.toml", 20.0, false}),
                         [](const ::testing::TestParamInfo<ExampleACase>& p) {
                           return "v" + std::to_string(static_cast<int>(p.param.speed));
                         });

// ---------------------------------------------------------------------------------------------------
// ADAMS (Project Chrono's test data). Every config uses ADAMS's global axes unchanged, with gravity set to
// (0, 0, −g0) in [environment], so positions and forces compare component by component.

// The acceleration of the CoM of real body b (Kane's v̇_P = α_P q̈ + η_P, KANE.md "A point on a body"), from
// a reference-solver evaluation of the current state.
Vector3d comAcceleration(const Model& m, const Data& d, int b) {
  const RealBody& rb = m.bodies[b];
  const int i = rb.vbody;
  const Vector3d r = d.kin.R[i] * rb.com;
  const Vector3d& w = d.kin.w[i];
  const Eigen::MatrixXd alphaP = d.partials.alpha[i] - skew(r) * d.partials.beta[i];
  const Vector3d etaP = d.kin.eta[i] - r.cross(d.kin.sigma[i]) + w.cross(w.cross(r));
  return alphaP * d.dyn.qdd + etaP;
}

struct Sample {
  double t;
  Vector3d p, v, a;
  Eigen::Quaterniond q;
  double tension = 0.0;
};

// Runs a config and samples the first body every `interval` seconds (and at t = 0).
std::vector<Sample> runSampled(const LoadedModel& lm, double interval) {
  Simulator sim(lm.model, lm.settings, lm.initial_state);
  Data data(lm.model);
  const long every = std::lround(interval / lm.settings.step);
  const long nsamples = std::lround(lm.settings.end_time / interval);
  std::vector<Sample> out;
  for (long j = 0; j <= nsamples; ++j) {
    if (j > 0)
      for (long s = 0; s < every; ++s) sim.step();
    const State& st = sim.state();
    evaluate(lm.model, data, st, Solver::Reference);
    const RealBody& rb = lm.model.bodies[0];
    const PointKinematics pk = findPointKinematics(data, rb.vbody, rb.com);
    Sample smp{st.t, pk.p, pk.v, comAcceleration(lm.model, data, 0), Eigen::Quaterniond(data.kin.R[rb.vbody]), 0.0};
    if (!lm.model.lines.empty()) smp.tension = data.forces.line_tension[0];
    out.push_back(smp);
  }
  return out;
}

Vector3d row3(const Table& t, std::size_t r, int first) {
  return {t.rows[r][static_cast<std::size_t>(first)], t.rows[r][static_cast<std::size_t>(first + 1)],
          t.rows[r][static_cast<std::size_t>(first + 2)]};
}

struct Deviation {
  double max = 0.0;
  double at = 0.0;
  void add(double e, double t) {
    if (e > max) max = e, at = t;
  }
};

// Compares a sampled run with an ADAMS file (columns 1-3 after Time) through f(sample) → vector.
template <typename F>
Deviation compareAdams(const std::vector<Sample>& run, const Table& adams, F f) {
  Deviation d;
  EXPECT_EQ(run.size(), adams.rows.size());
  for (std::size_t r = 0; r < std::min(run.size(), adams.rows.size()); ++r) {
    EXPECT_NEAR(run[r].t, adams.rows[r][0], 1e-9);
    d.add((f(run[r]) - row3(adams, r, 1)).norm(), run[r].t);
  }
  return d;
}

// ADAMS prints 7 significant digits: a value in [1, 10) is rounded to 1e-6 (±5e-7), one in [10, 100) to 1e-5.
// Three rounded components: |Δ| ≤ √3 · 5e-7 ≈ 8.7e-7 in [1, 10).
// TranSpring_Case02 and Distance_Case01: positions (|p| ≤ 2.3 m) and velocities (≤ 6.0 m/s) are in [1, 10); ADAMS's
// own error is below the print rounding (an independent DOP853 solution reproduces TranSpring to 5.0e-7 m,
// tests/data/validation/adams/README.md), our RK4 error at h = 1e-4 s (ω ≤ 10 rad/s) is ~1e-10. 1e-6.
constexpr double kPrint7Tol = 1e-6;  // [m], [m/s]
// The spring force reaches 27.4 N: rounded to ±5e-6 N per component, √3 · 5e-6 ≈ 8.7e-6 N. 2e-5 N.
constexpr double kSpringForceTol = 2e-5;  // [N]
// Revolute_Case01: ADAMS's JOINT run is less exact than its print precision; we agree with it to 6.2e-6 m and
// 6.7e-6 m/s. Chrono accepts these joint cases at an RMS of 1e-3 m (README); we hold the maximum to 2e-5 m, which
// still catches any kinematic error of the pendulum (an error of 1e-5 rad in angle).
constexpr double kRevolutePositionTol = 2e-5;  // [m]
// Reaction forces need accelerations, ADAMS's weakest output (an index-3 DAE's multipliers): the tolerance is ADAMS's
// own kinematic inconsistency, max |a·u + v²/|p||, the radial acceleration of its CM against the one its positions
// and velocities imply for a constant |p| (computed from the files: 1.4e-3 m/s² in Distance_Case01, 7.8e-4 in
// Revolute_Case01), times m, with 1.5 × for the tangential part it does not see.
constexpr double kAdamsAccelerationFactor = 1.5;

TEST(AdamsTranSpring, Case02ElasticPendulumOnCableVgc) {
  const LoadedModel lm = loadModelFile(configPath("adams_transpring_case02.toml"));
  ASSERT_FALSE(lm.model.lines[0].tension_only);  // ADAMS's spring is two-sided
  ASSERT_EQ(lm.model.lines[0].cable_vbody, 0);   // along the cable VGC's d (Eq. 18)
  const std::vector<Sample> run = runSampled(lm, 0.01);
  const Table pos = readAdams("adams/transpring_force/TranSpring_Case02_ADAMS_Pos.txt");
  const Table vel = readAdams("adams/transpring_force/TranSpring_Case02_ADAMS_Vel.txt");
  const Table frc = readAdams("adams/transpring_force/TranSpring_Case02_ADAMS_Rforce.txt");
  if (HasFatalFailure()) return;
  // The spring must really push at some samples (README: 37 of 501), or two-sidedness is not tested.
  int compressed = 0;
  for (const Sample& s : run) compressed += s.tension < 0.0;
  EXPECT_GT(compressed, 0);
  const Deviation dp = compareAdams(run, pos, [](const Sample& s) { return s.p; });
  const Deviation dv = compareAdams(run, vel, [](const Sample& s) { return s.v; });
  // Rforce is the spring force along the ground → CM direction: tension × p/|p| (its t = 0.01 s row: 1.246e-4 N
  // in +y, −3.06e-8 N in z, the CM being just below +y).
  const Deviation df = compareAdams(run, frc, [](const Sample& s) { return Vector3d(s.tension * s.p.normalized()); });
  std::cout << "[ ADAMS TranSpring_Case02, cable VGC ] max |dp| = " << dp.max << " m at t = " << dp.at
            << " s, max |dv| = " << dv.max << " m/s, max |dF| = " << df.max << " N at t = " << df.at << " s; " << compressed
            << " compressed samples\n";
  EXPECT_LT(dp.max, kPrint7Tol);
  EXPECT_LT(dv.max, kPrint7Tol);
  EXPECT_LT(df.max, kSpringForceTol);
}

TEST(AdamsTranSpring, Case02ElasticPendulumOnCartesianVgcWithLine) {
  const LoadedModel lm = loadModelFile(configPath("adams_transpring_case02_cartesian.toml"));
  ASSERT_FALSE(lm.model.lines[0].tension_only);
  ASSERT_LT(lm.model.lines[0].cable_vbody, 0);  // a point-to-point line (Eqs. 28-31)
  const std::vector<Sample> run = runSampled(lm, 0.01);
  const Table pos = readAdams("adams/transpring_force/TranSpring_Case02_ADAMS_Pos.txt");
  const Table vel = readAdams("adams/transpring_force/TranSpring_Case02_ADAMS_Vel.txt");
  const Table frc = readAdams("adams/transpring_force/TranSpring_Case02_ADAMS_Rforce.txt");
  const Table quat = readAdams("adams/transpring_force/TranSpring_Case02_ADAMS_Quat.txt");
  if (HasFatalFailure()) return;
  ASSERT_GE(quat.names.size(), 5u);  // Time, e0, e1, e2, e3
  const Deviation dp = compareAdams(run, pos, [](const Sample& s) { return s.p; });
  const Deviation dv = compareAdams(run, vel, [](const Sample& s) { return s.v; });
  const Deviation df = compareAdams(run, frc, [](const Sample& s) { return Vector3d(s.tension * s.p.normalized()); });
  // A translating body keeps its attitude; ADAMS's does too (the spring acts through the CM).
  double dq = 0.0;
  for (std::size_t r = 0; r < std::min(quat.rows.size(), run.size()); ++r) {
    const Eigen::Quaterniond qa(quat.rows[r][1], quat.rows[r][2], quat.rows[r][3], quat.rows[r][4]);
    dq = std::max(dq, qa.angularDistance(run[r].q));
  }
  std::cout << "[ ADAMS TranSpring_Case02, cartesian VGC + line ] max |dp| = " << dp.max << " m, max |dv| = " << dv.max
            << " m/s, max |dF| = " << df.max << " N, max attitude difference " << dq << " rad\n";
  EXPECT_LT(dp.max, kPrint7Tol);
  EXPECT_LT(dv.max, kPrint7Tol);
  EXPECT_LT(df.max, kSpringForceTol);
  EXPECT_LT(dq, 1e-6);  // ADAMS's quaternion is printed to 7 digits
}

// ADAMS's own kinematic inconsistency for a CM at constant distance from the ground origin:
// max |a·u + v²/|p||, u = p/|p| (for |p| constant, a·u = −v²/|p| exactly).
double adamsRadialInconsistency(const std::string& stem) {
  const Table pos = readAdams(stem + "_ADAMS_Pos.txt");
  const Table vel = readAdams(stem + "_ADAMS_Vel.txt");
  const Table acc = readAdams(stem + "_ADAMS_Acc.txt");
  double worst = 0.0;
  for (std::size_t r = 0; r < std::min({pos.rows.size(), vel.rows.size(), acc.rows.size()}); ++r) {
    const Vector3d p = row3(pos, r, 1), v = row3(vel, r, 1), a = row3(acc, r, 1);
    worst = std::max(worst, std::abs(a.dot(p.normalized()) + v.squaredNorm() / p.norm()));
  }
  return worst;
}

TEST(AdamsDistance, Case01RigidPendulumOnCableVgcWithLockedLength) {
  const LoadedModel lm = loadModelFile(configPath("adams_distance_case01.toml"));
  ASSERT_TRUE(lm.model.vbodies[0].locked[1]);  // d locked: a rigid line
  const std::vector<Sample> run = runSampled(lm, 0.01);
  const std::string stem = "adams/distance_constraint/Distance_Case01";
  const Table pos = readAdams(stem + "_ADAMS_Pos.txt");
  const Table vel = readAdams(stem + "_ADAMS_Vel.txt");
  const Table frc = readAdams(stem + "_ADAMS_Rforce.txt");
  if (HasFatalFailure()) return;
  const double m = lm.model.bodies[0].mass;
  const Deviation dp = compareAdams(run, pos, [](const Sample& s) { return s.p; });
  const Deviation dv = compareAdams(run, vel, [](const Sample& s) { return s.v; });
  // Rforce = T u, u = p/|p| (the sign as in TranSpring). Newton along the link: m a·u = m g·u − T, so
  // T = m (g − a)·u, with a our CoM acceleration (Kane's q̈) and g = (0, 0, −g0).
  const Vector3d g(0.0, 0.0, -kG0);
  const Deviation df = compareAdams(run, frc, [&](const Sample& s) {
    const Vector3d u = s.p.normalized();
    return Vector3d(m * (g - s.a).dot(u) * u);
  });
  const double force_tol = kAdamsAccelerationFactor * m * adamsRadialInconsistency(stem);
  std::cout << "[ ADAMS Distance_Case01 ] max |dp| = " << dp.max << " m at t = " << dp.at << " s, max |dv| = " << dv.max
            << " m/s, max |dR| = " << df.max << " N at t = " << df.at << " s (tolerance " << force_tol << " N)\n";
  EXPECT_LT(dp.max, kPrint7Tol);
  EXPECT_LT(dv.max, kPrint7Tol);
  EXPECT_LT(df.max, force_tol);
}

// Revolute_Case01 and Spherical_Case01, one compound pendulum. The reaction on the ground (ADAMS JOINT(…) at the
// ground's I marker, global axes) is m (g − a): at t = 0 it is −m g (1 − m d²/I_O) ẑ = −0.2392 N ẑ (README).
struct PendulumResult {
  std::vector<Sample> run;
  Deviation dp, dv, df;
};

PendulumResult runCompoundPendulum(const std::string& config, const std::string& stem) {
  const LoadedModel lm = loadModelFile(configPath(config));
  PendulumResult out;
  out.run = runSampled(lm, 0.01);
  const double m = lm.model.bodies[0].mass;
  const Vector3d g(0.0, 0.0, -kG0);
  out.dp = compareAdams(out.run, readAdams(stem + "_ADAMS_Pos.txt"), [](const Sample& s) { return s.p; });
  out.dv = compareAdams(out.run, readAdams(stem + "_ADAMS_Vel.txt"), [](const Sample& s) { return s.v; });
  out.df = compareAdams(out.run, readAdams(stem + "_ADAMS_Rforce.txt"), [&](const Sample& s) { return Vector3d(m * (g - s.a)); });
  // The CoM acceleration at rest in closed form: a_z = −g m d² / I_O, I_O = I_yy + m d² about the pivot.
  const double d = 2.0, I_O = 0.1 + m * d * d;
  EXPECT_NEAR(out.run[0].a.z(), -kG0 * m * d * d / I_O, 1e-9);
  return out;
}

constexpr const char* kRevoluteStem = "adams/revolute_joint/Revolute_Case01";
constexpr const char* kSphericalStem = "adams/spherical_joint/Spherical_Case01";

TEST(AdamsRevolute, Case01CompoundPendulumOnCableVgcWithLockedLengthAndRoll) {
  const PendulumResult r = runCompoundPendulum("adams_revolute_case01.toml", kRevoluteStem);
  if (HasFatalFailure()) return;
  const double force_tol = kAdamsAccelerationFactor * 1.0 * adamsRadialInconsistency(kRevoluteStem);
  std::cout << "[ ADAMS Revolute_Case01 ] max |dp| = " << r.dp.max << " m at t = " << r.dp.at << " s, max |dv| = " << r.dv.max
            << " m/s, max |dR| = " << r.df.max << " N at t = " << r.df.at << " s (tolerance " << force_tol << " N)\n";
  EXPECT_LT(r.dp.max, kRevolutePositionTol);
  EXPECT_LT(r.df.max, force_tol);
}

// ADAMS's Spherical_Case01 run is the less exact one of the two: the test holds us to Revolute_Case01's tolerances
// plus ADAMS's own spread between the two files (triangle inequality: |ours − S| ≤ |ours − R| + |R − S|).
TEST(AdamsSpherical, Case01CompoundPendulumOnEulerVgc) {
  const PendulumResult r = runCompoundPendulum("adams_spherical_case01.toml", kSphericalStem);
  if (HasFatalFailure()) return;
  const std::string rev = kRevoluteStem, sph = kSphericalStem;
  const Table rp = readAdams(rev + "_ADAMS_Pos.txt"), sp = readAdams(sph + "_ADAMS_Pos.txt");
  const Table rf = readAdams(rev + "_ADAMS_Rforce.txt"), sf = readAdams(sph + "_ADAMS_Rforce.txt");
  if (HasFatalFailure()) return;
  double spread_p = 0.0, spread_f = 0.0;
  for (std::size_t k = 0; k < std::min(rp.rows.size(), sp.rows.size()); ++k) {
    spread_p = std::max(spread_p, (row3(rp, k, 1) - row3(sp, k, 1)).norm());
    spread_f = std::max(spread_f, (row3(rf, k, 1) - row3(sf, k, 1)).norm());
  }
  const double force_tol = kAdamsAccelerationFactor * 1.0 * adamsRadialInconsistency(rev) + spread_f;
  const double position_tol = kRevolutePositionTol + spread_p;
  // Identity mount and attitude: our body axes are ADAMS's CM-marker axes, so the quaternions compare directly;
  // the CM moves by d = 2 m times an attitude error about an axis normal to the link.
  const Table quat = readAdams(sph + "_ADAMS_Quat.txt");
  if (HasFatalFailure()) return;
  ASSERT_GE(quat.names.size(), 5u);  // Time, e0, e1, e2, e3
  double dang = 0.0;
  for (std::size_t k = 0; k < std::min(quat.rows.size(), r.run.size()); ++k) {
    const Eigen::Quaterniond qa(quat.rows[k][1], quat.rows[k][2], quat.rows[k][3], quat.rows[k][4]);
    dang = std::max(dang, qa.angularDistance(r.run[k].q));
  }
  std::cout << "[ ADAMS Spherical_Case01 ] max |dp| = " << r.dp.max << " m at t = " << r.dp.at
            << " s (ADAMS Revolute vs Spherical: " << spread_p << " m), max |dv| = " << r.dv.max
            << " m/s, max |dR| = " << r.df.max << " N at t = " << r.df.at << " s (ADAMS Revolute vs Spherical: " << spread_f
            << " N), max attitude difference " << dang << " rad\n";
  EXPECT_LT(r.dp.max, position_tol);
  EXPECT_LT(r.df.max, force_tol);
  EXPECT_LT(2.0 * dang, position_tol);
}

// ---------------------------------------------------------------------------------------------------
// NASA NESC check case 2 (NASA/TM-2015-218675): a torque-free tumbling brick, inertial body rates
// (p, q, r) = (10, 20, 30) deg/s, 30 s. Axes: ours b1 = x_nesc, b2 = −z_nesc, b3 = y_nesc, so the inertia is
// diag(Ixx, Izz, Iyy) and our body rate is (p, −r, q).

// NESC brick inertia (README "Vehicles", from brick_inertia.dml) [slug ft^2], and the exact conversion to SI.
constexpr double kSlug = 14.593902937, kFt = 0.3048;
constexpr double kIxx = 0.00189422, kIyy = 0.006211019, kIzz = 0.007194665;
constexpr double kSlugFt2 = kSlug * kFt * kFt;
// Which tools recorded bodyAngularRateWrtEi for case 2: the copies hold sims 01, 02, 04, 05 and 06 (no sim 03).
const std::vector<std::string> kNescTools = {"01", "02", "04", "05", "06"};
// sims 01 and 04 agree with each other, and with an independent RK4 solution of Euler's torque-free equations
// (h = 1e-3 s, made while writing this test), to ~3e-10 deg/s over the 30 s;
// our RK4 at h = 1e-3 s (h ω ≈ 6e-4 rad for |ω| ≈ 0.65 rad/s, global error ~ T |ω| (h ω)^4 / 100 ~ 1e-14 rad/s) is
// as exact. 1e-6 deg/s still separates "the same torque-free solution" from any formulation error, which shows at
// the 1e-3 level (the tools' spread).
constexpr double kBestToolAgreement = 1e-6;  // [deg/s]
// NASA's largest difference from the ensemble in cases 1, 2, 6, 7 (Vol. II Table 77), as a fraction.
constexpr double kNasaBand = 0.0013;

TEST(NescCheckCase2, TumblingBrickBodyRatesWithinTheToolsSpread) {
  const LoadedModel lm = loadModelFile(configPath("nesc_case02_tumbling_brick.toml"));
  ASSERT_EQ(lm.model.bodies.size(), 1u);
  const RealBody& brick = lm.model.bodies[0];
  // The config's SI inertia is NESC's, axes mapped: diag(Ixx, Izz, Iyy) slug ft^2 → kg m^2.
  const Matrix3d J_expected = Vector3d(kIxx, kIzz, kIyy).asDiagonal() * kSlugFt2;
  EXPECT_LT((brick.inertia - J_expected).norm(), 1e-9 * J_expected.norm()) << brick.inertia;
  EXPECT_EQ(lm.settings.step, 1e-3);
  EXPECT_EQ(lm.model.loads.size(), 0u);  // no aero: torque-free (gravity acts at the CoM)
  const int rot = brick.vbody;
  ASSERT_EQ(lm.model.vbodies[static_cast<std::size_t>(rot)].type, VgcType::Euler);

  // The tools at their common 0.1 s grid (sim 05 records every ~0.01 s in float32 times: interpolated linearly,
  // one end of each bracket lies within 1e-7 s of the grid time, so the interpolation adds < 1e-5 deg/s).
  std::vector<Table> tools;
  for (const auto& k : kNescTools) tools.push_back(readCsv("nesc/Atmos_02_TumblingBrickNoDamping/Atmos_02_sim_" + k + ".csv"));
  if (HasFatalFailure()) return;
  const std::array<std::string, 3> cols = {"bodyAngularRateWrtEi_deg_s_Roll", "bodyAngularRateWrtEi_deg_s_Pitch",
                                           "bodyAngularRateWrtEi_deg_s_Yaw"};
  auto toolRate = [&](const Table& t, double time) {
    const int c0 = t.column("time");
    std::size_t r = 1;
    while (r + 1 < t.rows.size() && t.rows[r][static_cast<std::size_t>(c0)] < time) ++r;
    const double t0 = t.rows[r - 1][static_cast<std::size_t>(c0)], t1 = t.rows[r][static_cast<std::size_t>(c0)];
    const double a = std::clamp((time - t0) / (t1 - t0), 0.0, 1.0);
    Vector3d w;
    for (int c = 0; c < 3; ++c)
      w[c] = (1 - a) * t.at(r - 1, cols[static_cast<std::size_t>(c)]) + a * t.at(r, cols[static_cast<std::size_t>(c)]);
    return w;
  };
  for (const Table& t : tools) {
    ASSERT_GE(t.column("time"), 0);
    for (const auto& c : cols) ASSERT_GE(t.column(c), 0);
  }

  // Our run, sampled every 0.1 s: body rates (p, q, r) = (ω_b1, ω_b3, −ω_b2) in deg/s.
  Simulator sim(lm.model, lm.settings, lm.initial_state);
  Data data(lm.model);
  const double interval = 0.1;
  const long every = std::lround(interval / lm.settings.step);
  const long nsamples = std::lround(lm.settings.end_time / interval);
  Vector3d dev_ours = Vector3d::Zero(), dev_tools = Vector3d::Zero();
  std::vector<Vector3d> dev_each(tools.size(), Vector3d::Zero());
  double rel_ours = 0.0, min_cos = 1.0;
  Vector3d last = Vector3d::Zero();
  for (long j = 0; j <= nsamples; ++j) {
    if (j > 0)
      for (long s = 0; s < every; ++s) sim.step();
    const State& st = sim.state();
    evaluate(lm.model, data, st);
    min_cos = std::min(min_cos, std::abs(std::cos(st.q[3 * rot + 2])));
    const Vector3d wb = data.kin.R[static_cast<std::size_t>(rot)].transpose() * data.kin.w[static_cast<std::size_t>(rot)];
    const Vector3d ours = Vector3d(wb[0], wb[2], -wb[1]) / kDeg;
    last = ours;
    std::vector<Vector3d> w;
    Vector3d mean = Vector3d::Zero();
    for (const Table& t : tools) {
      w.push_back(toolRate(t, st.t));
      mean += w.back() / static_cast<double>(tools.size());
    }
    for (std::size_t k = 0; k < tools.size(); ++k) {
      dev_tools = dev_tools.cwiseMax((w[k] - mean).cwiseAbs());
      dev_each[k] = dev_each[k].cwiseMax((w[k] - ours).cwiseAbs());
    }
    dev_ours = dev_ours.cwiseMax((ours - mean).cwiseAbs());
    rel_ours = std::max(rel_ours, (ours - mean).cwiseAbs().maxCoeff() / mean.norm());
  }
  double best = std::numeric_limits<double>::infinity();
  std::cout << "[ NESC case 2 ] max |ours - mean| (p, q, r) = " << dev_ours.transpose()
            << " deg/s; tools' max |tool - mean| = " << dev_tools.transpose() << " deg/s; relative to |omega|: " << rel_ours
            << " (NASA band " << kNasaBand << "); min |cos theta| of the euler VGC = " << min_cos << "\n";
  for (std::size_t k = 0; k < tools.size(); ++k) {
    std::cout << "    sim_" << kNescTools[k] << ": max |tool - ours| = " << dev_each[k].transpose() << " deg/s\n";
    best = std::min(best, dev_each[k].maxCoeff());
  }
  std::cout << "    ours at 30 s: " << last.transpose() << " deg/s\n";
  // The criterion: per component, our largest deviation from the tools' mean is within the tools' own.
  for (int c = 0; c < 3; ++c) EXPECT_LE(dev_ours[c], dev_tools[c]) << "component " << c;
  EXPECT_LT(rel_ours, kNasaBand);
  EXPECT_LT(best, kBestToolAgreement);
}

// The euler VGC is singular at cos ϑ = 0, i.e. when the body's b1 axis lines up with the joint frame's ±Y. With
// the identity mount the brick stays clear (b1 = x_nesc, the minor axis, stays within asin(Ixx |p| / |H|) ≈ 8° of
// the plane normal to H, and global Y is 30° from H: |sin ϑ| ≤ cos(60° − 8°) ≈ 0.62; the test above reports the
// margin). Aimed badly, the tumble reaches the singularity and the core stops with a SimulationError: here the joint
// Y axis is put where b1 will be at t* = 15 s, read off a first run.
TEST(NescCheckCase2, EulerVgcAimedIntoTheTumbleReportsTheSingularity) {
  LoadedModel lm = loadModelFile(configPath("nesc_case02_tumbling_brick.toml"));
  const int rot = lm.model.bodies[0].vbody;
  constexpr double kHitTime = 15.0;  // [s]
  Vector3d b1_at_hit;
  {
    SimulationSettings to_hit = lm.settings;
    to_hit.end_time = kHitTime;
    Simulator sim(lm.model, to_hit, lm.initial_state);
    sim.run(nullptr);
    b1_at_hit = sim.evaluateNow().kin.R[static_cast<std::size_t>(rot)].col(0);
  }
  Matrix3d mount;  // columns: the joint axes in the parent's (global) frame, Y_j = b1(t*)
  mount.col(1) = b1_at_hit;
  mount.col(2) = b1_at_hit.cross(Vector3d::UnitY()).normalized();
  mount.col(0) = mount.col(1).cross(mount.col(2));
  VirtualBody& vb = lm.model.vbodies[static_cast<std::size_t>(rot)];
  vb.mount = mount;
  // The same physical start (attitude I, body rate ω0) in the new chart, set through q and q̇ directly.
  // The parent is a cartesian VGC (R_p = I): R = mount · R_J(q) = I and ω0 = R H^Ω(q) q̇.
  const Vector3d w0 = lm.initial.bodies[0].body_rate;
  ASSERT_GT(w0.norm(), 0.0);
  VirtualBodyInitial& vi = lm.initial.vbodies[static_cast<std::size_t>(rot)];
  vi.given = true;
  vi.q = eulerVgcFromRotation(mount.transpose());
  const JointTerms jt = computeJointTerms(vb, vi.q, Vector3d::Zero());  // jt.RJ includes the mount
  ASSERT_LT((jt.RJ - Matrix3d::Identity()).norm(), 1e-12);
  vi.qd = (jt.RJ * jt.HO).partialPivLu().solve(w0);
  const State s0 = makeInitialState(lm.model, lm.initial);
  EXPECT_GT(std::abs(std::cos(s0.q[3 * rot + 2])), 0.1);  // a fine start
  Simulator sim(lm.model, lm.settings, s0);
  bool thrown = false;
  try {
    sim.run(nullptr);
  } catch (const SimulationError& e) {
    thrown = true;
    std::cout << "[ NESC case 2, euler VGC aimed into the tumble ] at t = " << sim.state().t << " s: " << e.what() << "\n";
    EXPECT_NE(std::string(e.what()).find("singularity"), std::string::npos) << e.what();
    // |cos ϑ| < 1e-3 is met within ~1e-3 / |ω| ≈ 2 ms of t*.
    EXPECT_NEAR(sim.state().t, kHitTime, 0.01);
  }
  EXPECT_TRUE(thrown) << "the brick was expected to reach the euler VGC singularity with joint Y = b1(15 s)";
}

// ---------------------------------------------------------------------------------------------------
// Regression tests for a bug found while building the NESC case (core/initial.cpp, makeInitialState): it once formed
// R = R_p · mount · jt.RJ for euler and cable VGCs although computeJointTerms already puts the mount into jt.RJ, so
// the mount was applied twice when the initial angular velocity (euler) or velocity (cable) was solved for.
std::string mountedEulerConfig(const std::string& mount_deg) {
  return "[simulation]\nend_time = 1.0\n[[virtual_body]]\nname = \"rot\"\ntype = \"euler\"\nmount_deg = " + mount_deg +
         "\n[[body]]\nname = \"b\"\nvirtual_body = \"rot\"\nmass = 1.0\ninertia = [1.0, 2.0, 2.5]\n"
         "position = [0.0, 0.0, 0.0]\nattitude_deg = [0.0, 0.0, 0.0]\nbody_rate_deg = [10.0, 0.0, 0.0]\n";
}

TEST(InitialStateUnderMount, MountedEulerVgcGetsTheGivenInitialBodyRate) {
  for (const std::string mount : {"[0.0, 0.0, 0.0]", "[0.0, 90.0, 0.0]"}) {
    const LoadedModel lm = loadModelString(mountedEulerConfig(mount));
    Data d(lm.model);
    evaluate(lm.model, d, lm.initial_state);
    const Vector3d body_rate = d.kin.R[0].transpose() * d.kin.w[0];
    EXPECT_LT((body_rate - Vector3d(10.0, 0.0, 0.0) * kDeg).norm(), 1e-12)
        << "mount_deg = " << mount << ": body rate " << (body_rate / kDeg).transpose() << " deg/s, asked (10, 0, 0)";
  }
}

TEST(InitialStateUnderMount, MountedCableVgcAcceptsAnInitialVelocity) {
  // A point mass at (0, 2, 0) on a cable from the origin, joint Z turned to global X, moving at 1 m/s along +Z:
  // perpendicular to the line, so reachable by (γ̇, ϑ̇).
  const std::string cfg =
      "[simulation]\nend_time = 1.0\n[[virtual_body]]\nname = \"c\"\ntype = \"cable\"\nmount_deg = [0.0, 90.0, 0.0]\n"
      "[[body]]\nname = \"b\"\nvirtual_body = \"c\"\nmass = 1.0\nposition = [0.0, 2.0, 0.0]\nvelocity = [0.0, 0.0, 1.0]\n";
  try {
    const LoadedModel lm = loadModelString(cfg);
    Data d(lm.model);
    evaluate(lm.model, d, lm.initial_state);
    EXPECT_LT((d.kin.v[0] - Vector3d(0.0, 0.0, 1.0)).norm(), 1e-12);
  } catch (const ConfigError& e) {
    ADD_FAILURE() << e.what();
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------------
// NASA NESC check case 4 (data: tests/data/validation/nesc): dropped sphere with drag, US76,
// inverse-square gravity over a round non-rotating Earth. NASA gives no tolerance; the reference is the
// spread of its tools (sims 02, 04, 05, 06 have this case). Pass: at every 1-s mark, our altitude and
// downward speed deviate from the tools' mean by no more than the tools' own largest deviation from it,
// plus 0.01 % of the value for our drag-area rounding (6 significant digits).
TEST(NescCheckCase4, DroppedSphereWithDragWithinTheToolsSpread) {
  const LoadedModel lm = loadModelFile(std::string(PPSIM_SOURCE_DIR) + "/configs/validation/nesc_case04_dropped_sphere.toml");
  Trajectory traj;
  Simulator sim(lm.model, lm.settings, lm.initial_state);
  sim.run(&traj);
  std::vector<Table> tools;
  for (const std::string k : {"02", "04", "05", "06"})
    tools.push_back(readCsv("nesc/Atmos_04_DroppedSphereRoundNonRotation/Atmos_04_sim_" + k + ".csv"));
  if (HasFatalFailure()) return;
  for (const Table& tb : tools)
    for (const char* c : {"time", "altitudeMsl_ft", "feVelocity_ft_s_Z"}) ASSERT_GE(tb.column(c), 0) << c;
  const int cy = traj.column("sphere.y"), cvy = traj.column("sphere.vy");
  double worst_alt = 0.0, worst_v = 0.0;
  for (int sec = 1; sec <= 30; ++sec) {
    const double t = sec;
    std::vector<double> alt, vdown;
    for (const Table& tb : tools) {
      std::size_t best = 0;  // the row nearest to t (sim 05 samples every ~0.01 s, the others every 0.1 s)
      for (std::size_t r = 0; r < tb.rows.size(); ++r)
        if (std::abs(tb.at(r, "time") - t) < std::abs(tb.at(best, "time") - t)) best = r;
      ASSERT_NEAR(tb.at(best, "time"), t, 1e-6);
      alt.push_back(tb.at(best, "altitudeMsl_ft") * kFt);
      vdown.push_back(tb.at(best, "feVelocity_ft_s_Z") * kFt);
    }
    const std::size_t row = static_cast<std::size_t>(std::lround(t / lm.settings.output_interval));
    ASSERT_NEAR(traj.at(row, 0), t, 1e-9);
    const double our_alt = traj.at(row, static_cast<std::size_t>(cy)), our_v = -traj.at(row, static_cast<std::size_t>(cvy));
    auto check = [&](const std::vector<double>& xs, double ours, double& worst, const char* what) {
      double mean = 0.0;
      for (double x : xs) mean += x / static_cast<double>(xs.size());
      double spread = 0.0;
      for (double x : xs) spread = std::max(spread, std::abs(x - mean));
      EXPECT_LE(std::abs(ours - mean), spread + 1e-4 * std::abs(mean))
          << what << " at t = " << t << ": ours " << ours << ", tools' mean " << mean << " ± " << spread;
      worst = std::max(worst, std::abs(ours - mean) / std::abs(mean));
    };
    check(alt, our_alt, worst_alt, "altitude [m]");
    check(vdown, our_v, worst_v, "downward speed [m/s]");
  }
  std::cout << "[ NESC case 4 ] largest relative deviation from the tools' mean: altitude " << worst_alt << ", speed " << worst_v
            << "\n";
  EXPECT_GT(worst_v, 0.0);
  // Sim 05's end state (README table: 16231.30691 ft, 867.1047769 ft/s at 30 s), which sims 04-06 share to
  // ~1e-6: tighter than the spread above, which sim 02's truncated μ widens.
  const std::size_t last = traj.rows() - 1;
  EXPECT_NEAR(traj.at(last, static_cast<std::size_t>(cy)) / (16231.30691 * kFt), 1.0, 1e-4);
  EXPECT_NEAR(-traj.at(last, static_cast<std::size_t>(cvy)) / (867.1047769 * kFt), 1.0, 1e-4);
}
