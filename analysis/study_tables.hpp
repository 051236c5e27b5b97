// The per-run tables of a study file as requirements and Sobol indices read them: every run (not only the ok
// ones), in run order, NaN where a run did not reach a quantity (layout: docs/output.md).
#pragma once
#include <hdf5.h>

#include <cstdint>
#include <string>
#include <vector>

#include "analysis/study_view.hpp"

namespace ppsim::analysis {

struct StudyTables {
  std::size_t runs = 0;
  std::vector<std::uint8_t> status;                  // /status/code
  std::vector<std::string> events, phases, outputs;  // the column names
  std::vector<double> time, duration, output;        // [runs × columns], row-major
  const std::vector<std::string>& names(QuantityKind kind) const;
  // The column of one quantity over every run (all NaN when the table has no such column).
  std::vector<double> column(QuantityKind kind, const std::string& name) const;
};

StudyTables readStudyTables(hid_t file);

}  // namespace ppsim::analysis
