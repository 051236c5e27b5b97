// The options of `ppsim calibrate`, declared once for the two programs that parse them: ppsim itself (its --help,
// `ppsim calibrate --help` and the command line's checks, app/cmd_calibrate.cpp) and ppsim-calibrate, the
// program ppsim runs for it (app/calibrate_main.cpp), which alone links Ceres Solver (README.md, "Start-up").
#pragma once
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "app/option_checks.hpp"

namespace ppsim::cli {

struct CalibrateArgs {
  std::string model, tests, fit, conditions, out = "calib.h5", write_model, write_dispersions;
  bool per_drop = false, quiet = false;
  int threads = 0;
};

// The subcommand `calibrate` on `app`, its options stored in `args`.
inline CLI::App* addCalibrateOptions(CLI::App& app, CalibrateArgs& args) {
  CLI::App* sub = app.add_subcommand("calibrate", "Fit model parameters to drop tests with Ceres Solver (docs/calibrate.md)");
  sub->add_option("model", args.model, "Model config (TOML)")->required();
  sub->add_option("--tests", args.tests, "Drop-test CSV: drop_id,event,time_s (or value)")->required();
  sub->add_option("--fit", args.fit, "Fit file (TOML): [[parameter]]s, [[target]]s, [solver]")->required();
  sub->add_flag("--per-drop", args.per_drop, "One parameter set per drop (a reconstruction of each test)");
  sub->add_option("--conditions", args.conditions, "Each drop's release conditions: CSV drop_id,path,value");
  sub->add_option("--out", args.out, "The calibration file (HDF5, docs/output.md)")->capture_default_str();
  sub->add_option("--write-model", args.write_model, "Write the model with the joint fit's values");
  sub->add_option("--write-dispersions", args.write_dispersions, "Write a dispersion file from the --per-drop reconstructions");
  sub->add_option("--threads", args.threads, "OpenMP threads for the Jacobian's simulations (default: OMP_NUM_THREADS or all)")
      ->transform(integerIn(1, kMaxThreads, "a thread count"));
  sub->add_flag("-q,--quiet", args.quiet, "Print nothing but errors");
  return sub;
}

}  // namespace ppsim::cli
