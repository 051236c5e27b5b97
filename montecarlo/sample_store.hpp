// The kept trajectories of the runs written by this process, held in memory (up to a budget) for the
// study's envelopes (/statistics/envelopes, analysis/study_statistics.cpp): the envelopes take a run's
// samples from here when it is held and read them from the file otherwise (runs of an earlier session
// after --resume, `ppsim report`). The store copies the doubles of the datasets the envelopes read (and the
// time grid; not the quaternions nor the parachutes' codes) out of the packed chunks the file was written
// from, once the batch is on disk: only uncompressed chunks (their bytes are the doubles the file holds,
// H5T_IEEE_F64LE on a little-endian host), so a value from here is the value read back, bit for bit. A run
// that would take the store over its budget is simply not held.
// The copies go to large blocks mapped for the store (transparent huge pages where the kernel offers them),
// not to the heap: the packed chunks are freed with their batch, so the next runs' chunks reuse that warm
// memory (bench/README.md, "Session 10, envelopes from memory").
#pragma once
#include <hdf5.h>

#include <cstddef>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "montecarlo/io/h5.hpp"

namespace ppsim {

class SampleStore {
 public:
  static constexpr std::size_t kDefaultBudget = std::size_t{512} << 20;  // [bytes]
  // One held dataset: its path below the run's group ("bodies/payload/position"), units, shape and
  // values (row-major, `size` doubles).
  struct Dataset {
    std::string path, units;
    std::vector<hsize_t> dims;
    const double* values = nullptr;
    std::size_t size = 0;
  };

  explicit SampleStore(std::size_t budget_bytes) : budget_(budget_bytes) {}
  ~SampleStore();
  SampleStore(const SampleStore&) = delete;
  SampleStore& operator=(const SampleStore&) = delete;

  // Copies run `run`'s time grid `t` and the datasets the envelopes read (isEnvelopeSignal; the others are not
  // copied) when every dataset of the run is stored uncompressed and they fit the budget; returns whether it did.
  // A run held before is dropped first (its memory stays counted).
  bool keep(std::size_t run, const std::vector<h5::PackedDataset>& packed);
  // Whether the dataset named `name` (the last part of its path below the run's group) of a kept run has an
  // envelope: every one but the time grid, the quaternions and the parachutes' codes (reef stage, phase:
  // categories, not quantities to average). The one list the envelopes and the store share.
  static bool isEnvelopeSignal(std::string_view name);
  // The datasets of a held run, nullptr when it is not held.
  const std::vector<Dataset>* find(std::size_t run) const;
  // The dataset at `path` of a held run, nullptr when absent.
  static const Dataset* dataset(const std::vector<Dataset>& run, const std::string& path);
  // The memory the store has mapped, never more than the budget [bytes].
  std::size_t bytes() const { return mapped_; }
  // The memory its held runs take [bytes].
  std::size_t used() const { return used_; }
  std::size_t budget() const { return budget_; }
  std::size_t runs() const { return runs_.size(); }

 private:
  struct Block {
    unsigned char* base;
    std::size_t size, used;
  };
  double* allocate(std::size_t doubles);  // nullptr when the budget has no room
  std::size_t budget_, mapped_ = 0, used_ = 0;
  std::vector<Block> blocks_;
  std::map<std::size_t, std::vector<Dataset>> runs_;
};

}  // namespace ppsim
