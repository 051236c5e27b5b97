// The command line of both programs (app/main.cpp, app/calibrate_main.cpp): parse, or say why not.
#pragma once
#include <CLI/CLI.hpp>

namespace ppsim::cli {

// Parses argv into `app`: -1 when the program goes on, else its exit code (0 after --help, 2 for a bad command
// line, with CLI11's message).
inline int parseCommandLine(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  }
  return -1;
}

}  // namespace ppsim::cli
