// Failure modes of a canopy (parachute.failure, core/parachute.hpp) and of an event (event.enabled), against
// closed forms written here:
//   (a) no_inflation: a payload whose only canopy deploys but never fills falls at its own terminal speed,
//       v_t = sqrt(2 m g / (ρ C_D S_payload)) with the body's own drag area; the canopy's
//       inflation_complete never fires and its reef stage never disreefs;
//   (b) skip_reef: on a canopy held at a fixed airspeed V the drag during the opening is
//       q (A0 + (A_full − A0) τ^j), τ = (t − t0)/t_f with the full stage's t_f, so the opening load is q A_full,
//       above the reefed canopy's q A_reef; its disreef does nothing afterwards;
//   (c) partial: the canopy settles at f A_full (a reef stage above that is capped);
//   (d) the config keys and their located errors; an event with enabled = false never fires.
#include <cmath>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/config/config.hpp"
#include "core/data.hpp"
#include "core/dynamics.hpp"
#include "core/errors.hpp"
#include "core/forces.hpp"
#include "core/kinematics.hpp"
#include "core/parachute.hpp"
#include "core/run.hpp"
#include "core/simulator.hpp"
#include "tests/support/builders.hpp"

using namespace ppsim;
using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

namespace {

constexpr double kG = 9.80665;

// A model of one body "payload" of `mass` [kg] at `height` [m] on a cartesian root, its [simulation] keys and
// environment in `head`, more of the body's keys in `body_extra`.
std::string payloadModel(const std::string& head, double mass, double height, const std::string& body_extra) {
  return "[simulation]\n" + head +
         "\n[[virtual_body]]\nname = \"payload\"\ntype = \"cartesian\"\n[[body]]\nname = \"payload\"\n" +
         "virtual_body = \"payload\"\nmass = " + std::to_string(mass) + "\nposition = [0.0, " + std::to_string(height) +
         ", 0.0]\n" + body_extra + "\n";
}

// A single-canopy drop: a 100 kg payload with its own drag (0.5 m²) that is the canopy's body, in air of
// constant density; the canopy starts to inflate at 1 s (reefed to 10 m² for 3 s, then full 40 m²); `extra`
// is added to the parachute table.
std::string dropConfig(const std::string& extra) {
  return payloadModel("end_time = 90.0\nstep = 2e-3\n[environment]\natmosphere = \"constant\"\ndensity = 1.0", 100.0, 1.0e5,
                      "drag_area = 0.5") +
         R"(
[[event]]
name = "full"
trigger = "inflation_complete"
parachute = "main"
[[parachute]]
name = "main"
body = "payload"
nominal_diameter = 8.0
drag_area = 40.0
inflation_start = 1.0
fill_time = 0.5
)" + extra +
         R"(
[[parachute.reef]]
drag_area = 10.0
disreef_time = 3.0
)";
}

bool firedKeyTime(const RunOutcome& out, const std::string& name) {
  for (const KeyTime& k : out.key_times)
    if (k.name == name) return true;
  return false;
}

TEST(NoInflation, ThePayloadFallsAtItsOwnTerminalSpeed) {
  // After 90 s (14 time constants v_t/g of the 1-D law m v̇ = m g − ½ ρ C_D S v²) the speed is v_t to 1e-9.
  const LoadedModel lm = loadModelString(dropConfig("failure = \"no_inflation\""));
  const RunOutcome out = simulate(lm);
  ASSERT_TRUE(out.ok) << out.reason;
  const double vt = std::sqrt(2.0 * 100.0 * kG / (1.0 * 0.5));
  const std::size_t last = out.trajectory.rows() - 1;
  const double vy = out.trajectory.at(last, static_cast<std::size_t>(out.trajectory.column("payload.vy")));
  RecordProperty("terminal_speed_relative_error", std::to_string(std::abs(-vy / vt - 1.0)));
  EXPECT_NEAR(-vy, vt, 1e-6 * vt);
  EXPECT_FALSE(firedKeyTime(out, "full")) << "a canopy that never fills has no inflation_complete";
  // Without the failure it settles at the v_t of both drag areas, 0.5 + 40 m², far slower.
  const RunOutcome ok = simulate(loadModelString(dropConfig("")));
  ASSERT_TRUE(ok.ok) << ok.reason;
  EXPECT_TRUE(firedKeyTime(ok, "full"));
  const double vy_ok = ok.trajectory.at(ok.trajectory.rows() - 1, static_cast<std::size_t>(ok.trajectory.column("payload.vy")));
  EXPECT_NEAR(-vy_ok, std::sqrt(2.0 * 100.0 * kG / 40.5), 1e-6 * vt);
}

TEST(NoInflation, TheCanopyLeavesItsBagAtItsDeployedDragAreaAndNeverDisreefs) {
  // start_drag_area = 2 m²: the deployed bag's drag area, kept for the rest of the run.
  const LoadedModel lm = loadModelString(dropConfig("failure = \"no_inflation\"\nstart_drag_area = 2.0"));
  const Model& m = lm.model;
  State s = lm.initial_state;
  Data d(m);
  s.t = 1.0;
  computeKinematics_BaseToTip(m, d, s);
  ASSERT_TRUE(startInflation(m, d, s, 0));
  for (double t : {1.0, 1.3, 4.5, 50.0}) {
    s.t = t;
    EXPECT_EQ(findDragArea(m, s, 0), 2.0) << t;
    EXPECT_EQ(findCanopyPhase(m, s, 0), CanopyPhase::Inflating) << t;
  }
  EXPECT_TRUE(std::isinf(findScheduledTransitionTime(m, s, 0)));
  EXPECT_TRUE(std::isnan(findInflationCompleteTime(m, s, 0)));
  EXPECT_FALSE(disreef(m, d, s, 0));
}

// A drag-only canopy held at the airspeed V (velocity set, forces evaluated at each instant): no gravity,
// no apparent mass, so the force on it is the drag q A(t) along the flow.
struct FixedSpeedCanopy {
  Model m;
  static constexpr double kV = 40.0, kRho = 1.1, kTf = 0.8, kTfReef = 0.3, kJ = 2.0;
  static constexpr double kFull = 60.0, kReef = 12.0, kStart = 0.5;
};

FixedSpeedCanopy makeFixedSpeedCanopy(ParachuteFailure failure) {
  FixedSpeedCanopy fc;
  Model& m = fc.m;
  const int vb = test::addVirtualBody(m, "canopy", -1, VgcType::Cartesian);
  const int b = test::addBody(m, "canopy", vb, 5.0, Vector3d::Zero(), Matrix3d::Zero());
  m.atmosphere.kind = Atmosphere::Kind::Constant;
  m.atmosphere.constant.density = FixedSpeedCanopy::kRho;
  m.gravity = Vector3d::Zero();
  m.gravity_model.uniform = Vector3d::Zero();
  Parachute p;
  p.name = "main";
  p.body = b;
  p.nominal_diameter = 10.0;
  p.projected_diameter = 7.0;
  p.reference_area = 78.5;
  p.drag_area = FixedSpeedCanopy::kFull;
  p.start_drag_area = FixedSpeedCanopy::kStart;
  p.fill_time = FixedSpeedCanopy::kTf;
  p.fill_exponent = FixedSpeedCanopy::kJ;
  p.reef = {ReefStage{FixedSpeedCanopy::kReef, 2.0, FixedSpeedCanopy::kTfReef, 0.0}};
  p.failure = failure;
  m.parachutes.push_back(p);
  m.finalize();
  return fc;
}

// The largest drag over [0, t_end] sampled every 1 ms, and the worst difference from `law(t)` [N].
struct Opening {
  double peak = 0.0, worst = 0.0;
};
Opening openAtFixedSpeed(const Model& m, double t_end, const std::function<double(double)>& law) {
  Data d(m);
  State s(m);
  s.q.head<3>() = Vector3d(0.0, 1000.0, 0.0);
  s.qd.head<3>() = Vector3d(0.0, -FixedSpeedCanopy::kV, 0.0);
  computeKinematics_BaseToTip(m, d, s);
  EXPECT_TRUE(startInflation(m, d, s, 0));
  Opening o;
  for (int k = 0; k <= static_cast<int>(std::lround(t_end * 1000.0)); ++k) {
    s.t = 1e-3 * k;
    computeKinematics_BaseToTip(m, d, s);
    updateBodyProperties(m, d, s);
    computeForces(m, d, s);
    const double f = d.forces.wrench[0].tail<3>().norm();
    o.peak = std::max(o.peak, f);
    o.worst = std::max(o.worst, std::abs(f - law(s.t)));
  }
  return o;
}

TEST(SkipReef, TheOpeningLoadIsTheFullStagesClosedFormAboveTheReefedOne) {
  using F = FixedSpeedCanopy;
  const double q = 0.5 * F::kRho * F::kV * F::kV;
  const auto fill = [](double a0, double a1, double tf) {
    return [=](double t) { return 0.5 * F::kRho * F::kV * F::kV * (a0 + (a1 - a0) * std::pow(std::min(t / tf, 1.0), F::kJ)); };
  };
  // Reefed: the first segment fills to the reef stage in its own t_f (the disreef at 2 s is not reached).
  const FixedSpeedCanopy reefed = makeFixedSpeedCanopy(ParachuteFailure::None);
  const Opening r = openAtFixedSpeed(reefed.m, 1.5, fill(F::kStart, F::kReef, F::kTfReef));
  // Skipped stage: straight to full with the full stage's t_f.
  const FixedSpeedCanopy skipped = makeFixedSpeedCanopy(ParachuteFailure::SkipReef);
  const Opening k = openAtFixedSpeed(skipped.m, 1.5, fill(F::kStart, F::kFull, F::kTf));
  EXPECT_LT(r.worst, 1e-9 * q * F::kFull);
  EXPECT_LT(k.worst, 1e-9 * q * F::kFull);
  EXPECT_NEAR(r.peak, q * F::kReef, 1e-12 * q * F::kFull);
  EXPECT_NEAR(k.peak, q * F::kFull, 1e-12 * q * F::kFull);
  EXPECT_GT(k.peak, 4.0 * r.peak);  // A_full / A_reef = 5
  // Nothing is left to disreef: the stage's timer and a disreef event do nothing.
  Data d(skipped.m);
  State s(skipped.m);
  s.qd.head<3>() = Vector3d(0.0, -F::kV, 0.0);
  computeKinematics_BaseToTip(skipped.m, d, s);
  ASSERT_TRUE(startInflation(skipped.m, d, s, 0));
  EXPECT_TRUE(std::isinf(findScheduledTransitionTime(skipped.m, s, 0)));
  s.t = 2.5;
  EXPECT_FALSE(disreef(skipped.m, d, s, 0));
  EXPECT_EQ(findCanopyPhase(skipped.m, s, 0), CanopyPhase::Inflated);
  EXPECT_DOUBLE_EQ(findInflationCompleteTime(skipped.m, s, 0), F::kTf);
}

TEST(Partial, TheCanopySettlesAtTheFractionOfItsDragAreaAndCapsAReefStageAboveIt) {
  using F = FixedSpeedCanopy;
  for (double f : {0.5, 0.1}) {  // 0.1: 6 m², below the 12 m² reef stage, which is capped too
    FixedSpeedCanopy fc = makeFixedSpeedCanopy(ParachuteFailure::Partial);
    fc.m.parachutes[0].partial_fraction = f;
    const Model& m = fc.m;
    Data d(m);
    State s(m);
    s.qd.head<3>() = Vector3d(0.0, -F::kV, 0.0);
    computeKinematics_BaseToTip(m, d, s);
    ASSERT_TRUE(startInflation(m, d, s, 0));
    s.t = 1.0;  // reefed
    EXPECT_DOUBLE_EQ(findDragArea(m, s, 0), std::min(F::kReef, f * F::kFull)) << f;
    s.t = 2.0;
    computeKinematics_BaseToTip(m, d, s);
    ASSERT_TRUE(applyScheduledTransition(m, d, s, 0));
    s.t = 5.0;  // full
    EXPECT_DOUBLE_EQ(findDragArea(m, s, 0), f * F::kFull) << f;
    EXPECT_EQ(findCanopyPhase(m, s, 0), CanopyPhase::Inflated);
  }
}

TEST(FailureConfig, ReadsTheModesAndLocatesBadValues) {
  EXPECT_EQ(loadModelString(dropConfig("")).model.parachutes[0].failure, ParachuteFailure::None);
  const LoadedModel lm = loadModelString(dropConfig("failure = \"partial\"\npartial_fraction = 0.4"));
  EXPECT_EQ(lm.model.parachutes[0].failure, ParachuteFailure::Partial);
  EXPECT_EQ(lm.model.parachutes[0].partial_fraction, 0.4);
  EXPECT_EQ(loadModelString(dropConfig("failure = \"skip_reef\"")).model.parachutes[0].failure, ParachuteFailure::SkipReef);
  const auto bad = [](const std::string& extra) { return [extra] { (void)loadModelString(dropConfig(extra), "drop.toml"); }; };
  EXPECT_THAT(bad("failure = \"partial\"\npartial_fraction = 1.5"),
              ThrowsMessage<ConfigError>(AllOf(HasSubstr("drop.toml:"), HasSubstr("parachute[0].partial_fraction"),
                                               HasSubstr("(0, 1]"), HasSubstr("1.5"))));
  EXPECT_THAT(bad("failure = \"partial\"\npartial_fraction = 0.0"),
              ThrowsMessage<ConfigError>(AllOf(HasSubstr("parachute[0].partial_fraction"), HasSubstr("positive"))));
  EXPECT_THAT(bad("failure = \"partial\""),
              ThrowsMessage<ConfigError>(AllOf(HasSubstr("parachute[0].partial_fraction"), HasSubstr("missing"))));
  EXPECT_THAT(bad("failure = \"torn\""),
              ThrowsMessage<ConfigError>(AllOf(HasSubstr("parachute[0].failure"), HasSubstr("no_inflation"))));
  // skip_reef needs a reef stage: the same canopy without one.
  std::string no_reef = dropConfig("failure = \"skip_reef\"");
  no_reef = no_reef.substr(0, no_reef.find("[[parachute.reef]]"));
  EXPECT_THAT([&] { (void)loadModelString(no_reef, "drop.toml"); },
              ThrowsMessage<ConfigError>(AllOf(HasSubstr("parachute[0].failure"), HasSubstr("reef stage"))));
}

// A payload on a line from the ground anchor is released at 1 s (event `release` cuts it); `landed`
// follows it by 0.5 s.
std::string releaseConfig(const std::string& release_extra) {
  return payloadModel("end_time = 3.0\nstep = 1e-3", 10.0, 100.0, "") + R"(
[[line]]
name = "hold"
from = { ground = [0.0, 110.0, 0.0] }
to = { body = "payload" }
stiffness = 1e4
damping = 100.0
length = 9.99
[[event]]
name = "release"
trigger = "time"
time = 1.0
cut = ["hold"]
)" + release_extra +
         R"(
[[event]]
name = "after_release"
trigger = "after"
after = "release"
delay = 0.5
)";
}

TEST(EventEnabled, ADisabledEventNeverFiresNorDoesWhatFollowsIt) {
  const RunOutcome on = simulate(loadModelString(releaseConfig("")));
  ASSERT_TRUE(on.ok) << on.reason;
  EXPECT_TRUE(firedKeyTime(on, "release"));
  EXPECT_TRUE(firedKeyTime(on, "after_release"));
  const LoadedModel lm = loadModelString(releaseConfig("enabled = false"));
  EXPECT_FALSE(lm.model.events[0].enabled);
  const RunOutcome off = simulate(lm);
  ASSERT_TRUE(off.ok) << off.reason;
  EXPECT_FALSE(firedKeyTime(off, "release"));
  EXPECT_FALSE(firedKeyTime(off, "after_release"));
  // Still held at the line's length below the anchor 3 s on (released at 1 s, it would fall 19.6 m by then).
  const Trajectory& tr = off.trajectory;
  EXPECT_GT(tr.at(tr.rows() - 1, static_cast<std::size_t>(tr.column("payload.y"))), 99.0);
  EXPECT_THAT([] { (void)loadModelString(releaseConfig("enabled = 1"), "rel.toml"); },
              ThrowsMessage<ConfigError>(AllOf(HasSubstr("rel.toml:"), HasSubstr("event[0].enabled"))));
}

}  // namespace
