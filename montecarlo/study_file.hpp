// The HDF5 file of a dispersion study (layout in docs/output.md), written so that a kill at any moment
// leaves a file that opens and holds every finished batch:
// - create() writes /meta, all of /inputs and the fixed-size tables of /status, /outputs and /keytimes
//   (contiguous, allocated at creation, NaN-filled) into "<path>.partial", flushes, and renames it into place;
// - writeBatch() writes the batch's rows and kept trajectories, flushes, then marks the runs done in
//   /status/code and flushes again, so a run marked done has all of its data on disk;
// - the metadata cache never evicts (no metadata reaches the disk between two flushes; the file is closed
//   and reopened after each batch to empty the cache), freed file space is never reused (a flushed state
//   is never overwritten), and the groups of the kept trajectories are made with the file, so a batch
//   changes nothing an earlier batch's runs need.
// A run not marked done when the file is reopened is simply run again by --resume (and overwrites
// whatever part of it had reached the file).
#pragma once
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/model.hpp"
#include "montecarlo/io/h5.hpp"
#include "montecarlo/io/study_layout.hpp"
#include "montecarlo/sample_store.hpp"
#include "montecarlo/study.hpp"

namespace ppsim {

// A step run on the open study file once every run is in it, before the file is marked complete: the caller's
// post-processing of the finished study. The app hands analysis::writeStudyStatistics (the /statistics group),
// so montecarlo/ writes studies without depending on analysis/ and a study is never marked complete without
// its statistics. `samples` is the store of the kept runs this StudyFile wrote (StudyFile::samples(), for the
// envelopes), valid for the call only. Empty: no step.
using StudyFinishStep = std::function<void(hid_t file, const SampleStore* samples)>;

struct StudyFileSettings {
  long keep_trajectories = 100;                         // runs 0 … K−1 keep theirs; -1 all
  double trajectory_interval = 0.0;                     // [s]
  h5::Compression compression = h5::Compression::None;  // of the kept trajectories' chunks
  int threads = 1;
  int ranks = 1;                      // MPI ranks of the session
  std::size_t shard = 0, shards = 0;  // a shard k of N (montecarlo/driver.hpp inShard); 0: the whole study
  std::size_t sample_store_bytes = SampleStore::kDefaultBudget;  // the kept samples held for the envelopes [bytes]
};

// The /meta text of a shard ("k/N"), "" for a whole study.
std::string shardText(std::size_t shard, std::size_t shards);

class StudyFile {
 public:
  // A new file at `path` (an existing one is replaced: the caller decides whether that is allowed).
  static std::unique_ptr<StudyFile> create(const std::string& path, const StudyDefinition& def, const std::vector<double>& inputs,
                                           const StudyFileSettings& settings, const std::string& created_utc);
  // Reopens a study to finish it. Throws ConfigError if it is not a study of this definition (config,
  // dispersions, seed, runs, inputs) or cannot be read.
  static std::unique_ptr<StudyFile> reopen(const std::string& path, const StudyDefinition& def, const std::vector<double>& inputs,
                                           const StudyFileSettings& settings, const std::string& resumed_utc);
  ~StudyFile();

  std::vector<RunCode> codes() const;
  // Writes finished runs (any order of indices), then flushes as described above.
  void writeBatch(std::vector<RunResult>& batch);
  // Puts the key-time columns in their canonical order (by the first run that reaches them, then by time
  // in it, then by name), runs `step` (the statistics) on the file and this object's sample store, and marks the
  // study complete.
  void finish(const std::string& finished_utc, const StudyFinishStep& step);
  hid_t id() const { return file_.id(); }
  const std::vector<std::string>& keytimeNames() const { return keytime_names_; }
  // The kept samples of the runs this object wrote, held for the envelopes (montecarlo/sample_store.hpp).
  const SampleStore& samples() const { return *samples_; }

 private:
  StudyFile() = default;
  void flush();
  void closeAndReopen();
  std::uint64_t batchBytes(const std::vector<RunResult>& batch) const;
  std::string path_;
  h5::Handle file_;
  const StudyDefinition* def_ = nullptr;
  std::vector<std::string> keytime_names_;
  std::unique_ptr<SampleStore> samples_;
};

}  // namespace ppsim
