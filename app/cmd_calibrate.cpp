// `ppsim calibrate …` (docs/calibrate.md): parsed here, with the options of app/calibrate_options.hpp (its --help,
// the command line's checks and their exit code 2 are ppsim's), then run by ppsim-calibrate, the program that alone
// links Ceres Solver and its ~18 shared libraries (README.md, "Start-up"): ppsim execs it with the same arguments,
// so its pid, stdio, exit code and signals are those of `ppsim calibrate`. It is found relative to this executable
// (/proc/self/exe), at PPSIM_CALIBRATE_RELPATH: the same in the build tree and once installed
// (bin/ppsim -> libexec/ppsim/ppsim-calibrate). Missing: exit 127; there but not runnable: 126 (as a shell does).
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <system_error>

#include "app/calibrate_options.hpp"
#include "app/commands.hpp"

namespace {

// The calibration program next to this executable; empty if /proc/self/exe cannot be read.
std::string calibrateProgram() {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return {};
  return (self.parent_path() / PPSIM_CALIBRATE_RELPATH).lexically_normal().string();
}

int execCalibrate(char** argv) {
  const std::string program = calibrateProgram();
  if (program.empty()) {
    std::cerr << "ppsim: calibrate: cannot find the calibration program ppsim-calibrate: /proc/self/exe is unreadable\n";
    return 127;
  }
  std::fflush(nullptr);
  ::execv(program.c_str(), argv);  // returns only on failure
  const int err = errno;
  const bool missing = err == ENOENT || err == ENOTDIR;
  std::cerr << "ppsim: calibrate: "
            << (missing ? "the calibration program " + program + " is missing"
                        : "cannot run the calibration program " + program + ": " + std::strerror(err))
            << " (it is built and installed with ppsim: rebuild the target ppsim-calibrate, or reinstall)\n";
  return missing ? 127 : 126;
}

}  // namespace

namespace ppsim::cli {

Command addCalibrateCommand(CLI::App& app, char** argv) {
  auto args = std::make_shared<CalibrateArgs>();  // checked here, parsed again by ppsim-calibrate
  CLI::App* sub = addCalibrateOptions(app, *args);
  return {sub, [args, argv] { return execCalibrate(argv); }};
}

}  // namespace ppsim::cli
