// `ppsim merge`: the shards of one study (`ppsim mc … --shard k/N`, montecarlo/driver.hpp) into one study
// file, equal to the file a single process makes of the whole study (but for wall times and /meta).
//
// The shards must be of one study: the same config text, dispersion text, seed, runs, sampling, nominal
// run, kept trajectories and their rate, shard count N, and made by this ppsim version (the merge draws
// the inputs again and recomputes the statistics, and both must be this version's); their run sets must
// be disjoint (no two files hold the same run, no shard index twice). Anything else is bad input
// (ConfigError, exit 2) naming the files and the field that differs.
//
// A missing shard, or a shard with runs not done, is refused too, unless allow_incomplete: then the
// merged file is written without /statistics and marked incomplete, and `ppsim mc … --resume` on it
// (without --shard) runs the missing runs and writes the statistics.
//
// The merged file is made like a study file (StudyFile::create, one batch per shard, the kept
// trajectories copied as stored), its statistics by StudyFile::finish — the code of `ppsim mc` — and it
// appears atomically: written as "<out>.partial", renamed into place.
#pragma once
#include <string>
#include <vector>

#include "montecarlo/study_file.hpp"

namespace ppsim {

struct MergeOptions {
  std::vector<std::string> inputs;
  std::string out;
  bool force = false;             // replace an existing out
  bool allow_incomplete = false;  // write a merged file that lacks runs (for --resume)
  int threads = 0;                // OpenMP threads of the statistics (0: the default)
  StudyFinishStep finish_step;    // run on the merged file when it is complete (the statistics, as ppsim mc does)
};

struct MergeReport {
  std::size_t runs = 0, ok = 0, failed = 0;
  std::size_t shards = 0;                                                  // N
  std::vector<std::size_t> missing_shards;                                 // the k of no input file
  std::vector<std::size_t> missing_runs;                                   // runs no input file holds done
  bool complete = false;                                                   // every run is there: /statistics written
  std::string config_path, dispersion_path, seed_text, keep_trajectories;  // from the shards' /meta
  std::string compression;                                                 // likewise (--compression)
};

MergeReport mergeShards(const MergeOptions& opt);

// Runs as short text: "3, 7-9, 12" (at most `limit` stretches, then ", … (n in all)").
std::string describeRuns(const std::vector<std::size_t>& runs, std::size_t limit = 12);

}  // namespace ppsim
