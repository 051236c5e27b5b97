// The HCADS model (configs/hcads.toml, paper §V.C): one nominal drop, checked on physics-level properties
// computed here from the config's own numbers, not on recorded outputs.
//  - every key event fires, in the order of the deployment sequence (configs/hcads.md, "Key times");
//    each main disreefs exactly its reef timer after its line stretch;
//  - the stage switch conserves the linear momentum of the system (the main bags' mass is that of the
//    bodies that appear at them);
//  - the landing (the event's impact velocity) is at the terminal speed sqrt(2 m g / (ρ ΣC_D S)) of the
//    mass still attached to the cluster, and the riser then carries the weight hanging below it;
//  - the peak riser force is positive, finite and above that weight (the opening shock); the platform's
//    attitude stays bounded and settles.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/aero.hpp"
#include "core/config/config.hpp"
#include "core/stages.hpp"

namespace ppsim {
namespace {

const std::string kConfig = std::string(PPSIM_SOURCE_DIR) + "/configs/hcads.toml";
constexpr double kDeg = M_PI / 180.0;

struct NominalDrop {
  StagedModel sm;
  RunOutcome out;
  std::map<std::string, KeyTime> keys;
  NominalDrop() : sm(loadStagedModelFile(kConfig)) {
    out = simulateStaged(sm);
    for (const KeyTime& k : out.key_times) keys[k.name] = k;
  }
  double t(const std::string& name) const {
    const auto it = keys.find(name);
    return it == keys.end() ? std::nan("") : it->second.time;
  }
  const Model& stage(std::size_t k) const { return sm.stages.at(k).model; }
  double column(std::size_t row, const std::string& name) const {
    const int c = out.trajectory.column(name);
    return c < 0 ? std::nan("") : out.trajectory.at(row, static_cast<std::size_t>(c));
  }
};

const NominalDrop& drop() {
  static const NominalDrop d;
  return d;
}

double massOf(const Model& m, const std::string& body) {
  const int b = m.findBody(body);
  return b < 0 ? std::nan("") : m.bodies[static_cast<std::size_t>(b)].mass;
}

TEST(Hcads, TheNominalDropRunsToLandingInTwoStages) {
  const NominalDrop& d = drop();
  ASSERT_TRUE(d.out.ok) << d.out.reason;
  ASSERT_EQ(d.sm.names, (std::vector<std::string>{"extraction", "descent"}));
  EXPECT_EQ(d.sm.stages[0].settings.integrator, "dopri5");
  // Every event of both stages fired once.
  std::size_t n_events = 0;
  for (const LoadedModel& lm : d.sm.stages)
    for (const Event& e : lm.model.events) {
      ++n_events;
      EXPECT_EQ(d.keys.count(e.name), 1u) << e.name << " did not fire";
    }
  EXPECT_EQ(d.out.key_times.size(), n_events);
  EXPECT_EQ(d.out.key_times.back().name, "landing");
  std::printf("nominal drop: %zu key times, landing at %.4f s, %ld steps (%ld rejected), wall %.3f s\n", d.out.key_times.size(),
              d.t("landing"), d.out.steps, d.out.rejected, d.out.wall_time);
}

TEST(Hcads, KeyEventsFireInTheOrderOfTheDeploymentSequence) {
  const NominalDrop& d = drop();
  ASSERT_TRUE(d.out.ok) << d.out.reason;
  // t = 0 is the cargo clearing the ramp.
  EXPECT_EQ(d.t("ramp_clear"), 0.0);
  // Stage 1: the extraction parachute pulls the pilot to line stretch; the pilot fills while its pull
  // parts the bags' break tie; the bags fly off on the riser, which snatches; then the first bridles.
  EXPECT_GT(d.t("pilot_stretch"), 0.0);
  EXPECT_GT(d.t("pilot_inflated"), d.t("pilot_stretch"));
  EXPECT_GT(d.t("main_deploy_start"), d.t("pilot_stretch"));
  EXPECT_GT(d.t("riser_stretch"), std::max(d.t("pilot_inflated"), d.t("main_deploy_start")));
  EXPECT_GT(d.t("bridle_stretch"), d.t("riser_stretch"));
  // Stage 2 starts at that instant with the main bag opening.
  EXPECT_EQ(d.t("main_bag_open"), d.t("bridle_stretch"));
  EXPECT_GT(d.t("drogue_stretch"), d.t("main_bag_open"));
  EXPECT_GT(d.t("drogue_inflated"), d.t("drogue_stretch"));
  const Model& m2 = d.stage(1);
  double last_full = 0.0;
  for (int i = 1; i <= 4; ++i) {
    const std::string mi = "main" + std::to_string(i);
    EXPECT_GT(d.t(mi + "_stretch"), d.t("drogue_inflated")) << mi;
    // The disreef comes exactly the reef timer after inflation start (the line stretch); the event's
    // delay and the parachute's disreef_time must agree.
    const Parachute& p = m2.parachutes[static_cast<std::size_t>(m2.findParachute(mi))];
    ASSERT_EQ(p.reef.size(), 1u);
    EXPECT_NEAR(d.t(mi + "_disreef") - d.t(mi + "_stretch"), p.reef[0].disreef_time, 1e-9) << mi;
    EXPECT_GT(d.t(mi + "_full"), d.t(mi + "_disreef")) << mi;
    last_full = std::max(last_full, d.t(mi + "_full"));
  }
  // Landing long after the cluster is open (the descent from ~500 m at ~8 m/s).
  EXPECT_GT(d.t("landing"), last_full + 30.0);
  for (const KeyTime& k : d.out.key_times) std::printf("  %-18s %10.6f s\n", k.name.c_str(), k.time);
}

// Momentum across the switch: stage 1's last sample and stage 2's first are the same instant. The
// extraction parachute (cut loose, not in stage 2) is left out; the bags' 572 kg become the main link,
// the four mains and the drogues, all at the bags' velocity.
TEST(Hcads, TheStageSwitchConservesLinearMomentum) {
  const NominalDrop& d = drop();
  ASSERT_TRUE(d.out.ok) << d.out.reason;
  const double ts = d.t("bridle_stretch");
  const Trajectory& tr = d.out.trajectory;
  std::vector<std::size_t> rows;
  for (std::size_t r = 0; r < tr.rows(); ++r)
    if (std::abs(tr.at(r, 0) - ts) < 1e-12) rows.push_back(r);
  ASSERT_EQ(rows.size(), 2u) << "the last row of stage 1 and the first of stage 2";
  auto momentum = [&](const Model& m, std::size_t row) {
    Vector3d p = Vector3d::Zero();
    double mass = 0.0;
    for (const RealBody& b : m.bodies) {
      if (b.name == "extraction") continue;
      const Vector3d v(d.column(row, b.name + ".vx"), d.column(row, b.name + ".vy"), d.column(row, b.name + ".vz"));
      p += b.mass * v;
      mass += b.mass;
    }
    return std::make_pair(p, mass);
  };
  const auto [p1, m1] = momentum(d.stage(0), rows[0]);
  const auto [p2, m2] = momentum(d.stage(1), rows[1]);
  EXPECT_EQ(m1, m2) << "the bags' mass must be that of the bodies appearing at them";
  EXPECT_TRUE(p1.allFinite() && p2.allFinite());
  EXPECT_LT((p2 - p1).norm(), 1e-9 * p1.norm());
  std::printf("stage switch at %.6f s: |p| = %.6g kg m/s, |dp| = %.3g (mass %.1f kg)\n", ts, p1.norm(), (p2 - p1).norm(), m1);
}

// Terminal speed from the config: at landing the drogues and the pilot have left (their lines cut at
// main line stretch), so the cluster carries platform, fitting, main link and the four mains, with the
// mains' full drag areas and the platform's. Air density at the ground (the canopies are ~57 m up,
// where ρ is 0.6 % lower: inside the tolerance).
TEST(Hcads, TheCargoLandsAtTheTerminalSpeedOfTheCluster) {
  const NominalDrop& d = drop();
  ASSERT_TRUE(d.out.ok) << d.out.reason;
  const Model& m = d.stage(1);
  // The drogue lines go with the main line stretch.
  for (int i = 1; i <= 4; ++i) {
    const Event& e = m.events[static_cast<std::size_t>(m.findEvent("main" + std::to_string(i) + "_stretch"))];
    ASSERT_EQ(e.cut_lines.size(), 1u);
    EXPECT_EQ(m.lines[static_cast<std::size_t>(e.cut_lines[0])].name, "drogue_line" + std::to_string(i));
  }
  double mass = 0.0, cds = 0.0;
  for (const char* b : {"platform", "sling_confluence", "main_link", "main1", "main2", "main3", "main4"}) mass += massOf(m, b);
  for (const Parachute& p : m.parachutes)
    if (p.name.rfind("main", 0) == 0) cds += p.drag_area;
  for (const BodyDrag& bd : m.drags) cds += bd.drag_area;  // the platform's
  ASSERT_EQ(m.drags.size(), 1u);
  const KeyTime& land = d.keys.at("landing");
  ASSERT_EQ(m.bodies[static_cast<std::size_t>(land.body)].name, "platform");
  const double rho = findAirDensity(m, land.position, land.time);
  const double g = 9.80665;
  const double v_terminal = std::sqrt(2.0 * mass * g / (rho * cds));
  EXPECT_NEAR(land.position.y(), 1.2, 1e-6);  // the event's height: the CoM above the platform's bottom
  EXPECT_NEAR(-land.velocity.y(), v_terminal, 0.02 * v_terminal);
  EXPECT_LT(std::hypot(land.velocity.x(), land.velocity.z()), 0.5);  // calm air: drifting by little
  // The riser holds the platform and the fitting against their weight less the platform's drag.
  const Trajectory& tr = d.out.trajectory;
  const std::size_t last = tr.rows() - 1;
  const double w_below = (massOf(m, "platform") + massOf(m, "sling_confluence")) * g -
                         0.5 * rho * land.velocity.squaredNorm() * m.drags[0].drag_area;
  EXPECT_NEAR(d.column(last, "riser.tension"), w_below, 0.02 * w_below);
  std::printf(
      "landing: |v_y| = %.4f m/s vs terminal %.4f m/s (m = %.0f kg, sum CdS = %.1f m^2, rho = %.4f); riser %.4g N vs %.4g N\n",
      -land.velocity.y(), v_terminal, mass, cds, rho, d.column(last, "riser.tension"), w_below);
}

TEST(Hcads, ThePeakRiserForceIsTheOpeningShockAndFinite) {
  const NominalDrop& d = drop();
  ASSERT_TRUE(d.out.ok) << d.out.reason;
  const Trajectory& tr = d.out.trajectory;
  const int c = tr.column("riser.tension");
  ASSERT_GE(c, 0);
  double peak = 0.0, t_peak = 0.0;
  for (std::size_t r = 0; r < tr.rows(); ++r) {
    const double f = tr.at(r, static_cast<std::size_t>(c));
    if (std::isnan(f)) continue;
    ASSERT_TRUE(std::isfinite(f)) << "row " << r;
    ASSERT_GE(f, 0.0) << "a riser never pushes";
    if (f > peak) peak = f, t_peak = tr.at(r, 0);
  }
  const double weight = massOf(d.stage(1), "platform") * 9.80665;
  EXPECT_GT(peak, 1.5 * weight) << "the opening shock exceeds the steady load";
  EXPECT_LT(peak, 20.0 * weight);
  // It comes while the mains fill, between the first line stretch and the last full inflation.
  EXPECT_GT(t_peak, d.t("main1_stretch"));
  EXPECT_LT(t_peak, std::max({d.t("main1_full"), d.t("main2_full"), d.t("main3_full"), d.t("main4_full")}) + 1.0);
  std::printf("peak riser force (sampled every output interval) %.4g N = %.2f g of the platform, at %.2f s\n", peak,
              peak / weight, t_peak);
}

// The platform's tilt: the angle between its body Y (up) axis and the vertical, from the quaternion.
TEST(Hcads, ThePlatformAttitudeStaysBoundedAndSettles) {
  const NominalDrop& d = drop();
  ASSERT_TRUE(d.out.ok) << d.out.reason;
  const Trajectory& tr = d.out.trajectory;
  const double t_open = std::max({d.t("main1_full"), d.t("main2_full"), d.t("main3_full"), d.t("main4_full")});
  double max_tilt = 0.0, max_tilt_settled = 0.0, tilt_landing = 0.0;
  for (std::size_t r = 0; r < tr.rows(); ++r) {
    const double w = d.column(r, "platform.qw"), x = d.column(r, "platform.qx"), y = d.column(r, "platform.qy"),
                 z = d.column(r, "platform.qz");
    ASSERT_TRUE(std::isfinite(w + x + y + z)) << "row " << r;
    const double r11 = 1.0 - 2.0 * (x * x + z * z);  // R(1,1): body Y · global Y
    const double tilt = std::acos(std::clamp(r11, -1.0, 1.0));
    max_tilt = std::max(max_tilt, tilt);
    if (tr.at(r, 0) > t_open + 20.0) max_tilt_settled = std::max(max_tilt_settled, tilt);
    tilt_landing = tilt;
  }
  // The snatch pitches the cargo nose-up toward the riser (which points back along the flight path);
  // it must stay clear of turning over (and of the euler VGC's singularity, 135 deg under the mount).
  EXPECT_LT(max_tilt, 125.0 * kDeg);
  EXPECT_LT(max_tilt_settled, 10.0 * kDeg);
  EXPECT_LT(tilt_landing, 5.0 * kDeg);
  std::printf("platform tilt: max %.1f deg, after the cluster opened + 20 s max %.2f deg, at landing %.2f deg\n", max_tilt / kDeg,
              max_tilt_settled / kDeg, tilt_landing / kDeg);
}

}  // namespace
}  // namespace ppsim
