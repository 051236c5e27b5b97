#include "montecarlo/io/run_output.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <iomanip>
#include <map>
#include <stdexcept>

#include "montecarlo/io/h5.hpp"
#include "montecarlo/io/study_layout.hpp"

namespace ppsim {

std::string isoNow() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

namespace {

// One dataset of a trajectory: its path (docs/output.md), the trajectory's columns it takes, in order (its
// second dimension when there are several), and their unit.
struct SignalPlan {
  std::string path;
  std::vector<int> cols;
  bool vector = false;  // [N, cols] rather than [N]
  std::string units;
};

// The datasets of a trajectory of `model` with the columns `names`, in the layout of docs/output.md.
std::vector<SignalPlan> makeSignalPlan(const Model& model, const Trajectory& tr) {
  std::vector<SignalPlan> plan;
  using namespace layout;
  const auto add = [&](std::string path, const std::string& prefix, std::initializer_list<const char*> comps, bool vec) {
    SignalPlan s;
    for (const char* c : comps) {
      const int k = tr.column(prefix + c);
      if (k < 0) return;
      s.cols.push_back(k);
    }
    s.path = std::move(path);
    s.vector = vec;
    s.units = tr.units[static_cast<std::size_t>(s.cols[0])];
    plan.push_back(std::move(s));
  };
  add(kTrajectoryTime, "", {"t"}, false);
  for (const RealBody& b : model.bodies) {
    const std::string p = b.name + ".", g = std::string(kBodies) + "/" + b.name + "/";
    add(g + kBodyPosition, p, {"x", "y", "z"}, true);
    add(g + kBodyVelocity, p, {"vx", "vy", "vz"}, true);
    add(g + kBodyQuaternion, p, {"qw", "qx", "qy", "qz"}, true);
    add(g + kBodyAttitude, p, {"roll", "pitch", "yaw"}, true);
    add(g + kBodyAngularVelocity, p, {"wx", "wy", "wz"}, true);
  }
  for (const Line& l : model.lines)
    for (const char* s : {kLineLength, kLineTension}) add(std::string(kLines) + "/" + l.name + "/" + s, l.name + ".", {s}, false);
  for (const char* s : {kEnergyKinetic, kEnergyPotential, kEnergyWorkNc})
    add(std::string(kEnergy) + "/" + s, "energy.", {s}, false);
  for (const Parachute& p : model.parachutes)
    for (const char* s : {kParachuteDragArea, kParachuteReefStage, kParachutePhase})
      add(std::string(kParachutes) + "/" + p.name + "/" + s, p.name + ".", {s}, false);
  return plan;
}

// The plan of the last trajectory this thread wrote, made again only when its model's parts or its columns
// differ: a study's runs share it, so a kept run looks no column up by name.
const std::vector<SignalPlan>& signalPlan(const Model& model, const Trajectory& tr) {
  struct Cache {
    std::vector<std::string> names, parts;
    std::vector<SignalPlan> plan;
  };
  thread_local Cache cache;
  thread_local std::vector<std::string> parts;
  parts.clear();
  for (const RealBody& b : model.bodies) parts.push_back(b.name);
  parts.emplace_back();  // the separators keep a body and a line of the same name apart
  for (const Line& l : model.lines) parts.push_back(l.name);
  parts.emplace_back();
  for (const Parachute& p : model.parachutes) parts.push_back(p.name);
  if (cache.plan.empty() || cache.names != tr.names || cache.parts != parts) {
    cache.plan = makeSignalPlan(model, tr);
    cache.names = tr.names;
    cache.parts = parts;
  }
  return cache.plan;
}

// Calls fn(path, dims, data, units) for every signal of a trajectory, in the layout of docs/output.md.
template <class Fn>
void forEachSignal(const Model& model, const Trajectory& traj, Fn&& fn) {
  const hsize_t n = traj.rows();
  std::vector<double> buf;
  for (const SignalPlan& s : makeSignalPlan(model, traj)) {
    buf.resize(n * s.cols.size());
    for (std::size_t r = 0; r < n; ++r)
      for (std::size_t j = 0; j < s.cols.size(); ++j)
        buf[r * s.cols.size() + j] = traj.at(r, static_cast<std::size_t>(s.cols[j]));
    fn(s.path, s.vector ? std::vector<hsize_t>{n, static_cast<hsize_t>(s.cols.size())} : std::vector<hsize_t>{n}, buf, s.units);
  }
}

}  // namespace

void writeTrajectoryGroup(hid_t group, const Model& model, const Trajectory& traj, bool compress) {
  if (compress) {
    writePackedGroup(group, packTrajectory(model, traj));
    return;
  }
  forEachSignal(
      model, traj,
      [&](const std::string& path, const std::vector<hsize_t>& dims, const std::vector<double>& data, const std::string& units) {
        const std::size_t slash = path.rfind('/');
        if (slash == std::string::npos) {
          h5::writeDoubles(group, path, dims, data.data(), units);
        } else {
          h5::Handle g = h5::makeGroup(group, path.substr(0, slash));
          h5::writeDoubles(g.id(), path.substr(slash + 1), dims, data.data(), units);
        }
      });
}

std::vector<h5::PackedDataset> packTrajectory(const Model& model, const Trajectory& traj, h5::Compression compression) {
  return packTrajectory(model, traj, traj.rows(), compression);
}

std::vector<h5::PackedDataset> packTrajectory(const Model& model, const Trajectory& traj, std::size_t rows,
                                              h5::Compression compression) {
  if (rows > traj.rows()) throw std::logic_error("packTrajectory: more rows than the trajectory has");
  std::vector<h5::PackedDataset> out;
  const std::vector<SignalPlan>& plan = signalPlan(model, traj);
  out.reserve(plan.size());
  const std::size_t stride = traj.names.size();
  for (const SignalPlan& s : plan) {
    std::vector<hsize_t> dims{static_cast<hsize_t>(rows)};
    if (s.vector) dims.push_back(s.cols.size());
    out.push_back(h5::packColumns(s.path, dims, traj.values.data(), stride, s.cols.data(), s.units, compression));
  }
  return out;
}

void writePackedGroup(hid_t group, const std::vector<h5::PackedDataset>& datasets) {
  // The datasets of one group follow each other (bodies/<body>/…): each group is opened once, not per dataset.
  std::string open_path;
  h5::Handle open;
  for (const auto& d : datasets) {
    const std::size_t slash = d.path.rfind('/');
    if (slash == std::string::npos) {
      h5::writePackedAt(group, d.path, d);
      continue;
    }
    if (open.id() < 0 || open_path.size() != slash || d.path.compare(0, slash, open_path) != 0) {
      open = h5::makeGroup(group, d.path.substr(0, slash));
      open_path = d.path.substr(0, slash);
    }
    h5::writePackedAt(open.id(), d.path.substr(slash + 1), d);
  }
}

void writeRunHdf5(const std::string& path, const LoadedModel& lm, const Trajectory& traj, const RunRecord& rec,
                  const std::vector<Phase>& phases) {
  using namespace layout;
  h5::AtomicFile file(path);
  {
    h5::Handle meta = h5::makeGroup(file.id(), kMeta);
    h5::writeStringAttribute(meta.id(), kMetaPpsimVersion, PPSIM_VERSION);
    h5::writeStringAttribute(meta.id(), kMetaConfigPath, lm.path);
    h5::writeStringAttribute(meta.id(), kMetaConfigText, lm.text);
    h5::writeStringAttribute(meta.id(), kMetaCreated, isoNow());
    h5::writeStringAttribute(meta.id(), kMetaIntegrator, lm.settings.integrator);
    h5::writeDoubleAttribute(meta.id(), kMetaStep, lm.settings.step);
    h5::writeStringAttribute(meta.id(), kMetaAttitudeConvention, kAttitudeConvention);
    h5::makeGroup(file.id(), kStatus);
    h5::writeStrings(file.id(), kRunStatus, {rec.status});
    const double wall = rec.wall_time;
    h5::writeDoubles(file.id(), kStatusWallTime, {1}, &wall, "s");
  }
  {
    const auto& events = lm.model.events;
    const std::size_t ne = events.size();
    std::vector<std::string> names;
    std::vector<double> time(ne, std::nan("")), pos(3 * ne, std::nan("")), vel(3 * ne, std::nan(""));
    for (std::size_t e = 0; e < ne; ++e) {
      names.push_back(events[e].name);
      for (const KeyTime& k : rec.key_times)
        if (k.name == events[e].name) {
          time[e] = k.time;
          for (int c = 0; c < 3; ++c) {
            pos[3 * e + static_cast<std::size_t>(c)] = k.position[c];
            vel[3 * e + static_cast<std::size_t>(c)] = k.velocity[c];
          }
        }
    }
    h5::makeGroup(file.id(), kKeyTimes);
    h5::writeStrings(file.id(), kKeyTimeNames, names);
    const hsize_t nh = static_cast<hsize_t>(ne);
    h5::writeDoubles(file.id(), kKeyTimeTime, {1, nh}, time.data(), "s");
    h5::writeDoubles(file.id(), kKeyTimePosition, {1, nh, 3}, pos.data(), "m");
    h5::writeDoubles(file.id(), kKeyTimeVelocity, {1, nh, 3}, vel.data(), "m/s");
    if (!phases.empty()) {
      std::vector<std::string> pn;
      std::vector<double> d;
      for (const Phase& p : phases) {
        pn.push_back(p.name);
        d.push_back(phaseDuration(p, names, time.data()));
      }
      h5::makeGroup(file.id(), kPhases);
      h5::writeStrings(file.id(), kPhaseNames, pn);
      h5::writeDoubles(file.id(), kPhaseDuration, {1, static_cast<hsize_t>(pn.size())}, d.data(), "s");
    }
  }
  h5::Handle run = h5::makeGroup(file.id(), trajectoryGroup(0));
  writeTrajectoryGroup(run.id(), lm.model, traj, false);
  file.commit();
}

void writeRunCsv(const std::string& path, const Trajectory& traj) {
  const std::string partial = path + ".partial";
  {
    std::ofstream out(partial);
    if (!out) throw std::runtime_error("cannot write " + partial);
    for (std::size_t c = 0; c < traj.names.size(); ++c) out << (c ? "," : "") << traj.names[c];
    out << "\n" << std::setprecision(12);
    for (std::size_t r = 0; r < traj.rows(); ++r) {
      for (std::size_t c = 0; c < traj.names.size(); ++c) out << (c ? "," : "") << traj.at(r, c);
      out << "\n";
    }
    if (!out) throw std::runtime_error("cannot write " + partial);
  }
  if (std::rename(partial.c_str(), path.c_str()) != 0) throw std::runtime_error("cannot rename " + partial + " to " + path);
}

}  // namespace ppsim
