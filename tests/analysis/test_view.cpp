// `ppsim view` (docs/view.md): the parachutes' drag area, reef stage and phase in the trajectories (against the
// inflation law in closed form), the data export of a staged run (every body and line, sizes, times, the NaN gaps
// of the stages, the cuts), its encoding, and the command's bad input (exit 2, no output file).
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "analysis/view_data.hpp"
#include "analysis/view_page.hpp"
#include "core/config/config.hpp"
#include "core/errors.hpp"
#include "core/stages.hpp"
#include "montecarlo/io/h5.hpp"
#include "montecarlo/io/run_output.hpp"
#include "tests/support/cli_run.hpp"

namespace {

using ppsim::ConfigError;
using ppsim::test::CliResult;
using ppsim::test::runPpsim;
using ppsim::test::slurp;
using ppsim::test::tempPath;
using ::testing::HasSubstr;
namespace va = ppsim::analysis;

const std::string kSrc = PPSIM_SOURCE_DIR;
const std::string kModel = kSrc + "/tests/configs/view/staged_canopy.toml";

bool exists(const std::string& p) { return std::ifstream(p).good(); }

// The staged test model run once and written as `ppsim run --out` does.
const std::string& stagedRunFile() {
  static const std::string path = [] {
    const std::string p = tempPath("view_staged.h5");
    const ppsim::StagedModel sm = ppsim::loadStagedModelFile(kModel);
    const ppsim::RunOutcome res = ppsim::simulateStaged(sm);
    EXPECT_TRUE(res.ok) << res.reason;
    ppsim::RunRecord rec;
    rec.key_times = res.key_times;
    ppsim::writeRunHdf5(p, ppsim::makeOutputView(sm), res.trajectory, rec, sm.phases);
    return p;
  }();
  return path;
}

std::vector<double> readDataset(const std::string& file, const std::string& path, std::string* units = nullptr) {
  ppsim::h5::Handle f(H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (units) {
    ppsim::h5::Handle d = ppsim::h5::openDataset(f.id(), path);
    *units = ppsim::h5::readStringAttribute(d.id(), "units");
  }
  return ppsim::h5::readDoubles(f.id(), path);
}

// The inflation law of the test model in closed form (core/parachute.hpp, Knacke's power law with j = 2, no
// overshoot): inflation starts at 0.1 s and fills to the reef stage (2 m^2) in 0.2 s, is disreefed at 0.4 s and
// fills from 2 m^2 to full (8 m^2) in 0.3 s.
double expectedDragArea(double t) {
  const auto fill = [](double a, double b, double ts, double tf, double at) {
    const double tau = std::min(1.0, (at - ts) / tf);
    return a + (b - a) * tau * tau;
  };
  if (t < 0.1) return 0.0;
  if (t < 0.4) return fill(0.0, 2.0, 0.1, 0.2, t);
  return fill(2.0, 8.0, 0.4, 0.3, t);
}

// The view of a model file's run: `toml` written to <name>.toml, run by `ppsim run --out <name>.h5`, read back.
va::ViewData viewOfModel(const std::string& name, const std::string& toml) {
  const std::string cfg = tempPath(name + ".toml"), h5 = tempPath(name + ".h5");
  std::ofstream(cfg) << toml;
  const CliResult r = runPpsim("run " + cfg + " --out " + h5 + " --quiet");
  EXPECT_EQ(r.code, 0) << r.err;
  return va::readViewData(h5, std::nullopt);
}

}  // namespace

TEST(ViewTrajectory, ParachuteDragAreaReefStageAndPhaseFollowTheInflationLaw) {
  const std::string& f = stagedRunFile();
  std::string units;
  const std::vector<double> t = readDataset(f, "trajectories/0/t");
  const std::vector<double> A = readDataset(f, "trajectories/0/parachutes/main/drag_area", &units);
  EXPECT_EQ(units, "m^2");
  const std::vector<double> reef = readDataset(f, "trajectories/0/parachutes/main/reef_stage", &units);
  EXPECT_EQ(units, "1");
  const std::vector<double> phase = readDataset(f, "trajectories/0/parachutes/main/phase");
  ASSERT_EQ(A.size(), t.size());
  ASSERT_EQ(reef.size(), t.size());
  ASSERT_EQ(phase.size(), t.size());
  int packed = 0, reefed = 0, inflating = 0, inflated = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    // Sampled away from the transitions and the stage switch (a sample on such an instant may be either side).
    const bool near = std::abs(t[i] - 0.1) < 1e-6 || std::abs(t[i] - 0.3) < 1e-6 || std::abs(t[i] - 0.4) < 1e-6 ||
                      std::abs(t[i] - 0.7) < 1e-6 || std::abs(t[i] - 0.9) < 1e-6;
    if (near) continue;
    EXPECT_NEAR(A[i], expectedDragArea(t[i]), 1e-9) << "t = " << t[i];
    const double p = phase[i];
    if (t[i] < 0.1) {
      EXPECT_EQ(p, 0.0) << "packed at t = " << t[i];
      ++packed;
    } else if (t[i] < 0.3 || (t[i] > 0.4 && t[i] < 0.7)) {
      EXPECT_EQ(p, 1.0) << "inflating at t = " << t[i];
      ++inflating;
    } else if (t[i] < 0.4) {
      EXPECT_EQ(p, 2.0) << "reefed at t = " << t[i];
      ++reefed;
    } else {
      EXPECT_EQ(p, 3.0) << "inflated at t = " << t[i];
      ++inflated;
    }
    // The reef stages cut so far: 0 until the disreef at 0.4 s, then 1; the stage "free" starts inflated (0 cut).
    EXPECT_EQ(reef[i], t[i] > 0.4 && t[i] < 0.9 ? 1.0 : 0.0) << "t = " << t[i];
  }
  EXPECT_GT(packed, 3);
  EXPECT_GT(inflating, 3);
  EXPECT_GT(reefed, 3);
  EXPECT_GT(inflated, 3);
}

TEST(ViewTrajectory, ParachuteColumnsInTheCsvToo) {
  const ppsim::StagedModel sm = ppsim::loadStagedModelFile(kModel);
  const ppsim::RunOutcome res = ppsim::simulateStaged(sm);
  for (const char* c : {"main.drag_area", "main.reef_stage", "main.phase"}) {
    const int k = res.trajectory.column(c);
    ASSERT_GE(k, 0) << c;
  }
  EXPECT_EQ(res.trajectory.units[static_cast<std::size_t>(res.trajectory.column("main.drag_area"))], "m^2");
}

TEST(ViewData, EveryBodyAndLineWithTheFilesSamplesAndTheStagesGaps) {
  const std::string& f = stagedRunFile();
  const va::ViewData v = va::readViewData(f, std::nullopt);
  const std::vector<double> t = readDataset(f, "trajectories/0/t");
  EXPECT_EQ(v.kind, "run");
  EXPECT_EQ(v.status, "ok");
  ASSERT_EQ(v.t, t);
  const std::size_t N = t.size();
  ASSERT_EQ(v.bodies.size(), 3u);  // payload, canopy, weight (the union of the stages)
  EXPECT_EQ(v.bodies[0].name, "payload");
  EXPECT_EQ(v.bodies[1].name, "canopy");
  EXPECT_EQ(v.bodies[2].name, "weight");
  // The payload's body.shape, the canopy a canopy, the weight (a point mass) a sphere of 500 kg/m^3.
  EXPECT_EQ(v.bodies[0].shape, va::ViewShape::Box);
  EXPECT_EQ(v.bodies[0].size, ppsim::Vector3d(1.2, 0.8, 1.0));
  EXPECT_EQ(v.bodies[1].shape, va::ViewShape::Canopy);
  EXPECT_EQ(v.bodies[2].shape, va::ViewShape::Sphere);
  EXPECT_NEAR(v.bodies[2].size.x(), std::cbrt(3.0 * 5.0 / (4.0 * M_PI * 500.0)), 1e-12);
  EXPECT_EQ(v.follow, 0);
  const std::vector<double> p = readDataset(f, "trajectories/0/bodies/weight/position");
  for (const va::ViewBody& b : v.bodies) {
    ASSERT_EQ(b.position.size(), 3 * N) << b.name;
    ASSERT_EQ(b.quaternion.size(), 4 * N) << b.name;
  }
  // The weight is not in the stage "free" (from 0.9 s): NaN there in the file and in the export, finite before.
  std::size_t gaps = 0;
  for (std::size_t i = 0; i < N; ++i) {
    EXPECT_EQ(std::isnan(v.bodies[2].position[3 * i]), std::isnan(p[3 * i])) << i;
    if (t[i] < 0.9 - 1e-9) {
      EXPECT_TRUE(std::isfinite(v.bodies[2].position[3 * i])) << t[i];
    } else if (t[i] > 0.9 + 1e-9) {
      EXPECT_TRUE(std::isnan(v.bodies[2].position[3 * i])) << t[i];
    }
    if (std::isnan(p[3 * i])) ++gaps;
    if (std::isfinite(p[3 * i])) {
      EXPECT_NEAR(v.bodies[2].position[3 * i], p[3 * i], 1e-5 * std::abs(p[3 * i]));
    }
  }
  EXPECT_GT(gaps, 10u);
  // Stages and key times.
  ASSERT_EQ(v.stages.size(), 2u);
  EXPECT_EQ(v.stages[0].name, "drop");
  EXPECT_EQ(v.stages[1].name, "free");
  EXPECT_DOUBLE_EQ(v.stages[1].time, 0.9);
  ASSERT_EQ(v.events.size(), 2u);
  EXPECT_EQ(v.events[0].name, "cut_weight");
  EXPECT_EQ(v.events[1].name, "release");
  // Lines: the riser in both stages (two entries), the tether in the first, hidden from its cut to the stage's end.
  ASSERT_EQ(v.lines.size(), 2u);
  const va::ViewLine& riser = v.lines[0];
  const va::ViewLine& tether = v.lines[1];
  EXPECT_EQ(riser.name, "riser");
  ASSERT_EQ(riser.ends.size(), 2u);
  EXPECT_DOUBLE_EQ(riser.ends[1].from_time, 0.9);
  // The riser runs along its cable: from the payload's attachment (0, 0.5, 0) to the canopy's CoM.
  EXPECT_EQ(riser.ends[0].a.body, 0);
  EXPECT_EQ(riser.ends[0].a.point, ppsim::Vector3d(0.0, 0.5, 0.0));
  EXPECT_EQ(riser.ends[0].b.body, 1);
  EXPECT_EQ(riser.ends[0].b.point, ppsim::Vector3d::Zero());
  EXPECT_EQ(tether.name, "tether");
  ASSERT_EQ(tether.ends.size(), 1u);
  EXPECT_EQ(tether.ends[0].a.body, 0);
  EXPECT_EQ(tether.ends[0].a.point, ppsim::Vector3d(0.0, -0.4, 0.0));
  EXPECT_EQ(tether.ends[0].b.body, 2);
  ASSERT_EQ(tether.hidden.size(), 1u);
  EXPECT_DOUBLE_EQ(tether.hidden[0].first, 0.5);
  EXPECT_DOUBLE_EQ(tether.hidden[0].second, 0.9);
  ASSERT_EQ(tether.tension.size(), N);
  // The largest tension is the largest sample of any line.
  double peak = 0.0;
  for (const char* l : {"riser", "tether"})
    for (double x : readDataset(f, std::string("trajectories/0/lines/") + l + "/tension"))
      if (std::isfinite(x)) peak = std::max(peak, x);
  EXPECT_NEAR(v.max_tension, peak, 1e-6 * peak);
  // The canopy: its axis, full drag area and diameter (D0 without a projected diameter: D_p = 2/3 D0 by default).
  ASSERT_EQ(v.parachutes.size(), 1u);
  EXPECT_EQ(v.parachutes[0].body, 1);
  EXPECT_DOUBLE_EQ(v.parachutes[0].full_drag_area, 8.0);
  EXPECT_NEAR(v.parachutes[0].diameter, 4.0 * 2.0 / 3.0, 1e-12);
  ASSERT_EQ(v.parachutes[0].drag_area.size(), N);
  ASSERT_EQ(v.parachutes[0].phase.size(), N);
  ASSERT_EQ(v.follow_velocity.size(), 3 * N);
  ASSERT_EQ(v.wind.size(), 3 * N);
}

TEST(ViewData, TheEncodingHoldsEveryArrayWhereTheManifestSays) {
  const va::ViewData v = va::readViewData(stagedRunFile(), std::nullopt);
  const va::ViewEncoding e = va::encodeViewData(v);
  const std::size_t N = v.t.size();
  // Every array: float32 t (N), the followed body's velocity and the wind (3N each); per body position (3N
  // float32) and quaternion (4N int16); per line tension (N float32); per parachute drag area (N float32),
  // reef stage and phase (N uint8 each); each aligned to 4 bytes.
  const auto align = [](std::size_t b) { return (b + 3) / 4 * 4; };
  std::size_t bytes = align(4 * N) + align(12 * N) + align(12 * N);
  for (std::size_t k = 0; k < v.bodies.size(); ++k) bytes += align(12 * N) + align(8 * N);
  bytes += v.lines.size() * align(4 * N) + v.parachutes.size() * (align(4 * N) + 2 * align(N));
  EXPECT_EQ(align(e.blob.size()), bytes);
  // The manifest names the first array's place; the blob holds the times there.
  EXPECT_THAT(e.manifest, HasSubstr("\"t\":{\"offset\":0,\"count\":" + std::to_string(N) + ",\"type\":\"f32\"}"));
  float t1 = 0.0f;
  std::memcpy(&t1, e.blob.data() + 4, 4);
  EXPECT_EQ(t1, static_cast<float>(v.t[1]));
  for (const char* name : {"\"payload\"", "\"canopy\"", "\"weight\"", "\"riser\"", "\"tether\"", "\"main\"", "\"release\""})
    EXPECT_THAT(e.manifest, HasSubstr(name));
  // No "</script" can reach the page through a name.
  EXPECT_THAT(e.manifest, ::testing::Not(HasSubstr("<")));
}

TEST(ViewData, Base64MatchesTheStandardAlphabetAndPadding) {
  const auto b = [](const std::string& s) { return va::encodeBase64(std::vector<std::uint8_t>(s.begin(), s.end())); };
  EXPECT_EQ(b(""), "");
  EXPECT_EQ(b("f"), "Zg==");
  EXPECT_EQ(b("fo"), "Zm8=");
  EXPECT_EQ(b("foo"), "Zm9v");
  EXPECT_EQ(b("foobar"), "Zm9vYmFy");
  EXPECT_EQ(va::encodeBase64({0xff, 0xfe, 0x00}), "//4A");
}

TEST(ViewData, RunRangesAreNamedCompactly) {
  EXPECT_EQ(va::describeRuns({}), "");
  EXPECT_EQ(va::describeRuns({0, 1, 2, 3, 7, 9, 10}), "0-3, 7, 9, 10");
  EXPECT_EQ(va::describeRuns({5}), "5");
}

TEST(ViewData, ABoxFromTheInertiaHasThatInertia) {
  // A uniform box a × b × c of mass m has I_x = m (b² + c²)/12 …; the view's default box inverts that.
  const va::ViewData v =
      viewOfModel("view_box",
                  "[simulation]\nend_time = 0.02\nstep = 1e-3\noutput_interval = 0.01\n"
                  "[[virtual_body]]\nname = \"p\"\ntype = \"cartesian\"\n"
                  "[[virtual_body]]\nname = \"r\"\nparent = \"p\"\ntype = \"euler\"\n"
                  "[[body]]\nname = \"crate\"\nvirtual_body = \"r\"\nmass = 12.0\n"
                  "inertia = [[5.0, 0.0, 0.0], [0.0, 8.0, 0.0], [0.0, 0.0, 13.0]]\nposition = [0.0, 50.0, 0.0]\n");
  ASSERT_EQ(v.bodies.size(), 1u);
  ASSERT_EQ(v.bodies[0].shape, va::ViewShape::Box);
  const ppsim::Vector3d s = v.bodies[0].size;
  const double m = 12.0;
  EXPECT_NEAR(m * (s.y() * s.y() + s.z() * s.z()) / 12.0, 5.0, 1e-9);
  EXPECT_NEAR(m * (s.x() * s.x() + s.z() * s.z()) / 12.0, 8.0, 1e-9);
  EXPECT_NEAR(m * (s.x() * s.x() + s.y() * s.y()) / 12.0, 13.0, 1e-9);
}

TEST(ViewConfig, BodyShapeIsCheckedWhereItIsWritten) {
  const std::string base =
      "[simulation]\nend_time = 0.1\n[[virtual_body]]\nname = \"p\"\ntype = \"cartesian\"\n"
      "[[body]]\nname = \"b\"\nvirtual_body = \"p\"\nmass = 1.0\nposition = [0.0, 10.0, 0.0]\n";
  EXPECT_EQ(ppsim::loadModelString(base + "shape = { sphere = 0.3 }\n").model.bodies[0].shape.size.x(), 0.3);
  EXPECT_THAT([&] { ppsim::loadModelString(base + "shape = { box = [1.0, 0.0, 1.0] }\n", "m.toml"); },
              ::testing::ThrowsMessage<ConfigError>(HasSubstr("m.toml:11:17: body[0].shape.box")));
  EXPECT_THAT([&] { ppsim::loadModelString(base + "shape = { box = [1.0, 1.0, 1.0], sphere = 1.0 }\n"); },
              ::testing::ThrowsMessage<ConfigError>(HasSubstr("body[0].shape")));
  EXPECT_THAT([&] { ppsim::loadModelString(base + "shape = { cone = 1.0 }\n"); },
              ::testing::ThrowsMessage<ConfigError>(HasSubstr("unknown key 'cone'")));
}

// --- The command ---

TEST(ViewCli, WritesOnePageWithThreeJsAndTheData) {
  const std::string out = tempPath("view_page.html");
  std::remove(out.c_str());
  const CliResult r = runPpsim("view " + stagedRunFile() + " -o " + out);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("bytes per simulated second"));
  const std::string page = slurp(out);
  EXPECT_THAT(page, HasSubstr("REVISION=\"111\""));  // three.js inlined (Debian's r111)
  EXPECT_THAT(page, HasSubstr("id=\"ppsim-manifest\""));
  EXPECT_THAT(page, ::testing::Not(HasSubstr("@@")));          // every marker of the template filled
  EXPECT_THAT(page, ::testing::Not(HasSubstr("src=\"http")));  // nothing fetched at view time
  EXPECT_FALSE(exists(out + ".partial"));
}

TEST(ViewCli, BadInputExitsTwoAndWritesNothing) {
  const std::string out = tempPath("view_bad.html");
  std::remove(out.c_str());
  // Not a ppsim file: a text file, and an HDF5 file of something else.
  const std::string text = tempPath("view_not_h5.txt");
  std::ofstream(text) << "not hdf5\n";
  CliResult r = runPpsim("view " + text + " -o " + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("expected a ppsim run file"));
  const std::string other = tempPath("view_other.h5");
  { ppsim::h5::Handle f(H5Fcreate(other.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose); }
  r = runPpsim("view " + other + " -o " + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("an HDF5 file without /meta"));
  // A run file holds run 0 only.
  r = runPpsim("view " + stagedRunFile() + " --run 1 -o " + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("run 0 only"));
  // three.js missing: the message names where it looked.
  r = ppsim::test::runShell("PPSIM_THREE_JS=/nonexistent/three.min.js " + ppsim::test::ppsimPath() + " view " + stagedRunFile() +
                            " -o " + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("/nonexistent/three.min.js"));
  EXPECT_THAT(r.err, HasSubstr("libjs-three"));
  std::remove(out.c_str());
  // Studies: none kept; a run out of range; a run not kept.
  const std::string model = kSrc + "/tests/configs/mc/bungee_fast.toml", disp = kSrc + "/tests/configs/mc/vertical.disp.toml";
  const auto study = [&](const std::string& name, const std::string& keep) {
    const std::string f = tempPath(name);
    EXPECT_EQ(runPpsim("mc " + model + " --dispersions " + disp + " --runs 4 --seed 3 --out " + f + " --keep-trajectories " +
                       keep + " --force --quiet")
                  .code,
              0);
    return f;
  };
  const std::string none = study("view_none.h5", "none"), some = study("view_some.h5", "2");
  r = runPpsim("view " + none + " -o " + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("kept: none"));
  r = runPpsim("view " + some + " --run 7 -o " + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("0 … 3"));
  EXPECT_THAT(r.err, HasSubstr("kept: runs 0, 1"));
  r = runPpsim("view " + some + " --run 3 -o " + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("kept no trajectory of run 3"));
  r = runPpsim("view " + some + " --run -1 -o " + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_FALSE(exists(out));
  EXPECT_FALSE(exists(out + ".partial"));
  // A kept run of the study is shown, with the run's own model.
  r = runPpsim("view " + some + " --run 1 -o " + out + " --quiet");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(exists(out));
}

TEST(ViewSize, ASixtySecondHcadsDropAtOneHundredHertzIsUnderFiveMegabytes) {
  // The issue's budget: configs/hcads.toml sampled at 100 Hz (it lands at about 57 s), scaled to 60 s.
  std::string text = slurp(kSrc + "/configs/hcads.toml");
  const std::string from = "output_interval = 0.05";
  const std::size_t at = text.find(from);
  ASSERT_NE(at, std::string::npos) << "configs/hcads.toml no longer samples at " << from;
  text.replace(at, from.size(), "output_interval = 0.01");
  const ppsim::StagedModel sm = ppsim::loadStagedModelString(text, kSrc + "/configs/hcads.toml");
  const ppsim::RunOutcome res = ppsim::simulateStaged(sm);
  ASSERT_TRUE(res.ok) << res.reason;
  const std::string h5 = tempPath("view_hcads100.h5");
  ppsim::RunRecord rec;
  rec.key_times = res.key_times;
  ppsim::writeRunHdf5(h5, ppsim::makeOutputView(sm), res.trajectory, rec, sm.phases);
  const va::ViewData v = va::readViewData(h5, std::nullopt);
  const double duration = v.t.back() - v.t.front();
  ASSERT_GT(duration, 40.0);
  EXPECT_NEAR(static_cast<double>(v.t.size()) / duration, 100.0, 1.0);
  const std::string three = va::readThreeJs();
  const std::size_t page = va::makeViewPage(v, three).size();
  const double per_second = static_cast<double>(page - three.size()) / duration;
  EXPECT_LT(static_cast<double>(three.size()) + 60.0 * per_second, 5e6) << per_second << " bytes per simulated second";
}

TEST(ViewData, ALineThatBrokeIsHiddenForGood) {
  // A 10 kg mass hangs from a ground point on a line that breaks at 50 N (its weight is 98 N): the implicit key
  // time <line>.broke, and the line hidden from then to the end.
  const va::ViewData v =
      viewOfModel("view_break",
                  "[simulation]\nend_time = 0.5\nstep = 1e-4\noutput_interval = 0.01\n"
                  "[[virtual_body]]\nname = \"m\"\ntype = \"cartesian\"\n"
                  "[[body]]\nname = \"mass\"\nvirtual_body = \"m\"\nmass = 10.0\nposition = [0.0, 10.0, 0.0]\n"
                  "[[line]]\nname = \"hanger\"\nfrom = { body = \"mass\" }\nto = { ground = [0.0, 12.0, 0.0] }\n"
                  "stiffness = 1.0e4\nlength = 1.99\nbreaking_strength = 50.0\n");
  ASSERT_EQ(v.events.size(), 1u);
  EXPECT_EQ(v.events[0].name, "hanger.broke");
  ASSERT_EQ(v.lines.size(), 1u);
  ASSERT_EQ(v.lines[0].hidden.size(), 1u);
  EXPECT_DOUBLE_EQ(v.lines[0].hidden[0].first, v.events[0].time);
  EXPECT_TRUE(std::isinf(v.lines[0].hidden[0].second));
  // Its ends: the mass's CoM and the ground point.
  EXPECT_EQ(v.lines[0].ends[0].a.body, 0);
  EXPECT_EQ(v.lines[0].ends[0].b.body, -1);
  EXPECT_EQ(v.lines[0].ends[0].b.point, ppsim::Vector3d(0.0, 12.0, 0.0));
}
