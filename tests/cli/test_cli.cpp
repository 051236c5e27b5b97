// End-to-end tests of the ppsim command line (build/bin/ppsim): help, exit codes, outputs.
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "tests/support/cli_run.hpp"

namespace {

using ppsim::test::CliResult;
using ppsim::test::runPpsim;
using ppsim::test::slurp;

const std::string kSrc = PPSIM_SOURCE_DIR;

bool exists(const std::string& p) { return std::ifstream(p).good(); }

}  // namespace

TEST(Cli, HelpExplainsTheRunCommand) {
  const CliResult r = runPpsim("--help");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("run"), std::string::npos) << r.out;
  const CliResult rr = runPpsim("run --help");
  EXPECT_EQ(rr.code, 0);
  for (const char* w : {"--out", "--csv", "HDF5", "tension"}) EXPECT_NE(rr.out.find(w), std::string::npos) << w;
}

TEST(Cli, BadCommandLineAndMissingFileExitTwo) {
  EXPECT_EQ(runPpsim("").code, 2);
  EXPECT_EQ(runPpsim("frobnicate").code, 2);
  const CliResult r = runPpsim("run /nonexistent/model.toml");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("/nonexistent/model.toml"), std::string::npos) << r.err;
}

TEST(Cli, ConfigErrorExitsTwoWithFileLineAndKey) {
  const std::string cfg = ::testing::TempDir() + "/bad_cli.toml";
  std::ofstream(cfg) << "[simulation]\nend_time = 1.0\nstep = 0.0\n"
                        "[[virtual_body]]\nname = \"a\"\ntype = \"cartesian\"\n";
  const CliResult r = runPpsim("run " + cfg);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(cfg + ":3:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("simulation.step"), std::string::npos) << r.err;
}

TEST(Cli, RunWritesHdf5AndCsvAtomically) {
  const std::string dir = ::testing::TempDir();
  const std::string h5 = dir + "/sling.h5", csv = dir + "/sling.csv";
  std::remove(h5.c_str());
  std::remove(csv.c_str());
  const CliResult r = runPpsim("run " + kSrc + "/configs/examples/sling_swing.toml --out " + h5 + " --csv " + csv);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("ok"), std::string::npos);
  EXPECT_TRUE(exists(h5));
  EXPECT_FALSE(exists(h5 + ".partial"));
  EXPECT_FALSE(exists(csv + ".partial"));
  // HDF5 signature (the first 8 bytes of an HDF5 file with no user block)
  std::ifstream in(h5, std::ios::binary);
  char sig[8] = {};
  in.read(sig, 8);
  EXPECT_EQ(std::string(sig + 1, 3), "HDF");
  std::ifstream c(csv);
  std::string header, row;
  std::getline(c, header);
  EXPECT_EQ(header.rfind("t,", 0), 0u) << header;
  for (const char* col : {"platform.x", "platform.vx", "platform.qw", "platform.roll", "platform.wz", "riser_line.tension",
                          "bridle_fl.length", "energy.kinetic"})
    EXPECT_NE(header.find(col), std::string::npos) << col;
  int rows = 0;
  while (std::getline(c, row)) ++rows;
  EXPECT_EQ(rows, 601);  // 6 s every 0.01 s, both ends
}

// Without --out or --csv the run stores no rows between its first and last instants (issue 15): the summary,
// final states and sampled peak tensions included, is the one of a run that writes its trajectory.
TEST(Cli, RunWithoutAFilePrintsTheSameSummaryAsARunThatWritesOne) {
  const std::string csv = ::testing::TempDir() + "/sling_summary.csv";
  std::remove(csv.c_str());
  const std::string cfg = kSrc + "/configs/examples/sling_swing.toml";
  const CliResult bare = runPpsim("run " + cfg), written = runPpsim("run " + cfg + " --csv " + csv);
  ASSERT_EQ(bare.code, 0) << bare.err;
  ASSERT_EQ(written.code, 0) << written.err;
  const auto summary = [](const std::string& out) {  // without the wall time and the "wrote" line
    std::istringstream in(out);
    std::string line, kept;
    while (std::getline(in, line)) {
      if (line.rfind("  wrote ", 0) == 0) continue;
      const std::size_t w = line.find(", wall time ");
      kept += (w == std::string::npos ? line : line.substr(0, w)) + "\n";
    }
    return kept;
  };
  EXPECT_EQ(summary(bare.out), summary(written.out));
  EXPECT_NE(bare.out.find("peak tension"), std::string::npos) << bare.out;
  EXPECT_NE(bare.out.find("final state"), std::string::npos) << bare.out;
}

// Issue 14: an --out or --csv that cannot be written is found before the simulation, not after it.
TEST(Cli, AnUnwritableOutputFailsBeforeSimulating) {
  const std::string model = kSrc + "/configs/examples/sling_swing.toml";
  for (const char* opt : {"--out", "--csv"}) {
    const CliResult r = runPpsim("run " + model + " " + opt + " /nonexistent_dir/run.out");
    EXPECT_EQ(r.code, 1) << opt;
    EXPECT_NE(r.err.find(std::string(opt) +
                         ": cannot write /nonexistent_dir/run.out (No such file or directory); nothing was simulated"),
              std::string::npos)
        << r.err;
    EXPECT_EQ(r.out.find("simulated"), std::string::npos) << "it simulated first:\n" << r.out;
  }
}

TEST(Cli, StagedRunPrintsKeyTimesAndWritesThem) {
  const std::string dir = ::testing::TempDir();
  const std::string h5 = dir + "/staged.h5";
  std::remove(h5.c_str());
  const CliResult r = runPpsim("run " + kSrc + "/configs/examples/staged_release.toml --out " + h5);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("2 stages"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("release                      0.734500"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("bob_low"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("[ends the run]"), std::string::npos) << r.out;
  // /keytimes as h5py reads it (Debian's python3 with h5py: scripts/setup installs it).
  const std::string py = dir + "/keytimes.py", out = dir + "/keytimes.txt";
  std::ofstream(py)
      << "import h5py, sys\n"
         "f = h5py.File(sys.argv[1], 'r')\n"
         "names = [n.decode() for n in f['keytimes/names'][:]]\n"
         "t = f['keytimes/time'][0]\n"
         "print(names, round(float(t[0]), 6), f['keytimes/time'].attrs['units'].decode(), f['keytimes/position'].shape)\n"
         "d = f['phases/duration']\n"
         "print([n.decode() for n in f['phases/names'][:]], d.shape, d.attrs['units'].decode(), d[0, 0] == t[1] - t[0])\n";
  ASSERT_EQ(std::system(("/usr/bin/python3 " + py + " " + h5 + " >" + out).c_str()), 0);
  EXPECT_EQ(slurp(out), "['release', 'bob_low'] 0.7345 s (1, 2, 3)\n['release_to_low'] (1, 1) s True\n");
  EXPECT_NE(r.out.find("release_to_low"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("release -> bob_low"), std::string::npos) << r.out;
}
