// The dispersion driver end to end, in process (montecarlo/study, study_file, driver): the nominal run
// against a closed form, determinism across thread counts, replay, failure isolation, resume, the key-time
// union, the layout and its units.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <set>
#include <sstream>
#include <thread>

#include "analysis/statistics.hpp"
#include "core/errors.hpp"
#include "analysis/study_statistics.hpp"
#include "montecarlo/driver.hpp"
#include "montecarlo/sample_store.hpp"
#include "montecarlo/study.hpp"
#include "montecarlo/study_file.hpp"
#include "tests/support/study_compare.hpp"
#include "tests/support/study_run.hpp"

using namespace ppsim;
using ppsim::test::OpenFile;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

namespace {

const std::string kSrc = PPSIM_SOURCE_DIR;
const std::string kMc = kSrc + "/tests/configs/mc/";

std::string tmp(const std::string& name) {
  const std::string p =
      ::testing::TempDir() + "/mc_" + ::testing::UnitTest::GetInstance()->current_test_info()->name() + "_" + name;
  std::filesystem::remove(p);
  return p;
}

StudyOptions quietOptions(const std::string& out, int threads) {
  StudyOptions o;
  o.out = out;
  o.threads = threads;
  o.progress = false;
  o.keep_trajectories = 5;
  o.flush_seconds = 0.0;  // a batch after every run: the most flushing the writer can do
  o.finish_step = test::statisticsStep();
  return o;
}

}  // namespace

TEST(Study, NominalRunMatchesTheBungeeClosedForm) {
  const StudyDefinition def = makeStudy(kMc + "bungee.toml", kMc + "bungee.disp.toml", 1, 1);
  const RunResult r = executeRun(def, 0, drawRunInputs(def, 0), {});
  ASSERT_TRUE(r.ok) << r.reason;
  // Closed form (tests/configs/mc/bungee.toml): free fall over L, then simple harmonic motion about x_eq.
  const double g = 9.80665, m = 10.0, k = 1000.0, L = 5.0;
  const double t1 = std::sqrt(2 * L / g), v1 = g * t1, w = std::sqrt(k / m), xeq = m * g / k;
  const double C = std::hypot(xeq, v1 / w), ph = std::atan(xeq * w / v1);
  const double peak = k * (xeq + C), tpeak = t1 + (M_PI / 2 + ph) / w;
  auto out = [&](const std::string& n) {
    const auto it = std::find(def.output_names.begin(), def.output_names.end(), n);
    return r.outputs[static_cast<std::size_t>(it - def.output_names.begin())];
  };
  // Sampled every 1 ms: the sampled peak is within k C (ω δt)²/2 of the true one for |δt| <= 0.5 ms.
  EXPECT_NEAR(out("cord.peak_tension"), peak, k * C * std::pow(w * 5e-4, 2) / 2 + 1e-6 * peak);
  EXPECT_NEAR(out("cord.peak_tension_time"), tpeak, 5e-4 + 1e-9);
  // The cord goes slack again at τ_s = (π + 2φ)/ω after it came taut, the mass moving up at v1 (no damping);
  // then it flies freely: at t = 1.5 s, Δ = 1.5 − t1 − τ_s into that flight.
  const double ts = (M_PI + 2 * ph) / w, dt = 1.5 - t1 - ts;
  ASSERT_GT(dt, 0.0);
  EXPECT_NEAR(out("jumper.final_y"), 100.0 - L + v1 * dt - 0.5 * g * dt * dt, 1e-6);
  EXPECT_NEAR(out("jumper.final_speed"), std::abs(v1 - g * dt), 1e-6);
  EXPECT_EQ(out("t_end"), 1.5);
  // A kept run (its samples stored) has the same outputs to the bit: the peaks tracked without rows are the
  // scan of the rows.
  RunOptions kept;
  kept.keep_trajectory = true;
  const RunResult rk = executeRun(def, 0, drawRunInputs(def, 0), kept);
  ASSERT_EQ(rk.outputs.size(), r.outputs.size());
  for (std::size_t c = 0; c < r.outputs.size(); ++c)
    EXPECT_TRUE(rk.outputs[c] == r.outputs[c] || (std::isnan(rk.outputs[c]) && std::isnan(r.outputs[c]))) << def.output_names[c];
  EXPECT_EQ(rk.other_evaluations, r.other_evaluations);
  RecordProperty("peak_tension_error_N", std::to_string(out("cord.peak_tension") - peak));
  RecordProperty("final_y_error_m", std::to_string(out("jumper.final_y") - (100.0 - L + v1 * dt - 0.5 * g * dt * dt)));
}

TEST(Downsample, CopiesRowsOnTheGridAndInterpolatesBetween) {
  // Samples every 0.1 s (values that linear interpolation cannot reproduce exactly in general, a unit
  // quaternion rotating about y) and an off-grid last instant: at 0.1 s the rows come out as they are, bit for
  // bit; at 0.05 s the midpoints of neighbouring rows, quaternions renormalised; the off-grid last row is left out.
  Trajectory tr;
  tr.names = {"t", "b.qw", "b.qx", "b.qy", "b.qz", "b.x"};
  tr.units = {"s", "1", "1", "1", "1", "m"};
  for (int k = 0; k <= 10; ++k) {
    const double t = k < 10 ? 0.1 * k : 0.93, a = 0.7 * t;
    tr.values.insert(tr.values.end(), {t, std::cos(a), 0.0, std::sin(a), 0.0, std::exp(t)});
  }
  const Trajectory same = downsample(tr, 0.1);
  ASSERT_EQ(same.rows(), 10u);
  for (std::size_t r = 0; r < 10; ++r)
    for (std::size_t c = 0; c < tr.names.size(); ++c) EXPECT_EQ(same.at(r, c), tr.at(r, c)) << r << " " << c;
  const Trajectory half = downsample(tr, 0.05);
  ASSERT_EQ(half.rows(), 19u);  // 0 … 0.9 s
  for (std::size_t r = 1; r < 18; r += 2) {
    const std::size_t a = r / 2, b = a + 1;
    EXPECT_NEAR(half.at(r, 5), 0.5 * (tr.at(a, 5) + tr.at(b, 5)), 1e-13);
    const double w = 0.5 * (tr.at(a, 1) + tr.at(b, 1)), y = 0.5 * (tr.at(a, 3) + tr.at(b, 3)), norm = std::hypot(w, y);
    EXPECT_NEAR(half.at(r, 1), w / norm, 1e-13);
    EXPECT_NEAR(half.at(r, 3), y / norm, 1e-13);
    EXPECT_NEAR(std::hypot(half.at(r, 1), half.at(r, 3)), 1.0, 1e-15);
  }
}

TEST(Downsample, APrefixOfTheRowsIsFoundWithoutCopyingThemAndOnlyWhenItIsOne) {
  // downsampledPrefix says when downsample would return the first R rows as they are (a kept run at its own
  // output interval: the study packs them from where they are): then they are its rows, bit for bit.
  Trajectory tr;
  tr.names = {"t", "b.x"};
  tr.units = {"s", "m"};
  for (int k = 0; k <= 10; ++k) {
    const double t = k < 10 ? 0.1 * k : 0.93;
    tr.values.insert(tr.values.end(), {t, std::exp(t)});
  }
  const std::optional<std::size_t> rows = downsampledPrefix(tr, 0.1);
  ASSERT_TRUE(rows.has_value());
  const Trajectory d = downsample(tr, 0.1);
  ASSERT_EQ(*rows, d.rows());
  EXPECT_TRUE(std::equal(d.values.begin(), d.values.end(), tr.values.begin()));
  EXPECT_FALSE(downsampledPrefix(tr, 0.05).has_value());  // interpolated rows between
  EXPECT_FALSE(downsampledPrefix(tr, 0.2).has_value());   // every other row
  // The last row on the grid: downsample interpolates it from the one before (f = 1), so it is not a prefix.
  Trajectory on = tr;
  on.values[on.values.size() - 2] = 0.1 * 10;
  EXPECT_FALSE(downsampledPrefix(on, 0.1).has_value());
  EXPECT_EQ(downsampledPrefix(Trajectory{}, 0.1), std::optional<std::size_t>{0});
}

TEST(Study, AKeptRunPacksTheSameChunksWithTheMemoryOfEarlierRunsAsOnAFreshThread) {
  // A worker reuses its previous run's rows (simulateStaged's storage) and downsample's buffer: runs of
  // different lengths (bungee_landing: some land, some reach end_time), one after the other on one thread, pack
  // the chunks each packs on a thread of its own, byte for byte; at the output interval (rows packed where they
  // are) and at half its rate (downsampled).
  const StudyDefinition def = makeStudy(kMc + "bungee_landing.toml", kMc + "vertical.disp.toml", 8, 8);
  for (double interval : {0.0, 0.02}) {
    RunOptions opt;
    opt.keep_trajectory = true;
    opt.trajectory_interval = interval;
    std::vector<RunResult> seq, fresh(def.runs);
    for (std::size_t i = 0; i < def.runs; ++i) seq.push_back(executeRun(def, i, drawRunInputs(def, i), opt));
    for (std::size_t i = 0; i < def.runs; ++i) {
      std::thread th([&, i] { fresh[i] = executeRun(def, i, drawRunInputs(def, i), opt); });
      th.join();
    }
    std::set<hsize_t> lengths;
    for (std::size_t i = 0; i < def.runs; ++i) {
      ASSERT_EQ(seq[i].packed.size(), fresh[i].packed.size()) << i;
      ASSERT_FALSE(seq[i].packed.empty());
      lengths.insert(seq[i].packed.front().dims[0]);
      for (std::size_t d = 0; d < seq[i].packed.size(); ++d) {
        EXPECT_EQ(seq[i].packed[d].path, fresh[i].packed[d].path);
        EXPECT_EQ(seq[i].packed[d].dims, fresh[i].packed[d].dims);
        EXPECT_EQ(seq[i].packed[d].chunks, fresh[i].packed[d].chunks) << "run " << i << " " << seq[i].packed[d].path;
      }
    }
    EXPECT_GE(lengths.size(), 2u) << "the runs should differ in length";
  }
  // simulateStaged with the memory of a larger, different trajectory: the same trajectory as with none.
  const StagedModel sm = makeRunModel(def, drawRunInputs(def, 1), 1);
  Trajectory big;
  big.names.assign(30, "stale");
  big.units.assign(30, "1");
  big.values.assign(300000, 7.0);
  const RunOutcome a = simulateStaged(sm, {}), b = simulateStaged(sm, {}, std::move(big));
  EXPECT_EQ(a.trajectory.names, b.trajectory.names);
  EXPECT_EQ(a.trajectory.units, b.trajectory.units);
  EXPECT_EQ(a.trajectory.values, b.trajectory.values);
}

TEST(Study, BatchesCutByTheirTrajectoryBytesGiveTheSameFile) {
  // flush_bytes: a batch as soon as its kept trajectories reach that many bytes (here every run) against one
  // batch for the whole study: twelve batches against one, and the same file, every dataset (wall times aside).
  const StudyDefinition def = makeStudy(kMc + "bungee.toml", kMc + "bungee.disp.toml", 3, 12);
  const std::string a = tmp("a.h5"), b = tmp("b.h5");
  StudyOptions oa = quietOptions(a, 1), ob = quietOptions(b, 1);
  oa.flush_seconds = ob.flush_seconds = 1e9;
  oa.keep_trajectories = ob.keep_trajectories = -1;
  oa.flush_bytes = 1;
  ob.flush_bytes = std::numeric_limits<std::size_t>::max();
  const StudyReport ra = runStudy(def, oa), rb = runStudy(def, ob);
  EXPECT_EQ(ra.ok, 12u);
  EXPECT_EQ(rb.ok, 12u);
  EXPECT_EQ(ra.batches, 12u);  // every run's trajectory is over one byte
  EXPECT_EQ(rb.batches, 1u);   // by runs (256) or by time (1e9 s) none is due before the end
  EXPECT_TRUE(test::sameStudies(a, b, test::isWallTime));
}

TEST(Study, OneThreadEqualsTwoThreadsBitwise) {
  const StudyDefinition def = makeStudy(kMc + "bungee.toml", kMc + "bungee.disp.toml", 42, 48);
  const std::string a = tmp("1.h5"), b = tmp("2.h5");
  const StudyReport ra = runStudy(def, quietOptions(a, 1));
  const StudyReport rb = runStudy(def, quietOptions(b, 2));
  EXPECT_EQ(ra.ok, 48u);
  EXPECT_EQ(rb.ok, 48u);
  EXPECT_TRUE(test::sameStudies(a, b, test::isWallTime));
}

TEST(Study, ReplayedRunEqualsItsRow) {
  for (const char* disp : {"bungee.disp.toml"}) {
    const StudyDefinition def = makeStudy(kMc + "bungee.toml", kMc + disp, 7, 20);
    const std::string f = tmp("s.h5");
    (void)runStudy(def, quietOptions(f, 2));
    OpenFile file(f);
    std::vector<hsize_t> dims;
    const auto outputs = h5::readDoubles(file.id(), "outputs/values", &dims);
    const auto inputs = h5::readDoubles(file.id(), "inputs/values");
    const std::size_t M = dims[1], P = def.spec.parameters.size();
    for (std::size_t i : {0u, 3u, 19u}) {
      const std::vector<double> v = drawRunInputs(def, i);
      EXPECT_TRUE(std::equal(v.begin(), v.end(), inputs.begin() + static_cast<long>(i * P))) << i;
      const RunResult r = executeRun(def, i, v, {});
      for (std::size_t k = 0; k < M; ++k)
        EXPECT_EQ(r.outputs[k], outputs[i * M + k]) << "run " << i << " " << def.output_names[k];
    }
  }
}

TEST(Study, LhsAndSobolStudiesReplayTooAndKeepTheirStratification) {
  for (const char* method : {"lhs", "sobol"}) {
    const std::string disp =
        std::string("[sampling]\nmethod = \"") + method +
        "\"\n[[dispersion]]\npath = \"body[jumper].mass\"\ndistribution = \"uniform\"\nmin = 9.0\nmax = 11.0\n";
    const std::string model = [] {
      std::ifstream in(kMc + "bungee.toml");
      std::stringstream ss;
      ss << in.rdbuf();
      return ss.str();
    }();
    const StudyDefinition def = makeStudyFromStrings(model, "bungee.toml", disp, "d.toml", 5, 17);  // 16 sampled rows
    const std::vector<double> all = drawAllInputs(def);
    EXPECT_EQ(all[0], 10.0);  // run 0: the nominal (the mean)
    std::set<int> strata;
    for (std::size_t i = 1; i < 17; ++i) {
      strata.insert(static_cast<int>(std::floor((all[i] - 9.0) / 2.0 * 16)));
      EXPECT_EQ(drawRunInputs(def, i)[0], all[i]) << method << " run " << i;
    }
    EXPECT_EQ(strata.size(), 16u) << method;  // one sampled run per sixteenth of [9, 11]
  }
}

TEST(Study, FailuresAreRecordedWithTheirReasonAndTheStudyGoesOn) {
  const StudyDefinition def = makeStudy(kMc + "spring_rk4.toml", kMc + "diverge.disp.toml", 3, 40);
  const std::string f = tmp("s.h5");
  analysis::StudyStatistics statistics;
  StudyOptions o = quietOptions(f, 2);
  o.finish_step = test::statisticsStep(&statistics);
  const StudyReport rep = runStudy(def, o);
  EXPECT_EQ(rep.ok + rep.failed, 40u);
  EXPECT_FALSE(rep.interrupted);
  OpenFile file(f);
  const auto code = h5::readU8(file.id(), "status/code");
  const auto reason = h5::readStrings(file.id(), "status/reason");
  const auto inputs = h5::readDoubles(file.id(), "inputs/values");
  std::size_t diverged = 0, rejected = 0;
  for (std::size_t i = 0; i < 40; ++i) {
    const double h = inputs[2 * i], mass = inputs[2 * i + 1];
    // RK4 on ẍ = −ω² x is stable for h ω < 2.785 (the imaginary-axis bound of its stability region).
    const bool stable = h * 100.0 < 2.78;
    if (mass <= 0.0) {
      EXPECT_EQ(code[i], 2) << i;
      EXPECT_THAT(reason[i], HasSubstr("config: ")) << i;
      EXPECT_THAT(reason[i], HasSubstr("mass: expected a positive number [kg]")) << i;
      ++rejected;
    } else if (stable) {
      EXPECT_EQ(code[i], 1) << i << ": " << reason[i];
    } else if (code[i] == 2) {
      // Named as a divergence (issue 14): the coordinate beyond any parachute system's bounds, the last good time.
      EXPECT_THAT(reason[i], HasSubstr("the integration diverged at t = ")) << i;
      EXPECT_THAT(reason[i], HasSubstr("(no parachute system gets there); the last accepted state, at t = ")) << i;
      ++diverged;
    }
  }
  EXPECT_GT(diverged, 0u);
  EXPECT_GT(rejected, 0u);
  EXPECT_EQ(rep.failed, diverged + rejected);
  EXPECT_EQ(statistics.ok, rep.ok);
  // The statistics are over the ok runs only.
  for (const auto& c : statistics.outputs) EXPECT_EQ(c.summary.moments.n, rep.ok) << c.name;
  RecordProperty("diverged", static_cast<int>(diverged));
  RecordProperty("rejected", static_cast<int>(rejected));
}

TEST(Study, ResumeRunsOnlyTheMissingRunsAndEqualsAnUninterruptedStudy) {
  const StudyDefinition def = makeStudy(kMc + "bungee.toml", kMc + "bungee.disp.toml", 11, 30);
  const std::string full = tmp("full.h5"), cut = tmp("cut.h5");
  (void)runStudy(def, quietOptions(full, 2));
  (void)runStudy(def, quietOptions(cut, 1));
  // Take runs away as an interruption would: not marked done, their rows garbage, a trajectory gone,
  // no statistics, a leftover key-time column order.
  const std::vector<std::size_t> lost{1, 2, 3, 17, 29};
  {
    h5::Handle f(H5Fopen(cut.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
    for (std::size_t i : lost) {
      const std::uint8_t zero = 0;
      h5::writeRows(f.id(), "status/code", h5::Type::U8, i, 1, &zero);
      std::vector<double> junk(def.output_names.size(), -123.0);
      h5::writeRows(f.id(), "outputs/values", h5::Type::F64, i, 1, junk.data());
    }
    h5::removeLink(f.id(), "trajectories/2");
    h5::removeLink(f.id(), "statistics");
  }
  StudyOptions o = quietOptions(cut, 2);
  o.resume = true;
  const StudyReport rep = runStudy(def, o);
  EXPECT_EQ(rep.ran, lost.size());
  EXPECT_EQ(rep.already_done, 30u - lost.size());
  EXPECT_TRUE(test::sameStudies(full, cut, test::isWallTime));
}

TEST(Study, AnExistingFileIsRefusedWithoutResumeOrForceAndAMismatchIsRefusedOnResume) {
  const StudyDefinition def = makeStudy(kMc + "bungee.toml", kMc + "bungee.disp.toml", 1, 3);
  const std::string f = tmp("s.h5");
  (void)runStudy(def, quietOptions(f, 1));
  EXPECT_THAT([&] { (void)runStudy(def, quietOptions(f, 1)); },
              ThrowsMessage<ConfigError>(HasSubstr(f + ": expected a new results file, found an existing one (use --resume")));
  StudyOptions force = quietOptions(f, 1);
  force.force = true;
  EXPECT_EQ(runStudy(def, force).ran, 3u);
  StudyOptions resume = quietOptions(f, 1);
  resume.resume = true;
  EXPECT_EQ(runStudy(def, resume).ran, 0u);  // complete: nothing to run, statistics recomputed
  const StudyDefinition other = makeStudy(kMc + "bungee.toml", kMc + "bungee.disp.toml", 2, 3);
  EXPECT_THAT([&] { (void)runStudy(other, resume); }, ThrowsMessage<ConfigError>(HasSubstr("the same --seed")));
  StudyOptions other_keep = resume;
  other_keep.keep_trajectories = 2;
  EXPECT_THAT([&] { (void)runStudy(def, other_keep); }, ThrowsMessage<ConfigError>(HasSubstr("the same --keep-trajectories")));
  StudyOptions other_rate = resume;
  other_rate.trajectory_rate = 7.0;
  EXPECT_THAT([&] { (void)runStudy(def, other_rate); }, ThrowsMessage<ConfigError>(HasSubstr("the same --trajectory-rate")));
  const StudyDefinition longer = makeStudy(kMc + "bungee.toml", kMc + "bungee.disp.toml", 1, 4);
  EXPECT_THAT([&] { (void)runStudy(longer, resume); }, ThrowsMessage<ConfigError>(HasSubstr("the same --runs")));
  std::ofstream(tmp("not.h5")) << "not an HDF5 file";
  StudyOptions junk = quietOptions(tmp("not.h5"), 1);
  std::ofstream(junk.out) << "not an HDF5 file";
  junk.resume = true;
  EXPECT_THAT([&] { (void)runStudy(def, junk); }, ThrowsMessage<ConfigError>(HasSubstr("HDF5 cannot open")));
}

TEST(Study, EveryDatasetHasUnitsAndTheStatisticsAreThoseOfTheOkRows) {
  const StudyDefinition def = makeStudy(kMc + "bungee.toml", kMc + "bungee.disp.toml", 9, 25);
  const std::string f = tmp("s.h5");
  StudyOptions o = quietOptions(f, 2);
  o.keep_trajectories = 4;
  o.trajectory_rate = 50.0;
  (void)runStudy(def, o);
  OpenFile file(f);
  std::vector<std::string> all;
  test::listDatasets(file.id(), "", all);
  for (const std::string& p : all) {
    h5::Handle d = h5::openDataset(file.id(), p);
    EXPECT_TRUE(h5::hasAttribute(d.id(), "units")) << p;
  }
  EXPECT_EQ(h5::listGroup(file.id(), "trajectories"), (std::vector<std::string>{"0", "1", "2", "3"}));
  // Kept trajectories at 50 Hz: t = 0, 0.02, …, 1.5.
  const auto t = h5::readDoubles(file.id(), "trajectories/1/t");
  ASSERT_EQ(t.size(), 76u);
  EXPECT_NEAR(t[10], 0.2, 1e-12);
  // Downsampling picks the 1 ms samples of the full run (the grids coincide every 20 samples).
  RunOptions full;
  full.full_trajectory = true;
  const RunResult r1 = executeRun(def, 1, drawRunInputs(def, 1), full);
  const auto tension = h5::readDoubles(file.id(), "trajectories/1/lines/cord/tension");
  const int col = r1.trajectory.column("cord.tension");
  for (std::size_t k = 0; k < t.size(); ++k)
    EXPECT_NEAR(tension[k], r1.trajectory.at(20 * k, static_cast<std::size_t>(col)), 1e-9 * (1.0 + std::abs(tension[k]))) << k;
  // The envelope mean at a sample is the mean over the kept runs.
  const auto env = h5::readDoubles(file.id(), "statistics/envelopes/lines/cord/tension/mean");
  double s = 0;
  for (int run = 0; run < 4; ++run)
    s += h5::readDoubles(file.id(), "trajectories/" + std::to_string(run) + "/lines/cord/tension")[60];
  EXPECT_NEAR(env[60], s / 4, 1e-9 * std::abs(s));
  // /statistics/outputs/<name> are the moments of the ok rows of /outputs/values.
  std::vector<hsize_t> dims;
  const auto values = h5::readDoubles(file.id(), "outputs/values", &dims);
  const auto names = h5::readStrings(file.id(), "outputs/names");
  for (std::size_t c = 0; c < names.size(); ++c) {
    std::vector<double> col_values;
    for (std::size_t r = 0; r < dims[0]; ++r) col_values.push_back(values[r * dims[1] + c]);
    const analysis::Moments m = analysis::computeMoments(col_values);
    h5::Handle g = h5::openGroup(file.id(), "statistics/outputs/" + names[c]);
    EXPECT_EQ(h5::readDoubles(g.id(), "mean")[0], m.mean) << names[c];
    EXPECT_EQ(h5::readDoubles(g.id(), "std")[0], m.std) << names[c];
    EXPECT_EQ(h5::readDoubles(g.id(), "n")[0], 25.0);
  }
}

TEST(StudyFile, KeyTimeUnionIsIndependentOfTheOrderRunsFinishIn) {
  // Events fire by name; a run that does not reach one leaves NaN. Two writers that see the runs in
  // different orders (as threads would) end with the same table.
  const StudyDefinition def = makeStudy(kMc + "bungee.toml", kMc + "bungee.disp.toml", 1, 4);
  auto result = [&](std::size_t i, std::vector<KeyTime> kt) {
    RunResult r;
    r.index = i;
    r.ok = true;
    r.key_times = std::move(kt);
    r.outputs.assign(def.output_names.size(), 1.0);
    return r;
  };
  auto make = [&](const std::string& path, const std::vector<std::vector<std::size_t>>& batches) {
    const std::vector<double> inputs = drawAllInputs(def);
    auto f = StudyFile::create(path, def, inputs, {}, "now");
    const std::vector<RunResult> all{result(0, {{"deploy", 1.0}, {"line_stretch", 1.5}, {"full_open", 2.5}}),
                                     result(1, {{"deploy", 1.1}, {"full_open", 2.7}}),  // line_stretch not reached
                                     result(2, {{"deploy", 0.9}, {"cut", 0.95}, {"line_stretch", 1.4}}), result(3, {})};
    for (const auto& b : batches) {
      std::vector<RunResult> batch;
      for (std::size_t i : b) batch.push_back(all[i]);
      f->writeBatch(batch);
    }
    analysis::StudyStatistics st;
    f->finish("then", test::statisticsStep(&st));
    return st;
  };
  const std::string a = tmp("a.h5"), b = tmp("b.h5");
  const analysis::StudyStatistics sa = make(a, {{0}, {1}, {2, 3}});
  const analysis::StudyStatistics sb = make(b, {{3, 2}, {1}, {0}});
  EXPECT_TRUE(test::sameStudies(a, b, test::isWallTime));
  OpenFile file(a);
  // Ordered by the first run that reaches them, then by time in it: run 0 gives deploy, line_stretch,
  // full_open; cut first appears in run 2.
  EXPECT_EQ(h5::readStrings(file.id(), "keytimes/names"),
            (std::vector<std::string>{"deploy", "line_stretch", "full_open", "cut"}));
  const auto t = h5::readDoubles(file.id(), "keytimes/time");
  EXPECT_EQ(t[1 * 4 + 0], 1.1);
  EXPECT_TRUE(std::isnan(t[1 * 4 + 1]));
  EXPECT_TRUE(std::isnan(t[3 * 4 + 0]));
  EXPECT_EQ(t[2 * 4 + 3], 0.95);
  ASSERT_EQ(sa.keytimes.size(), 4u);
  EXPECT_EQ(sa.keytimes[0].summary.moments.n, 3u);
  EXPECT_DOUBLE_EQ(sa.keytimes[0].summary.moments.mean, (1.0 + 1.1 + 0.9) / 3);
  EXPECT_EQ(sa.keytimes[1].summary.moments.n, 2u);
  EXPECT_EQ(sb.keytimes[3].name, "cut");
}

TEST(Study, KeyTimesOfRealEventsFollowTheirClosedFormsRunByRun) {
  // tests/configs/mc/bungee_events.toml: three events whose instants are known in closed form for every
  // sampled mass m, stiffness k and cord length L (a vertical drop: tests/configs/mc/vertical.disp.toml).
  const StudyDefinition def = makeStudy(kMc + "bungee_events.toml", kMc + "vertical.disp.toml", 21, 33);
  const std::string f = tmp("s.h5");
  const StudyReport rep = runStudy(def, quietOptions(f, 2));
  ASSERT_EQ(rep.ok, 33u);
  OpenFile file(f);
  EXPECT_EQ(h5::readStrings(file.id(), "keytimes/names"),
            (std::vector<std::string>{"cord_taut", "three_metres_down", "heavy_load"}));
  std::vector<hsize_t> dims;
  const auto t = h5::readDoubles(file.id(), "keytimes/time", &dims);
  const auto vel = h5::readDoubles(file.id(), "keytimes/velocity");
  const auto in = h5::readDoubles(file.id(), "inputs/values");
  ASSERT_EQ(dims, (std::vector<hsize_t>{33, 3}));
  const double g = 9.80665, F = 1100.0;
  // The events are located by root finding on dopri5's dense output (rtol 1e-10): 1e-7 s is far above its error.
  constexpr double kTimeTol = 1e-7;
  std::size_t reached = 0, checked = 0;
  double worst = 0.0;
  for (std::size_t i = 0; i < 33; ++i) {
    const double m = in[3 * i], k = in[3 * i + 1], L = in[3 * i + 2];
    const double t1 = std::sqrt(2 * L / g), v1 = g * t1, w = std::sqrt(k / m), xeq = m * g / k;
    const double C = std::hypot(xeq, v1 / w), ph = std::atan(xeq * w / v1), peak = k * (xeq + C);
    EXPECT_NEAR(t[3 * i + 0], t1, kTimeTol) << "cord_taut, run " << i;
    worst = std::max({worst, std::abs(t[3 * i + 0] - t1), std::abs(t[3 * i + 1] - std::sqrt(6.0 / g))});
    EXPECT_NEAR(t[3 * i + 1], std::sqrt(6.0 / g), kTimeTol) << "three_metres_down, run " << i;
    EXPECT_NEAR(vel[(3 * i + 1) * 3 + 1], -std::sqrt(6.0 * g), 1e-6) << "its velocity, run " << i;
    if (std::abs(peak - F) < 0.1) continue;  // too close to call
    ++checked;
    if (peak > F) {
      ++reached;
      const double th = t1 + (std::asin((F / k - xeq) / C) + ph) / w;
      EXPECT_NEAR(t[3 * i + 2], th, kTimeTol) << "heavy_load, run " << i;
      worst = std::max(worst, std::abs(t[3 * i + 2] - th));
    } else {
      EXPECT_TRUE(std::isnan(t[3 * i + 2])) << "heavy_load is out of reach in run " << i << " (peak " << peak << " N)";
    }
  }
  EXPECT_GT(reached, 0u);
  EXPECT_LT(reached, checked);  // some runs do not reach it: NaN where not reached
  // Statistics over the runs that reached each event; the impact-style output is the body's speed there.
  h5::Handle g3 = h5::openGroup(file.id(), "statistics/keytimes/heavy_load");
  std::size_t n_heavy = 0;
  for (std::size_t i = 0; i < 33; ++i) n_heavy += std::isfinite(t[3 * i + 2]);
  EXPECT_EQ(h5::readDoubles(g3.id(), "n")[0], static_cast<double>(n_heavy));
  const auto onames = h5::readStrings(file.id(), "outputs/names");
  const auto it = std::find(onames.begin(), onames.end(), "three_metres_down.speed");
  ASSERT_NE(it, onames.end());
  h5::Handle gs = h5::openGroup(file.id(), "statistics/outputs/three_metres_down.speed");
  EXPECT_NEAR(h5::readDoubles(gs.id(), "mean")[0], std::sqrt(6.0 * g), 1e-6);
  // The phases: differences of the key times, per run, with the first of two starts; NaN where not reached.
  EXPECT_EQ(h5::readStrings(file.id(), "phases/names"), (std::vector<std::string>{"taut_after_three_metres", "to_heavy_load"}));
  EXPECT_EQ(h5::readStrings(file.id(), "phases/start"),
            (std::vector<std::string>{"three_metres_down", "cord_taut,three_metres_down"}));
  const auto d = h5::readDoubles(file.id(), "phases/duration", &dims);
  ASSERT_EQ(dims, (std::vector<hsize_t>{33, 2}));
  std::vector<double> d0;
  for (std::size_t i = 0; i < 33; ++i) {
    EXPECT_EQ(d[2 * i], t[3 * i] - t[3 * i + 1]) << "run " << i;
    const double first = std::min(t[3 * i], t[3 * i + 1]);
    if (std::isfinite(t[3 * i + 2]))
      EXPECT_EQ(d[2 * i + 1], t[3 * i + 2] - first) << "run " << i;
    else
      EXPECT_TRUE(std::isnan(d[2 * i + 1])) << "run " << i;
    d0.push_back(d[2 * i]);
  }
  h5::Handle gp = h5::openGroup(file.id(), "statistics/phases/to_heavy_load");
  EXPECT_EQ(h5::readDoubles(gp.id(), "n")[0], static_cast<double>(n_heavy));
  h5::Handle gp0 = h5::openGroup(file.id(), "statistics/phases/taut_after_three_metres");
  EXPECT_DOUBLE_EQ(h5::readDoubles(gp0.id(), "mean")[0], std::accumulate(d0.begin(), d0.end(), 0.0) / 33.0);
  EXPECT_EQ(h5::readStringAttribute(h5::openDataset(gp0.id(), "mean").id(), "units"), "s");
  // A replayed run reports the same key times, bit for bit.
  for (std::size_t i : {0u, 8u, 32u}) {
    const RunResult r = executeRun(def, i, drawRunInputs(def, i), {});
    for (const KeyTime& kt : r.key_times) {
      const std::size_t c = kt.name == "cord_taut" ? 0 : kt.name == "three_metres_down" ? 1 : 2;
      EXPECT_EQ(kt.time, t[3 * i + c]) << kt.name << ", run " << i;
    }
  }
  // And one thread writes the same file as two.
  const std::string f1 = tmp("one.h5");
  (void)runStudy(def, quietOptions(f1, 1));
  EXPECT_TRUE(test::sameStudies(f, f1, test::isWallTime));
  RecordProperty("runs_reaching_heavy_load", static_cast<int>(reached));
  RecordProperty("worst_key_time_error_s", std::to_string(worst));
  std::printf("worst key-time error %.3g s over %zu runs; heavy_load reached in %zu of %zu\n", worst, std::size_t{33}, reached,
              checked);
}

TEST(Study, ARunPastItsWallTimeLimitFailsAndTheStudyStillFinishes) {
  // A limit of 1 ns: the simulator checks the clock every 64 steps, so every run (about 200 steps) stops at
  // its 64th step, whatever the machine's speed.
  const StudyDefinition def = makeStudy(kMc + "bungee.toml", kMc + "bungee.disp.toml", 4, 6);
  const std::string f = tmp("s.h5");
  StudyOptions o = quietOptions(f, 2);
  o.wall_limit = 1e-9;
  analysis::StudyStatistics statistics;
  o.finish_step = test::statisticsStep(&statistics);
  const StudyReport rep = runStudy(def, o);
  EXPECT_EQ(rep.failed, 6u);
  ASSERT_EQ(rep.failures.size(), 1u);
  EXPECT_THAT(rep.failures.begin()->first, HasSubstr("wall-time limit"));
  EXPECT_EQ(rep.failures.begin()->second, 6u);
  OpenFile file(f);
  const auto end = h5::readDoubles(file.id(), "status/end_time");
  for (double t : end) EXPECT_LT(t, 1.5);  // stopped early
  h5::Handle meta = h5::openGroup(file.id(), "meta");
  EXPECT_EQ(h5::readStringAttribute(meta.id(), "complete"), "true");
  EXPECT_EQ(statistics.ok, 0u);
}

TEST(Study, ARunThatReachesEndTimeBeforeItsEndEventFailsItsSimulatedTimeLimit) {
  // tests/configs/mc/bungee_landing.toml ends a run when the mass gets down to 93.9 m. Its lowest point is
  // 100 − L − (x_eq + C) (closed form, tests/configs/mc/bungee.toml): the runs whose lowest point is higher
  // never end, and fail at end_time.
  const StudyDefinition def = makeStudy(kMc + "bungee_landing.toml", kMc + "vertical.disp.toml", 8, 24);
  const std::string f = tmp("s.h5");
  const StudyReport rep = runStudy(def, quietOptions(f, 2));
  OpenFile file(f);
  const auto code = h5::readU8(file.id(), "status/code");
  const auto reason = h5::readStrings(file.id(), "status/reason");
  const auto end = h5::readDoubles(file.id(), "status/end_time");
  const auto in = h5::readDoubles(file.id(), "inputs/values");
  const double g = 9.80665;
  std::size_t ended = 0, limited = 0;
  for (std::size_t i = 0; i < 24; ++i) {
    const double m = in[3 * i], k = in[3 * i + 1], L = in[3 * i + 2];
    const double v1 = std::sqrt(2 * g * L), w = std::sqrt(k / m), xeq = m * g / k;
    const double lowest = 100.0 - L - (xeq + std::hypot(xeq, v1 / w));
    if (std::abs(lowest - 93.9) < 1e-4) continue;
    if (lowest < 93.9) {
      EXPECT_EQ(code[i], 1) << i << ": " << reason[i];
      EXPECT_LT(end[i], 1.5) << i;
      ++ended;
    } else {
      EXPECT_EQ(code[i], 2) << i;
      EXPECT_THAT(
          reason[i],
          HasSubstr("simulated-time limit: simulation.end_time = 1.5 s reached before an event that ends the run (deep)"));
      ++limited;
    }
  }
  EXPECT_GT(ended, 0u);
  EXPECT_GT(limited, 0u);
  EXPECT_EQ(rep.failed, limited);
}

TEST(Study, EverySampledRunHasItsOwnTurbulenceAndTheNominalRunTheConfigs) {
  std::ifstream in(kMc + "bungee.toml");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string model = ss.str() + R"(
[environment.wind.turbulence]
wind_speed_20ft = 5.0
airspeed = 10.0
reference_height = 50.0
seed = 7
)";
  std::ifstream din(kMc + "bungee.disp.toml");
  std::stringstream ds;
  ds << din.rdbuf();
  const StudyDefinition def = makeStudyFromStrings(model, "turbulent.toml", ds.str(), "d.toml", 3, 5);
  auto seedOf = [&](std::size_t run) {
    const StagedModel sm = makeRunModel(def, drawRunInputs(def, run), run);
    return sm.stages[0].model.wind.turbulence->params().seed;
  };
  EXPECT_EQ(seedOf(0), 7u);  // the nominal run is the config's run
  EXPECT_EQ(seedOf(1), turbulenceSeed(3, 1));
  EXPECT_NE(seedOf(1), seedOf(2));
  EXPECT_EQ(seedOf(2), seedOf(2));
  EXPECT_LT(seedOf(3), 9000000000000000ull);
  // Different realisations: the turbulent wind of runs 1 and 2 differs, and a run replayed gets its own again.
  const StagedModel a = makeRunModel(def, drawRunInputs(def, 1), 1), b = makeRunModel(def, drawRunInputs(def, 2), 2);
  const Vector3d wa = a.stages[0].model.wind.at(Vector3d(0, 50, 0), 0.5, 50.0),
                 wb = b.stages[0].model.wind.at(Vector3d(0, 50, 0), 0.5, 50.0);
  EXPECT_GT((wa - wb).norm(), 1e-6);
  EXPECT_EQ(wa, makeRunModel(def, drawRunInputs(def, 1), 1).stages[0].model.wind.at(Vector3d(0, 50, 0), 0.5, 50.0));
}

namespace {

// Study `def` written through a StudyFile as the driver writes it (batches of two runs, runs 0 … keep−1 kept at
// 50 Hz), its kept samples held up to `budget` bytes, and finished with the statistics. Returns the store as the
// finish step was handed it.
struct StoreSeen {
  bool attached = false;
  std::size_t runs = 0, bytes = 0, used = 0;
};
StoreSeen writeStudyWithStore(const StudyDefinition& def, const std::string& path, std::size_t budget, std::size_t keep) {
  StudyFileSettings s;
  s.keep_trajectories = static_cast<long>(keep);
  s.trajectory_interval = 0.02;
  s.sample_store_bytes = budget;
  const std::unique_ptr<StudyFile> file = StudyFile::create(path, def, drawAllInputs(def), s, "2026-12-25T00:00:00Z");
  std::vector<RunResult> batch;
  for (std::size_t i = 0; i < def.runs; ++i) {
    RunOptions ro;
    ro.keep_trajectory = i < keep;
    ro.trajectory_interval = s.trajectory_interval;
    batch.push_back(executeRun(def, i, drawRunInputs(def, i), ro));
    if (batch.size() == 2) {
      file->writeBatch(batch);
      batch.clear();
    }
  }
  file->writeBatch(batch);
  StoreSeen seen;
  file->finish("2026-12-25T00:00:01Z", [&](hid_t f, const SampleStore* st) {
    seen.attached = st == &file->samples();
    seen.runs = st ? st->runs() : 0;
    seen.bytes = st ? st->bytes() : 0;
    seen.used = st ? st->used() : 0;
    (void)analysis::writeStudyStatistics(f, st);
  });
  return seen;
}

}  // namespace

TEST(SampleStore, HoldsUncompressedChunksOnlyAndGivesBackTheirDoubles) {
  // 1-D and [N, 3], one chunk and several (4096 rows a chunk, the edge one padded): the values come back as given.
  for (std::size_t n : {1u, 1483u, 9000u})
    for (std::size_t width : {1u, 3u}) {
      std::vector<double> v(n * width);
      for (std::size_t k = 0; k < v.size(); ++k)
        v[k] = std::sin(0.37 * static_cast<double>(k)) * 1e3 + 1e-9 * static_cast<double>(k);
      std::vector<hsize_t> dims{n};
      if (width > 1) dims.push_back(width);
      // The quaternion and the parachute's codes have no envelope: not copied (nor counted).
      const std::vector<h5::PackedDataset> run{
          h5::packCompressedDoubles("t", {n}, v.data(), "s", h5::Compression::None),
          h5::packCompressedDoubles("bodies/b/quaternion", dims, v.data(), "1", h5::Compression::None),
          h5::packCompressedDoubles("bodies/b/x", dims, v.data(), "m", h5::Compression::None),
          h5::packCompressedDoubles("parachutes/p/phase", {n}, v.data(), "1", h5::Compression::None),
          h5::packCompressedDoubles("parachutes/p/reef_stage", {n}, v.data(), "1", h5::Compression::None)};
      SampleStore store(std::size_t{1} << 30);
      ASSERT_TRUE(store.keep(7, run));
      EXPECT_EQ(store.used(), (n + v.size()) * 8 / 64 * 64 + ((n + v.size()) * 8 % 64 ? 64 : 0));
      const auto* held = store.find(7);
      ASSERT_NE(held, nullptr);
      const SampleStore::Dataset* p = SampleStore::dataset(*held, "bodies/b/x");
      ASSERT_NE(p, nullptr);
      EXPECT_EQ(p->units, "m");
      EXPECT_EQ(p->dims, dims);
      ASSERT_EQ(p->size, v.size());
      EXPECT_EQ(std::memcmp(p->values, v.data(), v.size() * 8), 0) << n << " rows, width " << width;
      const SampleStore::Dataset* t = SampleStore::dataset(*held, "t");
      ASSERT_NE(t, nullptr);
      EXPECT_EQ(std::memcmp(t->values, v.data(), n * 8), 0);
      EXPECT_EQ(SampleStore::dataset(*held, "bodies/b/y"), nullptr);
      for (const char* not_held : {"bodies/b/quaternion", "parachutes/p/phase", "parachutes/p/reef_stage"})
        EXPECT_EQ(SampleStore::dataset(*held, not_held), nullptr) << not_held;
      EXPECT_EQ(held->size(), 2u);
      EXPECT_EQ(store.find(6), nullptr);
    }
  // Compressed chunks are not the doubles: not held.
  const std::vector<double> v(100000, 1.5);
  for (h5::Compression c : {h5::Compression::Rle, h5::Compression::Deflate}) {
    SampleStore store(std::size_t{1} << 30);
    EXPECT_FALSE(store.keep(0, {h5::packCompressedDoubles("x", {100}, v.data(), "m", c)}));
    EXPECT_EQ(store.runs(), 0u);
    EXPECT_EQ(store.find(0), nullptr);
  }
  // The budget bounds the memory mapped: runs of 800 kB into 2 MB, two held, the others not; one held again
  // replaces itself.
  const std::vector<h5::PackedDataset> one{h5::packCompressedDoubles("x", {100000}, v.data(), "m", h5::Compression::None)};
  SampleStore store(std::size_t{2} << 20);
  for (std::size_t r = 0; r < 5; ++r) {
    EXPECT_EQ(store.keep(r, one), r < 2) << r;
    EXPECT_LE(store.bytes(), store.budget());
    EXPECT_LE(store.used(), store.bytes());
  }
  EXPECT_EQ(store.runs(), 2u);
  EXPECT_NE(store.find(1), nullptr);
  EXPECT_EQ(store.find(2), nullptr);
  EXPECT_FALSE(store.keep(1, one));  // dropped, and no room for it again (its memory stays counted)
  EXPECT_EQ(store.find(1), nullptr);
  EXPECT_EQ(store.runs(), 1u);
  SampleStore none(0);
  EXPECT_FALSE(none.keep(0, one));
  EXPECT_EQ(none.bytes(), 0u);
}

TEST(Study, EnvelopesFromTheStoreEqualThoseReadBackToTheBitWhateverTheBudget) {
  // The same study with every kept run held, none (a zero budget: everything read back) and two of six (the
  // others read): the same file, /statistics/envelopes included, byte for byte.
  const StudyDefinition def = makeStudy(kMc + "bungee.toml", kMc + "bungee.disp.toml", 3, 9);
  const std::string all = tmp("all.h5"), none = tmp("none.h5"), some = tmp("some.h5");
  const StoreSeen a = writeStudyWithStore(def, all, SampleStore::kDefaultBudget, 6);
  EXPECT_TRUE(a.attached);
  EXPECT_EQ(a.runs, 6u);  // every kept run (all ok)
  ASSERT_GT(a.bytes, 0u);
  const StoreSeen n = writeStudyWithStore(def, none, 0, 6);
  EXPECT_TRUE(n.attached);
  EXPECT_EQ(n.runs, 0u);
  const std::size_t per_run = a.used / a.runs, budget = per_run * 2 + per_run / 2;  // the runs are the same length
  const StoreSeen s = writeStudyWithStore(def, some, budget, 6);
  EXPECT_EQ(s.runs, 2u);
  EXPECT_LE(s.bytes, budget);
  {
    OpenFile f(all);
    EXPECT_EQ(h5::readDoubles(f.id(), "statistics/envelopes/runs"), (std::vector<double>{0, 1, 2, 3, 4, 5}));
    EXPECT_GT(h5::listGroup(f.id(), "statistics/envelopes").size(), 2u);
  }
  EXPECT_TRUE(test::sameStudies(all, none, test::isWallTime));
  EXPECT_TRUE(test::sameStudies(all, some, test::isWallTime));
  // The driver's option: a study with the store equals one without, and a resumed one (its first session's runs
  // read back, the second's held) equals both.
  const std::string with = tmp("with.h5"), without = tmp("without.h5"), resumed = tmp("resumed.h5");
  StudyOptions o = quietOptions(with, 2);
  o.keep_trajectories = -1;
  (void)runStudy(def, o);
  o.out = without;
  o.envelope_memory = 0;
  (void)runStudy(def, o);
  EXPECT_TRUE(test::sameStudies(with, without, test::isWallTime));
  o.out = resumed;
  o.envelope_memory = SampleStore::kDefaultBudget;
  (void)runStudy(def, o);
  {
    h5::Handle f(H5Fopen(resumed.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
    for (std::size_t i : {2u, 5u, 8u}) {
      const std::uint8_t zero = 0;
      h5::writeRows(f.id(), "status/code", h5::Type::U8, i, 1, &zero);
    }
    h5::removeLink(f.id(), "statistics");
  }
  o.resume = true;
  EXPECT_EQ(runStudy(def, o).ran, 3u);
  EXPECT_TRUE(test::sameStudies(with, resumed, test::isWallTime));
}
