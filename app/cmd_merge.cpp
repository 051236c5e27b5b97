// `ppsim merge part_*.h5 -o study.h5`: the shards of one study (`ppsim mc … --shard k/N`) into one study
// file with the statistics of the whole study (montecarlo/merge.hpp). Exit codes: 0 merged, 1 an I/O
// error, 2 the files are not the shards of one study (or lack runs without --allow-incomplete).
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "analysis/study_statistics.hpp"
#include "app/commands.hpp"
#include "app/option_checks.hpp"
#include "montecarlo/merge.hpp"

namespace ppsim::cli {

namespace {

struct MergeArgs {
  std::vector<std::string> inputs;
  std::string out;
  bool force = false, allow_incomplete = false, quiet = false;
  int threads = 0;
};

int runMerge(const MergeArgs& a) {
  MergeOptions opt;
  opt.inputs = a.inputs;
  opt.out = a.out;
  opt.force = a.force;
  opt.allow_incomplete = a.allow_incomplete;
  opt.threads = a.threads;
  // The statistics, as ppsim mc writes them.
  opt.finish_step = [](hid_t file, const SampleStore* samples) { analysis::writeStudyStatistics(file, samples); };
  const MergeReport rep = mergeShards(opt);
  if (!rep.complete) {
    std::fprintf(stderr, "ppsim merge: warning: %s lacks %zu of the %zu runs", a.out.c_str(), rep.missing_runs.size(), rep.runs);
    if (!rep.missing_shards.empty())
      std::fprintf(stderr, " (no file of shard %s of %zu)", describeRuns(rep.missing_shards).c_str(), rep.shards);
    std::fprintf(stderr,
                 ": runs %s. It is marked incomplete and has no /statistics; complete it with\n"
                 "  ppsim mc %s --dispersions %s --runs %zu --seed %s --keep-trajectories %s --compression %s --out %s --resume\n"
                 "(and the --trajectory-rate of the shards, if they had one)\n",
                 describeRuns(rep.missing_runs).c_str(), rep.config_path.c_str(), rep.dispersion_path.c_str(), rep.runs,
                 rep.seed_text.c_str(), rep.keep_trajectories.c_str(), rep.compression.c_str(), a.out.c_str());
  }
  if (!a.quiet) {
    std::printf("ppsim merge %s: %zu file(s) of %zu shard(s), %zu of %zu runs (%zu ok, %zu failed)%s\n", a.out.c_str(),
                a.inputs.size(), rep.shards, rep.ok + rep.failed, rep.runs, rep.ok, rep.failed,
                rep.complete ? "; statistics of the whole study written" : "; incomplete");
  }
  return 0;
}

}  // namespace

Command addMergeCommand(CLI::App& app) {
  auto args = std::make_shared<MergeArgs>();
  CLI::App* sub = app.add_subcommand("merge", "Merge the shards of a study (ppsim mc --shard k/N) into one study file");
  sub->add_option("shards", args->inputs, "The shard files (HDF5), in any order")->required()->check(CLI::ExistingFile);
  sub->add_option("-o,--out", args->out, "The merged study file (written as <out>.partial, then renamed)")->required();
  sub->add_flag("--force", args->force, "Replace an existing --out");
  sub->add_flag("--allow-incomplete", args->allow_incomplete,
                "Merge even if shards or runs are missing (a warning lists them): the file is marked incomplete, without "
                "statistics, and ppsim mc … --resume on it completes it");
  sub->add_option("--threads", args->threads, "OpenMP threads of the statistics (default: one per core)")
      ->check(integerIn(1, kMaxThreads, "a number of threads"));
  sub->add_flag("-q,--quiet", args->quiet, "Print nothing but errors and warnings");
  sub->footer(
      "The shards must be of one study: same config text, dispersion text, seed, runs, sampling, --keep-trajectories,\n"
      "--trajectory-rate, --compression and shard count N, made by this ppsim version, with disjoint run sets;\n"
      "otherwise the merge is refused naming the files and the field (exit 2). The statistics are computed as ppsim mc\n"
      "computes them, so they equal those of the whole study run at once. Exit codes: 0 merged, 1 I/O error, 2 bad\n"
      "input.");
  return {sub, [args] { return runMerge(*args); }};
}

}  // namespace ppsim::cli
