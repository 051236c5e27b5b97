// A study file's scalar quantities as `ppsim compare` and `ppsim check` read them: every key time, every
// phase duration and every output, over the runs that finished ok (layout: docs/output.md; phases:
// /phases, docs/compare_check.md). Read-only: nothing here writes.
#pragma once
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace ppsim::analysis {

enum class QuantityKind { KeyTime, Phase, Output };

struct StudyQuantity {
  QuantityKind kind = QuantityKind::KeyTime;
  std::string name;            // the event, phase or output name
  std::string unit;            // "s" for key times and phases
  std::vector<double> values;  // the finite values of the ok runs, in run order (NaN, not reached: left out)
  // "pilot_stretch", "phase:pilot_deployment", "output:riser.peak_tension" (/comparison/quantity uses the
  // first two forms).
  std::string label() const;
};

// One [[phase]] of the model: duration = t(end) − t(start), each the first (or last) firing among its
// events; NaN when any named event did not fire.
struct PhaseDefinition {
  std::string name;
  std::vector<std::string> start, end;
  bool start_last = false, end_last = false;
};
// time_of(event) returns the event's time, NaN when it did not fire (or the drop has no such row).
double phaseDuration(const PhaseDefinition& p, const std::function<double(const std::string&)>& time_of);

struct StudyInfo {
  std::string path, ppsim_version, config_path, dispersion_path, seed, runs_text, created_utc;
  std::size_t runs = 0, ok = 0;
};

struct StudyView {
  StudyInfo info;
  std::vector<StudyQuantity> quantities;  // key times (file order), then phases (file order), then outputs
  std::vector<PhaseDefinition> phases;
  const StudyQuantity* find(QuantityKind kind, const std::string& name) const;
};

// Reads the study at `path`. Bad input (ppsim::ConfigError, exit 2): a file HDF5 cannot open, a file that
// is not a study (no /status/code, /keytimes), or a study that is not complete (no /statistics, or
// /meta complete = "false": interrupted; the message says to finish it with --resume).
StudyView readStudyView(const std::string& path);

}  // namespace ppsim::analysis
