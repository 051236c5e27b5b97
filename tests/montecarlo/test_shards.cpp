// Studies in parts, in process: the bytes a rank sends for a run (montecarlo/run_codec), shards of a study
// (--shard k/N) and their merge (montecarlo/merge): the merged file equals the single study's bit for bit
// (inputs, status, outputs, key times, trajectories and /statistics), and shards that are not of one
// study are refused with the files and the field named.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <set>

#include "core/errors.hpp"
#include "montecarlo/driver.hpp"
#include "montecarlo/merge.hpp"
#include "montecarlo/run_codec.hpp"
#include "montecarlo/study.hpp"
#include "montecarlo/study_file.hpp"
#include "tests/support/study_compare.hpp"
#include "tests/support/study_run.hpp"

using namespace ppsim;
using ppsim::test::OpenFile;
using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

namespace {

const std::string kMc = std::string(PPSIM_SOURCE_DIR) + "/tests/configs/mc/";

std::string tmp(const std::string& name) {
  const std::string p =
      ::testing::TempDir() + "/shards_" + ::testing::UnitTest::GetInstance()->current_test_info()->name() + "_" + name;
  std::filesystem::remove(p);
  std::filesystem::remove(p + ".partial");
  return p;
}

StudyOptions options(const std::string& out, std::size_t shard = 0, std::size_t shards = 0) {
  StudyOptions o;
  o.out = out;
  o.threads = 2;
  o.progress = false;
  o.keep_trajectories = 7;
  o.flush_seconds = 0.0;
  o.shard = shard;
  o.shards = shards;
  o.finish_step = test::statisticsStep();
  return o;
}

// Runs shards 1 … N of `def` into files and returns their paths.
std::vector<std::string> runShards(const StudyDefinition& def, std::size_t n, const std::string& stem) {
  std::vector<std::string> paths;
  for (std::size_t k = 1; k <= n; ++k) {
    paths.push_back(tmp(stem + std::to_string(k) + ".h5"));
    (void)runStudy(def, options(paths.back(), k, n));
  }
  return paths;
}

MergeOptions mergeOptions(const std::vector<std::string>& in, const std::string& out) {
  MergeOptions m;
  m.inputs = in;
  m.out = out;
  m.threads = 2;
  m.finish_step = test::statisticsStep();
  return m;
}

void setAttribute(const std::string& path, const char* name, const std::string& value) {
  h5::Handle f(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
  h5::Handle meta = h5::openGroup(f.id(), "meta");
  h5::writeStringAttribute(meta.id(), name, value);
}

bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace

TEST(RunCodec, ARealRunRoundTripsBitForBit) {
  const StudyDefinition def = makeStudy(kMc + "bungee_events.toml", kMc + "vertical.disp.toml", 5, 4);
  RunOptions ro;
  ro.keep_trajectory = true;
  ro.trajectory_interval = 0.01;
  ro.compression = h5::Compression::Deflate;  // not the default: the codec carries it
  RunResult r = executeRun(def, 2, drawRunInputs(def, 2), ro);
  ASSERT_TRUE(r.ok) << r.reason;
  ASSERT_FALSE(r.packed.empty());
  r.reason = "a reason with\nline breaks and \0 bytes";
  r.outputs.push_back(std::numeric_limits<double>::quiet_NaN());
  r.outputs.push_back(-0.0);
  codec::Writer w;
  codec::putRun(w, r);
  codec::putRun(w, r);  // two in one message
  codec::Reader in(w.bytes().data(), w.bytes().size());
  for (int twice = 0; twice < 2; ++twice) {
    const RunResult b = codec::getRun(in);
    EXPECT_EQ(b.index, r.index);
    EXPECT_EQ(b.ok, r.ok);
    EXPECT_EQ(b.reason, r.reason);
    EXPECT_TRUE(sameBits(b.wall_time, r.wall_time));
    EXPECT_TRUE(sameBits(b.end_time, r.end_time));
    EXPECT_EQ(b.steps, r.steps);
    EXPECT_EQ(b.rhs_evaluations, r.rhs_evaluations);
    EXPECT_EQ(b.other_evaluations, r.other_evaluations);
    EXPECT_EQ(b.stream, r.stream);
    ASSERT_EQ(b.outputs.size(), r.outputs.size());
    for (std::size_t k = 0; k < r.outputs.size(); ++k) EXPECT_TRUE(sameBits(b.outputs[k], r.outputs[k])) << k;
    ASSERT_EQ(b.key_times.size(), r.key_times.size());
    for (std::size_t k = 0; k < r.key_times.size(); ++k) {
      EXPECT_EQ(b.key_times[k].name, r.key_times[k].name);
      EXPECT_TRUE(sameBits(b.key_times[k].time, r.key_times[k].time));
      EXPECT_EQ(b.key_times[k].body, r.key_times[k].body);
      for (int j = 0; j < 3; ++j) {
        EXPECT_TRUE(sameBits(b.key_times[k].position[j], r.key_times[k].position[j]));
        EXPECT_TRUE(sameBits(b.key_times[k].velocity[j], r.key_times[k].velocity[j]));
      }
    }
    EXPECT_EQ(b.has_trajectory, r.has_trajectory);
    ASSERT_EQ(b.packed.size(), r.packed.size());
    for (std::size_t k = 0; k < r.packed.size(); ++k) {
      EXPECT_EQ(b.packed[k].path, r.packed[k].path);
      EXPECT_EQ(b.packed[k].dims, r.packed[k].dims);
      EXPECT_EQ(b.packed[k].chunk, r.packed[k].chunk);
      EXPECT_EQ(b.packed[k].units, r.packed[k].units);
      EXPECT_EQ(b.packed[k].compression, h5::Compression::Deflate);
      EXPECT_EQ(b.packed[k].offsets, r.packed[k].offsets);
      EXPECT_EQ(b.packed[k].chunks, r.packed[k].chunks);
      EXPECT_EQ(b.packed[k].masks, r.packed[k].masks);
    }
  }
  EXPECT_TRUE(in.atEnd());
  RecordProperty("message_bytes", static_cast<int>(w.bytes().size()));
}

TEST(RunCodec, ATruncatedOrCorruptMessageThrows) {
  const StudyDefinition def = makeStudy(kMc + "bungee.toml", kMc + "bungee.disp.toml", 5, 2);
  const RunResult r = executeRun(def, 1, drawRunInputs(def, 1), {});
  codec::Writer w;
  codec::putRun(w, r);
  const std::vector<unsigned char> all = w.bytes();
  for (std::size_t cut : {std::size_t{0}, std::size_t{5}, all.size() / 2, all.size() - 1}) {
    codec::Reader in(all.data(), cut);
    EXPECT_THROW((void)codec::getRun(in), std::runtime_error) << cut;
  }
  std::vector<unsigned char> bad = all;
  const std::uint64_t huge = ~std::uint64_t{0};
  std::memcpy(bad.data() + 9, &huge, sizeof huge);  // the reason's length, after the index and ok
  codec::Reader in(bad.data(), bad.size());
  EXPECT_THAT([&] { (void)codec::getRun(in); }, ThrowsMessage<std::runtime_error>(HasSubstr("runs past the end")));
}

TEST(Shard, AShardRunsOnlyItsRunsAndIsMarked) {
  const StudyDefinition def = makeStudy(kMc + "bungee.toml", kMc + "bungee.disp.toml", 9, 11);
  const std::string f = tmp("s.h5");
  analysis::StudyStatistics statistics;
  StudyOptions o = options(f, 2, 3);
  o.finish_step = test::statisticsStep(&statistics);
  const StudyReport rep = runStudy(def, o);
  EXPECT_EQ(rep.shard_runs, 4u);  // 1, 4, 7, 10
  EXPECT_EQ(rep.ok, 4u);
  OpenFile file(f);
  const auto code = h5::readU8(file.id(), "status/code");
  for (std::size_t i = 0; i < code.size(); ++i) EXPECT_EQ(code[i] != 0, i % 3 == 1) << i;
  h5::Handle meta = h5::openGroup(file.id(), "meta");
  EXPECT_EQ(h5::readStringAttribute(meta.id(), "shard"), "2/3");
  EXPECT_EQ(h5::readU64Attribute(meta.id(), "shard_index"), 2u);
  EXPECT_EQ(h5::readU64Attribute(meta.id(), "shard_count"), 3u);
  EXPECT_EQ(h5::readStringAttribute(meta.id(), "complete"), "true");
  EXPECT_EQ(statistics.ok, 4u);
  EXPECT_EQ(statistics.not_run, 7u);
  // Every row the shard holds equals the row of the whole study.
  const std::string whole = tmp("whole.h5");
  (void)runStudy(def, options(whole));
  OpenFile w(whole);
  std::vector<hsize_t> dims;
  const auto a = h5::readDoubles(file.id(), "outputs/values", &dims), b = h5::readDoubles(w.id(), "outputs/values");
  for (std::size_t i = 1; i < code.size(); i += 3)
    for (std::size_t k = 0; k < dims[1]; ++k) EXPECT_EQ(a[i * dims[1] + k], b[i * dims[1] + k]) << i;
}

TEST(Shard, ResumeNeedsTheSameShardAndABadShardIsRefused) {
  const StudyDefinition def = makeStudy(kMc + "bungee.toml", kMc + "bungee.disp.toml", 9, 6);
  const std::string f = tmp("s.h5");
  (void)runStudy(def, options(f, 1, 2));
  StudyOptions other = options(f, 2, 2);
  other.resume = true;
  EXPECT_THAT([&] { (void)runStudy(def, other); },
              ThrowsMessage<ConfigError>(HasSubstr("expected a study made with the same --shard to resume, found shard 1/2 "
                                                   "where this is shard 2/2")));
  StudyOptions whole = options(f);
  whole.resume = true;
  EXPECT_THAT([&] { (void)runStudy(def, whole); }, ThrowsMessage<ConfigError>(HasSubstr("where this is a whole study")));
  StudyOptions same = options(f, 1, 2);
  same.resume = true;
  EXPECT_EQ(runStudy(def, same).ran, 0u);
  EXPECT_THAT([&] { (void)runStudy(def, options(tmp("bad.h5"), 3, 2)); },
              ThrowsMessage<ConfigError>(HasSubstr("--shard: expected k/N with 1 <= k <= N, found 3/2")));
}

TEST(Merge, ShardsMergeToTheSingleStudyBitForBit) {
  // Key times some runs do not reach (heavy_load), kept trajectories in every shard; and a study with
  // failed runs (diverged, rejected by the config) and Latin hypercube rows.
  struct Case {
    const char *config, *disp;
    std::size_t runs, shards;
  };
  for (const Case& c :
       {Case{"bungee_events.toml", "vertical.disp.toml", 23, 3}, Case{"spring_rk4.toml", "diverge.disp.toml", 24, 4}}) {
    const StudyDefinition def = makeStudy(kMc + c.config, kMc + c.disp, 21, c.runs);
    const std::string single = tmp(std::string(c.config) + "single.h5"), merged = tmp(std::string(c.config) + "merged.h5");
    const StudyReport whole = runStudy(def, options(single));
    std::vector<std::string> parts = runShards(def, c.shards, c.config);
    std::reverse(parts.begin(), parts.end());  // any order
    const MergeReport rep = mergeShards(mergeOptions(parts, merged));
    EXPECT_TRUE(rep.complete);
    EXPECT_EQ(rep.ok, whole.ok) << c.config;
    EXPECT_EQ(rep.failed, whole.failed) << c.config;
    EXPECT_FALSE(std::filesystem::exists(merged + ".partial"));
    const ::testing::AssertionResult same = test::sameStudies(single, merged, test::isWallTime);
    EXPECT_TRUE(same) << c.config;
    RecordProperty(std::string(c.config) + "_compared", same.message());
    OpenFile m(merged);
    EXPECT_TRUE(h5::exists(m.id(), "statistics/envelopes/t"));
    h5::Handle meta = h5::openGroup(m.id(), "meta");
    EXPECT_EQ(h5::readStringAttribute(meta.id(), "complete"), "true");
    EXPECT_FALSE(h5::hasAttribute(meta.id(), "shard"));
    EXPECT_EQ(h5::readU64Attribute(meta.id(), "merged_shard_count"), c.shards);
    if (std::string(c.disp) == "diverge.disp.toml") {
      EXPECT_GT(rep.failed, 0u);
    }
  }
}

TEST(Merge, ShardsOfDifferentSeedsOrConfigsAreRefusedNamingFilesAndField) {
  const StudyDefinition def = makeStudy(kMc + "bungee.toml", kMc + "bungee.disp.toml", 1, 8);
  const StudyDefinition seed2 = makeStudy(kMc + "bungee.toml", kMc + "bungee.disp.toml", 2, 8);
  const StudyDefinition fast = makeStudy(kMc + "bungee_fast.toml", kMc + "bungee.disp.toml", 1, 8);
  const StudyDefinition runs9 = makeStudy(kMc + "bungee.toml", kMc + "bungee.disp.toml", 1, 9);
  const std::string a = tmp("a.h5"), b = tmp("b.h5"), c = tmp("c.h5"), d = tmp("d.h5"), out = tmp("out.h5");
  (void)runStudy(def, options(a, 1, 2));
  (void)runStudy(seed2, options(b, 2, 2));
  (void)runStudy(fast, options(c, 2, 2));
  (void)runStudy(runs9, options(d, 2, 2));
  EXPECT_THAT(
      [&] {
        (void)mergeShards(mergeOptions({a, b}, out));
      },
      ThrowsMessage<ConfigError>(
          AllOf(HasSubstr("cannot merge " + a + " and " + b), HasSubstr("seed differs (1 in " + a + ", 2 in " + b + ")"))));
  EXPECT_THAT(
      [&] {
        (void)mergeShards(mergeOptions({a, c}, out));
      },
      ThrowsMessage<ConfigError>(
          AllOf(HasSubstr("cannot merge " + a + " and " + c), HasSubstr("model config (its text) differs"))));
  EXPECT_THAT(
      [&] {
        (void)mergeShards(mergeOptions({a, d}, out));
      },
      ThrowsMessage<ConfigError>(HasSubstr("runs differs (8 in " + a + ", 9 in " + d + ")")));
  // Another shard count, and another ppsim version (both shards say so: the merge refuses to recompute).
  const std::string e = tmp("e.h5");
  (void)runStudy(def, options(e, 2, 3));
  EXPECT_THAT(
      [&] {
        (void)mergeShards(mergeOptions({a, e}, out));
      },
      ThrowsMessage<ConfigError>(HasSubstr("shard count (N of --shard k/N) differs (2 in " + a + ", 3 in " + e + ")")));
  const std::string v1 = tmp("v1.h5"), v2 = tmp("v2.h5");
  std::filesystem::copy_file(a, v1);
  (void)runStudy(def, options(v2, 2, 2));
  setAttribute(v1, "ppsim_version", "0.0.1");
  EXPECT_THAT(
      [&] {
        (void)mergeShards(mergeOptions({v1, v2}, out));
      },
      ThrowsMessage<ConfigError>(HasSubstr("ppsim version differs (0.0.1 in " + v1)));
  setAttribute(v2, "ppsim_version", "0.0.1");
  EXPECT_THAT(
      [&] {
        (void)mergeShards(mergeOptions({v1, v2}, out));
      },
      ThrowsMessage<ConfigError>(HasSubstr("its shards were made by ppsim 0.0.1 and this is ppsim " PPSIM_VERSION)));
  EXPECT_FALSE(std::filesystem::exists(out));
  EXPECT_FALSE(std::filesystem::exists(out + ".partial"));
}

TEST(Merge, OverlappingShardsAreRefused) {
  const StudyDefinition def = makeStudy(kMc + "bungee.toml", kMc + "bungee.disp.toml", 1, 8);
  const std::string a = tmp("a.h5"), b = tmp("b.h5"), a2 = tmp("a2.h5"), out = tmp("out.h5");
  (void)runStudy(def, options(a, 1, 2));
  (void)runStudy(def, options(b, 2, 2));
  std::filesystem::copy_file(a, a2);
  EXPECT_THAT(
      [&] {
        (void)mergeShards(mergeOptions({a, b, a2}, out));
      },
      ThrowsMessage<ConfigError>(HasSubstr("cannot merge " + a + " and " + a2 + ": both are shard 1/2 (overlapping run sets")));
  // Two whole studies overlap everywhere.
  const std::string w1 = tmp("w1.h5"), w2 = tmp("w2.h5");
  (void)runStudy(def, options(w1));
  std::filesystem::copy_file(w1, w2);
  EXPECT_THAT(
      [&] {
        (void)mergeShards(mergeOptions({w1, w2}, out));
      },
      ThrowsMessage<ConfigError>(HasSubstr("both are a whole study (no --shard)")));
  // A shard file that holds a run of another shard.
  {
    h5::Handle f(H5Fopen(b.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
    const std::uint8_t ok = 1;
    h5::writeRows(f.id(), "status/code", h5::Type::U8, 4, 1, &ok);
  }
  EXPECT_THAT(
      [&] {
        (void)mergeShards(mergeOptions({a, b}, out));
      },
      ThrowsMessage<ConfigError>(HasSubstr(b + ": holds run 4, which is not in its shard 2/2")));
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(Merge, AMissingShardIsRefusedOrMergedIncompleteAndResumeCompletesIt) {
  const StudyDefinition def = makeStudy(kMc + "bungee_events.toml", kMc + "vertical.disp.toml", 4, 14);
  const std::vector<std::string> parts = runShards(def, 3, "p");
  const std::string out = tmp("out.h5"), single = tmp("single.h5");
  // Shard 2 lacks two of its runs as well (an interrupted shard): 1, 4, 7, 10, 13 and 5 are missing.
  {
    h5::Handle f(H5Fopen(parts[2].c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
    const std::uint8_t none = 0;
    h5::writeRows(f.id(), "status/code", h5::Type::U8, 5, 1, &none);
  }
  EXPECT_THAT(
      [&] {
        (void)mergeShards(mergeOptions({parts[0], parts[2]}, out));
      },
      ThrowsMessage<ConfigError>(
          AllOf(HasSubstr("the shards lack 6 of the 14 runs (no file of shard 2 of 3): runs 1, 4-5, 7, 10, 13"),
                HasSubstr("--allow-incomplete"))));
  EXPECT_FALSE(std::filesystem::exists(out));
  MergeOptions m = mergeOptions({parts[0], parts[2]}, out);
  m.allow_incomplete = true;
  const MergeReport rep = mergeShards(m);
  EXPECT_FALSE(rep.complete);
  EXPECT_EQ(rep.missing_shards, std::vector<std::size_t>{2});
  EXPECT_EQ(rep.missing_runs, (std::vector<std::size_t>{1, 4, 5, 7, 10, 13}));
  {
    OpenFile f(out);
    h5::Handle meta = h5::openGroup(f.id(), "meta");
    EXPECT_EQ(h5::readStringAttribute(meta.id(), "complete"), "false");
    EXPECT_FALSE(h5::exists(f.id(), "statistics"));
  }
  StudyOptions resume = options(out);
  resume.resume = true;
  const StudyReport r = runStudy(def, resume);
  EXPECT_EQ(r.ran, 6u);
  (void)runStudy(def, options(single));
  EXPECT_TRUE(test::sameStudies(single, out, test::isWallTime));
  // An existing output is replaced only with force.
  EXPECT_THAT([&] { (void)mergeShards(m); },
              ThrowsMessage<ConfigError>(HasSubstr(out + ": expected a new merged file, found an existing one (use --force")));
  m.force = true;
  EXPECT_EQ(mergeShards(m).missing_runs.size(), 6u);
  OpenFile f(out);
  h5::Handle meta = h5::openGroup(f.id(), "meta");
  EXPECT_EQ(h5::readStringAttribute(meta.id(), "complete"), "false");
}

TEST(Status, EvaluationCountsAreWrittenPlausibleAndSurviveMergeAndResume) {
  // dopri5 (FSAL: 6 new right-hand sides per attempted step, 7 on the first) and three located events.
  const StudyDefinition def = makeStudy(kMc + "bungee_events.toml", kMc + "vertical.disp.toml", 8, 9);
  const std::string single = tmp("single.h5"), merged = tmp("merged.h5");
  (void)runStudy(def, options(single));
  {
    OpenFile f(single);
    for (const char* table : {"status/rhs_evaluations", "status/other_evaluations"}) {
      ASSERT_TRUE(h5::exists(f.id(), table)) << table;
      h5::Handle d = h5::openDataset(f.id(), table);
      EXPECT_EQ(h5::readStringAttribute(d.id(), "units"), "1");
    }
    const std::vector<std::int64_t> steps = h5::readI64(f.id(), "status/steps"),
                                    rhs = h5::readI64(f.id(), "status/rhs_evaluations"),
                                    other = h5::readI64(f.id(), "status/other_evaluations");
    const std::vector<std::uint8_t> code = h5::readU8(f.id(), "status/code");
    for (std::size_t i = 0; i < def.runs; ++i) {
      ASSERT_EQ(code[i], 1) << i;
      EXPECT_GT(steps[i], 10) << i;
      EXPECT_GE(rhs[i], 6 * steps[i]) << i;        // every accepted step made 6 new ones (rejected ones as many)
      EXPECT_LE(rhs[i], 6 * steps[i] + 200) << i;  // … and not many more: restarts at events, a few rejections
      // The output samples (every 1 ms of 1.5 s) and the event locator's iterations.
      EXPECT_GE(other[i], 1500) << i;
    }
    // As the run itself counts them (run 3 keeps its trajectory in the study).
    RunOptions ro;
    ro.keep_trajectory = true;
    const RunResult r = executeRun(def, 3, drawRunInputs(def, 3), ro);
    EXPECT_EQ(r.rhs_evaluations, rhs[3]);
    EXPECT_EQ(r.other_evaluations, other[3]);
  }
  // Merged from shards, and resumed after a merge that lacked a shard: the same counts (sameStudies compares
  // every dataset but the wall times).
  const std::vector<std::string> parts = runShards(def, 3, "e");
  MergeOptions m = mergeOptions({parts[0], parts[1]}, merged);
  m.allow_incomplete = true;
  (void)mergeShards(m);
  StudyOptions resume = options(merged);
  resume.resume = true;
  EXPECT_EQ(runStudy(def, resume).ran, 3u);
  EXPECT_TRUE(test::sameStudies(single, merged, test::isWallTime));
  {
    OpenFile a(single), b(merged);
    EXPECT_EQ(h5::readI64(a.id(), "status/rhs_evaluations"), h5::readI64(b.id(), "status/rhs_evaluations"));
  }
}

TEST(Status, AnUnkeptRunOfAModelWithoutLinesSamplesOnlyItsEndsForTheSameOutputs) {
  // issue 15's single canopy: no lines, so its outputs (t_end, the final position and speed, the impact
  // speed) need the last instant only.
  const std::string ex = std::string(PPSIM_SOURCE_DIR) + "/configs/examples/";
  const StudyDefinition def = makeStudy(ex + "single_canopy_descent.toml", ex + "single_canopy_descent.disp.toml", 3, 4);
  RunOptions kept;
  kept.keep_trajectory = true;
  const RunResult a = executeRun(def, 2, drawRunInputs(def, 2), kept),
                  b = executeRun(def, 2, drawRunInputs(def, 2), RunOptions{});
  ASSERT_TRUE(a.ok && b.ok) << a.reason << b.reason;
  ASSERT_EQ(a.outputs.size(), b.outputs.size());
  for (std::size_t k = 0; k < a.outputs.size(); ++k) EXPECT_TRUE(sameBits(a.outputs[k], b.outputs[k])) << def.output_names[k];
  EXPECT_EQ(a.rhs_evaluations, b.rhs_evaluations);  // the integration is the same
  // Both take the impact's event function at every step's end from dopri5's last stage, which is that state
  // (no evaluation of their own), and locate the impact; the kept run also samples 148 s every 0.1 s, the unkept one
  // only the two ends.
  EXPECT_GT(a.other_evaluations - b.other_evaluations, 1400);
  EXPECT_GT(b.steps, 200);
  EXPECT_LT(b.other_evaluations, 30);
}

TEST(Merge, RunsAreDescribedAsStretches) {
  EXPECT_EQ(describeRuns({}), "");
  EXPECT_EQ(describeRuns({3}), "3");
  EXPECT_EQ(describeRuns({0, 1, 2, 5, 7, 8}), "0-2, 5, 7-8");
  EXPECT_EQ(describeRuns({0, 2, 4, 6}, 2), "0, 2, … (4 in all)");
}

TEST(Compression, EveryModeStoresTheSameNumbersAndResumeAndMergeKeepIt) {
  // --compression none (the default), rle and deflate store the kept trajectories differently (HDF5's filter
  // pipeline of each dataset says how) and read back as the same numbers: the three studies hold the same
  // values in every dataset, the envelopes included, while the compressed files are smaller.
  const StudyDefinition def = makeStudy(kMc + "bungee_events.toml", kMc + "vertical.disp.toml", 21, 12);
  std::map<h5::Compression, std::string> file;
  for (h5::Compression c : {h5::Compression::None, h5::Compression::Rle, h5::Compression::Deflate}) {
    file[c] = tmp(std::string(h5::compressionName(c)) + ".h5");
    StudyOptions o = options(file[c]);
    o.compression = c;
    (void)runStudy(def, o);
    OpenFile f(file[c]);
    h5::Handle meta = h5::openGroup(f.id(), "meta");
    EXPECT_EQ(h5::readStringAttribute(meta.id(), "trajectory_compression"), h5::compressionName(c));
    h5::Handle d = h5::openDataset(f.id(), "trajectories/3/bodies/jumper/position");
    h5::Handle dcpl(H5Dget_create_plist(d.id()), H5Pclose);
    // none: Fletcher32 only; rle and deflate: shuffle, deflate, Fletcher32.
    EXPECT_EQ(H5Pget_nfilters(dcpl.id()), c == h5::Compression::None ? 1 : 3) << h5::compressionName(c);
  }
  const auto size = [&](h5::Compression c) { return std::filesystem::file_size(file[c]); };
  for (h5::Compression c : {h5::Compression::Rle, h5::Compression::Deflate}) {
    EXPECT_TRUE(test::sameStudies(file[h5::Compression::None], file[c], test::isWallTime)) << h5::compressionName(c);
    EXPECT_LT(size(c), size(h5::Compression::None)) << h5::compressionName(c);
  }
  EXPECT_LE(size(h5::Compression::Deflate), size(h5::Compression::Rle));

  // A resume keeps the study's compression: another is refused, naming both.
  StudyOptions o = options(file[h5::Compression::Rle]);
  o.resume = true;
  EXPECT_THAT([&] { (void)runStudy(def, o); },
              ThrowsMessage<ConfigError>(
                  AllOf(HasSubstr("same --compression"), HasSubstr("found --compression rle where this is --compression none"))));

  // Shards merge into a study of their compression, equal to the single study; shards of two compressions are
  // not of one study.
  std::vector<std::string> parts;
  for (std::size_t k = 1; k <= 2; ++k) {
    parts.push_back(tmp("rle_part" + std::to_string(k) + ".h5"));
    StudyOptions s = options(parts.back(), k, 2);
    s.compression = h5::Compression::Rle;
    (void)runStudy(def, s);
  }
  const std::string merged = tmp("rle_merged.h5");
  EXPECT_TRUE(mergeShards(mergeOptions(parts, merged)).complete);
  EXPECT_TRUE(test::sameStudies(file[h5::Compression::Rle], merged, test::isWallTime));
  {
    OpenFile m(merged);
    h5::Handle meta = h5::openGroup(m.id(), "meta");
    EXPECT_EQ(h5::readStringAttribute(meta.id(), "trajectory_compression"), "rle");
  }
  const std::string other = tmp("none_part2.h5");
  (void)runStudy(def, options(other, 2, 2));
  EXPECT_THAT(
      [&] {
        (void)mergeShards(mergeOptions({parts[0], other}, tmp("mixed.h5")));
      },
      ThrowsMessage<ConfigError>(HasSubstr("--compression differs (rle in " + parts[0] + ", none in " + other + ")")));
}
