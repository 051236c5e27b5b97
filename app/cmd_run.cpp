// `ppsim run CONFIG`: one model simulated, its key times, phases and final states printed, its trajectory
// written to HDF5 and/or CSV; with --dispersions, --seed and --mc-run i, run i of a study replayed alone.
// Exit codes: 0 done, 1 the simulation failed (the output is still written, marked failed), 2 bad input.
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <unistd.h>

#include "app/commands.hpp"
#include "app/option_checks.hpp"
#include "core/config/config.hpp"
#include "core/errors.hpp"
#include "core/run.hpp"
#include "core/simulator.hpp"
#include "core/stages.hpp"
#include "montecarlo/io/run_output.hpp"
#include "montecarlo/study.hpp"

namespace {

using namespace ppsim;

// The summary `ppsim run` prints: model size, integrator, steps, key times, final states, peak tensions.
void printRunSummary(const StagedModel& sm, const LoadedModel& lm, const RunOutcome& res, const RunRecord& rec) {
  if (sm.stages.size() > 1) std::printf("  %zu stages; the first: ", sm.stages.size());
  std::printf("  %d virtual bodies (%d coordinates), %zu bodies, %zu lines; ", sm.stages[0].model.numVirtualBodies(),
              sm.stages[0].model.nq(), sm.stages[0].model.bodies.size(), sm.stages[0].model.lines.size());
  if (lm.settings.integrator != "rk4") {
    const double h_max = findLargestStep(sm.stages[0].model, lm.settings);
    std::printf("%s, rtol = %g, atol = %g, %s\n", lm.settings.integrator.c_str(), lm.settings.rtol, lm.settings.atol,
                std::isfinite(h_max) ? ("max step " + std::to_string(h_max) + " s").c_str() : "no max step");
  } else
    std::printf("%s, h = %g s\n", lm.settings.integrator.c_str(), lm.settings.step);
  std::printf(
      "  simulated %.6g s in %ld steps (%ld rejected), %ld right-hand sides (+ %ld evaluations for events and "
      "output), wall time %.3f s\n",
      res.end_time, rec.steps, res.rejected, res.rhs_evaluations, res.other_evaluations, rec.wall_time);
  const Trajectory& traj = res.trajectory;
  if (!lm.model.events.empty()) {
    std::printf("  %-24s %12s   %s\n", "key time", "t [s]", "position [m] / velocity [m/s] of its body");
    for (const Event& ev : lm.model.events) {
      const KeyTime* k = nullptr;
      for (const KeyTime& kt : res.key_times)
        if (kt.name == ev.name) k = &kt;
      if (!k) {
        std::printf("  %-24s %12s\n", ev.name.c_str(), "not reached");
        continue;
      }
      std::printf("  %-24s %12.6f", ev.name.c_str(), k->time);
      if (k->body >= 0)
        std::printf("   (%.2f, %.2f, %.2f) / (%.2f, %.2f, %.2f)", k->position.x(), k->position.y(), k->position.z(),
                    k->velocity.x(), k->velocity.y(), k->velocity.z());
      std::printf("%s\n", ev.end ? "   [ends the run]" : "");
    }
  }
  if (!sm.phases.empty()) {
    std::vector<std::string> names;
    std::vector<double> times;
    for (const KeyTime& kt : res.key_times) names.push_back(kt.name), times.push_back(kt.time);
    std::printf("  %-24s %12s   %s\n", "phase", "duration [s]", "from -> to");
    for (const Phase& p : sm.phases) {
      const double d = phaseDuration(p, names, times.data());
      const auto side = [](const std::vector<std::string>& ev, bool last) {
        return ev.size() == 1 ? ev[0] : std::string(last ? "last of " : "first of ") + joinEvents(ev);
      };
      if (std::isfinite(d))
        std::printf("  %-24s %12.6f   %s -> %s\n", p.name.c_str(), d, side(p.start, p.start_last).c_str(),
                    side(p.end, p.end_last).c_str());
      else
        std::printf("  %-24s %12s\n", p.name.c_str(), "not reached");
    }
  }
  if (traj.rows() > 0) {
    const std::size_t last = traj.rows() - 1;
    std::printf("  %-20s %12s %12s %12s %12s %12s %12s\n", "final state", "x [m]", "y [m]", "z [m]", "vx [m/s]", "vy [m/s]",
                "vz [m/s]");
    for (const RealBody& b : lm.model.bodies) {
      if (std::isnan(traj.at(last, static_cast<std::size_t>(traj.column(b.name + ".x"))))) continue;  // not in the last stage
      std::printf("  %-20s", b.name.c_str());
      for (const char* c : {".x", ".y", ".z", ".vx", ".vy", ".vz"})
        std::printf(" %12.5g", traj.at(last, static_cast<std::size_t>(traj.column(b.name + c))));
      std::printf("\n");
    }
    for (const LinePeak& p : res.line_peaks)
      std::printf("  line %-15s peak tension %12.5g N at t = %.4f s (sampled)\n", p.name.c_str(), p.tension, p.time);
  }
}

// Before simulating: that `path` can be created (its folder exists and is writable), so a run is not lost to a
// typo in --out. Probes with a file of its own next to it, removed at once. Throws std::runtime_error (exit 1).
void checkCanWrite(const std::string& path, const char* option) {
  if (path.empty()) return;
  const std::string probe = path + ".probe-" + std::to_string(static_cast<long>(getpid()));
  std::FILE* f = std::fopen(probe.c_str(), "w");
  if (!f)
    throw std::runtime_error(std::string(option) + ": cannot write " + path + " (" + std::strerror(errno) +
                             "); nothing was simulated");
  std::fclose(f);
  std::remove(probe.c_str());
}

int runCommand(const std::string& config, const std::string& out_h5, const std::string& out_csv, bool quiet) {
  const StagedModel sm = loadStagedModelFile(config);
  checkCanWrite(out_h5, "--out");
  checkCanWrite(out_csv, "--csv");
  const LoadedModel lm = makeOutputView(sm);
  // Without a file to write, the rows between the first and last instants are not stored (the summary needs
  // the last instant and the lines' peaks, which the run tracks over the same samples).
  RunLimits limits;
  limits.trajectory_samples = !out_h5.empty() || !out_csv.empty();
  limits.line_peaks = true;
  const RunOutcome res = simulateStaged(sm, limits);
  const Trajectory& traj = res.trajectory;
  RunRecord rec;
  int rc = 0;
  if (!res.ok) {
    rec.status = "failed: " + res.reason;
    std::cerr << "ppsim run: " << config << ": the simulation failed: " << res.reason << "\n";
    rc = 1;
  }
  rec.wall_time = res.wall_time;
  rec.steps = res.steps;
  rec.key_times = res.key_times;
  if (!out_h5.empty()) writeRunHdf5(out_h5, lm, traj, rec, sm.phases);
  if (!out_csv.empty()) writeRunCsv(out_csv, traj);
  if (!quiet) {
    std::printf("ppsim run %s: %s\n", config.c_str(), rec.status.c_str());
    printRunSummary(sm, lm, res, rec);
    if (!out_h5.empty()) std::printf("  wrote %s\n", out_h5.c_str());
    if (!out_csv.empty()) std::printf("  wrote %s\n", out_csv.c_str());
  }
  return rc;
}

// `ppsim run CONFIG --dispersions DISP --seed S --mc-run i`: run i of a study, alone. Its inputs, key times
// and outputs (printed to 17 digits) equal the study's row.
int replayCommand(const std::string& config, const std::string& disp, std::uint64_t seed, long run, long runs, double wall_limit,
                  const std::string& out_h5, const std::string& out_csv, bool quiet) {
  if (run < 0) throw ConfigError("--mc-run: expected a run index >= 0, found " + std::to_string(run));
  const auto i = static_cast<std::size_t>(run);
  // The definition only needs the number of runs where the rows depend on it (lhs).
  const StudyDefinition def = makeStudy(config, disp, seed, runs > 0 ? static_cast<std::size_t>(runs) : i + 1);
  if (def.spec.method == SamplingMethod::LatinHypercube && runs <= 0)
    throw ConfigError(
        "--runs: expected the study's number of runs with --mc-run (Latin hypercube rows depend on it), found none");
  if (i >= def.runs)
    throw ConfigError("--mc-run: expected a run of the study (0 to " + std::to_string(def.runs - 1) + "), found " +
                      std::to_string(i));
  checkCanWrite(out_h5, "--out");
  checkCanWrite(out_csv, "--csv");
  const std::vector<double> values = drawRunInputs(def, i);
  RunOptions ro;
  ro.wall_limit = wall_limit;
  ro.full_trajectory = true;
  const RunResult r = executeRun(def, i, values, ro);
  RunRecord rec;
  rec.status = r.ok ? "ok" : "failed: " + r.reason;
  rec.wall_time = r.wall_time;
  rec.steps = r.steps;
  rec.key_times = r.key_times;
  if (!out_h5.empty() && r.has_trajectory) writeRunHdf5(out_h5, r.model, r.trajectory, rec);
  if (!out_csv.empty() && r.has_trajectory) writeRunCsv(out_csv, r.trajectory);
  if (!r.ok) std::cerr << "ppsim run: " << config << ", run " << i << ": the run failed: " << r.reason << "\n";
  if (!quiet) {
    std::printf("ppsim run %s, run %zu of the study (%s, seed %llu, %s%s): %s\n", config.c_str(), i, disp.c_str(),
                static_cast<unsigned long long>(seed), samplingMethodName(def.spec.method),
                def.isNominal(i) ? ", the nominal run" : "", rec.status.c_str());
    std::printf("  inputs\n");
    for (std::size_t j = 0; j < values.size(); ++j) {
      const DispersedParameter& p = def.spec.parameters[j];
      const std::string label = p.labelOf(values[j]);
      std::printf("    %-40s %.17g %s%s\n", p.name.c_str(), values[j], p.unit.c_str(),
                  label.empty() ? "" : (" (= " + label + ")").c_str());
    }
    std::printf("  key times\n");
    for (const KeyTime& kt : r.key_times) std::printf("    %-40s %.17g s\n", kt.name.c_str(), kt.time);
    std::printf("  outputs\n");
    for (std::size_t k = 0; k < r.outputs.size(); ++k)
      std::printf("    %-40s %.17g %s\n", def.output_names[k].c_str(), r.outputs[k], def.output_units[k].c_str());
    if (r.has_trajectory) {
      RunOutcome res;
      res.trajectory = r.trajectory;
      res.key_times = r.key_times;
      res.end_time = r.end_time;
      res.steps = r.steps;
      res.rhs_evaluations = r.rhs_evaluations;
      res.other_evaluations = r.other_evaluations;
      res.line_peaks = r.line_peaks;
      printRunSummary(makeRunModel(def, values, i), r.model, res, rec);
    }
    if (!out_h5.empty()) std::printf("  wrote %s\n", out_h5.c_str());
    if (!out_csv.empty()) std::printf("  wrote %s\n", out_csv.c_str());
  }
  return r.ok ? 0 : 1;
}

struct RunArgs {
  std::string config, out_h5, out_csv, disp;
  bool quiet = false;
  std::uint64_t seed = 0;
  long mc_run = -1, runs = 0;
  double wall_limit = std::numeric_limits<double>::infinity();
};

}  // namespace

namespace ppsim::cli {

Command addRunCommand(CLI::App& app) {
  auto a = std::make_shared<RunArgs>();
  CLI::App* run = app.add_subcommand("run", "Simulate one model and write its trajectory (HDF5 and/or CSV)");
  run->add_option("config", a->config, "Model file (TOML; keys in docs/config.md)")->required()->check(CLI::ExistingFile);
  run->add_option("--out", a->out_h5, "Write the trajectory to this HDF5 file (layout in docs/output.md)");
  run->add_option("--csv", a->out_csv, "Write the trajectory to this CSV file (columns in docs/output.md)");
  run->add_flag("-q,--quiet", a->quiet, "Print nothing but errors");
  CLI::Option* run_disp =
      run->add_option("--dispersions", a->disp, "With --mc-run: the study's dispersion file (docs/dispersions.md)")
          ->check(CLI::ExistingFile);
  CLI::Option* run_seed = run->add_option("--seed", a->seed, "With --mc-run: the study's master seed")->check(seedText());
  CLI::Option* run_i =
      run->add_option("--mc-run", a->mc_run, "Replay run i of the study alone (its key times and outputs equal the study's row)")
          ->check(integerIn(0, kMaxRuns - 1, "a run index"));
  run->add_option("--runs", a->runs, "With --mc-run: the study's number of runs (needed for lhs sampling)")
      ->check(integerIn(1, kMaxRuns, "a number of runs"));
  run->add_option("--wall-limit", a->wall_limit, "With --mc-run: the wall-time limit of the run [s]")->check(positiveNumber("s"));
  run_i->needs(run_disp)->needs(run_seed);
  run_disp->needs(run_i);
  run->footer(
      "Writes per real body position [m], velocity [m/s], attitude (quaternion and roll/pitch/yaw [rad]) and angular\n"
      "velocity [rad/s], per line length [m] and tension [N], and the energies [J], every simulation.output_interval.\n"
      "Exit codes: 0 done, 1 the simulation failed (output still written, marked failed) or --out / --csv cannot be\n"
      "written (checked before simulating), 2 bad input.");
  return {run, [a, run_i]() {
            if (a->mc_run >= 0 || run_i->count() > 0)
              return replayCommand(a->config, a->disp, a->seed, a->mc_run, a->runs, a->wall_limit, a->out_h5, a->out_csv,
                                   a->quiet);
            return runCommand(a->config, a->out_h5, a->out_csv, a->quiet);
          }};
}

}  // namespace ppsim::cli
