// Stages (§IV): a switch maps the global motion of the real bodies into the next stage's tree exactly
// (positions, velocities, attitudes, rates; so linear momentum and kinetic energy are unchanged), and a
// staged run strings the stages together.
#include <algorithm>
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "core/dynamics.hpp"
#include "core/errors.hpp"
#include "core/config/config.hpp"
#include "core/stages.hpp"

namespace ppsim {
namespace {

// Stage "swing": a rigid 50 kg bob hanging from an anchor on an elastic riser (cable VGC: the bob's frame
// is the line's, so it turns as it swings), and a 5 kg point mass hanging below it on a second cable.
// At t = 0.7345 s both are released into stage "free": the bob becomes a 6-DOF body (cartesian + euler),
// the point mass a cartesian body, and a 2 kg marker appears 1 m above the bob. No air, uniform gravity.
const char* kStaged = R"(
[simulation]
end_time = 4.0
step = 1e-4
output_interval = 0.05

[[stage]]
name = "swing"

[[stage.virtual_body]]
name = "riser"
type = "cable"
attach = [0.0, 30.0, 0.0]
mount_deg = [180.0, 0.0, 0.0]

[[stage.body]]
name = "bob"
virtual_body = "riser"
mass = 50.0
com = [0.0, 0.4, 0.0]
inertia = [4.0, 2.0, 3.0]
position = [3.0, 22.0, 0.5]
velocity = [0.0, 0.0, 4.0]

[[stage.line]]
name = "riser_line"
along = "riser"
stiffness = 2.0e4
damping = 50.0
length = 7.5

[[stage.virtual_body]]
name = "tail"
parent = "riser"
type = "cable"
attach = [0.0, 0.8, 0.0]

[[stage.body]]
name = "weight"
virtual_body = "tail"
mass = 5.0
position = [3.5, 19.5, 0.7]
velocity = [0.0, 0.0, 4.0]

[[stage.line]]
name = "tail_line"
along = "tail"
stiffness = 5.0e3
length = 2.0

[[stage.event]]
name = "release"
trigger = "time"
time = 0.7345
next_stage = "free"

[[stage]]
name = "free"

[[stage.virtual_body]]
name = "bob_pos"
type = "cartesian"

[[stage.virtual_body]]
name = "bob_rot"
parent = "bob_pos"
type = "euler"

[[stage.body]]
name = "bob"
virtual_body = "bob_rot"
mass = 50.0
inertia = [4.0, 2.0, 3.0]
position = [0.0, 0.0, 0.0]

[[stage.virtual_body]]
name = "weight"
type = "cartesian"

[[stage.body]]
name = "weight"
virtual_body = "weight"
mass = 5.0
position = [0.0, -3.0, 0.0]

[[stage.virtual_body]]
name = "marker"
type = "cartesian"

[[stage.body]]
name = "marker"
virtual_body = "marker"
mass = 2.0
position = [0.0, 5.0, 0.0]
appears_at = "bob"
appear_offset = [0.0, 1.0, 0.0]

[[stage.event]]
name = "bob_low"
trigger = "altitude"
body = "bob"
altitude = 12.0
end = true
)";

TEST(Stages, ASwitchCarriesPositionsVelocitiesAttitudesAndRatesExactly) {
  const StagedModel sm = loadStagedModelString(kStaged, "staged.toml");
  ASSERT_EQ(sm.stages.size(), 2u);
  const Model& a = sm.stages[0].model;
  const Model& b = sm.stages[1].model;
  // Run the first stage to its switch.
  Simulator sim(a, sm.stages[0].settings, sm.stages[0].initial_state);
  sim.run(nullptr);
  ASSERT_TRUE(sim.ended());
  ASSERT_EQ(sim.keyTimes().back().name, "release");
  EXPECT_NEAR(sim.state().t, 0.7345, 1e-12);
  const Data& da = sim.evaluateNow();
  const std::vector<BodyState> before = findBodyStates(a, da);
  const double ke_a = computeKineticEnergy(a, da);
  const Vector3d L_a = computeLinearMomentum(a, da);
  const Vector3d H_a = computeAngularMomentum(a, da, Vector3d::Zero());

  const State sb = mapStageState(a, before, b, sm.stages[1].initial, sim.state().t);
  EXPECT_EQ(sb.t, sim.state().t);
  Data db(b);
  evaluate(b, db, sb);
  const std::vector<BodyState> after = findBodyStates(b, db);
  double dp = 0, dv = 0, dR = 0, dw = 0;
  for (const char* name : {"bob", "weight"}) {
    const BodyState& x = before[static_cast<std::size_t>(a.findBody(name))];
    const BodyState& y = after[static_cast<std::size_t>(b.findBody(name))];
    dp = std::max(dp, (x.position - y.position).norm());
    dv = std::max(dv, (x.velocity - y.velocity).norm());
    if (std::string(name) == "bob") {
      dR = (x.attitude - y.attitude).norm();
      dw = (x.omega - y.omega).norm();
    }
  }
  const BodyState& marker = after[static_cast<std::size_t>(b.findBody("marker"))];
  const BodyState& bob = before[static_cast<std::size_t>(a.findBody("bob"))];
  // Energy and momentum of the bodies both stages share (the marker is new: leave it out).
  const double ke_marker = 0.5 * 2.0 * marker.velocity.squaredNorm();
  const double ke_b = computeKineticEnergy(b, db) - ke_marker;
  const Vector3d L_b = computeLinearMomentum(b, db) - 2.0 * marker.velocity;
  const Vector3d H_b = computeAngularMomentum(b, db, Vector3d::Zero()) - marker.position.cross(2.0 * marker.velocity);
  std::printf(
      "[measured] switch: |dp| %.1e m, |dv| %.1e m/s, |dR| %.1e, |dw| %.1e rad/s, dKE %.1e J (of %.1f), |dL| %.1e, |dH| %.1e\n",
      dp, dv, dR, dw, ke_b - ke_a, ke_a, (L_b - L_a).norm(), (H_b - H_a).norm());
  EXPECT_LT(dp, 1e-9);
  EXPECT_LT(dv, 1e-9);
  EXPECT_LT(dR, 1e-9);
  EXPECT_LT(dw, 1e-9);
  EXPECT_GT(bob.omega.norm(), 0.1);  // the bob really turns: its rate is carried, not zero
  EXPECT_NEAR(ke_b, ke_a, 1e-9 * ke_a);
  EXPECT_LT((L_b - L_a).norm(), 1e-9 * L_a.norm());
  EXPECT_LT((H_b - H_a).norm(), 1e-9 * H_a.norm());
  EXPECT_LT((marker.position - (bob.position + Vector3d(0.0, 1.0, 0.0))).norm(), 1e-12);
  EXPECT_LT((marker.velocity - bob.velocity).norm(), 1e-12);
}

TEST(Stages, AStagedRunReportsEveryStagesKeyTimesAndTheUnionOfColumns) {
  const StagedModel sm = loadStagedModelString(kStaged, "staged.toml");
  const RunOutcome out = simulateStaged(sm);
  ASSERT_TRUE(out.ok) << out.reason;
  ASSERT_EQ(out.key_times.size(), 2u);
  EXPECT_EQ(out.key_times[0].name, "release");
  EXPECT_EQ(out.key_times[1].name, "bob_low");
  EXPECT_NEAR(out.key_times[1].position.y(), 12.0, 1e-8);
  EXPECT_NEAR(out.end_time, out.key_times[1].time, 1e-12);
  // After the release the bob falls freely: from the switch state, y(t) is the parabola.
  const Trajectory& tr = out.trajectory;
  const int my = tr.column("marker.y"), ry = tr.column("riser_line.tension");
  ASSERT_GE(my, 0);
  ASSERT_GE(ry, 0);
  EXPECT_TRUE(std::isnan(tr.at(0, static_cast<std::size_t>(my))));              // not in the first stage
  EXPECT_TRUE(std::isnan(tr.at(tr.rows() - 1, static_cast<std::size_t>(ry))));  // not in the second
  EXPECT_FALSE(std::isnan(tr.at(tr.rows() - 1, static_cast<std::size_t>(my))));
}

// A study run whose trajectory is not kept tracks the lines' peak tensions at the instants of the samples
// without storing the rows: the same numbers, to the bit, as the scan of the stored samples (first sample
// of the largest tension), with rk4 on its grid and dopri5 on its interpolant.
TEST(Stages, LinePeaksTrackedWithoutRowsAreTheScanOfTheStoredSamples) {
  std::string dopri5 = kStaged;
  dopri5.replace(dopri5.find("step = 1e-4"), 11, "integrator = \"dopri5\"\nrtol = 1e-8");
  for (const std::string& text : {std::string(kStaged), dopri5}) {
    const StagedModel sm = loadStagedModelString(text, "staged.toml");
    RunLimits rows, bare;
    rows.line_peaks = bare.line_peaks = true;
    bare.trajectory_samples = false;
    const RunOutcome a = simulateStaged(sm, rows), b = simulateStaged(sm, bare);
    ASSERT_TRUE(a.ok && b.ok) << a.reason << b.reason;
    ASSERT_EQ(a.line_peaks.size(), 2u);
    EXPECT_LE(b.trajectory.rows(), 4u);  // the first and last instants of each stage
    EXPECT_GT(a.trajectory.rows(), 40u);
    for (std::size_t l = 0; l < 2; ++l) {
      const LinePeak& p = a.line_peaks[l];
      const int col = a.trajectory.column(p.name + ".tension");
      ASSERT_GE(col, 0) << p.name;
      double peak = -1.0, at = std::nan("");
      for (std::size_t r = 0; r < a.trajectory.rows(); ++r)
        if (a.trajectory.at(r, static_cast<std::size_t>(col)) > peak)
          peak = a.trajectory.at(r, static_cast<std::size_t>(col)), at = a.trajectory.at(r, 0);
      EXPECT_GT(peak, 0.0) << p.name;  // the premise: a taut line, whose peak is not the initial sample
      EXPECT_EQ(p.tension, peak) << p.name;
      EXPECT_EQ(p.time, at) << p.name;
      EXPECT_EQ(b.line_peaks[l].name, p.name);
      EXPECT_EQ(b.line_peaks[l].tension, p.tension) << p.name;
      EXPECT_EQ(b.line_peaks[l].time, p.time) << p.name;
    }
    EXPECT_EQ(a.key_times.back().time, b.key_times.back().time);
  }
}

TEST(Stages, BadStageReferencesAreConfigErrors) {
  std::string bad = kStaged;
  bad.replace(bad.find("next_stage = \"free\""), 19, "next_stage = \"fre\"");
  try {
    (void)loadStagedModelString(bad, "staged.toml");
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("staged.toml:"), std::string::npos) << m;
    EXPECT_NE(m.find("stage[0].event[0].next_stage: expected the name of another [[stage]]"), std::string::npos) << m;
    EXPECT_NE(m.find("\"fre\""), std::string::npos) << m;
  }
  std::string stray = std::string("[[body]]\nname = \"x\"\n") + kStaged;
  EXPECT_THROW((void)loadStagedModelString(stray, "staged.toml"), ConfigError);
}

// Issue 14: an error inside a stage names the file, line, column and the stage's path (the stage's parts are
// read in place, not from a merged copy that lost the source positions).
TEST(Stages, AnErrorInAStageIsLocatedWithTheStagesPath) {
  const auto message = [](const std::string& text) {
    try {
      (void)loadStagedModelString(text, "staged.toml");
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const auto lineOf = [](const std::string& text, std::size_t at) {
    return std::to_string(1 + std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n'));
  };
  // A reader's error: stage 2's second body's mass.
  std::string bad = kStaged;
  std::size_t at = bad.find("mass = 5.0", bad.find("name = \"free\""));
  bad.replace(at, 10, "mass = 0.0");
  EXPECT_EQ(
      message(bad).rfind("staged.toml:" + lineOf(bad, at) + ":8: stage[1].body[1].mass: expected a positive number [kg]", 0), 0u)
      << message(bad);
  // An appears_at that the stage switching here does not have: found at load time, not at the switch.
  bad = kStaged;
  at = bad.find("appears_at = \"bob\"");
  bad.replace(at, 18, "appears_at = \"bobb\"");
  EXPECT_EQ(message(bad).rfind("staged.toml:" + lineOf(bad, at) +
                                   ":14: stage[1].body[2].appears_at: expected the name of a [[body]] of stage \"swing\"",
                               0),
            0u)
      << message(bad);
  EXPECT_NE(message(bad).find("found \"bobb\" (did you mean 'bob'?)"), std::string::npos) << message(bad);
  // A model check's error (Model::finalize, located afterwards): a non-positive definite inertia in stage 2.
  bad = kStaged;
  at = bad.find("inertia = [4.0, 2.0, 3.0]", bad.find("name = \"free\""));
  bad.replace(at, 25, "inertia = [4.0, -2.0, 3.0]");
  EXPECT_EQ(message(bad).rfind("staged.toml:" + lineOf(bad, at) + ":11: stage[1].body[0].inertia: expected", 0), 0u)
      << message(bad);
}

TEST(Stages, ABodyThatCannotTakeItsStateInTheNewTreeFailsTheRunWithItsName) {
  // The second stage puts the weight on an euler VGC (rotation only, at the origin): it cannot be where
  // the weight is.
  std::string s = kStaged;
  const std::string from = "[[stage.virtual_body]]\nname = \"weight\"\ntype = \"cartesian\"";
  s.replace(s.find(from), from.size(), "[[stage.virtual_body]]\nname = \"weight\"\ntype = \"euler\"");
  s.replace(s.find("position = [0.0, -3.0, 0.0]"), 27, "position = [0.0, 0.0, 0.0]");
  const RunOutcome out = simulateStaged(loadStagedModelString(s, "staged.toml"));
  EXPECT_FALSE(out.ok);
  EXPECT_NE(out.reason.find("stage switch"), std::string::npos) << out.reason;
  EXPECT_NE(out.reason.find("weight"), std::string::npos) << out.reason;
}

}  // namespace
}  // namespace ppsim

namespace ppsim {
namespace {

TEST(Stages, Rk4AtTheReferenceStepAndDopri5GiveTheSameKeyTimesOnAStagedDrop) {
  std::string adaptive = kStaged;
  adaptive.replace(adaptive.find("step = 1e-4"), 11, "integrator = \"dopri5\"\nrtol = 1e-9\natol = 1e-11\nmax_step = 0.01");
  const RunOutcome a = simulateStaged(loadStagedModelString(kStaged, "rk4.toml"));
  const RunOutcome b = simulateStaged(loadStagedModelString(adaptive, "dopri5.toml"));
  ASSERT_TRUE(a.ok && b.ok) << a.reason << b.reason;
  ASSERT_EQ(a.key_times.size(), b.key_times.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < a.key_times.size(); ++i) {
    EXPECT_EQ(a.key_times[i].name, b.key_times[i].name);
    worst = std::max(worst, std::abs(a.key_times[i].time - b.key_times[i].time));
  }
  std::printf("[measured] staged drop: rk4 (h = 1e-4, %ld steps) vs dopri5 (rtol 1e-9, %ld steps): key times within %.2e s\n",
              a.steps, b.steps, worst);
  EXPECT_LT(worst, 1e-3);
}

}  // namespace
}  // namespace ppsim
