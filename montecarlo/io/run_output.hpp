// Writing the result of one deterministic run (`ppsim run`): HDF5 (layout in docs/output.md) and CSV.
#pragma once
#include <hdf5.h>

#include <string>
#include <vector>

#include "core/loaded_model.hpp"
#include "core/phases.hpp"
#include "core/simulator.hpp"
#include "montecarlo/io/h5.hpp"

namespace ppsim {

struct RunRecord {
  std::string status = "ok";  // "ok" or "failed: <reason>"
  double wall_time = 0.0;     // [s]
  long steps = 0;
  std::vector<KeyTime> key_times;  // the events that fired, in order
};

// Writes /meta, /status, /keytimes (one row: every [[event]] of the model, NaN if it did not fire) and
// /trajectories/0 (per body: position, velocity, quaternion, attitude,
// angular_velocity; per line: length, tension; energy; per parachute: drag_area, reef_stage, phase). Atomic: the file appears
// whole or not at all. phases: the model file's [[phase]] tables; their durations go to /phases (docs/output.md).
// The time now, UTC, ISO 8601 to the second ("2026-12-25T14:20:00Z"): the files' creation stamps.
std::string isoNow();
void writeRunHdf5(const std::string& path, const LoadedModel& lm, const Trajectory& traj, const RunRecord& rec,
                  const std::vector<Phase>& phases = {});
// The signals of one trajectory under `group` (t; bodies/<body>/position …; lines/<line>/length, tension;
// energy/…), as docs/output.md lists them; `compress`: chunked, shuffled and deflated (the study's runs).
void writeTrajectoryGroup(hid_t group, const Model& model, const Trajectory& traj, bool compress);
// The compressed datasets of writeTrajectoryGroup(…, true), made without HDF5 (any thread), and their writing.
std::vector<h5::PackedDataset> packTrajectory(const Model& model, const Trajectory& traj,
                                              h5::Compression compression = h5::Compression::Rle);
// The same of the first `rows` rows only (a study's kept run whose samples are its grid: no copy of them).
std::vector<h5::PackedDataset> packTrajectory(const Model& model, const Trajectory& traj, std::size_t rows,
                                              h5::Compression compression);
void writePackedGroup(hid_t group, const std::vector<h5::PackedDataset>& datasets);
// One header line of column names (docs/output.md), then one row per sample; atomic as well.
void writeRunCsv(const std::string& path, const Trajectory& traj);

}  // namespace ppsim
