// `ppsim mc --shard`, `ppsim merge` and `mpirun -np 2 ppsim mc` as processes: shards merge to the single
// study, refusals exit 2 naming the files and the field, two MPI ranks write the file one process writes,
// and a rank killed part-way loses only its runs in flight (--resume completes the file). The MPI tests
// exist only in a build with MPI (PPSIM_MPIEXEC); a build without refuses to run under a launcher.
#include <dirent.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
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
const std::string kFast = kSrc + "/tests/configs/mc/bungee_fast.toml";
const std::string kDisp = kSrc + "/tests/configs/mc/bungee.disp.toml";

std::string tmp(const std::string& name) {
  const std::string p =
      ::testing::TempDir() + "/cluster_" + ::testing::UnitTest::GetInstance()->current_test_info()->name() + "_" + name;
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

// Runs a shell command line (ppsim, or mpirun … ppsim) with its output captured.
Result shell(const std::string& cmd) {
  const std::string o = tmp("out.txt"), e = tmp("err.txt");
  const int status = std::system((cmd + " >" + o + " 2>" + e).c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status), slurp(o), slurp(e)};
}
Result run(const std::string& args) { return shell(kPpsim + " " + args); }

std::string study(const std::string& out, int runs, const std::string& extra = "") {
  return "mc " + kFast + " --dispersions " + kDisp + " --runs " + std::to_string(runs) +
         " --seed 77 --keep-trajectories 5 --out " + out + " " + extra;
}

}  // namespace

TEST(MergeCli, ShardsFromTheCommandLineMergeToTheSingleStudy) {
  const std::string single = tmp("single.h5"), merged = tmp("merged.h5");
  ASSERT_EQ(run(study(single, 40, "--threads 2 -q")).code, 0);
  std::string parts;
  for (int k = 1; k <= 3; ++k) {
    const std::string p = tmp("part_" + std::to_string(k) + ".h5");
    const Result r = run(study(p, 40, "--threads 1 --shard " + std::to_string(k) + "/3"));
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("shard " + std::to_string(k) + "/3, " + std::to_string(k == 1 ? 14 : 13) + " of the 40 runs"),
              std::string::npos)
        << r.out;
    parts += " " + p;
  }
  const Result m = run("merge" + parts + " -o " + merged);
  ASSERT_EQ(m.code, 0) << m.err;
  EXPECT_NE(m.out.find("3 file(s) of 3 shard(s), 40 of 40 runs"), std::string::npos) << m.out;
  EXPECT_FALSE(std::filesystem::exists(merged + ".partial"));
  EXPECT_TRUE(test::sameStudies(single, merged, test::isWallTime));
}

TEST(MergeCli, RefusalsExitTwoNamingTheFilesAndTheField) {
  const std::string a = tmp("a.h5"), b = tmp("b.h5"), c = tmp("c.h5"), out = tmp("out.h5");
  ASSERT_EQ(run(study(a, 10, "-q --shard 1/2")).code, 0);
  ASSERT_EQ(
      run("mc " + kFast + " --dispersions " + kDisp + " --runs 10 --seed 78 --keep-trajectories 5 -q --shard 2/2 --out " + b)
          .code,
      0);
  Result r = run("merge " + a + " " + b + " -o " + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("cannot merge " + a + " and " + b + ": they are not shards of one study, their seed differs (77 in " + a +
                       ", 78 in " + b + ")"),
            std::string::npos)
      << r.err;
  r = run("merge " + a + " " + a + " -o " + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("both are shard 1/2 (overlapping run sets"), std::string::npos) << r.err;
  // A missing shard: refused, or merged incomplete with a warning; --resume completes it.
  r = run("merge " + a + " -o " + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("the shards lack 5 of the 10 runs (no file of shard 2 of 2): runs 1, 3, 5, 7, 9"), std::string::npos)
      << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
  r = run("merge " + a + " -o " + out + " --allow-incomplete");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: " + out + " lacks 5 of the 10 runs"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--out " + out + " --resume"), std::string::npos) << r.err;
  ASSERT_EQ(run(study(out, 10, "-q --resume")).code, 0);
  ASSERT_EQ(run(study(c, 10, "-q")).code, 0);
  EXPECT_TRUE(test::sameStudies(c, out, test::isWallTime));
  EXPECT_EQ(run(study(tmp("bad.h5"), 10, "-q --shard 0/2")).code, 2);
  EXPECT_EQ(run(study(tmp("bad.h5"), 10, "-q --shard 2")).code, 2);
  EXPECT_EQ(run("merge --help").code, 0);
}

#ifdef PPSIM_MPIEXEC

namespace {

const std::string kMpirun = std::string(PPSIM_MPIEXEC) + " --allow-run-as-root --oversubscribe -np 2 ";

std::size_t doneRuns(const std::string& path) {
  OpenFile f(path);
  std::size_t n = 0;
  for (std::uint8_t c : h5::readU8(f.id(), "status/code")) n += c != 0;
  return n;
}

// The pid of the `ppsim mc` process of MPI rank `rank` whose command line has `needle`; -1 if none.
pid_t findRank(int rank, const std::string& needle) {
  DIR* proc = opendir("/proc");
  if (!proc) return -1;
  pid_t found = -1;
  while (dirent* d = readdir(proc)) {
    const pid_t pid = static_cast<pid_t>(std::atol(d->d_name));
    if (pid <= 0) continue;
    const std::string dir = std::string("/proc/") + d->d_name;
    std::string cmd = slurp(dir + "/cmdline"), env = slurp(dir + "/environ");
    std::replace(cmd.begin(), cmd.end(), '\0', ' ');
    std::replace(env.begin(), env.end(), '\0', '\n');
    if (cmd.find("ppsim mc") == std::string::npos || cmd.find(needle) == std::string::npos) continue;
    env = "\n" + env;
    for (const char* var : {"OMPI_COMM_WORLD_RANK", "PMIX_RANK", "PMI_RANK"})
      if (env.find("\n" + std::string(var) + "=" + std::to_string(rank) + "\n") != std::string::npos) found = pid;
    if (found > 0) break;
  }
  closedir(proc);
  return found;
}

pid_t spawnShell(const std::string& cmd, const std::string& err) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  const std::string full = "exec " + cmd;
  const char* argv[] = {"/bin/sh", "-c", full.c_str(), nullptr};
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, "/bin/sh", &fa, nullptr, const_cast<char* const*>(argv), environ);
  posix_spawn_file_actions_destroy(&fa);
  return rc == 0 ? pid : -1;
}

// The most runs rank 0's progress lines have reported on disk; 0 if the job ended first or a minute
// passed (a guard, not a timing assertion).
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

}  // namespace

TEST(MpiCli, TwoRanksWriteTheFileOfOneProcess) {
  // Many short runs (dispatch under load), with two threads per rank too; and the sling platform of
  // configs/examples (a few 0.3 s runs with trajectories).
  struct Case {
    std::string name, args;
  };
  const std::string sling =
      kSrc + "/configs/examples/sling_swing.toml --dispersions " + kSrc +
      "/configs/examples/sling_swing.disp.toml --runs 4 --seed 3 --keep-trajectories 2 --trajectory-rate 20";
  for (const Case& c : {Case{"fast1", study("%", 200, "--threads 1")}, Case{"fast2", study("%", 200, "--threads 2")},
                        Case{"sling", "mc " + sling + " --out % --threads 1"}}) {
    const std::string one = tmp(c.name + "_one.h5"), two = tmp(c.name + "_two.h5");
    auto with = [&](const std::string& out) { return std::regex_replace(c.args, std::regex("%"), out); };
    ASSERT_EQ(run(with(one) + " -q").code, 0) << c.name;
    const Result r = shell("OMP_WAIT_POLICY=passive " + kMpirun + kPpsim + " " + with(two) + " --progress-seconds 1000");
    ASSERT_EQ(r.code, 0) << c.name << "\n" << r.out << r.err;
    EXPECT_NE(r.out.find("MPI: 2 ranks"), std::string::npos) << r.out;
    EXPECT_TRUE(test::sameStudies(one, two, test::isWallTime)) << c.name;
    OpenFile f(two);
    h5::Handle meta = h5::openGroup(f.id(), "meta");
    EXPECT_EQ(h5::readU64Attribute(meta.id(), "ranks"), 2u);
    EXPECT_NE(h5::readStringAttribute(meta.id(), "sessions").find("2 MPI rank(s)"), std::string::npos);
    EXPECT_EQ(h5::readStringAttribute(meta.id(), "complete"), "true");
  }
}

TEST(MpiCli, BadInputUnderMpirunExitsTwoWithOneMessage) {
  const std::string f = tmp("s.h5");
  ASSERT_EQ(run(study(f, 4, "-q")).code, 0);
  const Result r = shell(kMpirun + kPpsim + " " + study(f, 4, "-q"));
  EXPECT_EQ(r.code, 2);
  const std::string msg = "expected a new results file, found an existing one";
  const auto at = r.err.find(msg);
  EXPECT_NE(at, std::string::npos) << r.err;
  EXPECT_EQ(r.err.find(msg, at + 1), std::string::npos) << "printed by more than rank 0:\n" << r.err;
}

TEST(MpiCli, ARankKilledPartWayLosesOnlyItsRunsInFlightAndResumeCompletesTheFile) {
  constexpr int kRuns = 2000;
  const std::string cut = tmp("cut.h5"), ref = tmp("ref.h5"), err = tmp("err.log");
  const std::string args = study(cut, kRuns, "--threads 1 --batch-seconds 0.05 --progress-seconds 0.05");
  long flushed = 0;
  int status = 0;
  bool killed = false;
  for (int attempt = 0; attempt < 5 && !killed; ++attempt) {
    std::filesystem::remove(cut);
    const pid_t job = spawnShell("env OMP_WAIT_POLICY=passive " + kMpirun + kPpsim + " " + args, err);
    ASSERT_GT(job, 0);
    flushed = waitForFlushedRuns(job, err);
    const pid_t rank1 = findRank(1, cut);
    if (flushed > 0 && rank1 > 0) killed = kill(rank1, SIGKILL) == 0;
    waitpid(job, &status, 0);  // mpirun ends the job when a rank dies
    killed = killed && doneRuns(cut) < static_cast<std::size_t>(kRuns);
  }
  ASSERT_TRUE(killed) << "could not kill rank 1 part-way:\n" << slurp(err);
  EXPECT_NE(status, 0);
  const std::size_t done = doneRuns(cut);  // the file opens
  EXPECT_GE(done, static_cast<std::size_t>(flushed));
  RecordProperty("runs_on_disk_after_the_kill", static_cast<int>(done));

  ASSERT_EQ(run(study(ref, kRuns, "--threads 2 -q")).code, 0);
  {
    OpenFile a(cut), b(ref);
    const auto code = h5::readU8(a.id(), "status/code");
    std::vector<hsize_t> dims;
    const auto va = h5::readDoubles(a.id(), "outputs/values", &dims), vb = h5::readDoubles(b.id(), "outputs/values");
    for (std::size_t i = 0; i < code.size(); ++i) {
      if (code[i] == 0) continue;
      for (std::size_t k = 0; k < dims[1]; ++k) ASSERT_EQ(va[i * dims[1] + k], vb[i * dims[1] + k]) << "run " << i;
    }
  }
  const Result resumed = run(study(cut, kRuns, "--threads 2 --resume"));
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  EXPECT_NE(resumed.out.find("(" + std::to_string(kRuns - done) + " this session, " + std::to_string(done) + " from before)"),
            std::string::npos)
      << resumed.out;
  EXPECT_TRUE(test::sameStudies(ref, cut, test::isWallTime));
}

#endif

#ifndef PPSIM_MPIEXEC
TEST(NoMpiCli, ABuildWithoutMpiRefusesToRunUnderAnMpiLauncher) {
  // What mpirun -np 2 sets; without MPI every rank would run the whole study into one file.
  const std::string f = tmp("s.h5");
  Result r = shell("OMPI_COMM_WORLD_SIZE=2 OMPI_COMM_WORLD_RANK=0 " + kPpsim + " " + study(f, 4, "-q"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("expected one process (this ppsim is built without MPI), found an MPI launcher with 2 ranks"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(std::filesystem::exists(f));
  r = shell("OMPI_COMM_WORLD_SIZE=2 OMPI_COMM_WORLD_RANK=1 " + kPpsim + " " + study(f, 4, "-q"));
  EXPECT_EQ(r.code, 0);  // rank 0 reports it
  EXPECT_FALSE(std::filesystem::exists(f));
  EXPECT_EQ(shell("OMPI_COMM_WORLD_SIZE=1 " + kPpsim + " " + study(f, 4, "-q")).code, 0);
}
#endif
