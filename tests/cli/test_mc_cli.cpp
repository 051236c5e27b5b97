// `ppsim mc` and `ppsim run --mc-run` as processes: a real kill -9 part-way through a study leaves a
// file that opens and holds every finished batch, --resume completes it to the bytes of an
// uninterrupted study, SIGTERM stops it cleanly, a replayed run prints its row, bad input exits 2.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

#include "montecarlo/io/file_lock.hpp"
#include "montecarlo/io/h5.hpp"
#include "tests/support/cli_run.hpp"
#include "tests/support/study_compare.hpp"

using namespace ppsim;
using ppsim::test::CliResult;
using ppsim::test::OpenFile;
using ppsim::test::runPpsim;
using ppsim::test::slurp;
using ppsim::test::tempPath;

namespace {

const std::string kSrc = PPSIM_SOURCE_DIR;
const std::string kModel = kSrc + "/tests/configs/mc/bungee.toml";
const std::string kDisp = kSrc + "/tests/configs/mc/bungee.disp.toml";
const std::string kFast = kSrc + "/tests/configs/mc/bungee_fast.toml";  // for the long studies

// Starts a study into `out`, waits for its first flushed batch and sends `sig`. A study that finished
// before the signal arrived (a fast machine, or this process descheduled) is started again, up to five
// times. Returns the wait status of the signalled process, and the runs it had reported on disk.
std::pair<int, long> signalPartWay(const std::vector<std::string>& args, const std::string& out, const std::string& err,
                                   int sig) {
  int status = 0;
  long flushed = 0;
  for (int attempt = 0; attempt < 5; ++attempt) {
    std::filesystem::remove(out);
    const pid_t pid = test::spawnPpsim(args, err);
    if (pid <= 0) return {-1, 0};
    flushed = test::waitForFlushedRuns(pid, err);
    kill(pid, sig);
    waitpid(pid, &status, 0);
    if (!(WIFEXITED(status) && WEXITSTATUS(status) == 0)) break;  // it was signalled part-way
  }
  return {status, flushed};
}

std::vector<std::string> studyArgs(const std::string& out, int runs) {
  return {"mc",
          kFast,
          "--dispersions",
          kDisp,
          "--runs",
          std::to_string(runs),
          "--seed",
          "77",
          "--out",
          out,
          "--threads",
          "2",
          "--keep-trajectories",
          "5",
          "--batch-seconds",
          "0.05",
          "--progress-seconds",
          "0.05"};
}

// The sizes of the signalled studies: long enough that the signal, sent at the first flushed batch, arrives
// part-way. Under AddressSanitizer a run takes ~15 times longer, so a quarter of the runs still keeps the
// study running about four times as long as the full size does in the Release build.
#if defined(__SANITIZE_ADDRESS__)
constexpr int kKillRuns = 150, kTermRuns = 100;
#else
constexpr int kKillRuns = 600, kTermRuns = 400;
#endif

std::string joined(const std::vector<std::string>& a) {
  std::string s;
  for (const auto& x : a) s += " " + x;
  return s;
}

}  // namespace

TEST(Hdf5, AFileKilledBeforeItsFirstFlushIsLostAndOneKilledAfterItOpens) {
  // The control for the kill tests below: plain HDF5 keeps its metadata in memory, so a process killed
  // before it flushes leaves a file that cannot be opened, and one killed after a flush does not.
  for (const bool flush : {false, true}) {
    const std::string path = tempPath(flush ? "flushed.h5" : "unflushed.h5");
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
      h5::Handle g = h5::makeGroup(f, "runs/0");
      const std::vector<double> v(1000, 1.0);
      h5::writeDoubles(g.id(), "x", {1000}, v.data(), "m");
      if (flush) H5Fflush(f, H5F_SCOPE_GLOBAL);
      raise(SIGKILL);
    }
    int status = 0;
    waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFSIGNALED(status));
    hid_t f = -1;
    H5E_BEGIN_TRY { f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT); }
    H5E_END_TRY;
    EXPECT_EQ(f >= 0, flush) << path;
    if (f >= 0) {
      EXPECT_EQ(h5::readDoubles(f, "runs/0/x")[999], 1.0);
      H5Fclose(f);
    }
  }
}

TEST(McCli, KillNineKeepsEveryFinishedBatchAndResumeCompletesTheStudy) {
  constexpr int kRuns = kKillRuns;
  const std::string ref = tempPath("ref.h5"), cut = tempPath("cut.h5"), err = tempPath("err.log");
  const auto [status, flushed] = signalPartWay(studyArgs(cut, kRuns), cut, err, SIGKILL);
  ASSERT_GT(flushed, 0) << slurp(err);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "the study ended before the kill:\n" << slurp(err);

  // The killed file opens and holds at least the runs reported on disk.
  ASSERT_GE(OpenFile(cut).id(), 0) << "the killed study's file does not open";
  const std::size_t done = test::doneRuns(cut);
  EXPECT_GE(done, static_cast<std::size_t>(flushed));
  EXPECT_LT(done, static_cast<std::size_t>(kRuns));
  RecordProperty("runs_on_disk_at_kill", static_cast<int>(done));

  // An uninterrupted study of the same definition.
  const CliResult r = runPpsim(joined(studyArgs(ref, kRuns)) + " -q");
  ASSERT_EQ(r.code, 0) << r.err;
  // Every run marked done in the killed file equals the uninterrupted one's row.
  ASSERT_TRUE(test::doneRowsEqual(cut, ref));
  const CliResult resumed = runPpsim(joined(studyArgs(cut, kRuns)) + " --resume");
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  EXPECT_NE(resumed.out.find("(" + std::to_string(kRuns - done) + " this session, " + std::to_string(done) + " from before)"),
            std::string::npos)
      << resumed.out;
  EXPECT_TRUE(test::sameStudies(ref, cut, test::isWallTime));
}

TEST(McCli, SigtermStopsBetweenRunsAndTheFileIsReadyToResume) {
  const std::string f = tempPath("s.h5"), err = tempPath("err.log");
  const auto [status, flushed] = signalPartWay(studyArgs(f, kTermRuns), f, err, SIGTERM);
  ASSERT_GT(flushed, 0) << slurp(err);
  ASSERT_TRUE(WIFEXITED(status)) << "killed by signal " << WTERMSIG(status);
  EXPECT_EQ(WEXITSTATUS(status), 128 + SIGTERM);
  EXPECT_NE(slurp(err).find("stopped by signal 15"), std::string::npos) << slurp(err);
  {
    OpenFile file(f);
    ASSERT_GE(file.id(), 0);
    h5::Handle meta = h5::openGroup(file.id(), "meta");
    EXPECT_EQ(h5::readStringAttribute(meta.id(), "complete"), "false");
    EXPECT_FALSE(h5::exists(file.id(), "statistics"));
  }
  const CliResult again = runPpsim(joined(studyArgs(f, kTermRuns)));
  EXPECT_EQ(again.code, 2);  // neither --resume nor --force
  EXPECT_NE(again.err.find("use --resume"), std::string::npos) << again.err;
  ASSERT_EQ(runPpsim(joined(studyArgs(f, kTermRuns)) + " --resume -q").code, 0);
  OpenFile file(f);
  h5::Handle meta = h5::openGroup(file.id(), "meta");
  EXPECT_EQ(h5::readStringAttribute(meta.id(), "complete"), "true");
}

TEST(McCli, AReplayedRunPrintsItsRowOfTheStudy) {
  const std::string f = tempPath("s.h5");
  const CliResult s =
      runPpsim("mc " + kModel + " --dispersions " + kDisp + " --runs 8 --seed 5 --out " + f + " --threads 2 --target-se 0.001");
  ASSERT_EQ(s.code, 0) << s.err;
  EXPECT_NE(s.out.find("cord.peak_tension"), std::string::npos) << s.out;
  EXPECT_NE(s.out.find("runs for SE(mean) = 0.001 s"), std::string::npos) << s.out;
  OpenFile file(f);
  std::vector<hsize_t> dims;
  const auto outputs = h5::readDoubles(file.id(), "outputs/values", &dims);
  const auto inputs = h5::readDoubles(file.id(), "inputs/values");
  const auto onames = h5::readStrings(file.id(), "outputs/names"), inames = h5::readStrings(file.id(), "inputs/names");
  const auto knames = h5::readStrings(file.id(), "keytimes/names");
  const auto ktimes = h5::readDoubles(file.id(), "keytimes/time");
  for (int i : {0, 5}) {
    const std::string csv = tempPath("run" + std::to_string(i) + ".csv");
    const CliResult r =
        runPpsim("run " + kModel + " --dispersions " + kDisp + " --seed 5 --mc-run " + std::to_string(i) + " --csv " + csv);
    ASSERT_EQ(r.code, 0) << r.err;
    auto printed = [&](const std::string& name) {
      const std::regex line("\\n    " + std::regex_replace(name, std::regex(R"([\[\].])"), R"(\$&)") + R"( +(\S+))");
      std::smatch m;
      EXPECT_TRUE(std::regex_search(r.out, m, line)) << name << " not printed:\n" << r.out;
      return m.size() > 1 ? std::strtod(m[1].str().c_str(), nullptr) : std::nan("");
    };
    for (std::size_t k = 0; k < onames.size(); ++k)
      EXPECT_EQ(printed(onames[k]), outputs[static_cast<std::size_t>(i) * dims[1] + k]) << onames[k];
    for (std::size_t k = 0; k < inames.size(); ++k)
      EXPECT_EQ(printed(inames[k]), inputs[static_cast<std::size_t>(i) * inames.size() + k]) << inames[k];
    EXPECT_TRUE(std::filesystem::exists(csv));
  }
}

TEST(McCli, AReplayedRunReproducesItsFailureScenario) {
  // A categorical failure mode, a bernoulli `enabled` and a dispersed `delay`: /inputs holds the choice's
  // index and its labels, a canopy that never fills has no `full` key time, the delayed event fires its
  // drawn delay after the release, and --mc-run i replays run i's scenario (its labels printed, its key
  // times to the digit).
  const std::string model = kSrc + "/tests/configs/mc/canopy_failure.toml";
  const std::string disp = kSrc + "/tests/configs/mc/canopy_failure.disp.toml";
  const std::string f = tempPath("fail.h5");
  constexpr std::size_t N = 12;
  const CliResult s = runPpsim("mc " + model + " --dispersions " + disp + " --runs 12 --seed 3 --out " + f + " --threads 2 -q");
  ASSERT_EQ(s.code, 0) << s.err;
  OpenFile file(f);
  const auto inputs = h5::readDoubles(file.id(), "inputs/values");
  const auto labels = h5::readStrings(file.id(), "inputs/labels");
  ASSERT_EQ(labels.size(), 4u);
  EXPECT_EQ(labels[0], "[\"none\", \"no_inflation\", \"skip_reef\"]");
  EXPECT_EQ(labels[1], "[\"false\", \"true\"]");
  EXPECT_EQ(labels[2], "");
  EXPECT_EQ(labels[3], "");
  const auto knames = h5::readStrings(file.id(), "keytimes/names");
  const auto ktimes = h5::readDoubles(file.id(), "keytimes/time");
  const auto column = [&](const std::string& n) {
    return static_cast<std::size_t>(std::find(knames.begin(), knames.end(), n) - knames.begin());
  };
  const std::size_t full = column("full"), release = column("release"), late = column("late");
  ASSERT_LT(full, knames.size());
  ASSERT_LT(release, knames.size());
  std::set<double> modes;
  for (std::size_t i = 0; i < N; ++i) {
    const double mode = inputs[i * 4], enabled = inputs[i * 4 + 1], delay = inputs[i * 4 + 3];
    const double* kt = &ktimes[i * knames.size()];
    modes.insert(mode);
    EXPECT_EQ(std::isnan(kt[full]), mode == 1.0) << "run " << i << ": no_inflation never fills";
    EXPECT_EQ(std::isnan(kt[release]), enabled == 0.0) << "run " << i;
    EXPECT_EQ(std::isnan(kt[late]), enabled == 0.0) << "run " << i << ": an after event of a disabled one never fires";
    if (enabled == 1.0) {
      EXPECT_NEAR(kt[late] - kt[release], delay, 1e-12) << "run " << i << ": the dispersed delay";
    }
  }
  EXPECT_EQ(modes.size(), 3u) << "12 runs should draw each of the three modes (p >= 0.25 each)";
  const char* names[] = {"none", "no_inflation", "skip_reef"};
  for (std::size_t i = 0; i < N; ++i) {
    const CliResult r = runPpsim("run " + model + " --dispersions " + disp + " --seed 3 --mc-run " + std::to_string(i));
    ASSERT_EQ(r.code, 0) << r.err;
    const double mode = inputs[i * 4];
    EXPECT_NE(r.out.find("(= " + std::string(names[static_cast<int>(mode)]) + ")"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(inputs[i * 4 + 1] == 1.0 ? "(= true)" : "(= false)"), std::string::npos) << r.out;
    for (const std::size_t k : {full, release, late}) {
      const double t = ktimes[i * knames.size() + k];
      const std::regex line("\\n    " + knames[k] + R"( +(\S+) s)");
      std::smatch m;
      const bool printed = std::regex_search(r.out, m, line);
      EXPECT_EQ(printed, !std::isnan(t)) << "run " << i << ", " << knames[k] << ":\n" << r.out;
      if (printed) {
        EXPECT_EQ(std::strtod(m[1].str().c_str(), nullptr), t) << "run " << i << ", " << knames[k];
      }
    }
  }
}

TEST(McCli, BadInputExitsTwoWithItsMessage) {
  const std::string f = tempPath("s.h5");
  const std::string bad = kSrc + "/tests/configs/bad_dispersion/negative_sigma.toml";
  CliResult r = runPpsim("mc " + kModel + " --dispersions " + bad + " --runs 4 --seed 1 --out " + f);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(bad + ":5:9: dispersion[0].sigma: expected a number >= 0 [kg], found -0.5"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(f));
  r = runPpsim("mc " + kModel + " --dispersions " + kDisp + " --runs 4 --seed 1 --out " + f + " --keep-trajectories some");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--keep-trajectories: expected a number of runs >= 0, \"all\" or \"none\""), std::string::npos) << r.err;
  r = runPpsim("mc " + kModel + " --dispersions " + kDisp + " --runs 0 --seed 1 --out " + f);
  EXPECT_EQ(r.code, 2);
  const std::string lhs = tempPath("lhs.toml");
  std::ofstream(lhs)
      << "[sampling]\nmethod = \"lhs\"\n[[dispersion]]\npath = \"body[jumper].mass\"\ndistribution = \"normal\"\nsigma = 0.1\n";
  r = runPpsim("run " + kModel + " --dispersions " + lhs + " --seed 1 --mc-run 2");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("Latin hypercube rows depend on it"), std::string::npos) << r.err;
  EXPECT_EQ(runPpsim("run " + kModel + " --dispersions " + lhs + " --seed 1 --mc-run 2 --runs 10 -q").code, 0);
  EXPECT_EQ(runPpsim("mc --help").code, 0);
}

// Issue 14: numeric options are checked on their text, strictly, before anything runs (CLI11 alone turned
// --seed -1, 2^64 and 1e23 into the same seed 2^64 - 1, and let --threads 0 or --trajectory-rate nan through).
TEST(McCli, NumericOptionsAreCheckedStrictly) {
  const std::string f = tempPath("strict.h5");
  const std::string base = "mc " + kFast + " --dispersions " + kDisp + " --out " + f;
  const auto refused = [&](const std::string& args, const std::string& message) {
    const CliResult r = runPpsim(base + " " + args);
    EXPECT_EQ(r.code, 2) << args << "\n" << r.err;
    EXPECT_NE(r.err.find(message), std::string::npos) << args << "\n" << r.err;
    EXPECT_FALSE(std::filesystem::exists(f)) << args;
  };
  const std::string seed_range = "expected a seed, an integer in 0 … 18446744073709551615, found \"";
  for (const char* seed : {"-1", "18446744073709551616", "1e23", "12abc", "0x10", "+5", "1.0"})
    refused(std::string("--runs 2 --seed ") + seed, seed_range + seed + "\"");
  refused("--runs 0 --seed 1", "expected a number of runs, an integer in 1 … ");
  refused("--runs -3 --seed 1", "expected a number of runs, an integer in 1 … ");
  refused("--runs 2.5 --seed 1", "expected a number of runs, an integer in 1 … ");
  for (const char* t : {"0", "-1", "two"})
    refused(std::string("--runs 2 --seed 1 --threads ") + t, "expected a number of threads");
  for (const char* v : {"0", "-1", "nan", "inf"}) {
    refused(std::string("--runs 2 --seed 1 --trajectory-rate ") + v,
            std::string("expected a finite number > 0 [Hz], found \"") + v);
    refused(std::string("--runs 2 --seed 1 --wall-limit ") + v, std::string("expected a finite number > 0 [s], found \"") + v);
  }
  // More runs than the machine's memory holds: refused before any run, with the bound (not std::bad_alloc).
  refused("--runs 99999999999 --seed 1", "--runs: expected at most ");
  // The largest seed is a seed like any other.
  const CliResult ok = runPpsim(base + " --runs 2 --seed 18446744073709551615 -q");
  EXPECT_EQ(ok.code, 0) << ok.err;
  EXPECT_EQ(runPpsim("run " + kModel + " --dispersions " + kDisp + " --seed -1 --mc-run 1").code, 2);
  EXPECT_EQ(runPpsim("run " + kModel + " --dispersions " + kDisp + " --seed 1 --mc-run -1").code, 2);
}

// Issue 14: HDF5's own error stack (10-200 lines of HDF5-DIAG) is silenced; its innermost cause is one line.
TEST(McCli, AnHdf5FailureIsOneLine) {
  // The study's temporary file name is taken by a folder: HDF5 cannot create it.
  const std::string out = tempPath("s.h5");
  std::filesystem::create_directories(out + ".partial");
  const CliResult r = runPpsim("mc " + kFast + " --dispersions " + kDisp + " --runs 2 --seed 1 --out " + out);
  std::filesystem::remove(out + ".partial");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("HDF5: cannot create " + out + ".partial (Is a directory)"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("HDF5-DIAG"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

TEST(McCli, TheH5pyExampleOfDocsOutputMdReadsAStudy) {
  if (std::system("/usr/bin/python3 -c 'import h5py, numpy' >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "no /usr/bin/python3 with h5py";
  const std::string dir = ::testing::TempDir() + "/mccli_h5py";
  std::filesystem::create_directories(dir);
  std::filesystem::remove(dir + "/study.h5");
  const CliResult s = runPpsim("mc " + kSrc + "/tests/configs/mc/bungee_events.toml --dispersions " + kSrc +
                               "/tests/configs/mc/vertical.disp.toml --runs 12 --seed 1 -q --out " + dir + "/study.h5");
  ASSERT_EQ(s.code, 0) << s.err;
  // The python block of the study section, run as it stands, in the directory of study.h5.
  const std::string docs = slurp(kSrc + "/docs/output.md");
  const auto section = docs.find("# Output of `ppsim mc`");
  ASSERT_NE(section, std::string::npos);
  const auto a = docs.find("```python\n", section), b = docs.find("```", a + 10);
  ASSERT_NE(a, std::string::npos);
  std::ofstream(dir + "/example.py") << docs.substr(a + 10, b - a - 10);
  const CliResult py{WEXITSTATUS(std::system(("cd " + dir + " && /usr/bin/python3 example.py >out.txt 2>err.txt").c_str())),
                     slurp(dir + "/out.txt"), slurp(dir + "/err.txt")};
  EXPECT_EQ(py.code, 0) << py.err;
  EXPECT_NE(py.out.find("12 of 12 runs ok"), std::string::npos) << py.out;
  EXPECT_NE(py.out.find("peak tension"), std::string::npos) << py.out;
}

// A lock held by this process (a POSIX lock: another process's ppsim sees it): a new study, a --resume and a
// --force into the locked path are refused naming this pid, and the existing file is left as it was.
TEST(McCli, AStudyInUseIsRefusedAndForceDoesNotRemoveIt) {
  const std::string f = tempPath("locked.h5");
  ASSERT_EQ(runPpsim("mc " + kModel + " --dispersions " + kDisp + " --runs 4 --seed 5 -q --out " + f).code, 0);
  const std::string before = slurp(f);
  const h5::FileLock lock = h5::FileLock::acquire(f);
  const std::string pid = "in use by process " + std::to_string(getpid());
  for (const std::string extra : {"", " --resume", " --force"}) {
    const CliResult r = runPpsim("mc " + kModel + " --dispersions " + kDisp + " --runs 4 --seed 5 -q --out " + f + extra);
    EXPECT_EQ(r.code, 2) << extra << ": " << r.err;
    EXPECT_NE(r.err.find(f + ": " + pid), std::string::npos) << extra << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  const CliResult nowhere =
      runPpsim("mc " + kModel + " --dispersions " + kDisp + " --runs 4 --seed 1 --out /nonexistent_dir/s.h5");
  EXPECT_EQ(nowhere.code, 2) << nowhere.err;
  EXPECT_NE(nowhere.err.find("/nonexistent_dir/s.h5: cannot write there (no folder /nonexistent_dir)"), std::string::npos)
      << nowhere.err;
  const CliResult m = runPpsim("merge " + f + " --out " + f + " --force");
  EXPECT_EQ(m.code, 2) << m.err;
  EXPECT_NE(m.err.find(pid), std::string::npos) << m.err;
  EXPECT_EQ(slurp(f), before) << "a refused writer changed the file";
}

// A real second process: while a study writes its file, --resume and --force on it are refused with the
// writer's pid and the writer finishes its study untouched; after it ended (its lock released), --resume
// opens the file. A writer that finished before the second command ran (a fast machine) is retried.
TEST(McCli, ASecondWriterIsRefusedWhileTheFirstRuns) {
  // The first writer's study must outlast two more ppsim starts (slow under AddressSanitizer): twice the
  // runs of the signalled studies on one thread, about four times their wall time (session 11's speed-ups
  // made the 2-thread study end first in a sanitizer build, five times out of five).
  std::vector<std::string> busy = studyArgs(tempPath("busy.h5"), 2 * kTermRuns);
  *(std::find(busy.begin(), busy.end(), "--threads") + 1) = "1";
  const std::string f = tempPath("busy.h5"), err = tempPath("busy.log"), args = joined(busy);
  for (int attempt = 0; attempt < 5; ++attempt) {
    std::filesystem::remove(f);
    const pid_t pid = test::spawnPpsim(busy, err);
    ASSERT_GT(pid, 0);
    ASSERT_GT(test::waitForFlushedRuns(pid, err), 0) << slurp(err);
    const CliResult resume = runPpsim(args + " --resume -q");
    const CliResult force = runPpsim(args + " --force -q");
    int status = 0;
    const bool still_running = waitpid(pid, &status, WNOHANG) == 0;
    if (still_running) waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << slurp(err);
    if (!still_running) continue;  // the writer may have ended before the second commands: no evidence
    const std::string in_use = f + ": in use by process " + std::to_string(pid);
    EXPECT_EQ(resume.code, 2) << resume.err;
    EXPECT_NE(resume.err.find(in_use), std::string::npos) << resume.err;
    EXPECT_EQ(force.code, 2) << force.err;
    EXPECT_NE(force.err.find(in_use), std::string::npos) << force.err;
    {
      OpenFile file(f);
      ASSERT_GE(file.id(), 0);
      h5::Handle meta = h5::openGroup(file.id(), "meta");
      EXPECT_EQ(h5::readStringAttribute(meta.id(), "complete"), "true");
    }
    EXPECT_FALSE(std::filesystem::exists(f + ".lock")) << "the writer left its lock file";
    const CliResult after = runPpsim(args + " --resume -q");
    EXPECT_EQ(after.code, 0) << after.err;
    return;
  }
  GTEST_SKIP() << "the study ended before the second writer started, five times: nothing was shown";
}

namespace {

// The full-disk studies: the bungee model at its 1 ms output rate (about 300 kB a kept run), every trajectory
// kept (the file grows with every batch), a batch every 1 ms, so that a batch holds a run or two however fast
// the machine runs them (at 0.05 s a fast machine put 69 of the 80 runs in the first batch).
#if defined(__SANITIZE_ADDRESS__)
constexpr int kDiskRuns = 24;
#else
constexpr int kDiskRuns = 80;
#endif
std::string keepAllArgs(const std::string& out) {
  std::vector<std::string> a = studyArgs(out, kDiskRuns);
  *std::find(a.begin(), a.end(), kFast) = kModel;
  *(std::find(a.begin(), a.end(), "--keep-trajectories") + 1) = "all";
  *(std::find(a.begin(), a.end(), "--batch-seconds") + 1) = "0.001";
  return joined(a);
}

// The most runs the progress lines in `err` reported on disk.
long lastOnDisk(const std::string& err) {
  const std::regex on_disk(R"(\((\d+) on disk\))");
  long best = -1;
  for (auto it = std::sregex_iterator(err.begin(), err.end(), on_disk); it != std::sregex_iterator(); ++it)
    best = std::max(best, std::stol((*it)[1]));
  return best;
}

// A study into `out` that cannot fit where it goes (`prefix` makes it so: a file-size limit, or a small
// disk) ends with exit 1 and one clear message, not a signal; the file opens and holds exactly the runs the
// progress line and the message said; once there is room (`make_room`), --resume completes it to the
// uninterrupted study `ref`.
void expectFullDiskRecovers(const std::string& prefix, const std::string& out, const std::string& ref,
                            const std::string& make_room, const std::string& why) {
  const std::string args = keepAllArgs(out);
  const CliResult full = test::runShell(prefix + test::ppsimPath() + args);
  ASSERT_EQ(full.code, 1) << full.err;
  EXPECT_NE(full.err.find(why), std::string::npos) << full.err;
  EXPECT_NE(full.err.find("make room, then finish the study with --resume"), std::string::npos) << full.err;
  EXPECT_EQ(full.err.find("HDF5-DIAG"), std::string::npos) << full.err;
  const long shown = lastOnDisk(full.err);
  ASSERT_GE(OpenFile(out).id(), 0) << "the file of the full disk does not open";
  const std::size_t done = test::doneRuns(out);
  EXPECT_GT(done, 0u) << "the limit left no batch on disk: the test shows less than it could";
  EXPECT_LT(done, static_cast<std::size_t>(kDiskRuns));
  EXPECT_EQ(static_cast<long>(done), shown) << "the progress line said " << shown << " on disk";
  EXPECT_NE(full.err.find("the file holds the " + std::to_string(done) + " runs"), std::string::npos) << full.err;
  ASSERT_EQ(std::system(make_room.c_str()), 0) << make_room;
  const CliResult resumed = runPpsim(args + " --resume -q");
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  EXPECT_TRUE(test::sameStudies(ref, out, test::isWallTime));
}

// The uninterrupted study the full-disk tests compare with; its file size.
std::uintmax_t referenceStudy(const std::string& ref) {
  const CliResult r = runPpsim(keepAllArgs(ref) + " -q");
  EXPECT_EQ(r.code, 0) << r.err;
  return std::filesystem::file_size(ref);
}

}  // namespace

// Each limit is half the study's size plus the 1 MiB a batch reserves for its flush's metadata
// (StudyFile::batchBytes), so that about half the runs fit.
std::uintmax_t halfStudy(std::uintmax_t size) { return size / 2 + (std::uintmax_t{1} << 20); }

// Issue 14: `ulimit -f` at half the study's size (any user can set it). The writes past it would be EFBIG (and
// SIGXFSZ, which ppsim ignores); the study stops before them.
TEST(McCli, AFileSizeLimitEndsTheStudyCleanlyAndResumeCompletesIt) {
  const std::string ref = tempPath("fsize_ref.h5"), out = tempPath("fsize.h5");
  const std::uintmax_t size = referenceStudy(ref);
  expectFullDiskRecovers("ulimit -f " + std::to_string(halfStudy(size) / 512) + "; exec ", out, ref, "true",
                         "file-size limit (ulimit -f");
}

// Issue 14: a real full disk, a tmpfs of half the study's size (root only); made bigger for the --resume.
TEST(McCli, AFullDiskEndsTheStudyCleanlyAndResumeCompletesIt) {
  if (geteuid() != 0) GTEST_SKIP() << "mounting a small tmpfs needs root (the ulimit -f test covers the same path)";
  const std::string ref = tempPath("disk_ref.h5"), dir = tempPath("small_disk");
  const std::uintmax_t size = referenceStudy(ref);
  std::filesystem::create_directories(dir);
  const std::string mount =
      "mount -t tmpfs -o size=" + std::to_string(halfStudy(size) / 1024) + "k tmpfs " + dir + " 2>/dev/null";
  if (std::system(mount.c_str()) != 0) GTEST_SKIP() << "cannot mount a tmpfs here (a container without CAP_SYS_ADMIN?)";
  struct Unmount {
    std::string dir;
    ~Unmount() { (void)std::system(("umount " + dir).c_str()); }
  } unmount{dir};
  expectFullDiskRecovers("", dir + "/s.h5", ref, "mount -o remount,size=" + std::to_string(4 * size / 1024) + "k " + dir,
                         "no space left on its disk");
}
