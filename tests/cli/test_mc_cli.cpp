// `ppsim mc` and `ppsim run --mc-run` as processes: a real kill -9 part-way through a study leaves a
// file that opens and holds every finished batch, --resume completes it to the bytes of an
// uninterrupted study, SIGTERM stops it cleanly, a replayed run prints its row, bad input exits 2.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>

#include "montecarlo/io/h5.hpp"
#include "tests/support/study_compare.hpp"

extern char** environ;

using namespace ppsim;
using ppsim::test::OpenFile;

namespace {

const std::string kPpsim = std::string(PPSIM_BINARY_DIR) + "/bin/ppsim";
const std::string kSrc = PPSIM_SOURCE_DIR;
const std::string kModel = kSrc + "/tests/configs/mc/bungee.toml";
const std::string kDisp = kSrc + "/tests/configs/mc/bungee.disp.toml";
const std::string kFast = kSrc + "/tests/configs/mc/bungee_fast.toml";  // for the long studies

std::string tmp(const std::string& name) {
  const std::string p =
      ::testing::TempDir() + "/mccli_" + ::testing::UnitTest::GetInstance()->current_test_info()->name() + "_" + name;
  std::filesystem::remove(p);
  return p;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct Result {
  int code;
  std::string out, err;
};

Result run(const std::string& args) {
  const std::string o = tmp("out.txt"), e = tmp("err.txt");
  const int status = std::system((kPpsim + " " + args + " >" + o + " 2>" + e).c_str());
  return {WEXITSTATUS(status), slurp(o), slurp(e)};
}

// Starts ppsim with stderr to `err` and returns its pid.
pid_t spawn(const std::vector<std::string>& args, const std::string& err) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<std::string> all{kPpsim};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, kPpsim.c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  return rc == 0 ? pid : -1;
}

// Waits until the study's progress lines report at least one flushed run ("(N on disk)", N > 0).
// Returns N, or 0 if the process ended first or a minute passed (a guard, not a timing assertion).
long waitForFlushedRuns(pid_t pid, const std::string& err) {
  const std::regex on_disk(R"(\((\d+) on disk\))");
  const auto start = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - start < std::chrono::seconds(60)) {
    const std::string text = slurp(err);
    long best = 0;
    for (auto it = std::sregex_iterator(text.begin(), text.end(), on_disk); it != std::sregex_iterator(); ++it)
      best = std::max(best, std::stol((*it)[1]));
    if (best > 0) return best;
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) return 0;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return 0;
}

// Starts a study into `out`, waits for its first flushed batch and sends `sig`. A study that finished
// before the signal arrived (a fast machine, or this process descheduled) is started again, up to five
// times. Returns the wait status of the signalled process, and the runs it had reported on disk.
std::pair<int, long> signalPartWay(const std::vector<std::string>& args, const std::string& out, const std::string& err,
                                   int sig) {
  int status = 0;
  long flushed = 0;
  for (int attempt = 0; attempt < 5; ++attempt) {
    std::filesystem::remove(out);
    const pid_t pid = spawn(args, err);
    if (pid <= 0) return {-1, 0};
    flushed = waitForFlushedRuns(pid, err);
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
    const std::string path = tmp(flush ? "flushed.h5" : "unflushed.h5");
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
  const std::string ref = tmp("ref.h5"), cut = tmp("cut.h5"), err = tmp("err.log");
  const auto [status, flushed] = signalPartWay(studyArgs(cut, kRuns), cut, err, SIGKILL);
  ASSERT_GT(flushed, 0) << slurp(err);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "the study ended before the kill:\n" << slurp(err);

  // The killed file opens and holds at least the runs reported on disk.
  std::size_t done = 0;
  {
    OpenFile f(cut);
    ASSERT_GE(f.id(), 0) << "the killed study's file does not open";
    for (std::uint8_t c : h5::readU8(f.id(), "status/code")) done += c != 0;
  }
  EXPECT_GE(done, static_cast<std::size_t>(flushed));
  EXPECT_LT(done, static_cast<std::size_t>(kRuns));
  RecordProperty("runs_on_disk_at_kill", static_cast<int>(done));

  // An uninterrupted study of the same definition.
  const Result r = run(joined(studyArgs(ref, kRuns)) + " -q");
  ASSERT_EQ(r.code, 0) << r.err;
  {
    // Every run marked done in the killed file equals the uninterrupted one's row.
    OpenFile a(cut), b(ref);
    const auto code = h5::readU8(a.id(), "status/code");
    std::vector<hsize_t> dims;
    const auto va = h5::readDoubles(a.id(), "outputs/values", &dims), vb = h5::readDoubles(b.id(), "outputs/values");
    for (std::size_t i = 0; i < code.size(); ++i) {
      if (code[i] == 0) continue;
      for (std::size_t k = 0; k < dims[1]; ++k) ASSERT_EQ(va[i * dims[1] + k], vb[i * dims[1] + k]) << "run " << i;
    }
  }
  const Result resumed = run(joined(studyArgs(cut, kRuns)) + " --resume");
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  EXPECT_NE(resumed.out.find("(" + std::to_string(kRuns - done) + " this session, " + std::to_string(done) + " from before)"),
            std::string::npos)
      << resumed.out;
  EXPECT_TRUE(test::sameStudies(ref, cut, test::isWallTime));
}

TEST(McCli, SigtermStopsBetweenRunsAndTheFileIsReadyToResume) {
  const std::string f = tmp("s.h5"), err = tmp("err.log");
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
  const Result again = run(joined(studyArgs(f, kTermRuns)));
  EXPECT_EQ(again.code, 2);  // neither --resume nor --force
  EXPECT_NE(again.err.find("use --resume"), std::string::npos) << again.err;
  ASSERT_EQ(run(joined(studyArgs(f, kTermRuns)) + " --resume -q").code, 0);
  OpenFile file(f);
  h5::Handle meta = h5::openGroup(file.id(), "meta");
  EXPECT_EQ(h5::readStringAttribute(meta.id(), "complete"), "true");
}

TEST(McCli, AReplayedRunPrintsItsRowOfTheStudy) {
  const std::string f = tmp("s.h5");
  const Result s =
      run("mc " + kModel + " --dispersions " + kDisp + " --runs 8 --seed 5 --out " + f + " --threads 2 --target-se 0.001");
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
    const std::string csv = tmp("run" + std::to_string(i) + ".csv");
    const Result r =
        run("run " + kModel + " --dispersions " + kDisp + " --seed 5 --mc-run " + std::to_string(i) + " --csv " + csv);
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

TEST(McCli, BadInputExitsTwoWithItsMessage) {
  const std::string f = tmp("s.h5");
  const std::string bad = kSrc + "/tests/configs/bad_dispersion/negative_sigma.toml";
  Result r = run("mc " + kModel + " --dispersions " + bad + " --runs 4 --seed 1 --out " + f);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(bad + ":5:9: dispersion[0].sigma: expected a number >= 0 [kg], found -0.5"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(f));
  r = run("mc " + kModel + " --dispersions " + kDisp + " --runs 4 --seed 1 --out " + f + " --keep-trajectories some");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--keep-trajectories: expected a number of runs >= 0, \"all\" or \"none\""), std::string::npos) << r.err;
  r = run("mc " + kModel + " --dispersions " + kDisp + " --runs 0 --seed 1 --out " + f);
  EXPECT_EQ(r.code, 2);
  const std::string lhs = tmp("lhs.toml");
  std::ofstream(lhs)
      << "[sampling]\nmethod = \"lhs\"\n[[dispersion]]\npath = \"body[jumper].mass\"\ndistribution = \"normal\"\nsigma = 0.1\n";
  r = run("run " + kModel + " --dispersions " + lhs + " --seed 1 --mc-run 2");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("Latin hypercube rows depend on it"), std::string::npos) << r.err;
  EXPECT_EQ(run("run " + kModel + " --dispersions " + lhs + " --seed 1 --mc-run 2 --runs 10 -q").code, 0);
  EXPECT_EQ(run("mc --help").code, 0);
}

TEST(McCli, TheH5pyExampleOfDocsOutputMdReadsAStudy) {
  if (std::system("/usr/bin/python3 -c 'import h5py, numpy' >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "no /usr/bin/python3 with h5py";
  const std::string dir = ::testing::TempDir() + "/mccli_h5py";
  std::filesystem::create_directories(dir);
  std::filesystem::remove(dir + "/study.h5");
  const Result s = run("mc " + kSrc + "/tests/configs/mc/bungee_events.toml --dispersions " + kSrc +
                       "/tests/configs/mc/vertical.disp.toml --runs 12 --seed 1 -q --out " + dir + "/study.h5");
  ASSERT_EQ(s.code, 0) << s.err;
  // The python block of the study section, run as it stands, in the directory of study.h5.
  const std::string docs = slurp(kSrc + "/docs/output.md");
  const auto section = docs.find("# Output of `ppsim mc`");
  ASSERT_NE(section, std::string::npos);
  const auto a = docs.find("```python\n", section), b = docs.find("```", a + 10);
  ASSERT_NE(a, std::string::npos);
  std::ofstream(dir + "/example.py") << docs.substr(a + 10, b - a - 10);
  const Result py{WEXITSTATUS(std::system(("cd " + dir + " && /usr/bin/python3 example.py >out.txt 2>err.txt").c_str())),
                  slurp(dir + "/out.txt"), slurp(dir + "/err.txt")};
  EXPECT_EQ(py.code, 0) << py.err;
  EXPECT_NE(py.out.find("12 of 12 runs ok"), std::string::npos) << py.out;
  EXPECT_NE(py.out.find("peak tension"), std::string::npos) << py.out;
}
