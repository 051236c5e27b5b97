#include "montecarlo/driver.hpp"

#include <omp.h>
#include <time.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <stdexcept>

#include "core/errors.hpp"
#include "montecarlo/driver_detail.hpp"
#include "montecarlo/mpi.hpp"
#include "montecarlo/study_file.hpp"
#include "montecarlo/io/run_output.hpp"

namespace ppsim {

namespace {

std::atomic<int> g_signal{0};

extern "C" void onSignal(int sig) {
  g_signal.store(sig);
  std::signal(sig, SIG_DFL);  // a second one ends the process
}

// A reason with its numbers replaced by '#', so that failures of one kind are counted together.
std::string reasonClass(const std::string& reason) {
  std::string out;
  const std::string first = reason.substr(0, reason.find('\n'));
  for (std::size_t i = 0; i < first.size();) {
    if (std::isdigit(static_cast<unsigned char>(first[i]))) {
      while (i < first.size() && (std::isdigit(static_cast<unsigned char>(first[i])) || first[i] == '.' || first[i] == 'e' ||
                                  ((first[i] == '-' || first[i] == '+') && i > 0 && first[i - 1] == 'e')))
        ++i;
      out += '#';
    } else {
      out += first[i++];
    }
  }
  return out;
}

std::string formatSeconds(double s) {
  char buf[32];
  if (!std::isfinite(s)) return "?";
  if (s < 60)
    std::snprintf(buf, sizeof buf, "%.0f s", s);
  else if (s < 3600)
    std::snprintf(buf, sizeof buf, "%dm%02ds", static_cast<int>(s / 60), static_cast<int>(s) % 60);
  else
    std::snprintf(buf, sizeof buf, "%dh%02dm", static_cast<int>(s / 3600), static_cast<int>(s / 60) % 60);
  return buf;
}

}  // namespace

namespace detail {

int pendingSignal() { return g_signal.load(); }

SignalGuard::SignalGuard() {
  g_signal.store(0);
  old_int_ = std::signal(SIGINT, onSignal);
  old_term_ = std::signal(SIGTERM, onSignal);
}

SignalGuard::~SignalGuard() {
  std::signal(SIGINT, old_int_);
  std::signal(SIGTERM, old_term_);
}

double threadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// The progress line: a bar on a terminal (redrawn in place), plain lines every few seconds otherwise.
class Progress {
 public:
  Progress(bool enabled, std::size_t total, std::size_t done_before, double plain_seconds)
      : enabled_(enabled),
        tty_(isatty(STDERR_FILENO) != 0),
        total_(total),
        before_(done_before),
        plain_(plain_seconds),
        start_(std::chrono::steady_clock::now()),
        last_(start_) {}
  void update(std::size_t done, std::size_t failed, std::size_t on_disk, bool final) {
    if (!enabled_) return;
    const auto now = std::chrono::steady_clock::now();
    const double since = std::chrono::duration<double>(now - last_).count();
    if (!final && since < (tty_ ? 0.2 : plain_)) return;
    last_ = now;
    const double el = std::chrono::duration<double>(now - start_).count();
    const std::size_t ran = done - before_;
    const double rate = el > 0 ? static_cast<double>(ran) / el : 0.0;
    const double eta = rate > 0 ? static_cast<double>(total_ - done) / rate : NAN;
    char line[256];
    if (tty_) {
      constexpr int kWidth = 30;
      const int filled = total_ ? static_cast<int>(kWidth * static_cast<double>(done) / static_cast<double>(total_)) : kWidth;
      std::string bar(static_cast<std::size_t>(filled), '#');
      bar.resize(kWidth, '.');
      std::snprintf(line, sizeof line, "\r[%s] %zu/%zu runs, %zu failed, %.1f runs/s, ETA %s   ", bar.c_str(), done, total_,
                    failed, rate, formatSeconds(eta).c_str());
      std::fputs(line, stderr);
      if (final) std::fputs("\n", stderr);
    } else {
      std::snprintf(line, sizeof line, "ppsim mc: %zu/%zu runs done (%zu on disk), %zu failed, %.1f runs/s, ETA %s\n", done,
                    total_, on_disk, failed, rate, formatSeconds(eta).c_str());
      std::fputs(line, stderr);
    }
    std::fflush(stderr);
  }

 private:
  bool enabled_, tty_;
  std::size_t total_, before_;
  double plain_;
  std::chrono::steady_clock::time_point start_, last_;
};

PreparedStudy prepareStudy(const StudyDefinition& def, const StudyOptions& opt, const std::vector<double>& inputs, int threads,
                           int ranks, StudyReport& rep) {
  if (opt.shards > 0 && (opt.shard < 1 || opt.shard > opt.shards))
    throw ConfigError("--shard: expected k/N with 1 <= k <= N, found " + std::to_string(opt.shard) + "/" +
                      std::to_string(opt.shards));
  PreparedStudy p;
  p.settings.keep_trajectories = opt.keep_trajectories;
  p.settings.trajectory_interval = trajectoryInterval(def, opt);
  p.settings.compression = opt.compression;
  p.settings.threads = threads;
  p.settings.ranks = ranks;
  p.settings.shard = opt.shard;
  p.settings.shards = opt.shards;
  p.settings.sample_store_bytes = opt.envelope_memory;
  p.lock = h5::FileLock::acquire(opt.out);  // before looking at the file: --force never removes a file in use
  const bool exists = std::filesystem::exists(opt.out);
  if (exists && opt.resume) {
    p.file = StudyFile::reopen(opt.out, def, inputs, p.settings, isoNow());
  } else {
    if (exists && !opt.force)
      throw ConfigError(opt.out +
                        ": expected a new results file, found an existing one (use --resume to finish that study, "
                        "or --force to replace it)");
    if (exists) std::filesystem::remove(opt.out);
    p.file = StudyFile::create(opt.out, def, inputs, p.settings, isoNow());
  }
  const std::vector<RunCode> codes = p.file->codes();
  rep.runs = def.runs;
  rep.shard_runs = 0;
  for (std::size_t i = 0; i < codes.size(); ++i) {
    if (!inShard(i, opt.shard, opt.shards)) continue;
    ++rep.shard_runs;
    if (codes[i] == RunCode::NotRun) p.todo.push_back(i);
    p.failed_before += codes[i] == RunCode::Failed;
  }
  rep.already_done = rep.shard_runs - p.todo.size();
  return p;
}

double trajectoryInterval(const StudyDefinition& def, const StudyOptions& opt) {
  return opt.trajectory_rate > 0.0 ? 1.0 / opt.trajectory_rate : def.nominal_output_interval;
}

RunResult runOne(const StudyDefinition& def, const StudyOptions& opt, const std::vector<double>& inputs, std::size_t i) {
  const std::size_t P = def.spec.parameters.size();
  RunOptions ro;
  ro.wall_limit = opt.wall_limit;
  ro.trajectory_interval = trajectoryInterval(def, opt);
  ro.keep_trajectory = opt.keep_trajectories < 0 || i < static_cast<std::size_t>(opt.keep_trajectories);
  ro.compression = opt.compression;
  const std::vector<double> values(inputs.begin() + static_cast<std::ptrdiff_t>(i * P),
                                   inputs.begin() + static_cast<std::ptrdiff_t>((i + 1) * P));
  return executeRun(def, i, values, ro);
}

BatchWriter::BatchWriter(StudyFile& file, const StudyOptions& opt, StudyReport& rep, std::size_t failed_before)
    : file_(file),
      opt_(opt),
      rep_(rep),
      progress_(std::make_unique<Progress>(opt.progress, rep.shard_runs, rep.already_done, opt.progress_seconds)),
      last_flush_(std::chrono::steady_clock::now()),
      done_(rep.already_done),
      failed_(failed_before),
      on_disk_(rep.already_done) {}

BatchWriter::~BatchWriter() = default;

void BatchWriter::add(RunResult&& r) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto entered = std::chrono::steady_clock::now();
  addLocked(std::move(r));
  flushLocked(false);
  progress_->update(done_, failed_, on_disk_, false);
  rep_.writer_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - entered).count();
}

void BatchWriter::add(std::vector<RunResult>&& runs) {
  if (runs.empty()) return;
  std::lock_guard<std::mutex> lock(mutex_);
  const auto entered = std::chrono::steady_clock::now();
  for (RunResult& r : runs) addLocked(std::move(r));
  flushLocked(false);
  progress_->update(done_, failed_, on_disk_, false);
  rep_.writer_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - entered).count();
}

void BatchWriter::tick(bool force) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto entered = std::chrono::steady_clock::now();
  if (!pending_.empty()) flushLocked(force);
  progress_->update(done_, failed_, on_disk_, false);
  rep_.writer_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - entered).count();
}

bool BatchWriter::failed() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return !error_.empty();
}

void BatchWriter::addLocked(RunResult&& r) {
  rep_.run_seconds += r.wall_time;
  ++done_;
  failed_ += !r.ok;
  for (const h5::PackedDataset& d : r.packed)
    for (const auto& c : d.chunks) pending_bytes_ += c.size();
  pending_.push_back(std::move(r));
}

void BatchWriter::flushLocked(bool force) {
  const auto now = std::chrono::steady_clock::now();
  if (!error_.empty()) return;
  if (!force && pending_.size() < opt_.flush_runs && pending_bytes_ < opt_.flush_bytes &&
      std::chrono::duration<double>(now - last_flush_).count() < opt_.flush_seconds)
    return;
  try {
    file_.writeBatch(pending_);
    rep_.batches += !pending_.empty();
    on_disk_ += pending_.size();  // only what the file holds now
    pending_.clear();
    pending_bytes_ = 0;
  } catch (const h5::NoSpace& e) {
    error_ = std::string(e.what()) + "; the file holds the " + std::to_string(on_disk_) +
             " runs finished before: make room, then finish the study with --resume";
  } catch (const std::exception& e) {
    error_ = e.what();
  }
  last_flush_ = now;
}

void BatchWriter::close() {
  std::lock_guard<std::mutex> lock(mutex_);
  // A failed write ends the study: the last progress line says what the file holds, as the message does.
  if (!error_.empty()) {
    progress_->update(done_, failed_, on_disk_, true);
    throw std::runtime_error(opt_.out + ": writing a batch failed: " + error_);
  }
  const auto t_last = std::chrono::steady_clock::now();
  try {
    file_.writeBatch(pending_);
  } catch (const h5::NoSpace& e) {
    progress_->update(done_, failed_, on_disk_, true);
    throw std::runtime_error(opt_.out + ": writing a batch failed: " + e.what() + "; the file holds the " +
                             std::to_string(on_disk_) + " runs finished before: make room, then finish the study with --resume");
  }
  rep_.batches += !pending_.empty();
  on_disk_ += pending_.size();
  pending_.clear();
  pending_bytes_ = 0;
  rep_.writer_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t_last).count();
  rep_.ran = done_ - rep_.already_done;
  progress_->update(done_, failed_, on_disk_, true);
}

void finishStudy(StudyFile& file, const StudyFinishStep& step, StudyReport& rep) {
  rep.signal = g_signal.load();
  rep.interrupted = rep.signal != 0;
  if (!rep.interrupted) {
    const auto t_fin = std::chrono::steady_clock::now();
    try {
      file.finish(isoNow(), step);
    } catch (const h5::NoSpace& e) {
      throw std::runtime_error(std::string(e.what()) +
                               ": every run is in the file, its statistics are not; make room, then --resume writes them");
    }
    rep.writer_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t_fin).count();
  }
  // The failures over the whole file, grouped by kind.
  const std::vector<RunCode> final_codes = file.codes();
  const std::vector<std::string> reasons = h5::readStrings(file.id(), layout::kStatusReason);
  for (std::size_t i = 0; i < final_codes.size(); ++i) {
    if (final_codes[i] == RunCode::Ok) ++rep.ok;
    if (final_codes[i] == RunCode::Failed) {
      ++rep.failed;
      ++rep.failures[reasonClass(reasons[i])];
    }
  }
}

}  // namespace detail

StudyReport runStudy(const StudyDefinition& def, const StudyOptions& opt) {
#ifdef PPSIM_HAVE_MPI
  if (mpi::worldSize() > 1) return detail::runStudyMpi(def, opt);
#endif
  const auto t0 = std::chrono::steady_clock::now();
  const double session_cpu0 = detail::threadCpuSeconds();
  StudyReport rep;
  const int threads = opt.threads > 0 ? opt.threads : omp_get_max_threads();
  // The statistics at the end use as many threads as the runs (and the caller's setting comes back after).
  struct ThreadsGuard {
    int old = omp_get_max_threads();
    ~ThreadsGuard() { omp_set_num_threads(old); }
  } threads_guard;
  omp_set_num_threads(threads);

  // Every input is drawn (and, for a new study, written) before any run starts.
  const std::vector<double> inputs = drawAllInputs(def);
  detail::PreparedStudy study = detail::prepareStudy(def, opt, inputs, threads, 1, rep);
  rep.rank_threads = {threads};

  detail::SignalGuard guard;
  detail::BatchWriter writer(*study.file, opt, rep, study.failed_before);
  const long n = static_cast<long>(study.todo.size());

  rep.thread_cpu.assign(static_cast<std::size_t>(threads), 0.0);
#pragma omp parallel num_threads(threads)
  {
    const double cpu0 = detail::threadCpuSeconds();
#pragma omp for schedule(dynamic, 1) nowait
    for (long k = 0; k < n; ++k) {
      if (writer.failed() || detail::pendingSignal() != 0) continue;
      writer.add(detail::runOne(def, opt, inputs, study.todo[static_cast<std::size_t>(k)]));
    }
    rep.thread_cpu[static_cast<std::size_t>(omp_get_thread_num())] = detail::threadCpuSeconds() - cpu0;
  }
  writer.close();
  detail::finishStudy(*study.file, opt.finish_step, rep);
  rep.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // The master thread (thread 0 of the team) outside the parallel region.
  rep.serial_cpu = detail::threadCpuSeconds() - session_cpu0 - rep.thread_cpu[0];
  return rep;
}

}  // namespace ppsim
