// The parallel driver of a dispersion study (`ppsim mc`): draws every run's inputs and writes them
// before any run starts, runs the missing runs on OpenMP threads (one simulation per thread at a time,
// dynamic schedule), and lets one writer at a time (a critical section) flush finished runs in batches.
// SIGINT and SIGTERM stop it between runs: the runs in flight finish, the last batch is flushed and the
// file is left ready for --resume. A second signal ends the process at once (the file still holds every
// flushed batch).
// Under an MPI launcher with more than one rank (`mpirun -np N ppsim mc …`, montecarlo/mpi_driver.cpp) rank 0
// opens and writes the file and hands run indices to the ranks; the file equals a single process's.
// With a shard (--shard k/N) only the runs i with i mod N = k − 1 are run (a job array's part of a study;
// `ppsim merge` puts the parts together, montecarlo/merge.hpp).
#pragma once
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "montecarlo/study.hpp"
#include "montecarlo/study_file.hpp"

namespace ppsim {

struct StudyOptions {
  std::string out;
  bool resume = false, force = false;
  int threads = 0;                                              // 0: OpenMP's default (the number of cores)
  long keep_trajectories = 100;                                 // runs 0 … K−1 keep a downsampled trajectory; -1 all, 0 none
  double trajectory_rate = 0.0;                                 // [Hz]; 0: the model's own output rate
  h5::Compression compression = h5::Compression::None;          // of the kept trajectories (--compression)
  double wall_limit = std::numeric_limits<double>::infinity();  // [s] per run
  double flush_seconds = 1.0;                                   // a batch is flushed when this old …
  std::size_t flush_runs = 256;                                 // … or this large …
  // … or when its kept trajectories reach this many bytes: the next runs' trajectories then reuse the memory
  // the written ones held (warm, mapped) instead of faulting in fresh pages (bench/README.md, "Session 10").
  std::size_t flush_bytes = std::size_t{4} << 20;
  double progress_seconds = 5.0;  // plain progress lines when stderr is not a terminal
  bool progress = true;
  std::size_t shard = 0, shards = 0;  // 1 <= shard <= shards; 0: the whole study
  StudyFinishStep finish_step;        // run on the file when the study is complete (statistics)
  // The kept samples of this session's runs held in memory for the envelopes, up to this many bytes (more
  // runs are read back from the file): montecarlo/sample_store.hpp.
  std::size_t envelope_memory = SampleStore::kDefaultBudget;
};

// Whether run i belongs to shard k of N (round robin: i mod N = k − 1, so every shard gets runs from the
// whole index range: the nominal run 0 in shard 1, and cheap and costly runs alike).
inline bool inShard(std::size_t run, std::size_t shard, std::size_t shards) { return shards == 0 || run % shards == shard - 1; }

struct StudyReport {
  std::size_t runs = 0, already_done = 0, ran = 0, ok = 0, failed = 0;
  std::size_t shard_runs = 0;                   // the runs this file is for: runs, or those of the shard
  std::map<std::string, std::size_t> failures;  // reason (first line, numbers kept) → count, over the whole file
  bool interrupted = false;
  int signal = 0;
  double wall_time = 0.0;              // [s] of this session
  double run_seconds = 0.0;            // [s] the runs' own wall times, summed (the parallel part)
  double writer_seconds = 0.0;         // [s] in the writer's critical section (the serial part)
  std::size_t batches = 0;             // batches of finished runs written this session (the last one included)
  std::vector<double> thread_cpu;      // [s] CPU time of each thread in the parallel part (a load-independent
                                       // measure of balance: on idle cores the parallel part takes the largest)
  double serial_cpu = 0.0;             // [s] CPU time of the session outside the parallel part (with MPI: rank 0's
                                       // main thread: setup, dispatch, writing, statistics)
  int rank = 0, ranks = 1;             // MPI: this process's rank and the job's ranks (1 without MPI)
  std::vector<int> rank_threads;       // MPI: the compute threads of each rank (thread_cpu holds rank 0's first)
  std::vector<std::size_t> rank_runs;  // MPI: the runs each rank ran this session
  int exit_code = 0;                   // MPI, ranks > 0: the exit code the job has (rank 0 reports it)
};

// Throws ConfigError for bad input (the study file exists without --resume/--force, or does not match).
// Under MPI every rank calls it with the same arguments; only rank 0's report has the results (the
// others return rank > 0 and exit_code).
StudyReport runStudy(const StudyDefinition& def, const StudyOptions& opt);

}  // namespace ppsim
