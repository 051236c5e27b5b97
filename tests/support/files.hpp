// Files in tests: per-test temporary paths, a file's text, its lines, the lines a marker comment points at.
#pragma once
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace ppsim::test {

// A fresh path in the test's temporary directory, unique to the running test.
inline std::string tempPath(const std::string& name) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string p = ::testing::TempDir() + "/" + info->test_suite_name() + "_" + info->name() + "_" + name;
  std::filesystem::remove(p);
  return p;
}

// The file's bytes; empty if it cannot be read.
inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline void writeText(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

inline std::vector<std::string> splitLines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream is(text);
  for (std::string l; std::getline(is, l);) lines.push_back(l);
  return lines;
}

// The numbers (from 1) of the lines that end in a `marker` comment ("x = 1  # defect"); comment lines
// that mention the marker do not count.
inline std::vector<int> markedLines(const std::vector<std::string>& lines, const std::string& marker) {
  std::vector<int> out;
  for (std::size_t i = 0; i < lines.size(); ++i)
    if (lines[i].find(marker) != std::string::npos && lines[i].rfind("#", 0) != 0) out.push_back(static_cast<int>(i) + 1);
  return out;
}

}  // namespace ppsim::test
