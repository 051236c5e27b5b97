// The parts of the study driver (montecarlo/driver.cpp) that the MPI driver (montecarlo/mpi_driver.cpp)
// shares: signals, the file's preparation, the writer that flushes finished runs in batches, the end.
#pragma once
#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "montecarlo/driver.hpp"
#include "montecarlo/io/file_lock.hpp"
#include "montecarlo/study_file.hpp"

namespace ppsim::detail {

// The signal (SIGINT, SIGTERM) received while a SignalGuard lives; 0 if none.
int pendingSignal();

// Installs the handlers for the life of the study and puts the old ones back. The first signal is
// recorded; a second one ends the process.
class SignalGuard {
 public:
  SignalGuard();
  ~SignalGuard();
  SignalGuard(const SignalGuard&) = delete;
  SignalGuard& operator=(const SignalGuard&) = delete;

 private:
  void (*old_int_)(int);
  void (*old_term_)(int);
};

double threadCpuSeconds();

struct PreparedStudy {
  h5::FileLock lock;  // held while the file is written (declared first: released after the file is closed)
  std::unique_ptr<StudyFile> file;
  StudyFileSettings settings;
  std::vector<std::size_t> todo;  // the runs (of the shard) not done yet, in index order
  std::size_t failed_before = 0;
};

// Creates the file (or reopens it with --resume) and lists the runs to do; fills rep.runs, shard_runs and
// already_done. Throws ConfigError for bad input.
PreparedStudy prepareStudy(const StudyDefinition& def, const StudyOptions& opt, const std::vector<double>& inputs, int threads,
                           int ranks, StudyReport& rep);

// The trajectory sample interval of the study's kept runs [s].
double trajectoryInterval(const StudyDefinition& def, const StudyOptions& opt);
// Runs run i (its inputs: row i of `inputs`).
RunResult runOne(const StudyDefinition& def, const StudyOptions& opt, const std::vector<double>& inputs, std::size_t run);

class Progress;

// The one writer: finished runs are added from any thread and flushed in batches (at least every
// --batch-seconds, or every flush_runs runs, or flush_bytes of kept trajectories). A batch that cannot be written stops the study
// (failed()).
class BatchWriter {
 public:
  BatchWriter(StudyFile& file, const StudyOptions& opt, StudyReport& rep, std::size_t failed_before);
  ~BatchWriter();
  void add(RunResult&& r);
  void add(std::vector<RunResult>&& runs);
  // Flushes what is pending if the batch is old enough (or `force`), and redraws the progress line.
  void tick(bool force);
  bool failed() const;
  // The last batch; throws if a batch could not be written. Returns the runs done this session.
  void close();

 private:
  void addLocked(RunResult&& r);
  void flushLocked(bool force);
  mutable std::mutex mutex_;
  StudyFile& file_;
  const StudyOptions& opt_;
  StudyReport& rep_;
  std::unique_ptr<Progress> progress_;
  std::vector<RunResult> pending_;
  std::chrono::steady_clock::time_point last_flush_;
  std::size_t done_, failed_, on_disk_;
  std::size_t pending_bytes_ = 0;  // of the pending runs' packed trajectories
  std::string error_;
};

// After the last batch: the statistics (unless a signal stopped the study) and the failures by kind.
void finishStudy(StudyFile& file, const StudyFinishStep& step, StudyReport& rep);

// Runs the study on the ranks of an MPI job (montecarlo/mpi_driver.cpp; only in a build with MPI).
StudyReport runStudyMpi(const StudyDefinition& def, const StudyOptions& opt);

}  // namespace ppsim::detail
