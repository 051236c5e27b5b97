// ppsim: the command line. Exit codes: 0 success, 1 the simulation failed (the output is still
// written, marked failed) or an I/O error, 2 bad input (config, dispersions or command line);
// `ppsim mc` stopped by SIGINT / SIGTERM: 128 + the signal (130, 143), the file ready for --resume;
// `ppsim calibrate` without its program ppsim-calibrate: 127 (missing), 126 (there but not runnable).
// Each subcommand lives in app/cmd_<verb>.cpp (app/commands.hpp); this file holds the top level.
#include <vector>

#include <CLI/CLI.hpp>

#include "app/commands.hpp"
#include "app/parse.hpp"
#include "app/process.hpp"

namespace {

// Runs the action of the subcommand that was parsed (app/process.hpp: ConfigError, bad input, is exit code 2,
// any other exception 1).
int runParsed(const std::vector<ppsim::cli::Command>& commands) {
  for (const ppsim::cli::Command& c : commands)
    if (*c.sub) return ppsim::cli::runWithExitCodes(c.action);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  ppsim::cli::prepareProcess();  // the heap, HDF5 without its atexit, SIGXFSZ ignored (app/process.hpp)
  CLI::App app{"ppsim " PPSIM_VERSION
               ": simulator of parachute-payload systems (Kane's method on a tree of virtual bodies, after Ke, Yang et "
               "al.)"};
  app.require_subcommand(1);
  // In this order in --help.
  const std::vector<ppsim::cli::Command> commands{ppsim::cli::addRunCommand(app),     ppsim::cli::addMcCommand(app),
                                                  ppsim::cli::addCompareCommand(app), ppsim::cli::addCheckCommand(app),
                                                  ppsim::cli::addReportCommand(app),  ppsim::cli::addMergeCommand(app),
                                                  ppsim::cli::addViewCommand(app),    ppsim::cli::addCalibrateCommand(app, argv)};
  if (const int code = ppsim::cli::parseCommandLine(app, argc, argv); code >= 0) return code;
  return runParsed(commands);
}
