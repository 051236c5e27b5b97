// Running the ppsim executable from a test: its exit code, stdout and stderr; per-test temporary paths.
#pragma once
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace ppsim::test {

inline const std::string& ppsimPath() {
  static const std::string p = std::string(PPSIM_BINARY_DIR) + "/bin/ppsim";
  return p;
}

// A fresh path in the test's temporary directory, unique to the running test.
inline std::string tempPath(const std::string& name) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string p = ::testing::TempDir() + "/" + info->test_suite_name() + "_" + info->name() + "_" + name;
  std::filesystem::remove(p);
  return p;
}

inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline void writeText(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

struct CliResult {
  int code = -1;
  std::string out, err;
};

// ppsim with `args` (a shell word list); stdout and stderr captured.
inline CliResult runPpsim(const std::string& args) {
  const std::string o = tempPath("stdout.txt"), e = tempPath("stderr.txt");
  const int status = std::system((ppsimPath() + " " + args + " >" + o + " 2>" + e).c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(o), slurp(e)};
}

}  // namespace ppsim::test
