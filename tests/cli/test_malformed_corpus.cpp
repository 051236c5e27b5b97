// Issue 14: the malformed-input corpus through the command line. Every file of tests/configs/bad/ (models),
// tests/configs/bad_dispersion/ (dispersion files), tests/data/compare/bad/ (drop-test CSVs) and
// tests/data/check/bad/ (baselines) — each with one defect on a line its "# defect" comment marks — given to
// the command a user would give it to, in a subprocess: exit code 2 and one message that starts with
// "<file>:<line>:" of the defect. (The loaders' tests check the rest of each message: key, expected, found.)
// And damaged or foreign study files given to check, compare and report: exit code 2, the file named.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "tests/support/cli_run.hpp"
#include "tests/support/files.hpp"

using ppsim::test::CliResult;
using ppsim::test::runPpsim;
using ppsim::test::slurp;
using ppsim::test::tempPath;

namespace {

const std::string kSrc = PPSIM_SOURCE_DIR;
const std::string kModel = kSrc + "/tests/configs/mc/bungee_events.toml";
const std::string kDisp = kSrc + "/tests/configs/mc/bungee.disp.toml";

#if defined(__SANITIZE_ADDRESS__)
constexpr std::size_t kEvery = 4;  // a process is ~15 times slower: every fourth file (all of them in build/)
#else
constexpr std::size_t kEvery = 1;
#endif

std::vector<std::string> filesIn(const std::string& dir, const std::string& ext) {
  std::vector<std::string> out;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().extension() == ext) out.push_back(e.path().string());
  std::sort(out.begin(), out.end());
  std::vector<std::string> picked;
  for (std::size_t i = 0; i < out.size(); i += kEvery) picked.push_back(out[i]);
  return picked;
}

std::vector<std::string> linesOf(const std::string& path) {
  std::vector<std::string> lines;
  std::ifstream in(path);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

// The 1-based line of the defect: the last line with a "# defect" comment (TOML), or the first data line
// after a line that starts with "# defect" (CSV, where a comment is a line of its own).
int defectLine(const std::string& path, bool csv) {
  const std::vector<std::string> lines = linesOf(path);
  int found = 0;
  bool marked = false;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string& l = lines[i];
    if (!csv) {
      if (l.find("# defect") != std::string::npos) found = static_cast<int>(i + 1);
    } else if (l.rfind("# defect", 0) == 0) {
      marked = true;
    } else if (marked && !l.empty() && l[0] != '#') {
      return static_cast<int>(i + 1);
    }
  }
  return found;
}

// Runs `args` (FILE replaced by each file) and expects exit 2 with one message naming file:line.
void expectEveryFileLocated(const std::vector<std::string>& files, const std::string& args, bool csv) {
  ASSERT_FALSE(files.empty());
  for (const std::string& f : files) {
    const int line = defectLine(f, csv);
    ASSERT_GT(line, 0) << "no # defect line in " << f;
    std::string a = args;
    a.replace(a.find("FILE"), 4, f);
    const CliResult r = runPpsim(a);
    EXPECT_EQ(r.code, 2) << a << "\n" << r.err;
    EXPECT_NE(r.err.find(f + ":" + std::to_string(line) + ":"), std::string::npos)
        << a << ": the message does not name line " << line << ":\n"
        << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << a << "\n" << r.err;
  }
  ::testing::Test::RecordProperty("files", static_cast<int>(files.size()));
}

// A small study of kModel (key times cord_taut, three_metres_down, heavy_load), made once.
const std::string& study() {
  static const std::string f = [] {
    const std::string p = tempPath("corpus_study.h5");
    const CliResult r = runPpsim("mc " + kModel + " --dispersions " + kDisp + " --runs 8 --seed 3 -q --force --out " + p);
    EXPECT_EQ(r.code, 0) << r.err;
    return p;
  }();
  return f;
}

}  // namespace

TEST(MalformedCorpus, EveryBadModelIsExitTwoAtItsLine) {
  expectEveryFileLocated(filesIn(kSrc + "/tests/configs/bad", ".toml"), "run FILE", false);
}

TEST(MalformedCorpus, EveryBadDispersionFileIsExitTwoAtItsLine) {
  expectEveryFileLocated(filesIn(kSrc + "/tests/configs/bad_dispersion", ".toml"),
                         "mc " + kSrc + "/tests/configs/mc/bungee.toml --dispersions FILE --runs 2 --seed 1 -q --force --out " +
                             tempPath("never.h5"),
                         false);
  EXPECT_FALSE(std::filesystem::exists(tempPath("never.h5")));
}

TEST(MalformedCorpus, EveryBadDropTestCsvIsExitTwoAtItsLine) {
  expectEveryFileLocated(filesIn(kSrc + "/tests/data/compare/bad", ".csv"), "compare " + study() + " FILE -q", true);
}

TEST(MalformedCorpus, EveryBadBaselineIsExitTwoAtItsLine) {
  expectEveryFileLocated(filesIn(kSrc + "/tests/data/check/bad", ".toml"), "check " + study() + " --baseline FILE -q", false);
}

// Files that are not studies, or no longer are: each consumer says which file and what it found.
TEST(MalformedCorpus, ForeignAndDamagedStudyFilesAreExitTwoNamingTheFile) {
  const std::string dir = ::testing::TempDir() + "/MalformedCorpus_studies";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::vector<std::pair<std::string, std::string>> files;  // path, a word of the message
  const auto add = [&](const std::string& name, const std::string& bytes, const std::string& word) {
    const std::string p = dir + "/" + name;
    std::ofstream(p, std::ios::binary) << bytes;
    files.emplace_back(p, word);
  };
  const std::string s = slurp(study());
  add("empty.h5", "", "HDF5 cannot open");
  add("text.h5", "drop_id,event,time_s\n1,a,1\n", "HDF5 cannot open");
  add("truncated_header.h5", s.substr(0, 512), "");
  add("truncated_half.h5", s.substr(0, s.size() / 2), "");
  add("truncated_last_byte.h5", s.substr(0, s.size() - 1), "");
  {
    const std::string run = dir + "/run.h5";
    ASSERT_EQ(runPpsim("run " + kModel + " --out " + run).code, 0);
    files.emplace_back(run, "one run");
  }
  files.emplace_back(dir, "directory");
  files.emplace_back(dir + "/missing.h5", "no such file");
  const std::string tests = tempPath("corpus_tests.csv"), baseline = tempPath("corpus_baseline.toml");
  std::ofstream(tests) << "drop_id,event,time_s\n1,cord_taut,1.01\n";
  ASSERT_EQ(runPpsim("check " + study() + " --baseline " + baseline + " --write-baseline -q").code, 0);
  for (const auto& [f, word] : files) {
    for (const std::string& cmd : {"check " + f + " --baseline " + baseline + " -q", "compare " + f + " " + tests + " -q",
                                   "report " + f + " -o " + dir + "/rep"}) {
      const CliResult r = runPpsim(cmd);
      EXPECT_EQ(r.code, 2) << cmd << "\n" << r.err;
      EXPECT_NE(r.err.find(f), std::string::npos) << cmd << ": the message does not name the file:\n" << r.err;
      if (!word.empty() && cmd.rfind("report", 0) != 0) {
        EXPECT_NE(r.err.find(word), std::string::npos) << cmd << ": expected '" << word << "' in:\n" << r.err;
      }
      EXPECT_EQ(r.err.find("Traceback"), std::string::npos) << cmd << "\n" << r.err;
    }
  }
}
