// ppsim-calibrate, the program that runs `ppsim calibrate MODEL --tests TESTS.csv --fit FIT.toml [--per-drop]
// [--conditions COND.csv] [--out calib.h5] [--write-model FITTED.toml] [--write-dispersions DISP.toml]`: model
// parameters fitted to drop tests (docs/calibrate.md). ppsim parses the command line and execs this program with
// the same arguments (app/cmd_calibrate.cpp), which parses them again (app/calibrate_options.hpp): only this
// program links Ceres Solver. Exit 0 when every fit converged with every parameter identified, 1 otherwise (the
// outputs are still written and say why), 2 on bad input (nothing written).
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <omp.h>

#include "analysis/calibrate/calibrate.hpp"
#include "app/calibrate_options.hpp"
#include "app/parse.hpp"
#include "app/process.hpp"
#include "app/table_text.hpp"
#include "core/errors.hpp"
#include "montecarlo/io/run_output.hpp"

namespace {

using namespace ppsim;
using ppsim::cli::pad;

// Text written to <path>.partial, then renamed: never half a file under `path`.
void writeAtomically(const std::string& path, const std::string& text) {
  const std::string partial = path + ".partial";
  {
    std::ofstream out(partial, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write " + partial);
    out << text;
    out.close();
    if (!out) throw std::runtime_error("cannot write " + partial);
  }
  std::filesystem::rename(partial, path);
}

std::string g(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

void printFit(const calib::Calibration& c, const calib::FitResult& f) {
  std::printf("\n  fit %s (%zu drop(s)): %s; %d iteration(s), %zu simulations, %.1f s; cost %s -> %s; residual variance %s\n",
              f.name.c_str(), f.drops.size(), f.status.c_str(), f.iterations, f.simulations, f.wall_time,
              g(f.cost_history.empty() ? NAN : f.cost_history.front()).c_str(),
              g(f.cost_history.empty() ? NAN : f.cost_history.back()).c_str(), g(f.residual_variance).c_str());
  std::printf("    %s %s %s %s %s  %s\n", pad("parameter", 34).c_str(), pad("start", 12, true).c_str(),
              pad("fitted", 14, true).c_str(), pad("std error", 12, true).c_str(), pad("unit", 8).c_str(), "verdict");
  for (std::size_t j = 0; j < c.spec.parameters.size(); ++j) {
    const calib::FitParameter& p = c.spec.parameters[j];
    std::printf("    %s %s %s %s %s  %s\n", pad(p.name, 34).c_str(), pad(g(f.start[j]), 12, true).c_str(),
                pad(g(f.value[j]), 14, true).c_str(), pad(g(f.std_error[j]), 12, true).c_str(), pad(p.unit, 8).c_str(),
                f.verdict[j].c_str());
  }
  for (const std::string& n : f.null_combinations) std::printf("    NOT IDENTIFIABLE: %s\n", n.c_str());
  const auto P = static_cast<Eigen::Index>(c.spec.parameters.size());
  if (P > 1) {
    std::printf("    correlation:\n");
    for (Eigen::Index i = 0; i < P; ++i) {
      std::string row = "      " + pad(c.spec.parameters[static_cast<std::size_t>(i)].name, 32);
      for (Eigen::Index j = 0; j < P; ++j) {
        char buf[16];
        std::snprintf(buf, sizeof buf, "%+.3f", f.correlation(i, j));
        row += " " + pad(std::isfinite(f.correlation(i, j)) ? buf : "–", 6, true);
      }
      std::printf("%s\n", row.c_str());
    }
  }
  std::printf("    %s %s %s %s %s %s\n", pad("drop", 10).c_str(), pad("target", 28).c_str(), pad("measured", 12, true).c_str(),
              pad("simulated", 12, true).c_str(), pad("residual", 12, true).c_str(), pad("res/σ", 8, true).c_str());
  for (std::size_t d = 0; d < f.drops.size(); ++d)
    for (std::size_t t = 0; t < c.spec.targets.size(); ++t) {
      const auto di = static_cast<Eigen::Index>(d), ti = static_cast<Eigen::Index>(t);
      const double res = f.simulated(di, ti) - f.measured(di, ti);
      const calib::FitTarget& tg = c.spec.targets[t];
      const std::string label = (tg.kind == calib::TargetKind::Phase ? "phase:" : "") + tg.name + " [" + tg.unit + "]";
      std::printf("    %s %s %s %s %s %s\n", pad(c.drops[f.drops[d]].id, 10).c_str(), pad(label, 28).c_str(),
                  pad(g(f.measured(di, ti)), 12, true).c_str(), pad(g(f.simulated(di, ti)), 12, true).c_str(),
                  pad(g(res), 12, true).c_str(), pad(g(res / tg.sigma), 8, true).c_str());
    }
}

void printCalibration(const calib::Calibration& c) {
  std::printf("ppsim calibrate %s --tests %s --fit %s%s\n", c.model_path.c_str(), c.tests_path.c_str(), c.fit_path.c_str(),
              c.per_drop ? " --per-drop" : "");
  if (c.illustrative)
    std::printf(
        "  ## ILLUSTRATIVE TEST DATA, NOT MEASUREMENTS (%s says so): the fitted values say nothing about the real system.\n",
        c.tests_path.c_str());
  std::printf("  %zu parameter(s), %zu target(s), %zu drop(s)%s; %s; %d thread(s)\n", c.spec.parameters.size(),
              c.spec.targets.size(), c.drops.size(),
              c.conditions.names.empty() ? "" : (", conditions from " + c.conditions.path).c_str(),
              c.per_drop ? "one fit per drop" : "one joint fit", c.threads);
  for (const calib::FitResult& f : c.fits) printFit(c, f);
  std::printf(
      "\n  %zu simulations in %.1f s; %s\n", c.simulations, c.wall_time,
      c.ok() ? "every fit converged, every parameter identified" : "NOT every fit converged with every parameter identified");
  if (c.illustrative) std::printf("  [ILLUSTRATIVE test data, not measurements]\n");
}

int run(const ppsim::cli::CalibrateArgs& a) {
  if (!a.write_model.empty() && a.per_drop)
    throw ConfigError("--write-model: expected a joint fit (one parameter set), found --per-drop (use --write-dispersions)");
  if (!a.write_dispersions.empty() && !a.per_drop)
    throw ConfigError("--write-dispersions: expected --per-drop (the distributions come from one reconstruction per drop)");
  const StudyDefinition model = calib::loadModelDefinition(a.model);
  const calib::FitSpec spec = calib::loadFitFile(a.fit, model);
  const analysis::TestData tests = analysis::readTestCsv(a.tests);
  const calib::Conditions cond =
      a.conditions.empty() ? calib::Conditions{} : calib::readConditionsCsv(a.conditions, model.config_root);
  if (a.per_drop && !a.write_dispersions.empty() && tests.drops.size() < 2)
    throw ConfigError(a.tests + ": --write-dispersions: expected at least two drops, found " +
                      std::to_string(tests.drops.size()));
  calib::Options opt;
  opt.per_drop = a.per_drop;
  opt.threads = a.threads > 0 ? a.threads : omp_get_max_threads();
  const calib::Calibration c = calib::calibrate(model, spec, tests, cond, opt);
  if (!a.quiet) printCalibration(c);
  calib::writeCalibration(a.out, c, isoNow());
  if (!a.write_model.empty()) writeAtomically(a.write_model, calib::fittedModelText(c, model));
  if (!a.write_dispersions.empty()) writeAtomically(a.write_dispersions, calib::dispersionText(c));
  if (!a.quiet) {
    std::printf("  wrote %s", a.out.c_str());
    if (!a.write_model.empty()) std::printf(", %s", a.write_model.c_str());
    if (!a.write_dispersions.empty()) std::printf(", %s", a.write_dispersions.c_str());
    std::printf("\n");
  }
  return c.ok() ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  ppsim::cli::prepareProcess();
  CLI::App app{"ppsim-calibrate: the program that `ppsim calibrate` runs (Ceres Solver); run it as `ppsim calibrate`"};
  app.require_subcommand(1);
  ppsim::cli::CalibrateArgs args;
  CLI::App* sub = ppsim::cli::addCalibrateOptions(app, args);
  if (const int code = ppsim::cli::parseCommandLine(app, argc, argv); code >= 0) return code;
  return *sub ? ppsim::cli::runWithExitCodes([&] { return run(args); }) : 2;
}
