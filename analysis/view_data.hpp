// The data `ppsim view` draws (docs/view.md): one run's sampled trajectory read back from a `ppsim run --out`
// file or from a kept run of a study, with what the model says about the parts (shapes, line end points per
// stage, canopy sizes), and its compact encoding for the page (float32 / int16 / uint8 arrays in one blob).
// Read-only: nothing here writes the HDF5 file.
#pragma once
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "core/math.hpp"

namespace ppsim::analysis {

// How a body is drawn.
enum class ViewShape { Box, Sphere, Canopy };
const char* viewShapeName(ViewShape s);  // "box", "sphere", "canopy"

struct ViewBody {
  std::string name;
  ViewShape shape = ViewShape::Sphere;
  Vector3d size = Vector3d::Zero();                              // box: edge lengths [m]; sphere: x() the radius [m]
  Eigen::Quaterniond box_axes = Eigen::Quaterniond::Identity();  // box edges → body axes (principal axes)
  double mass = 0.0;                                             // [kg]
  std::string shape_source;       // "body.shape", "inertia", "point mass", "deployment bag", "parachute <name>"
  std::vector<float> position;    // [N,3] m, global CoM; NaN where the body is not in the stage
  std::vector<float> quaternion;  // [N,4] (w, x, y, z) body → global
};

// A line end: a point of a body (from its CoM, body axes) or, body < 0, a fixed global point.
struct ViewEnd {
  int body = -1;                      // index into ViewData::bodies
  Vector3d point = Vector3d::Zero();  // [m]
};

// Where a line runs from `from_time` on (one entry per stage that has the line).
struct ViewLineEnds {
  double from_time = 0.0;  // [s] the stage's start
  ViewEnd a, b;
};

struct ViewLine {
  std::string name;
  std::vector<ViewLineEnds> ends;                 // in time order
  std::vector<std::pair<double, double>> hidden;  // [from, to) s: cut (to the stage's end) or broken (for good)
  bool tension_only = true;
  std::vector<float> tension;  // [N] N; NaN where the line is not in the stage
};

struct ViewParachute {
  std::string name;
  int body = -1;                                // index into ViewData::bodies
  Vector3d axis = Vector3d::UnitY();            // e in the body's axes (unit): attachment → canopy
  double full_drag_area = 0.0;                  // A_full [m^2]
  double diameter = 0.0;                        // drawn diameter when full [m]: D_p, else D0, else that of a disc of A_full
  std::vector<float> drag_area;                 // [N] m^2 (empty: the file has none, drawn full once the body exists)
  std::vector<std::uint8_t> reef_stage, phase;  // [N]; 255 where unknown
};

struct ViewEvent {
  std::string name;
  double time = 0.0;  // [s]
};

struct ViewData {
  std::string source;   // the file's path
  std::string kind;     // "run" or "study"
  std::size_t run = 0;  // the run shown
  std::string status;   // "ok" or "failed: …"
  std::string config_path;
  double ground_altitude = 0.0;  // [m] altitude of Y = 0
  std::vector<double> t;         // [N] s
  std::vector<ViewBody> bodies;
  std::vector<ViewLine> lines;
  std::vector<ViewParachute> parachutes;
  std::vector<ViewEvent> events;       // the key times that fired, in time order
  std::vector<ViewEvent> stages;       // each stage's name and start, in order
  int follow = 0;                      // the body the camera follows: the heaviest box (else the heaviest body)
  std::vector<float> follow_velocity;  // [N,3] m/s of that body (its speed in the page)
  std::vector<float> wind;             // [N,3] m/s, the mean wind (constant, profile, shear, gusts) at that body
  double max_tension = 0.0;            // [N] over every line and sample
  std::vector<std::string> notes;      // what the view approximates (printed by the command)
};

// Reads run `run` of the file at `path`: a `ppsim run --out` file (run 0 only) or a study of `ppsim mc` (a kept
// run; default 0). The parts come from the model in /meta (for a study: with the run's sampled values,
// makeRunModel). Bad input is ConfigError (exit 2): a file HDF5 cannot open, a file that is neither, a run out
// of range or not kept (the message names the kept runs), a study that kept none.
ViewData readViewData(const std::string& path, std::optional<std::size_t> run);

// "0-99, 120, 130-131": a sorted list of run indices as ranges.
std::string describeRuns(const std::vector<std::size_t>& runs);

// The encoding the page reads: the manifest (JSON, every array as {offset, count, type} into the blob)
// and the blob (little-endian float32 / int16 / uint8 arrays, each aligned to 4 bytes).
struct ViewEncoding {
  std::string manifest;
  std::vector<std::uint8_t> blob;
};
ViewEncoding encodeViewData(const ViewData& v);
std::string encodeBase64(const std::vector<std::uint8_t>& bytes);

}  // namespace ppsim::analysis
