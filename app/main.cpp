// ppsim: the command line. Exit codes: 0 success, 1 the simulation failed (the output is still
// written, marked failed) or an I/O error, 2 bad input (config, dispersions or command line);
// `ppsim mc` stopped by SIGINT / SIGTERM: 128 + the signal (130, 143), the file ready for --resume.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "analysis/study_statistics.hpp"
#include "app/commands.hpp"
#include "core/config/config.hpp"
#include "core/errors.hpp"
#include "core/run.hpp"
#include "core/stages.hpp"
#include "core/simulator.hpp"
#include "montecarlo/driver.hpp"
#include "montecarlo/mpi.hpp"
#include "montecarlo/io/run_output.hpp"
#include "montecarlo/study.hpp"

namespace {

using namespace ppsim;

// The summary `ppsim run` prints: model size, integrator, steps, key times, final states, peak tensions.
void printRunSummary(const StagedModel& sm, const LoadedModel& lm, const RunOutcome& res, const RunRecord& rec) {
  if (sm.stages.size() > 1) std::printf("  %zu stages; the first: ", sm.stages.size());
  std::printf("  %d virtual bodies (%d coordinates), %zu bodies, %zu lines; ", sm.stages[0].model.numVirtualBodies(),
              sm.stages[0].model.nq(), sm.stages[0].model.bodies.size(), sm.stages[0].model.lines.size());
  if (lm.settings.integrator == "dopri5")
    std::printf("dopri5, rtol = %g, atol = %g, max step %g s\n", lm.settings.rtol, lm.settings.atol, lm.settings.max_step);
  else
    std::printf("%s, h = %g s\n", lm.settings.integrator.c_str(), lm.settings.step);
  std::printf("  simulated %.6g s in %ld steps (%ld rejected), wall time %.3f s\n", res.end_time, rec.steps, res.rejected,
              rec.wall_time);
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
    for (const Line& l : lm.model.lines) {
      const auto col = static_cast<std::size_t>(traj.column(l.name + ".tension"));
      double peak = 0.0, tpeak = 0.0;
      for (std::size_t r = 0; r < traj.rows(); ++r)
        if (traj.at(r, col) > peak) peak = traj.at(r, col), tpeak = traj.at(r, 0);
      std::printf("  line %-15s peak tension %12.5g N at t = %.4f s (sampled)\n", l.name.c_str(), peak, tpeak);
    }
  }
}

int runCommand(const std::string& config, const std::string& out_h5, const std::string& out_csv, bool quiet) {
  const StagedModel sm = loadStagedModelFile(config);
  const LoadedModel lm = makeOutputView(sm);
  const RunOutcome res = simulateStaged(sm);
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
    for (std::size_t j = 0; j < values.size(); ++j)
      std::printf("    %-40s %.17g %s\n", def.spec.parameters[j].name.c_str(), values[j], def.spec.parameters[j].unit.c_str());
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
      printRunSummary(makeRunModel(def, values, i), r.model, res, rec);
    }
    if (!out_h5.empty()) std::printf("  wrote %s\n", out_h5.c_str());
    if (!out_csv.empty()) std::printf("  wrote %s\n", out_csv.c_str());
  }
  return r.ok ? 0 : 1;
}

void printTable(const char* title, const std::vector<analysis::ColumnSummary>& cols, double target_se) {
  if (cols.empty()) return;
  std::printf("  %s\n", title);
  std::printf("    %-32s %-6s %6s %27s %27s %11s %11s", "name", "unit", "n", "mean ± σ", "min – max", "SE(mean)", "SE(σ)");
  if (target_se > 0) std::printf("  runs for SE(mean) = %g s", target_se);
  std::printf("\n");
  for (const auto& c : cols) {
    const auto& m = c.summary.moments;
    char ms[64], mm[64];
    std::snprintf(ms, sizeof ms, "%.6g ± %.4g", m.mean, m.std);
    std::snprintf(mm, sizeof mm, "%.6g – %.6g", m.min, m.max);
    std::printf("    %-32s %-6s %6zu %27s %27s %11.3g %11.3g", c.name.c_str(), c.unit.c_str(), m.n, ms, mm, c.summary.se_mean,
                c.summary.se_std);
    if (target_se > 0 && c.unit == "s") std::printf("  %.0f", analysis::runsForStandardError(m.std, target_se));
    std::printf("\n");
  }
}

struct McArgs {
  std::string config, disp, out, keep = "100", shard;
  std::uint64_t seed = 0;
  long runs = 0;
  int threads = 0;
  bool resume = false, force = false, quiet = false;
  double rate = 0.0, target_se = 0.0, wall_limit = std::numeric_limits<double>::infinity(), progress_seconds = 5.0;
  double batch_seconds = 1.0;
};

// "k/N" with 1 <= k <= N.
void parseShard(const std::string& text, StudyOptions& opt) {
  const std::size_t slash = text.find('/');
  std::size_t k = 0, n = 0, used_k = 0, used_n = 0;
  try {
    if (slash != std::string::npos) {
      k = std::stoul(text.substr(0, slash), &used_k);
      n = std::stoul(text.substr(slash + 1), &used_n);
    }
  } catch (const std::exception&) {
    used_k = 0;
  }
  if (slash == std::string::npos || used_k != slash || used_n != text.size() - slash - 1 || text[0] == '-' ||
      text[slash + 1] == '-' || k < 1 || k > n)
    throw ConfigError("--shard: expected k/N with 1 <= k <= N (k is 1-based, like SLURM_ARRAY_TASK_ID in --array=1-N), found \"" +
                      text + "\"");
  opt.shard = k;
  opt.shards = n;
}

int mcStudy(const McArgs& a, bool quiet);

// Under an MPI launcher every rank runs this; rank 0 reports, the others stay silent (bad input is the
// same on every rank and rank 0 prints it).
int mcCommand(const McArgs& a) {
  if (!ppsim::mpi::available() && ppsim::mpi::launcherSize() > 1) {
    // Every rank would run the whole study into the same file.
    if (ppsim::mpi::launcherRank() != 0) return 0;  // rank 0 reports it, and its exit code ends the job
    throw ConfigError(
        "ppsim mc: expected one process (this ppsim is built without MPI), found an MPI launcher with " +
        std::to_string(ppsim::mpi::launcherSize()) +
        " ranks; build with -DPPSIM_WITH_MPI=ON (Debian: libopenmpi-dev), or use --shard k/N for separate processes");
  }
  ppsim::mpi::Session session;
  if (ppsim::mpi::worldRank() == 0) return mcStudy(a, a.quiet);
  try {
    return mcStudy(a, true);
  } catch (const ppsim::ConfigError&) {
    return 2;
  } catch (const std::exception&) {
    return 1;
  }
}

int mcStudy(const McArgs& a, bool quiet) {
  StudyOptions opt;
  opt.out = a.out;
  opt.resume = a.resume;
  opt.force = a.force;
  opt.threads = a.threads;
  opt.trajectory_rate = a.rate;
  opt.wall_limit = a.wall_limit;
  opt.progress_seconds = a.progress_seconds;
  opt.flush_seconds = a.batch_seconds;
  opt.progress = !quiet;
  if (!a.shard.empty()) parseShard(a.shard, opt);
  if (a.keep == "all") {
    opt.keep_trajectories = -1;
  } else if (a.keep == "none") {
    opt.keep_trajectories = 0;
  } else {
    std::size_t used = 0;
    long k = -1;
    try {
      k = std::stol(a.keep, &used);
    } catch (const std::exception&) {
    }
    if (used != a.keep.size() || k < 0)
      throw ConfigError("--keep-trajectories: expected a number of runs >= 0, \"all\" or \"none\", found \"" + a.keep + "\"");
    opt.keep_trajectories = k;
  }
  if (a.runs < 1) throw ConfigError("--runs: expected at least 1 run, found " + std::to_string(a.runs));
  const StudyDefinition def = makeStudy(a.config, a.disp, a.seed, static_cast<std::size_t>(a.runs));
  analysis::StudyStatistics statistics;  // written into the file by the driver when the study is complete
  opt.finish_step = [&statistics](hid_t file) { statistics = analysis::writeStudyStatistics(file); };
  const StudyReport rep = runStudy(def, opt);
  if (rep.rank > 0) return rep.exit_code;
  if (!quiet) {
    if (opt.shards > 0)
      std::printf(
          "ppsim mc %s: shard %zu/%zu, %zu of the %zu runs (%zu this session, %zu from before), %zu ok, %zu failed; %.1f s",
          a.out.c_str(), opt.shard, opt.shards, rep.shard_runs, rep.runs, rep.ran, rep.already_done, rep.ok, rep.failed,
          rep.wall_time);
    else
      std::printf("ppsim mc %s: %zu runs (%zu this session, %zu from before), %zu ok, %zu failed; %.1f s", a.out.c_str(),
                  rep.runs, rep.ran, rep.already_done, rep.ok, rep.failed, rep.wall_time);
    if (rep.ran > 0 && rep.wall_time > 0) std::printf(" (%.2f runs/s)", static_cast<double>(rep.ran) / rep.wall_time);
    std::printf("\n  time in runs %.2f s (summed over threads), in the writer %.2f s (one at a time: batches, statistics)\n",
                rep.run_seconds, rep.writer_seconds);
    std::printf("  CPU: %.2f s serial; per thread", rep.serial_cpu);
    for (double c : rep.thread_cpu) std::printf(" %.2f", c);
    std::printf(" s\n");
    if (rep.ranks > 1) {
      std::printf("  MPI: %d ranks, compute threads per rank", rep.ranks);
      for (int t : rep.rank_threads) std::printf(" %d", t);
      std::printf(", runs per rank");
      for (std::size_t n : rep.rank_runs) std::printf(" %zu", n);
      std::printf(" (rank 0's main thread dispatches and writes)\n");
    }
    if (!rep.failures.empty()) {
      std::printf("  failures by kind (numbers shown as #)\n");
      for (const auto& [why, count] : rep.failures) std::printf("    %6zu  %s\n", count, why.c_str());
    }
    if (!rep.interrupted) {
      printTable("key times", statistics.keytimes, a.target_se);
      printTable("outputs", statistics.outputs, a.target_se);
      std::printf("  statistics over the %zu ok runs written to %s:/statistics\n", statistics.ok, a.out.c_str());
    }
  }
  if (rep.interrupted) {
    std::fprintf(stderr,
                 "ppsim mc: stopped by signal %d after %zu of %zu runs; every finished run is in %s. Finish it with --resume.\n",
                 rep.signal, rep.ok + rep.failed, rep.runs, a.out.c_str());
    return 128 + rep.signal;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"ppsim " PPSIM_VERSION
               ": simulator of parachute-payload systems (Kane's method on a tree of virtual bodies, after Ke, Yang et "
               "al.)"};
  app.require_subcommand(1);
  std::string config, out_h5, out_csv, disp;
  bool quiet = false;
  std::uint64_t seed = 0;
  long mc_run = -1, runs = 0;
  double wall_limit = std::numeric_limits<double>::infinity();
  CLI::App* run = app.add_subcommand("run", "Simulate one model and write its trajectory (HDF5 and/or CSV)");
  run->add_option("config", config, "Model file (TOML; keys in docs/config.md)")->required()->check(CLI::ExistingFile);
  run->add_option("--out", out_h5, "Write the trajectory to this HDF5 file (layout in docs/output.md)");
  run->add_option("--csv", out_csv, "Write the trajectory to this CSV file (columns in docs/output.md)");
  run->add_flag("-q,--quiet", quiet, "Print nothing but errors");
  CLI::Option* run_disp =
      run->add_option("--dispersions", disp, "With --mc-run: the study's dispersion file (docs/dispersions.md)")
          ->check(CLI::ExistingFile);
  CLI::Option* run_seed = run->add_option("--seed", seed, "With --mc-run: the study's master seed");
  CLI::Option* run_i =
      run->add_option("--mc-run", mc_run, "Replay run i of the study alone (its key times and outputs equal the study's row)");
  run->add_option("--runs", runs, "With --mc-run: the study's number of runs (needed for lhs sampling)");
  run->add_option("--wall-limit", wall_limit, "With --mc-run: the wall-time limit of the run [s]");
  run_i->needs(run_disp)->needs(run_seed);
  run_disp->needs(run_i);
  run->footer(
      "Writes per real body position [m], velocity [m/s], attitude (quaternion and roll/pitch/yaw [rad]) and angular\n"
      "velocity [rad/s], per line length [m] and tension [N], and the energies [J], every simulation.output_interval.\n"
      "Exit codes: 0 done, 1 the simulation failed (output still written, marked failed), 2 bad input.");

  McArgs mc;
  CLI::App* mcc = app.add_subcommand("mc", "Run a Monte Carlo dispersion study and write it to one HDF5 file");
  mcc->add_option("config", mc.config, "Model file (TOML; keys in docs/config.md)")->required()->check(CLI::ExistingFile);
  mcc->add_option("--dispersions", mc.disp, "Dispersion file (TOML; docs/dispersions.md)")->required()->check(CLI::ExistingFile);
  mcc->add_option("--runs", mc.runs, "Number of runs N (run 0 is the nominal one unless [sampling] nominal_run = false)")
      ->required();
  mcc->add_option("--seed", mc.seed, "Master seed: run i's numbers come from (seed, i) alone")->required();
  mcc->add_option("--out", mc.out, "The study's HDF5 file (layout in docs/output.md)")->required();
  mcc->add_option("--threads", mc.threads, "OpenMP threads (default: one per core); results do not depend on it");
  mcc->add_flag("--resume", mc.resume, "Finish an interrupted study in --out: run only the runs it does not hold yet");
  mcc->add_flag("--force", mc.force, "Replace an existing --out");
  mcc->add_option("--keep-trajectories", mc.keep, "Keep the trajectories of runs 0 … K-1, or all, or none (default 100)");
  mcc->add_option("--trajectory-rate", mc.rate, "Sample rate of kept trajectories [Hz] (default: the model's output rate)");
  mcc->add_option("--target-se", mc.target_se, "Print the runs needed for this standard error of each mean key time [s]");
  mcc->add_option("--wall-limit", mc.wall_limit, "Wall-time limit per run [s]: a slower run is recorded as failed");
  mcc->add_option("--progress-seconds", mc.progress_seconds,
                  "Seconds between progress lines when stderr is not a terminal (default 5)");
  mcc->add_option(
      "--batch-seconds", mc.batch_seconds,
      "Finished runs are flushed to the file at least this often [s] (default 1): a kill loses at most that much work");
  mcc->add_option("--shard", mc.shard,
                  "Run only shard k of N (1 <= k <= N): the runs i with i mod N = k-1, into a file of their own; "
                  "`ppsim merge` joins the shards");
  mcc->add_flag("-q,--quiet", mc.quiet, "Print nothing but errors");
  mcc->footer(
      "Writes /meta, /inputs (runs x parameters), /status, /outputs, /keytimes, /trajectories and /statistics\n"
      "(docs/output.md). Finished runs are flushed in batches: after Ctrl-C, SIGTERM or kill -9 the file holds every\n"
      "finished batch, and --resume completes it with the same statistics as an uninterrupted study.\n"
      "Under mpirun (a build with MPI) rank 0 writes the file and hands runs to every rank; the file equals one process's.\n"
      "Exit codes: 0 done (failed runs are recorded, not fatal), 1 I/O error, 2 bad input, 130/143 stopped by a signal.");
  std::vector<ppsim::cli::Command> extra;  // app/cmd_*.cpp add theirs here
  extra.push_back(ppsim::cli::addCompareCommand(app));
  extra.push_back(ppsim::cli::addCheckCommand(app));
  extra.push_back(ppsim::cli::addReportCommand(app));
  extra.push_back(ppsim::cli::addMergeCommand(app));
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  }
  try {
    if (*run) {
      if (mc_run >= 0 || run_i->count() > 0)
        return replayCommand(config, disp, seed, mc_run, runs, wall_limit, out_h5, out_csv, quiet);
      return runCommand(config, out_h5, out_csv, quiet);
    }
    if (*mcc) return mcCommand(mc);
    for (const ppsim::cli::Command& c : extra)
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
