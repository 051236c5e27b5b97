// Events (§IV): trigger instants located inside the step, against closed forms; actions (cut, end);
// the key times a run reports. Models come from config strings, so the [[event]] loader is exercised too.
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "core/config/config.hpp"
#include "core/parachute.hpp"
#include "core/run.hpp"
#include "core/simulator.hpp"

namespace ppsim {
namespace {

constexpr double kG = 9.80665;

// A point mass dropped from rest at 100 m in vacuum (no drag).
std::string freeFall(const std::string& integrator, double step, const std::string& events) {
  return R"(
[simulation]
end_time = 10.0
step = )" +
         std::to_string(step) + R"(
output_interval = 0.01
integrator = ")" +
         integrator + "\"\n" + (integrator == "dopri5" ? "rtol = 1e-10\natol = 1e-12\nmax_step = 0.05\n" : "") + R"(

[[virtual_body]]
name = "mass"
type = "cartesian"

[[body]]
name = "mass"
virtual_body = "mass"
mass = 2.0
position = [0.0, 100.0, 0.0]
)" + events;
}

const char* kFallEvents = R"(
[[event]]
name = "half_way"
trigger = "altitude"
body = "mass"
altitude = 50.0

[[event]]
name = "a_bit_later"
trigger = "after"
after = "half_way"
delay = 0.1234

[[event]]
name = "clock"
trigger = "time"
time = 1.23456

[[event]]
name = "landing"
trigger = "ground_contact"
body = "mass"
height = 0.5
end = true
)";

const KeyTime* find(const std::vector<KeyTime>& kts, const std::string& name) {
  for (const auto& k : kts)
    if (k.name == name) return &k;
  return nullptr;
}

class FreeFallEvents : public ::testing::TestWithParam<std::string> {};

TEST_P(FreeFallEvents, FireAtTheClosedFormInstantsAndLandingEndsTheRun) {
  const LoadedModel lm = loadModelString(freeFall(GetParam(), 1e-2, kFallEvents));
  const RunOutcome out = simulate(lm);
  ASSERT_TRUE(out.ok) << out.reason;
  ASSERT_EQ(out.key_times.size(), 4u);
  const double t_half = std::sqrt(2.0 * 50.0 / kG), t_land = std::sqrt(2.0 * 99.5 / kG);
  // y(t) is a parabola: rk4 integrates it exactly and its Hermite interpolant is exact too, so the error
  // is the root finder's.
  EXPECT_NEAR(find(out.key_times, "half_way")->time, t_half, 1e-10);
  EXPECT_NEAR(find(out.key_times, "a_bit_later")->time, t_half + 0.1234, 1e-10);
  EXPECT_NEAR(find(out.key_times, "clock")->time, 1.23456, 1e-14);
  const KeyTime& land = *find(out.key_times, "landing");
  EXPECT_NEAR(land.time, t_land, 1e-10);
  EXPECT_NEAR(land.position.y(), 0.5, 1e-9);
  EXPECT_NEAR(land.velocity.y(), -kG * t_land, 1e-8);
  // Firing order is time order; the run ends at the landing and its last row is the landing.
  for (std::size_t i = 1; i < out.key_times.size(); ++i) EXPECT_LE(out.key_times[i - 1].time, out.key_times[i].time);
  EXPECT_NEAR(out.end_time, t_land, 1e-10);
  const Trajectory& tr = out.trajectory;
  ASSERT_GT(tr.rows(), 2u);
  EXPECT_NEAR(tr.at(tr.rows() - 1, 0), t_land, 1e-10);
  EXPECT_NEAR(tr.at(tr.rows() - 1, static_cast<std::size_t>(tr.column("mass.y"))), 0.5, 1e-9);
  std::printf("[measured] %s: |t_half error| = %.2e s, |t_land error| = %.2e s, |v_impact error| = %.2e m/s\n",
              GetParam().c_str(), std::abs(find(out.key_times, "half_way")->time - t_half), std::abs(land.time - t_land),
              std::abs(land.velocity.y() + kG * t_land));
}

INSTANTIATE_TEST_SUITE_P(Integrators, FreeFallEvents, ::testing::Values("rk4", "dopri5"));

TEST(Events, ATriggerMetAtTheStartFiresAtTheStart) {
  const LoadedModel lm = loadModelString(freeFall("rk4", 1e-3, R"(
[[event]]
name = "below_200"
trigger = "altitude"
body = "mass"
altitude = 200.0

[[event]]
name = "stop"
trigger = "after"
after = "below_200"
end = true
)"));
  const RunOutcome out = simulate(lm);
  ASSERT_EQ(out.key_times.size(), 2u);
  EXPECT_EQ(out.key_times[0].time, 0.0);
  EXPECT_EQ(out.key_times[1].name, "stop");
  EXPECT_EQ(out.end_time, 0.0);  // "after" with no delay fires at the same instant, and ends the run
}

// A 10 kg mass in zero gravity moving at 10 m/s away from a ground anchor on a slack tension-only line
// (5 m, k = 1e4 N/m). It reaches the end at t = 0.5 s, then the line stretches as x = L + (v/ω) sin ωτ:
// the tension k(v/ω) sin ωτ peaks at v√(km); once it is slack again the mass flies back at v.
std::string snatch(const std::string& integrator, double step, const std::string& events) {
  return R"(
[simulation]
end_time = 0.8
step = )" +
         std::to_string(step) + R"(
integrator = ")" +
         integrator + "\"\n" + (integrator == "dopri5" ? "rtol = 1e-11\natol = 1e-13\nmax_step = 0.01\n" : "") + R"(

[environment]
gravity = [0.0, 0.0, 0.0]

[[virtual_body]]
name = "mass"
type = "cartesian"

[[body]]
name = "mass"
virtual_body = "mass"
mass = 10.0
position = [0.0, 0.0, 0.0]
velocity = [10.0, 0.0, 0.0]

[[line]]
name = "tether"
from = { ground = [0.0, 0.0, 0.0] }
to = { body = "mass" }
stiffness = 1.0e4
length = 5.0
)" + events;
}

constexpr double kV = 10.0, kM = 10.0, kK = 1.0e4, kL = 5.0;
const double kOmega = std::sqrt(kK / kM);

const char* kSnatchEvents = R"(
[[event]]
name = "stretch"
trigger = "line_stretch"
line = "tether"

[[event]]
name = "near_peak"
trigger = "line_force"
line = "tether"
force = 3130.0

[[event]]
name = "slowed"
trigger = "speed"
body = "mass"
speed = 5.0
direction = "below"
)";

struct SnatchCase {
  std::string integrator;
  double step;
};
class SnatchEvents : public ::testing::TestWithParam<SnatchCase> {};

TEST_P(SnatchEvents, StretchForceAndSpeedTriggersMatchTheClosedForm) {
  const LoadedModel lm = loadModelString(snatch(GetParam().integrator, GetParam().step, kSnatchEvents));
  const RunOutcome out = simulate(lm);
  ASSERT_TRUE(out.ok) << out.reason;
  ASSERT_EQ(out.key_times.size(), 3u);
  const double t_s = kL / kV;
  const double peak = kV * std::sqrt(kK * kM);  // the closed form of issue 3 §7
  const double t_force = t_s + std::asin(3130.0 / peak) / kOmega;
  const double t_slow = t_s + std::acos(0.5) / kOmega;  // v cos ωτ = v/2
  const double e1 = std::abs(find(out.key_times, "stretch")->time - t_s);
  const double e2 = std::abs(find(out.key_times, "near_peak")->time - t_force);
  const double e3 = std::abs(find(out.key_times, "slowed")->time - t_slow);
  std::printf("[measured] %s h=%g: key-time errors stretch %.2e, line force %.2e, speed %.2e s\n", GetParam().integrator.c_str(),
              GetParam().step, e1, e2, e3);
  EXPECT_LT(e1, 1e-9);
  EXPECT_LT(e2, 1e-7);
  EXPECT_LT(e3, 1e-7);
  // The tension peaks at v√(km): sampled finely around the peak from the trajectory.
  double fmax = 0.0;
  for (std::size_t r = 0; r < out.trajectory.rows(); ++r)
    fmax = std::max(fmax, out.trajectory.at(r, static_cast<std::size_t>(out.trajectory.column("tether.tension"))));
  EXPECT_LT(fmax, peak * (1.0 + 1e-6));
}

INSTANTIATE_TEST_SUITE_P(Integrators, SnatchEvents,
                         ::testing::Values(SnatchCase{"rk4", 1e-4}, SnatchCase{"rk4", 1e-3}, SnatchCase{"dopri5", 1e-4}),
                         [](const ::testing::TestParamInfo<SnatchCase>& p) {
                           return p.param.integrator + (p.param.step < 5e-4 ? "_fine" : "_coarse");
                         });

TEST(Events, CuttingTheLineAtItsForceLetsTheMassFlyOnAtItsVelocity) {
  // Cut at 90 % of the peak tension: the mass then keeps x_c + v_c (t − t_c), with x_c, v_c from the
  // closed-form stretch.
  for (const std::string integ : {"rk4", "dopri5"}) {
    const LoadedModel lm = loadModelString(snatch(integ, 1e-4, R"(
[[event]]
name = "cut"
trigger = "line_force"
line = "tether"
force = 2846.05
cut = ["tether"]
)"));
    const RunOutcome out = simulate(lm);
    ASSERT_TRUE(out.ok) << out.reason;
    ASSERT_EQ(out.key_times.size(), 1u);
    const double peak = kV * std::sqrt(kK * kM);
    const double tau = std::asin(2846.05 / peak) / kOmega;
    const double t_c = kL / kV + tau;
    const double x_c = kL + kV / kOmega * std::sin(kOmega * tau), v_c = kV * std::cos(kOmega * tau);
    EXPECT_NEAR(out.key_times[0].time, t_c, 1e-8);
    const Trajectory& tr = out.trajectory;
    const std::size_t last = tr.rows() - 1;
    const double t_end = tr.at(last, 0);
    EXPECT_NEAR(t_end, 0.8, 1e-12);
    const double x_expect = x_c + v_c * (t_end - t_c);
    const double x = tr.at(last, static_cast<std::size_t>(tr.column("mass.x")));
    std::printf("[measured] %s: cut at %.9f s (closed form %.9f), final x error %.2e m, tension after cut %g N\n", integ.c_str(),
                out.key_times[0].time, t_c, std::abs(x - x_expect),
                tr.at(last, static_cast<std::size_t>(tr.column("tether.tension"))));
    EXPECT_NEAR(x, x_expect, 1e-6);
    EXPECT_EQ(tr.at(last, static_cast<std::size_t>(tr.column("tether.tension"))), 0.0);
    EXPECT_NEAR(tr.at(last, static_cast<std::size_t>(tr.column("mass.vx"))), v_c, 1e-6);
  }
}

TEST(Events, Rk4AndDopri5KeyTimesAgreeWithinAMillisecond) {
  const RunOutcome a = simulate(loadModelString(snatch("rk4", 1e-4, kSnatchEvents)));
  const RunOutcome b = simulate(loadModelString(snatch("dopri5", 1e-4, kSnatchEvents)));
  ASSERT_EQ(a.key_times.size(), b.key_times.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < a.key_times.size(); ++i) {
    EXPECT_EQ(a.key_times[i].name, b.key_times[i].name);
    worst = std::max(worst, std::abs(a.key_times[i].time - b.key_times[i].time));
  }
  std::printf("[measured] rk4 (h = 1e-4) vs dopri5 (rtol 1e-11): largest key-time difference %.2e s; steps %ld vs %ld\n", worst,
              a.steps, b.steps);
  EXPECT_LT(worst, 1e-3);
}

TEST(Events, AWallTimeLimitFailsTheRunWithItsReason) {
  RunLimits lim;
  lim.wall_time = 0.0;
  const RunOutcome out = simulate(loadModelString(snatch("rk4", 1e-5, "")), lim);
  EXPECT_FALSE(out.ok);
  EXPECT_NE(out.reason.find("wall-time limit"), std::string::npos) << out.reason;
  EXPECT_LT(out.end_time, 0.8);
}

}  // namespace
}  // namespace ppsim

namespace ppsim {
namespace {

std::string readExample(const std::string& name) {
  std::ifstream in(std::string(PPSIM_SOURCE_DIR) + "/configs/examples/" + name);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(Events, StartInflationByAnEventEqualsTheScheduledStartAndInflationCompleteFiresAtItsEnd) {
  // configs/examples/parachute_drop.toml starts inflation at 1 s by its schedule (inflation_start); the
  // same model with the start made by a time event instead must give the same motion, and its
  // inflation_complete key time must be the end of filling the scheduled run computes.
  const std::string scheduled = readExample("parachute_drop.toml");
  std::string evented = scheduled;
  const std::string key = "inflation_start = 1.0";
  const auto at = evented.find(key);
  ASSERT_NE(at, std::string::npos);
  evented.erase(at, evented.find('\n', at) - at);
  evented += R"(
[[event]]
name = "open"
trigger = "time"
time = 1.0
start_inflation = ["main"]

[[event]]
name = "main_full"
trigger = "inflation_complete"
parachute = "main"
)";
  const LoadedModel a = loadModelString(scheduled, "parachute_drop.toml");
  const LoadedModel b = loadModelString(evented, "evented.toml");
  Simulator sa(a.model, a.settings, a.initial_state);
  Trajectory ta;
  sa.run(&ta);
  const RunOutcome ob = simulate(b);
  ASSERT_TRUE(ob.ok) << ob.reason;
  ASSERT_EQ(ob.key_times.size(), 2u);
  EXPECT_EQ(ob.key_times[0].time, 1.0);
  const double t_full = findInflationCompleteTime(a.model, sa.state(), 0);
  EXPECT_GT(t_full, 1.5);
  EXPECT_NEAR(ob.key_times[1].time, t_full, 1e-9);
  const Trajectory& tb = ob.trajectory;
  ASSERT_EQ(ta.rows(), tb.rows());
  // Up to the end of filling the runs are the same computation. There the inflation thrust stops at once:
  // the evented run ends a step on that instant (a time-like trigger), the scheduled one steps across the
  // jump, which costs it O(h) afterwards.
  double worst = 0.0, after = 0.0;
  const auto cy = static_cast<std::size_t>(ta.column("payload.vy"));
  for (std::size_t r = 0; r < ta.rows(); ++r) {
    const double d = std::abs(ta.at(r, cy) - tb.at(r, cy));
    (ta.at(r, 0) < t_full ? worst : after) = std::max(ta.at(r, 0) < t_full ? worst : after, d);
  }
  std::printf(
      "[measured] scheduled vs evented inflation start: largest payload vy difference %.2e m/s before full "
      "inflation at %.6f s, %.2e after\n",
      worst, ob.key_times[1].time, after);
  EXPECT_LT(worst, 1e-9);
}

// Event location with long steps (docs/config.md, "Event location"). A 1 kg mass in zero gravity between two
// ground anchors (y = 0 and y = 20) on two pre-stretched lines (9.5 m, 50 N/m each: always taut), started at y = 10
// moving down at v0: y = 10 − A sin ωt with ω = 10 rad/s, A = v0/ω. An altitude trigger just above the trough
// 10 − A is met only while sin ωt > 1 − δ: a dip of 1 % of a period, inside what dopri5 at rtol 1e-7 takes as one
// step. Its first crossing is t1 = asin(1 − δ)/ω.
constexpr double kOscOmega = 10.0, kOscV0 = 4.5, kOscDip = 0.01;     // rad/s, m/s, fraction of a period
double oscillatorDelta() { return 1.0 - std::cos(kOscDip * M_PI); }  // half the dip is kOscDip·π of phase
std::string dipOscillator(const std::string& location) {
  const double a = kOscV0 / kOscOmega, threshold = 10.0 - a * (1.0 - oscillatorDelta());
  std::ostringstream os;
  os.precision(17);
  os << R"(
[simulation]
end_time = 0.3
output_interval = 0.01
integrator = "dopri5"
rtol = 1e-7
atol = 1e-9
event_location = ")"
     << location << R"("

[environment]
gravity = [0.0, 0.0, 0.0]

[initial]
velocity = [0.0, )"
     << -kOscV0 << R"(, 0.0]

[[virtual_body]]
name = "mass"
type = "cartesian"

[[body]]
name = "mass"
virtual_body = "mass"
mass = 1.0
position = [0.0, 10.0, 0.0]

[[line]]
name = "up"
from = { ground = [0.0, 20.0, 0.0] }
to = { body = "mass" }
stiffness = 50.0
length = 9.5

[[line]]
name = "down"
from = { ground = [0.0, 0.0, 0.0] }
to = { body = "mass" }
stiffness = 50.0
length = 9.5

[[event]]
name = "dip"
trigger = "altitude"
body = "mass"
altitude = )"
     << threshold << "\n";
  return os.str();
}

TEST(EventLocation, ADipInsideOneStepIsMissedAtTheStepEndsAndFoundByTheRateBoundAndBySampling) {
  const double t1 = std::asin(1.0 - oscillatorDelta()) / kOscOmega;
  const RunOutcome ends = simulate(loadModelString(dipOscillator("step_ends")));
  ASSERT_TRUE(ends.ok) << ends.reason;
  // The premise: with only the step's ends looked at, the dip falls inside one step and is not seen.
  EXPECT_EQ(find(ends.key_times, "dip"), nullptr) << "the dip was seen at a step's end: the test no longer straddles it";
  for (const char* location : {"rate_bound", "sampled", "auto"}) {
    const RunOutcome out = simulate(loadModelString(dipOscillator(location)));
    ASSERT_TRUE(out.ok) << out.reason;
    const KeyTime* dip = find(out.key_times, "dip");
    ASSERT_NE(dip, nullptr) << location << ": the dip was missed";
    // The located instant is as good as the interpolant: a position error of ~1e-6 m at a speed of
    // v0 sin(π·1 %) = 0.14 m/s through the threshold.
    EXPECT_NEAR(dip->time, t1, 2e-6) << location;
    std::printf("[measured] %s: dip at %.9f s (exact %.9f, error %.1e s), %ld steps (step_ends: %ld)\n", location, dip->time, t1,
                dip->time - t1, out.steps, ends.steps);
  }
}

TEST(EventLocation, TheRateBoundCostsFewStepsOnATriggerApproachedSteadily) {
  // The free fall's landing: g = 0.5 − y rises steadily for 4.5 s; the bound shortens the steps only near the
  // crossing, where Newton-like steps close in on it from below.
  std::string cfg = freeFall("dopri5", 1e-2, kFallEvents);
  cfg.replace(cfg.find("max_step = 0.05\n"), 16, "");
  const RunOutcome bound = simulate(loadModelString(cfg));
  const std::string ends_cfg = std::string(cfg).insert(cfg.find("rtol"), "event_location = \"step_ends\"\n");
  const RunOutcome ends = simulate(loadModelString(ends_cfg));
  ASSERT_TRUE(bound.ok && ends.ok) << bound.reason << ends.reason;
  EXPECT_NEAR(find(bound.key_times, "landing")->time, std::sqrt(2.0 * 99.5 / kG), 1e-9);
  EXPECT_LE(bound.steps, ends.steps + 6);
  std::printf("[measured] free fall without max_step: %ld steps with rate_bound, %ld with step_ends\n", bound.steps, ends.steps);
}

TEST(EventLocation, ConfigErrorsNameTheKey) {
  std::string cfg = dipOscillator("sampled");
  cfg.insert(cfg.find("[environment]"), "event_samples = 1\n");
  try {
    loadModelString(cfg, "osc.toml");
    FAIL() << "event_samples = 1 was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("simulation.event_samples: expected an integer number of pieces per step, 2 to 1000"),
              std::string::npos)
        << e.what();
  }
  cfg = dipOscillator("rate_bound");
  cfg.insert(cfg.find("[environment]"), "event_samples = 4\n");
  EXPECT_THROW(loadModelString(cfg), ConfigError);  // only with "sampled"
  EXPECT_THROW(loadModelString(dipOscillator("bisect")), ConfigError);
}

// A gust shorter than dopri5's step in a steady descent (0.68 s: the drag's stability limit) must not fall between
// the stages unseen: the step ends where it starts and where it ends (findNextTimeTrigger). Held to the same descent
// with steps of at most 5 ms.
std::string gustDescent(const std::string& extra) {
  return R"(
[simulation]
end_time = 60.0
output_interval = 1.0
integrator = "dopri5"
rtol = 1e-8
)" + extra +
         R"(

[environment.wind]
gust = [{ start = 40.3, duration = 0.15, amplitude = [6.0, 0.0, 0.0] }]

[[virtual_body]]
name = "payload"
type = "cartesian"

[[body]]
name = "payload"
virtual_body = "payload"
mass = 10.0
position = [0.0, 600.0, 0.0]
drag_area = 10.0
)";
}

TEST(LongSteps, AGustShorterThanTheStepIsNotSteppedOver) {
  const RunOutcome out = simulate(loadModelString(gustDescent("")));
  const RunOutcome ref = simulate(loadModelString(gustDescent("max_step = 0.005")));
  ASSERT_TRUE(out.ok && ref.ok) << out.reason << ref.reason;
  const auto x = [](const RunOutcome& r) {
    const Trajectory& t = r.trajectory;
    return t.at(t.rows() - 1, static_cast<std::size_t>(t.column("payload.x")));
  };
  // The gust carries the payload downwind by about A·T/2 = 0.45 m, less the drag's lag.
  EXPECT_GT(x(ref), 0.1);
  EXPECT_NEAR(x(out), x(ref), 1e-5 * x(ref));
  EXPECT_LT(out.steps, ref.steps / 10);
  std::printf("[measured] gust drift %.9f m in %ld steps (max_step 5 ms: %.9f m in %ld steps)\n", x(out), out.steps, x(ref),
              ref.steps);
}

TEST(LongSteps, TurbulenceCapsTheStepAtItsSampleIntervalUnlessMaxStepIsSet) {
  const std::string turb = R"(
[environment.wind.turbulence]
wind_speed_20ft = 5.0
airspeed = 4.0
reference_height = 100.0
sample_interval = 0.02
)";
  std::string cfg = gustDescent("");
  cfg.insert(cfg.find("[[virtual_body]]"), turb);
  const LoadedModel lm = loadModelString(cfg);
  EXPECT_EQ(findLargestStep(lm.model, lm.settings), 0.02);
  std::string capped = gustDescent("max_step = 0.5");
  capped.insert(capped.find("[[virtual_body]]"), turb);
  const LoadedModel lc = loadModelString(capped);
  EXPECT_EQ(findLargestStep(lc.model, lc.settings), 0.5);
  const LoadedModel plain = loadModelString(gustDescent(""));
  EXPECT_EQ(findLargestStep(plain.model, plain.settings), std::numeric_limits<double>::infinity());
}

}  // namespace
}  // namespace ppsim
