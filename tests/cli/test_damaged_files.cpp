// Issue 14: readers that distrust the file. One flipped bit in a study file, at the data of every dataset
// and at seeded random offsets, given to every consumer (check, compare, merge, mc --resume, report) in a
// subprocess: no signal, no crash, no internal error; a consumer that succeeds prints what it prints for the
// undamaged file (the flip was in bytes it does not use), so no damaged number is ever averaged in; one
// that fails exits 2 with one message. HDF5's Fletcher32 checksums on every chunk (docs/output.md) are
// what makes a flipped data bit visible.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "montecarlo/io/h5.hpp"
#include "tests/support/cli_run.hpp"

using namespace ppsim;
using ppsim::test::CliResult;
using ppsim::test::runPpsim;
using ppsim::test::slurp;
using ppsim::test::tempPath;

namespace {

const std::string kSrc = PPSIM_SOURCE_DIR;
const std::string kModel = kSrc + "/tests/configs/mc/bungee_events.toml";
const std::string kDisp = kSrc + "/tests/configs/mc/bungee.disp.toml";

#if defined(__SANITIZE_ADDRESS__)
constexpr int kRandomOffsets = 16, kEvery = 6;  // ~15 times slower per process: a sixth of the targets
#else
constexpr int kRandomOffsets = 16, kEvery = 1;
#endif

struct Target {
  std::string what;  // the dataset, or "random"
  haddr_t offset;
};

// The middle of the first and of the last chunk of every dataset with data (its only block when contiguous),
// but of the kept trajectories only run 0's.
std::vector<Target> datasetOffsets(const std::string& path) {
  h5::silenceDiagnostics();  // H5Dget_num_chunks of a contiguous dataset fails, by design
  struct Visit {
    hid_t file;
    std::vector<Target> out;
  } v{H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), {}};
  EXPECT_GE(v.file, 0);
  H5Ovisit2(
      v.file, H5_INDEX_NAME, H5_ITER_INC,
      [](hid_t root, const char* name, const H5O_info_t* info, void* data) -> herr_t {
        auto& vis = *static_cast<Visit*>(data);
        const std::string n = name;
        if (info->type != H5O_TYPE_DATASET || (n.rfind("trajectories/", 0) == 0 && n.rfind("trajectories/0/", 0) != 0)) return 0;
        const hid_t d = H5Dopen2(root, name, H5P_DEFAULT);
        const hid_t space = H5Dget_space(d);
        hsize_t chunks = 0;
        if (H5Dget_num_chunks(d, space, &chunks) >= 0 && chunks > 0) {
          for (hsize_t c : {hsize_t{0}, chunks - 1}) {
            haddr_t addr = 0;
            hsize_t size = 0;
            unsigned mask = 0;
            if (H5Dget_chunk_info(d, space, c, nullptr, &mask, &addr, &size) >= 0 && size > 0)
              vis.out.push_back({"/" + n, addr + size / 2});
            if (chunks == 1) break;
          }
        } else if (H5Dget_offset(d) != HADDR_UNDEF && H5Dget_storage_size(d) > 0) {
          vis.out.push_back({"/" + n, H5Dget_offset(d) + H5Dget_storage_size(d) / 2});
        }
        H5Sclose(space);
        H5Dclose(d);
        return 0;
      },
      &v, H5O_INFO_BASIC);
  H5Fclose(v.file);
  return v.out;
}

// Every table's data (all datasets outside /statistics and /trajectories), every tenth dataset of
// /statistics, three of run 0's trajectory, and seeded random offsets anywhere in the file (metadata, heaps,
// free space): every kEvery-th of them.
std::vector<Target> flipTargets(const std::string& path) {
  std::vector<Target> picked, out;
  std::size_t stats = 0, trajectory = 0;
  for (const Target& t : datasetOffsets(path)) {
    if (t.what.rfind("/statistics/", 0) == 0) {
      if (stats++ % 10 == 0) picked.push_back(t);
    } else if (t.what.rfind("/trajectories/", 0) == 0) {
      if (trajectory++ < 3) picked.push_back(t);
    } else {
      picked.push_back(t);
    }
  }
  const auto size = std::filesystem::file_size(path);
  std::mt19937_64 rng(14);
  for (int k = 0; k < kRandomOffsets; ++k) picked.push_back({"random", rng() % size});
  for (std::size_t i = 0; i < picked.size(); i += kEvery) out.push_back(picked[i]);
  return out;
}

std::string bytesOf(const std::string& path) { return slurp(path); }

void writeFlipped(const std::string& bytes, haddr_t offset, const std::string& to) {
  std::string b = bytes;
  b[offset] = static_cast<char>(b[offset] ^ 0x10);
  std::ofstream(to, std::ios::binary) << b;
}

struct Consumer {
  std::string name;
  std::string args;  // with FILE for the damaged study
  bool same_output;  // a success must print what the undamaged file gives (no timings in its output)
};

std::string withFile(std::string args, const std::string& file) {
  for (std::size_t p; (p = args.find("FILE")) != std::string::npos;) args.replace(p, 4, file);
  return args;
}

// Runs every consumer on `file` damaged at every target; `clean` is the undamaged file.
void flipAndRun(const std::string& clean, const std::string& file, const std::vector<Consumer>& consumers,
                const std::vector<Target>& targets) {
  const std::string bytes = bytesOf(clean);
  std::vector<CliResult> undamaged;
  for (const Consumer& c : consumers) {
    std::filesystem::copy_file(clean, file, std::filesystem::copy_options::overwrite_existing);
    undamaged.push_back(runPpsim(withFile(c.args, file)));
    ASSERT_EQ(undamaged.back().code, 0) << c.name << " on the undamaged file: " << undamaged.back().err;
  }
  int failed = 0;
  for (const Target& t : targets) {
    for (std::size_t k = 0; k < consumers.size(); ++k) {
      const Consumer& c = consumers[k];
      writeFlipped(bytes, t.offset, file);
      const CliResult r = runPpsim(withFile(c.args, file));
      const std::string where = c.name + " with a bit flipped at byte " + std::to_string(t.offset) + " (" + t.what + ")";
      // Data flips fail a chunk's checksum: exit 2. A random flip may land in HDF5's own metadata, where HDF5
      // finds most damage by checksum or signature (exit 2) and the rest as a failed operation: exit 1 with one
      // line is still a clear error (never a signal).
      const bool clear_io_error = t.what == "random" && r.code == 1 && r.err.rfind("ppsim: error: HDF5: cannot ", 0) == 0;
      EXPECT_TRUE(r.code == 0 || r.code == 2 || clear_io_error) << where << ": exit " << r.code << "\n" << r.err;
      EXPECT_EQ(r.err.find("internal error"), std::string::npos) << where << ": " << r.err;
      EXPECT_EQ(r.err.find("Traceback"), std::string::npos) << where << ": " << r.err;
      if (r.code == 0 && c.same_output) {
        EXPECT_EQ(r.out, undamaged[k].out) << where << ": succeeded with other results";
      }
      if (r.code != 0) {
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << where << ": " << r.err;
        ++failed;
      }
    }
  }
  ::testing::Test::RecordProperty("refused", failed);
}

// A small complete study with key times, phases, outputs, statistics and two kept trajectories.
std::string makeStudy(const std::string& name, const std::string& extra = "") {
  const std::string f = tempPath(name);
  const CliResult r = runPpsim("mc " + kModel + " --dispersions " + kDisp +
                               " --runs 12 --seed 5 -q --keep-trajectories 2 --out " + f + " --force" + extra);
  EXPECT_EQ(r.code, 0) << r.err;
  return f;
}

}  // namespace

TEST(DamagedFiles, ADataBitFlippedInTheTablesIsRefusedNamingTheDataset) {
  const std::string clean = makeStudy("flip_clean.h5"), file = tempPath("flip.h5");
  const std::vector<Target> targets = datasetOffsets(clean);
  bool found = false;
  for (const Target& t : targets) {
    if (t.what != "/keytimes/time") continue;
    found = true;
    writeFlipped(bytesOf(clean), t.offset, file);
    const std::string baseline = tempPath("flip_baseline.toml");
    ASSERT_EQ(runPpsim("check " + clean + " --baseline " + baseline + " --write-baseline -q").code, 0);
    const CliResult r = runPpsim("check " + file + " --baseline " + baseline + " -q");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find(file + ": damaged: cannot read /keytimes/time (data error detected by Fletcher32 checksum)"),
              std::string::npos)
        << r.err;
  }
  EXPECT_TRUE(found) << "no chunk of /keytimes/time found";
}

TEST(DamagedFiles, CheckCompareAndResumeNeverCrashOrAverageADamagedBitIn) {
  const std::string clean = makeStudy("fz_clean.h5"), file = tempPath("fz.h5");
  const std::string baseline = tempPath("fz_baseline.toml"), tests = tempPath("fz_tests.csv");
  ASSERT_EQ(runPpsim("check " + clean + " --baseline " + baseline + " --write-baseline -q").code, 0);
  std::ofstream(tests) << "drop_id,event,time_s\n1,cord_taut,1.01\n2,cord_taut,1.02\n1,three_metres_down,0.78\n";
  flipAndRun(
      clean, file,
      {{"check", "check FILE --baseline " + baseline + " -q", true},
       {"compare", "compare FILE " + tests + " -q", true},
       {"mc --resume",
        "mc " + kModel + " --dispersions " + kDisp + " --runs 12 --seed 5 -q --keep-trajectories 2 --out FILE --resume", false}},
      flipTargets(clean));
}

TEST(DamagedFiles, MergeNeverCrashesOnADamagedShard) {
  const std::string one = makeStudy("fz_shard1.h5", " --shard 1/2"), two = makeStudy("fz_shard2.h5", " --shard 2/2");
  const std::string file = tempPath("fz_shard1_damaged.h5"), merged = tempPath("fz_merged.h5");
  flipAndRun(one, file, {{"merge", "merge FILE " + two + " -o " + merged + " --force", false}}, flipTargets(one));
}

#if !defined(__SANITIZE_ADDRESS__)  // the report is Python: the sanitizers see nothing of it
TEST(DamagedFiles, TheReportNeverCrashesOnADamagedStudy) {
  const std::string clean = makeStudy("fz_report_clean.h5"), file = tempPath("fz_report.h5");
  std::vector<Target> targets;
  for (const Target& t : datasetOffsets(clean))
    if (t.what == "/keytimes/time" || t.what == "/status/code" || t.what == "/outputs/values" || t.what == "/keytimes/names" ||
        t.what == "/trajectories/0/t" || t.what.rfind("/statistics/", 0) == 0)
      if (targets.size() < 10) targets.push_back(t);
  std::mt19937_64 rng(18);
  for (int k = 0; k < 4; ++k) targets.push_back({"random", rng() % std::filesystem::file_size(clean)});
  const std::string out = ::testing::TempDir() + "/DamagedFiles_report_dir";
  std::filesystem::remove_all(out);
  flipAndRun(clean, file, {{"report", "report FILE -o " + out, false}}, targets);
}
#endif
