// `mpirun -np N ppsim mc …`: the study on the ranks of an MPI job (built with PPSIM_WITH_MPI).
//
// Every rank parses the same command line, so every rank has the study's definition and draws the same
// inputs (they depend on the seed and the run index alone). Rank 0 alone opens the file (creates it, or
// reopens it with --resume) and broadcasts whether that worked; then:
// - rank 0's main thread is the dispatcher and the writer: it polls for messages (MPI_Iprobe, sleeping
//   1 to 10 ms when there is none, so it costs next to no CPU), answers each request with the next run indices
//   of the to-do list, adds the results that come with it to the one BatchWriter, and flushes batches
//   on time (the kill-safe discipline of montecarlo/study_file.hpp);
// - rank 0 computes as well: its OpenMP team (a thread started for it) takes run indices from the same
//   to-do list and hands its results to the same writer;
// - every other rank's main thread talks to rank 0 and its OpenMP team runs what it is given. A rank
//   holds at most one run per thread plus one in reserve (so a thread that finishes finds its next run
//   without waiting for a round trip), and asks for more as runs finish, sending their results with the
//   request: runs go one at a time to whichever rank is free, so uneven run times balance out. (For very
//   short runs the reserve grows to about 20 ms of work, so that the round trip never idles a thread.)
// Only main threads call MPI (MPI_THREAD_FUNNELED). The file's rows are those of a single process: a run's
// numbers come from (seed, run index), and the writer stores runs by index whatever their order.
//
// Messages (bytes, montecarlo/run_codec.hpp): to rank 0, kToRoot {u8 final, u64 wanted, u64 n, n runs,
// [final: the thread CPU times]}; from rank 0, kAssign {u8 no_more, the run indices} (an answer to every
// message that is not final), and at the very end kDone to every rank.
//
// A signal (SIGINT, SIGTERM; mpirun sends SIGTERM to every rank when it is stopped) ends the handing out:
// rank 0 flushes what it holds at once, every rank finishes its runs in flight and sends them, rank 0
// writes them and leaves the file ready for --resume. A rank that dies loses only its runs in flight: they
// stay "not run" in /status/code (mpirun then usually ends the whole job; the file holds every flushed
// batch, and --resume completes it).
#include <mpi.h>
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <chrono>
#include <climits>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>

#include "core/errors.hpp"
#include "montecarlo/driver_detail.hpp"
#include "montecarlo/mpi.hpp"
#include "montecarlo/run_codec.hpp"

namespace ppsim::detail {

namespace {

constexpr int kToRoot = 101, kAssign = 102, kDone = 103;
// Sleeps between polls: rank 0 for requests (a rank's reserve, at least one run and 20 ms of work, covers
// the wait: a twentieth of the mean run time, 1 to 10 ms), a rank for rank 0's answer, and a rank with
// nothing to send (a finished run wakes it at once).
constexpr auto kAnswerPoll = std::chrono::milliseconds(1), kIdleWait = std::chrono::milliseconds(5);
std::chrono::microseconds rootPoll(std::size_t runs_seen, double seconds_seen) {
  if (runs_seen == 0) return std::chrono::microseconds(2000);
  const double us = 1e6 * seconds_seen / static_cast<double>(runs_seen) / 20.0;
  return std::chrono::microseconds(static_cast<long>(std::clamp(us, 1000.0, 10000.0)));
}

void send(int dest, int tag, const std::vector<unsigned char>& bytes) {
  if (bytes.size() > static_cast<std::size_t>(INT_MAX)) throw std::runtime_error("MPI: a message of more than 2 GB");
  MPI_Send(bytes.data(), static_cast<int>(bytes.size()), MPI_BYTE, dest, tag, MPI_COMM_WORLD);
}

// A waiting message from `source` with `tag`, received; false if there is none.
bool receive(int source, int tag, std::vector<unsigned char>& bytes, int& from) {
  int flag = 0;
  MPI_Status st;
  MPI_Iprobe(source, tag, MPI_COMM_WORLD, &flag, &st);
  if (!flag) return false;
  int count = 0;
  MPI_Get_count(&st, MPI_BYTE, &count);
  bytes.resize(static_cast<std::size_t>(count));
  MPI_Recv(bytes.data(), count, MPI_BYTE, st.MPI_SOURCE, tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  from = st.MPI_SOURCE;
  return true;
}

// The to-do list of rank 0, shared by its own threads and the requests of the other ranks.
class Dispenser {
 public:
  explicit Dispenser(const std::vector<std::size_t>& todo) : todo_(todo) {}
  std::vector<std::size_t> take(std::size_t wanted) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<std::size_t> out;
    while (out.size() < wanted && !stopped_ && next_ < todo_.size()) out.push_back(todo_[next_++]);
    return out;
  }
  bool exhausted() {
    std::lock_guard<std::mutex> lock(mutex_);
    return stopped_ || next_ >= todo_.size();
  }
  void stop() {
    std::lock_guard<std::mutex> lock(mutex_);
    stopped_ = true;
  }

 private:
  std::mutex mutex_;
  const std::vector<std::size_t>& todo_;
  std::size_t next_ = 0;
  bool stopped_ = false;
};

// Tells every other rank that rank 0 is done with the file (sent however rank 0 leaves), so that they
// wait for it asleep rather than spinning in MPI_Finalize while rank 0 computes the statistics.
struct DoneNotice {
  int size;
  ~DoneNotice() {
    const std::vector<unsigned char> none;
    for (int r = 1; r < size; ++r) send(r, kDone, none);
  }
};

// Rank 0's own runs: its OpenMP team takes run indices from the to-do list until it is empty, a signal
// comes or the writer fails; each thread's CPU time goes into cpu.
void computeOnRoot(const StudyDefinition& def, const StudyOptions& opt, const std::vector<double>& inputs, int threads,
                   BatchWriter& writer, Dispenser& dispenser, std::atomic<std::size_t>& runs, std::vector<double>& cpu) {
#pragma omp parallel num_threads(threads)
  {
    const double cpu0 = threadCpuSeconds();
    for (;;) {
      if (writer.failed() || pendingSignal() != 0) break;
      const std::vector<std::size_t> next = dispenser.take(1);
      if (next.empty()) break;
      writer.add(runOne(def, opt, inputs, next[0]));
      ++runs;
    }
    cpu[static_cast<std::size_t>(omp_get_thread_num())] = threadCpuSeconds() - cpu0;
  }
}

// Rank 0's dispatcher: what it knows of the other ranks.
struct Dispatch {
  BatchWriter& writer;
  Dispenser& dispenser;
  StudyReport& rep;
  std::vector<std::vector<double>> rank_cpu;  // per rank, its threads' CPU times (from its final message)
  int active;                                 // the ranks that have not sent their final message
  std::size_t runs_seen = 0;
  double seconds_seen = 0.0;
};

// A kToRoot message of rank `from`: its results to the writer, and unless it is the rank's final message,
// the answer with the next run indices.
void handleMessage(Dispatch& d, const std::vector<unsigned char>& bytes, int from) {
  codec::Reader in(bytes.data(), bytes.size());
  const bool final = in.get<std::uint8_t>() != 0;
  const auto wanted = in.get<std::uint64_t>();
  const auto n = in.get<std::uint64_t>();
  std::vector<RunResult> runs;
  for (std::uint64_t k = 0; k < n; ++k) {
    runs.push_back(codec::getRun(in));
    ++d.runs_seen;
    d.seconds_seen += runs.back().wall_time;
  }
  if (final) d.rank_cpu[static_cast<std::size_t>(from)] = in.getVector<double>();
  d.rep.rank_runs[static_cast<std::size_t>(from)] += runs.size();
  d.writer.add(std::move(runs));
  if (d.writer.failed()) d.dispenser.stop();
  if (final) {
    --d.active;
    return;
  }
  const std::vector<std::size_t> next = d.dispenser.take(static_cast<std::size_t>(wanted));
  codec::Writer out;
  out.put<std::uint8_t>(d.dispenser.exhausted() ? 1 : 0);
  std::vector<std::uint64_t> idx(next.begin(), next.end());
  out.putVector(idx);
  send(from, kAssign, out.bytes());
}

// Answers the other ranks and flushes batches on time until every rank, rank 0's team too, is done.
void dispatchRuns(Dispatch& d, const std::atomic<bool>& local_done) {
  bool signalled = false;
  std::vector<unsigned char> bytes;
  for (;;) {
    bool busy = false;
    int from = -1;
    while (receive(MPI_ANY_SOURCE, kToRoot, bytes, from)) {
      busy = true;
      handleMessage(d, bytes, from);
    }
    if (!signalled && pendingSignal() != 0) {
      signalled = true;
      d.dispenser.stop();
      d.writer.tick(true);  // what has arrived is on disk before mpirun's SIGKILL can come
    }
    if (d.writer.failed()) d.dispenser.stop();
    d.writer.tick(false);
    if (d.active == 0 && local_done.load()) break;
    if (!busy) std::this_thread::sleep_for(rootPoll(d.runs_seen, d.seconds_seen));
  }
}

StudyReport runRoot(const StudyDefinition& def, const StudyOptions& opt, const std::vector<double>& inputs, int threads,
                    PreparedStudy& study, StudyReport& rep, std::chrono::steady_clock::time_point t0, double session_cpu0) {
  const int size = rep.ranks;
  DoneNotice notice{size};
  SignalGuard guard;
  BatchWriter writer(*study.file, opt, rep, study.failed_before);
  Dispenser dispenser(study.todo);

  std::atomic<bool> local_done{false};
  std::atomic<std::size_t> local_runs{0};
  std::vector<double> local_cpu(static_cast<std::size_t>(threads), 0.0);
  std::thread compute([&] {
    computeOnRoot(def, opt, inputs, threads, writer, dispenser, local_runs, local_cpu);
    local_done.store(true);
  });

  rep.rank_runs.assign(static_cast<std::size_t>(size), 0);
  Dispatch d{writer, dispenser, rep, std::vector<std::vector<double>>(static_cast<std::size_t>(size)), size - 1};
  try {
    dispatchRuns(d, local_done);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ppsim: error: rank 0: %s\n", e.what());
    mpi::abortJob(1);
  }
  compute.join();
  writer.close();
  finishStudy(*study.file, opt.finish_step, rep);
  rep.thread_cpu = local_cpu;
  rep.rank_threads = {threads};
  rep.rank_runs[0] = local_runs.load();
  for (int r = 1; r < size; ++r) {
    const auto& c = d.rank_cpu[static_cast<std::size_t>(r)];
    rep.thread_cpu.insert(rep.thread_cpu.end(), c.begin(), c.end());
    rep.rank_threads.push_back(static_cast<int>(c.size()));
  }
  rep.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  rep.serial_cpu = threadCpuSeconds() - session_cpu0;  // the main thread: it computes no run
  return rep;
}

// How many runs a rank holds beyond one per thread: enough for about 20 ms of work (so that a round trip
// to rank 0 never leaves a thread idle, even for runs of a millisecond), at least one.
std::size_t reserveRuns(int threads, std::size_t runs_done, double seconds_done) {
  if (runs_done == 0 || seconds_done <= 0.0) return 1;
  const double mean = seconds_done / static_cast<double>(runs_done);
  return static_cast<std::size_t>(std::clamp(std::ceil(threads * 0.02 / mean), 1.0, 256.0));
}

// A kToRoot message: the finished runs, how many more the rank wants, and with `cpu` (the final message)
// its threads' CPU times.
std::vector<unsigned char> toRootMessage(std::size_t wanted, const std::vector<RunResult>& results,
                                         const std::vector<double>* cpu) {
  codec::Writer out;
  out.put<std::uint8_t>(cpu ? 1 : 0);
  out.put<std::uint64_t>(wanted);
  out.put<std::uint64_t>(results.size());
  for (const RunResult& r : results) codec::putRun(out, r);
  if (cpu) out.putVector(*cpu);
  return out.bytes();
}

// The runs a rank other than 0 holds: the indices rank 0 gave it, those running, the results not yet sent.
// Its OpenMP threads take from it and put back; its main thread fills it and empties it.
class WorkerQueue {
 public:
  // Indices from rank 0; with `close`, rank 0 has no more: the threads end when the queue is empty.
  void push(const std::vector<std::uint64_t>& idx, bool close) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      for (std::uint64_t i : idx) queue_.push_back(static_cast<std::size_t>(i));
      closed_ = closed_ || close;
    }
    work_.notify_all();
  }
  // A thread's next run; false when there is none to come (or a signal came).
  bool take(std::size_t& i) {
    std::unique_lock<std::mutex> lock(mutex_);
    work_.wait(lock, [&] { return !queue_.empty() || closed_; });
    if (queue_.empty() || pendingSignal() != 0) return false;
    i = queue_.front();
    queue_.pop_front();
    ++running_;
    return true;
  }
  void finished(RunResult&& r) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      --running_;
      ++runs_done_;
      seconds_done_ += r.wall_time;
      finished_.push_back(std::move(r));
    }
    results_ready_.notify_one();
  }
  struct Poll {
    std::vector<RunResult> results;  // finished since the last poll
    std::size_t wanted = 0;          // runs to ask rank 0 for
    bool idle = false;               // nothing runs or will: time for the final message
  };
  Poll poll(int threads, bool no_more) {
    Poll p;
    std::lock_guard<std::mutex> lock(mutex_);
    p.results.swap(finished_);
    const std::size_t holding = running_ + queue_.size();
    const std::size_t target = static_cast<std::size_t>(threads) + reserveRuns(threads, runs_done_, seconds_done_);
    p.wanted = no_more || holding >= target ? 0 : target - holding;
    p.idle = no_more && running_ == 0 && (queue_.empty() || pendingSignal() != 0);
    return p;
  }
  // Asleep until `timeout`, or (when this rank may send) until a run finishes.
  void sleep(std::chrono::milliseconds timeout, bool may_send) {
    std::unique_lock<std::mutex> lock(mutex_);
    results_ready_.wait_for(lock, timeout, [&] { return may_send && !finished_.empty(); });
  }

 private:
  std::mutex mutex_;
  std::condition_variable work_, results_ready_;
  std::deque<std::size_t> queue_;
  std::size_t running_ = 0, runs_done_ = 0;
  double seconds_done_ = 0.0;
  std::vector<RunResult> finished_;
  bool closed_ = false;
};

// A rank's OpenMP team: runs what the queue holds until it is closed and empty; each thread's CPU time
// goes into cpu.
void computeOnWorker(const StudyDefinition& def, const StudyOptions& opt, const std::vector<double>& inputs, int threads,
                     WorkerQueue& q, std::vector<double>& cpu) {
#pragma omp parallel num_threads(threads)
  {
    const double cpu0 = threadCpuSeconds();
    std::size_t i = 0;
    while (q.take(i)) q.finished(runOne(def, opt, inputs, i));
    cpu[static_cast<std::size_t>(omp_get_thread_num())] = threadCpuSeconds() - cpu0;
  }
}

// A rank's main thread: asks rank 0 for runs (one request in flight at a time), sending the results with
// each request, until rank 0 has no more and nothing runs; then the final message, after the team ended.
void talkToRoot(int threads, WorkerQueue& q, std::thread& compute, const std::vector<double>& cpu) {
  bool outstanding = false, no_more = false;
  std::vector<unsigned char> bytes;
  int from = -1;
  for (;;) {
    bool busy = false;
    if (outstanding && receive(0, kAssign, bytes, from)) {
      busy = true;
      outstanding = false;
      codec::Reader in(bytes.data(), bytes.size());
      const bool last = in.get<std::uint8_t>() != 0;
      const std::vector<std::uint64_t> idx = in.getVector<std::uint64_t>();
      no_more = no_more || last;
      q.push(idx, no_more);
    }
    if (pendingSignal() != 0 && !no_more) {
      no_more = true;
      q.push({}, true);
    }
    if (!outstanding) {
      const WorkerQueue::Poll p = q.poll(threads, no_more);
      if (p.idle) {
        compute.join();
        send(0, kToRoot, toRootMessage(0, p.results, &cpu));
        return;
      }
      if (!p.results.empty() || p.wanted > 0) {
        send(0, kToRoot, toRootMessage(p.wanted, p.results, nullptr));
        outstanding = true;
        busy = true;
      }
    }
    if (!busy) q.sleep(outstanding ? kAnswerPoll : kIdleWait, !outstanding);
  }
}

StudyReport runWorker(const StudyDefinition& def, const StudyOptions& opt, const std::vector<double>& inputs, int threads,
                      StudyReport& rep) {
  SignalGuard guard;
  WorkerQueue queue;
  std::vector<double> cpu(static_cast<std::size_t>(threads), 0.0);
  std::thread compute([&] { computeOnWorker(def, opt, inputs, threads, queue, cpu); });
  try {
    talkToRoot(threads, queue, compute, cpu);
    // Rank 0 writes the last batch and the statistics: wait for it asleep.
    std::vector<unsigned char> bytes;
    int from = -1;
    while (!receive(0, kDone, bytes, from)) std::this_thread::sleep_for(kIdleWait);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ppsim: error: rank %d: %s\n", rep.rank, e.what());
    mpi::abortJob(1);
  }
  rep.thread_cpu = cpu;
  rep.rank_threads = {threads};
  return rep;
}

}  // namespace

StudyReport runStudyMpi(const StudyDefinition& def, const StudyOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  const double session_cpu0 = threadCpuSeconds();
  StudyReport rep;
  rep.rank = mpi::worldRank();
  rep.ranks = mpi::worldSize();
  const int threads = opt.threads > 0 ? opt.threads : omp_get_max_threads();
  struct ThreadsGuard {
    int old = omp_get_max_threads();
    ~ThreadsGuard() { omp_set_num_threads(old); }
  } threads_guard;
  omp_set_num_threads(threads);
  const std::vector<double> inputs = drawAllInputs(def);

  // Rank 0 opens the file; the others learn whether it could (and leave with its exit code if not).
  int code = 0;
  PreparedStudy study;
  std::exception_ptr error;
  if (rep.rank == 0) {
    try {
      study = prepareStudy(def, opt, inputs, threads, rep.ranks, rep);
    } catch (const ConfigError&) {
      code = 2;
      error = std::current_exception();
    } catch (...) {
      code = 1;
      error = std::current_exception();
    }
  }
  MPI_Bcast(&code, 1, MPI_INT, 0, MPI_COMM_WORLD);
  if (error) std::rethrow_exception(error);
  if (code != 0) {
    rep.exit_code = code;
    return rep;
  }
  if (rep.rank == 0) return runRoot(def, opt, inputs, threads, study, rep, t0, session_cpu0);
  return runWorker(def, opt, inputs, threads, rep);
}

}  // namespace ppsim::detail
