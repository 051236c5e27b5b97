// The CLI's subcommands: each lives in its own app/cmd_<name>.cpp and registers itself on the CLI11 app;
// main() calls the action of the one that was parsed and maps exceptions to exit codes (ConfigError and
// bad input: 2, anything else: 1).
#pragma once
#include <functional>

#include <CLI/CLI.hpp>

namespace ppsim::cli {

struct Command {
  CLI::App* sub = nullptr;      // the parsed subcommand
  std::function<int()> action;  // runs it after parsing; returns the exit code
};

// `ppsim run CONFIG` (app/cmd_run.cpp): one simulation, or with --mc-run one run of a study replayed alone.
Command addRunCommand(CLI::App& app);
// `ppsim mc CONFIG --dispersions DISP …` (app/cmd_mc.cpp): a dispersion study into one HDF5 file.
Command addMcCommand(CLI::App& app);
Command addCompareCommand(CLI::App& app);  // app/cmd_compare.cpp
Command addCheckCommand(CLI::App& app);    // app/cmd_check.cpp
// `ppsim report`: the envelope report of a dispersion study (app/cmd_report.cpp, docs/report.md).
Command addReportCommand(CLI::App& app);
// `ppsim merge SHARD.h5 … -o STUDY.h5` (app/cmd_merge.cpp): the shards of a study into one study file.
Command addMergeCommand(CLI::App& app);
// `ppsim view FILE.h5 -o drop.html [--run N]` (app/cmd_view.cpp): one run in 3-D, a self-contained page.
Command addViewCommand(CLI::App& app);
// `ppsim calibrate MODEL --tests T.csv --fit FIT.toml …` (app/cmd_calibrate.cpp): parameters fitted to drop tests,
// by the program ppsim-calibrate (app/calibrate_main.cpp), which ppsim execs with its own `argv`.
Command addCalibrateCommand(CLI::App& app, char** argv);

}  // namespace ppsim::cli
