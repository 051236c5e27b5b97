// ppsim: the command line. Exit codes: 0 success, 1 the simulation failed (the output is still
// written, marked failed) or an I/O error, 2 bad input (config, dispersions or command line);
// `ppsim mc` stopped by SIGINT / SIGTERM: 128 + the signal (130, 143), the file ready for --resume.
// Each subcommand lives in app/cmd_<verb>.cpp (app/commands.hpp); this file holds the top level.
#include <csignal>
#include <iostream>
#include <vector>

#include <CLI/CLI.hpp>

#include "app/commands.hpp"
#include "app/process.hpp"
#include "core/errors.hpp"
#include "montecarlo/io/h5.hpp"

namespace {

// Runs the action of the subcommand that was parsed; ConfigError (bad input) is exit code 2, any other
// exception 1.
int runParsed(const std::vector<ppsim::cli::Command>& commands) {
  try {
    for (const ppsim::cli::Command& c : commands)
      if (*c.sub) return c.action();
  } catch (const ppsim::ConfigError& e) {
    std::cerr << "ppsim: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "ppsim: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  ppsim::cli::configureHeap();  // before any thread: the heap on huge pages (app/process.hpp)
  // No HDF5 clean-up at exit: every file is closed by its owner before main returns, and a file whose write
  // failed (a full disk) cannot be closed; HDF5's atexit would then crash on it (issue 14).
  H5dont_atexit();
  // A write past `ulimit -f` fails with EFBIG (reported) instead of killing the process with SIGXFSZ.
  std::signal(SIGXFSZ, SIG_IGN);
  ppsim::h5::silenceDiagnostics();  // HDF5's failures become one-line messages (montecarlo/io/h5.hpp)
  CLI::App app{"ppsim " PPSIM_VERSION
               ": simulator of parachute-payload systems (Kane's method on a tree of virtual bodies, after Ke, Yang et "
               "al.)"};
  app.require_subcommand(1);
  // In this order in --help.
  const std::vector<ppsim::cli::Command> commands{ppsim::cli::addRunCommand(app),     ppsim::cli::addMcCommand(app),
                                                  ppsim::cli::addCompareCommand(app), ppsim::cli::addCheckCommand(app),
                                                  ppsim::cli::addReportCommand(app),  ppsim::cli::addMergeCommand(app),
                                                  ppsim::cli::addViewCommand(app),    ppsim::cli::addCalibrateCommand(app)};
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  }
  return runParsed(commands);
}
