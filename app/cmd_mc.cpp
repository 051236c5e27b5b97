// `ppsim mc CONFIG --dispersions DISP --runs N --seed S --out STUDY.h5`: a Monte Carlo dispersion study
// into one HDF5 file (montecarlo/driver.hpp), its statistics written by analysis/ when it is complete, a
// summary printed. Exit codes: 0 done (failed runs are recorded, not fatal), 1 an I/O error, 2 bad input,
// 128 + the signal (130, 143) when SIGINT / SIGTERM stopped it (the file ready for --resume).
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <unistd.h>

#include "analysis/requirements.hpp"
#include "analysis/study_statistics.hpp"
#include "app/commands.hpp"
#include "app/option_checks.hpp"
#include "app/process.hpp"
#include "core/errors.hpp"
#include "montecarlo/driver.hpp"
#include "montecarlo/mpi.hpp"
#include "montecarlo/study.hpp"

namespace {

using namespace ppsim;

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
  std::string config, disp, out, keep = "100", shard, compression = "none";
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

// The dispersion file's [[requirement]]s name quantities of this model: bad input before any run starts.
void checkRequirementNames(const StudyDefinition& def) {
  std::vector<analysis::Requirement> reqs = analysis::parseRequirements(def.spec.text, def.spec.path, false);
  std::vector<std::string> events, phases;
  for (const Event& e : def.view.model.events) events.push_back(e.name);
  for (const Phase& p : def.phases) phases.push_back(p.name);
  analysis::resolveRequirements(reqs, events, phases, def.output_names);
}

// The study's per-run tables (inputs, status, outputs, key times with their body's position and velocity,
// phases) live in memory while the statistics are computed, about twice over; measured: 0.23 kB per run for
// a 3-input, 7-output, 3-event study, 31 doubles. A --runs whose tables would take more than half of the
// machine's memory is refused before anything runs, naming the bound, instead of ending in std::bad_alloc.
void checkRunsFitMemory(const StudyDefinition& def, std::size_t shards) {
  const double per_run = 16.0 * static_cast<double>(def.spec.parameters.size() + def.output_names.size() +
                                                    7 * def.view.model.events.size() + def.phases.size() + 8);
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
  if (pages <= 0 || page <= 0) return;  // unknown: let the allocation decide
  const double memory = static_cast<double>(pages) * static_cast<double>(page);
  const auto max_runs = static_cast<std::size_t>(0.5 * memory / per_run);
  const std::size_t held = shards > 0 ? (def.runs + shards - 1) / shards : def.runs;  // a shard holds its runs only
  if (held <= max_runs) return;
  char buf[400];
  std::snprintf(buf, sizeof buf,
                "--runs: expected at most %zu runs for this study on this machine (its per-run tables take about %.0f bytes "
                "a run in memory, and %.1f GiB is half of the memory), found %zu; split it with --shard k/N on machines "
                "of their own",
                max_runs * std::max<std::size_t>(shards, 1), per_run, 0.5 * memory / (1024.0 * 1024.0 * 1024.0), def.runs);
  throw ConfigError(buf);
}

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
  // Rank 0 prints its error before the session's MPI_Finalize, which waits for every rank: a rank that
  // failed alike and returned could otherwise end the job (mpirun stops it at a rank's non-zero exit)
  // before rank 0's message reached mpirun (MpiCli.BadInputUnderMpirunExitsTwoWithOneMessage, under load).
  if (ppsim::mpi::worldRank() == 0) return ppsim::cli::runWithExitCodes([&] { return mcStudy(a, a.quiet); });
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
  if (!h5::compressionFromName(a.compression, opt.compression))
    throw ConfigError("--compression: expected none, rle or deflate, found \"" + a.compression + "\"");
  if (a.runs < 1) throw ConfigError("--runs: expected at least 1 run, found " + std::to_string(a.runs));
  const StudyDefinition def = makeStudy(a.config, a.disp, a.seed, static_cast<std::size_t>(a.runs));
  checkRunsFitMemory(def, opt.shards);
  checkRequirementNames(def);
  checkSamplingRuns(def);
  analysis::StudyStatistics statistics;  // written into the file by the driver when the study is complete
  opt.finish_step = [&statistics](hid_t file, const SampleStore* samples) {
    statistics = analysis::writeStudyStatistics(file, samples);
  };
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
      if (!statistics.requirements.empty())
        std::printf("  requirements (failed runs count as violations unless a requirement says otherwise)\n%s",
                    analysis::formatRequirementResults(statistics.requirements, "    ").c_str());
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

namespace ppsim::cli {

Command addMcCommand(CLI::App& app) {
  auto mc = std::make_shared<McArgs>();
  CLI::App* mcc = app.add_subcommand("mc", "Run a Monte Carlo dispersion study and write it to one HDF5 file");
  mcc->add_option("config", mc->config, "Model file (TOML; keys in docs/config.md)")->required()->check(CLI::ExistingFile);
  mcc->add_option("--dispersions", mc->disp, "Dispersion file (TOML; docs/dispersions.md)")->required()->check(CLI::ExistingFile);
  mcc->add_option("--runs", mc->runs, "Number of runs N (run 0 is the nominal one unless [sampling] nominal_run = false)")
      ->required()
      ->check(integerIn(1, kMaxRuns, "a number of runs"));
  mcc->add_option("--seed", mc->seed, "Master seed: run i's numbers come from (seed, i) alone")->required()->check(seedText());
  mcc->add_option("--out", mc->out, "The study's HDF5 file (layout in docs/output.md)")->required();
  mcc->add_option("--threads", mc->threads, "OpenMP threads (default: one per core); results do not depend on it")
      ->check(integerIn(1, kMaxThreads, "a number of threads"));
  mcc->add_flag("--resume", mc->resume, "Finish an interrupted study in --out: run only the runs it does not hold yet");
  mcc->add_flag("--force", mc->force, "Replace an existing --out");
  mcc->add_option("--keep-trajectories", mc->keep, "Keep the trajectories of runs 0 … K-1, or all, or none (default 100)");
  mcc->add_option("--trajectory-rate", mc->rate, "Sample rate of kept trajectories [Hz] (default: the model's output rate)")
      ->check(positiveNumber("Hz"));
  mcc->add_option("--compression", mc->compression,
                  "How kept trajectories are stored: none (default, the fastest), rle or deflate (smaller files)");
  mcc->add_option("--target-se", mc->target_se, "Print the runs needed for this standard error of each mean key time [s]")
      ->check(positiveNumber("s"));
  mcc->add_option("--wall-limit", mc->wall_limit, "Wall-time limit per run [s]: a slower run is recorded as failed")
      ->check(positiveNumber("s"));
  mcc->add_option("--progress-seconds", mc->progress_seconds,
                  "Seconds between progress lines when stderr is not a terminal (default 5)")
      ->check(positiveNumber("s"));
  mcc->add_option(
         "--batch-seconds", mc->batch_seconds,
         "Finished runs are flushed to the file at least this often [s] (default 1): a kill loses at most that much work")
      ->check(positiveNumber("s"));
  mcc->add_option("--shard", mc->shard,
                  "Run only shard k of N (1 <= k <= N): the runs i with i mod N = k-1, into a file of their own; "
                  "`ppsim merge` joins the shards");
  mcc->add_flag("-q,--quiet", mc->quiet, "Print nothing but errors");
  mcc->footer(
      "Writes /meta, /inputs (runs x parameters), /status, /outputs, /keytimes, /trajectories and /statistics\n"
      "(docs/output.md). Finished runs are flushed in batches: after Ctrl-C, SIGTERM or kill -9 the file holds every\n"
      "finished batch, and --resume completes it with the same statistics as an uninterrupted study.\n"
      "Under mpirun (a build with MPI) rank 0 writes the file and hands runs to every rank; the file equals one process's.\n"
      "Exit codes: 0 done (failed runs are recorded, not fatal), 1 I/O error, 2 bad input, 130/143 stopped by a signal.");
  return {mcc, [mc]() { return mcCommand(*mc); }};
}

}  // namespace ppsim::cli
