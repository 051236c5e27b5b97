// A study file's scalar quantities as `ppsim compare` and `ppsim check` read them: every key time, every
// phase duration and every output, over the runs that finished ok (layout: docs/output.md; phases:
// /phases, docs/compare_check.md). Read-only: nothing here writes.
#pragma once
#include <cstddef>
#include <string>
#include <vector>

#include "core/phases.hpp"  // header-only: the one rule of a phase's duration (t(end) − t(start))

namespace ppsim::analysis {

enum class QuantityKind { KeyTime, Phase, Output };

// "pilot_stretch", "phase:pilot_deployment", "output:riser.peak_tension": a quantity's name with its kind
// (/comparison/quantity and the baseline use the first two forms).
std::string quantityLabel(QuantityKind kind, const std::string& name);

struct StudyQuantity {
  QuantityKind kind = QuantityKind::KeyTime;
  std::string name;            // the event, phase or output name
  std::string unit;            // "s" for key times and phases
  std::vector<double> values;  // the finite values of the ok runs, in run order (NaN, not reached: left out)
  std::string label() const { return quantityLabel(kind, name); }
};

struct StudyInfo {
  std::string path, ppsim_version, config_path, dispersion_path, seed, runs_text, created_utc;
  std::size_t runs = 0, ok = 0;
};

struct StudyView {
  StudyInfo info;
  std::vector<StudyQuantity> quantities;  // key times (file order), then phases (file order), then outputs
  std::vector<Phase> phases;              // the /phases definitions (none when the study has no /phases)
  const StudyQuantity* find(QuantityKind kind, const std::string& name) const;
};

// Reads the study at `path`. Bad input (ppsim::ConfigError, exit 2): a file HDF5 cannot open, a file that
// is not a study (ppsim::openStudy, montecarlo/io/study_layout.hpp), or a study that is not complete (no /statistics, or
// /meta complete = "false": interrupted; the message says to finish it with --resume).
StudyView readStudyView(const std::string& path);

}  // namespace ppsim::analysis
