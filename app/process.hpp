// What both programs of the command line do around their work: ppsim (app/main.cpp) and ppsim-calibrate, which
// `ppsim calibrate` runs (app/calibrate_main.cpp). Exit codes (app/main.cpp): a ConfigError (bad input) is 2, any
// other exception 1. The heap on transparent huge pages (configureHeap, below; app/process.cpp; bench/README.md,
// "Session 12, the heap on huge pages"). Linked into the executables only.
#pragma once
#include <csignal>
#include <exception>
#include <functional>
#include <iostream>

#include "core/errors.hpp"
#include "montecarlo/io/h5.hpp"

namespace ppsim::cli {

// Call first in main, before any thread starts. With glibc on Linux: every thread allocates from the main
// arena, allocations up to 32 MiB come from the heap (none from mmap), the heap is never trimmed, and the
// next 256 MiB of it are marked MADV_HUGEPAGE, so that a study's growing heap (HDF5's objects, the packed
// trajectories) takes a page fault per 2 MiB instead of per 4 KiB. Elsewhere, or with the environment
// variable PPSIM_HEAP=default, it does nothing. Returns whether the huge-page range was set.
bool configureHeap();

// Before anything else in main().
inline void prepareProcess() {
  configureHeap();  // before any thread
  // No HDF5 clean-up at exit: every file is closed by its owner before main returns, and a file whose write
  // failed (a full disk) cannot be closed; HDF5's atexit would then crash on it (issue 14).
  H5dont_atexit();
  // A write past `ulimit -f` fails with EFBIG (reported) instead of killing the process with SIGXFSZ.
  std::signal(SIGXFSZ, SIG_IGN);
  ppsim::h5::silenceDiagnostics();  // HDF5's failures become one-line messages (montecarlo/io/h5.hpp)
}

// Runs a parsed subcommand's action: its exit code, or 2 for a ConfigError and 1 for any other exception
// (the message on stderr).
inline int runWithExitCodes(const std::function<int()>& action) {
  try {
    return action();
  } catch (const ppsim::ConfigError& e) {
    std::cerr << "ppsim: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "ppsim: error: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace ppsim::cli
