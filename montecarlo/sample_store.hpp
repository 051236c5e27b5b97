// The kept trajectories of the runs written by this process, held in memory (up to a budget) for the
// study's envelopes (/statistics/envelopes, analysis/study_statistics.cpp): the envelopes take a run's
// samples from here when it is held and read them from the file otherwise (runs of an earlier session
// after --resume, a merge, `ppsim report`). The store holds the packed chunks the file was written from,
// moved out of the batch once it is on disk: only uncompressed chunks (their bytes are the doubles the
// file holds, H5T_IEEE_F64LE on a little-endian host), so a value from here is the value read back, bit
// for bit. A run whose chunks would take the store over its budget is simply not held.
#pragma once
#include <hdf5.h>

#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include "montecarlo/io/h5.hpp"

namespace ppsim {

class SampleStore {
 public:
  static constexpr std::size_t kDefaultBudget = std::size_t{512} << 20;  // [bytes]
  explicit SampleStore(std::size_t budget_bytes) : budget_(budget_bytes) {}

  // Holds run `run`'s datasets (moved out of `packed` on success) when every one is stored uncompressed and
  // they fit the budget; otherwise leaves `packed` as it is and returns false. A run held before is replaced.
  bool keep(std::size_t run, std::vector<h5::PackedDataset>& packed);
  // The datasets of a held run (paths relative to its group), nullptr when it is not held.
  const std::vector<h5::PackedDataset>* find(std::size_t run) const;
  // The dataset at `path` of a held run, nullptr when absent.
  static const h5::PackedDataset* dataset(const std::vector<h5::PackedDataset>& run, const std::string& path);
  std::size_t bytes() const { return bytes_; }
  std::size_t budget() const { return budget_; }
  std::size_t runs() const { return runs_.size(); }

  // The store of the study file `file` while an Attach for it lives (StudyFile::finish attaches its store
  // around the finish step), nullptr otherwise.
  static const SampleStore* attachedTo(hid_t file);
  class Attach {
   public:
    Attach(hid_t file, const SampleStore* store);
    ~Attach();
    Attach(const Attach&) = delete;
    Attach& operator=(const Attach&) = delete;

   private:
    hid_t file_;
  };

 private:
  std::size_t budget_, bytes_ = 0;
  std::map<std::size_t, std::pair<std::vector<h5::PackedDataset>, std::size_t>> runs_;  // run → datasets, bytes
};

// The values of a dataset the store holds, row-major (the product of its dims), into `out`.
void copyStoredValues(const h5::PackedDataset& p, double* out);

}  // namespace ppsim
