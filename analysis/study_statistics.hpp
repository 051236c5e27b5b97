// The /statistics of a study file (layout in docs/output.md), computed from what the file holds: the
// runs that finished ok, their /keytimes and /outputs, and their kept /trajectories. Computing from the
// file makes a resumed study's statistics those of an uninterrupted one, and lets a file made elsewhere
// be analysed the same way.
#pragma once
#include <hdf5.h>

#include <string>
#include <vector>

#include "analysis/requirements.hpp"
#include "analysis/statistics.hpp"

namespace ppsim {
class SampleStore;  // montecarlo/sample_store.hpp
}

namespace ppsim::analysis {

struct ColumnSummary {
  std::string name, unit;
  Summary summary;
};

struct StudyStatistics {
  std::size_t runs = 0, ok = 0, failed = 0, not_run = 0;
  std::vector<ColumnSummary> keytimes, outputs, phases;
  std::size_t envelope_runs = 0, envelope_signals = 0;
  std::size_t sobol_quantities = 0;             // quantities with Sobol indices (saltelli sampling: /statistics/sobol)
  std::vector<RequirementResult> requirements;  // the dispersion file's [[requirement]]s (/statistics/requirements)
};

// Reads the study in `file` and (re)writes its /statistics group. The envelopes take a kept run's samples from
// `samples` where it holds the run (the store of the runs this process wrote: the finish step's, StudyFile::finish)
// and read them from the file otherwise; nullptr: everything from the file. The same numbers either way.
StudyStatistics writeStudyStatistics(hid_t file, const SampleStore* samples, const BootstrapOptions& bootstrap = {});

}  // namespace ppsim::analysis
