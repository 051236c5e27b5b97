// Running the ppsim executable from a test: its exit code, stdout and stderr (temporary paths and file text:
// tests/support/files.hpp); a study started in the background and watched until its first batch is on disk.
#pragma once
#include <gtest/gtest.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "tests/support/files.hpp"

extern char** environ;

namespace ppsim::test {

inline const std::string& ppsimPath() {
  static const std::string p = std::string(PPSIM_BINARY_DIR) + "/bin/ppsim";
  return p;
}

struct CliResult {
  int code = -1;  // the exit code; 128 + the signal if a signal ended the process
  std::string out, err;
};

// A shell command line (ppsim, or mpirun … ppsim, with environment assignments) with stdout and stderr captured.
inline CliResult runShell(const std::string& cmd) {
  const std::string o = tempPath("stdout.txt"), e = tempPath("stderr.txt");
  const int status = std::system((cmd + " >" + o + " 2>" + e).c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status), slurp(o), slurp(e)};
}

// ppsim with `args` (a shell word list); stdout and stderr captured.
inline CliResult runPpsim(const std::string& args) { return runShell(ppsimPath() + " " + args); }

// Starts argv[0] (a full path) with stdout to /dev/null and stderr to `err`; returns its pid, -1 if it cannot.
inline pid_t spawnWithStderr(std::vector<std::string> argv, const std::string& err) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<char*> ptrs;
  for (auto& a : argv) ptrs.push_back(a.data());
  ptrs.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0].c_str(), &fa, nullptr, ptrs.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  return rc == 0 ? pid : -1;
}

// ppsim with `args`, started in the background (stderr to `err`); its pid.
inline pid_t spawnPpsim(const std::vector<std::string>& args, const std::string& err) {
  std::vector<std::string> argv{ppsimPath()};
  argv.insert(argv.end(), args.begin(), args.end());
  return spawnWithStderr(argv, err);
}

// A shell command line, started in the background (stderr to `err`); the pid is that of the command
// itself (the shell execs it).
inline pid_t spawnShell(const std::string& cmd, const std::string& err) {
  return spawnWithStderr({"/bin/sh", "-c", "exec " + cmd}, err);
}

// The most runs the study's progress lines in `err` have reported on disk ("(N on disk)", N > 0); 0 if
// the process `pid` ended first or a minute passed (a guard, not a timing assertion).
inline long waitForFlushedRuns(pid_t pid, const std::string& err) {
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

}  // namespace ppsim::test
