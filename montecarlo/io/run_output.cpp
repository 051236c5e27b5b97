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

namespace {

std::string isoNow() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

// Gathers columns "<prefix><c>" for c in comps into an (N × comps) row-major array.
bool gather(const Trajectory& tr, const std::string& prefix, std::initializer_list<const char*> comps, std::vector<double>& out,
            std::string& units) {
  std::vector<int> cols;
  for (const char* c : comps) {
    const int k = tr.column(prefix + c);
    if (k < 0) return false;
    cols.push_back(k);
  }
  units = tr.units[static_cast<std::size_t>(cols[0])];
  out.resize(tr.rows() * cols.size());
  for (std::size_t r = 0; r < tr.rows(); ++r)
    for (std::size_t j = 0; j < cols.size(); ++j) out[r * cols.size() + j] = tr.at(r, static_cast<std::size_t>(cols[j]));
  return true;
}

}  // namespace

namespace {
// Calls fn(path, dims, data, units) for every signal of a trajectory, in the layout of docs/output.md.
template <class Fn>
void forEachSignal(const Model& model, const Trajectory& traj, Fn&& fn) {
  const hsize_t n = traj.rows();
  std::vector<double> buf;
  std::string units;
  using namespace layout;
  if (gather(traj, "", {"t"}, buf, units)) fn(std::string(kTrajectoryTime), std::vector<hsize_t>{n}, buf, units);
  for (const RealBody& b : model.bodies) {
    const std::string p = b.name + ".";
    struct Sig {
      const char* name;
      std::initializer_list<const char*> comps;
    };
    for (const Sig& s : {Sig{kBodyPosition, {"x", "y", "z"}}, Sig{kBodyVelocity, {"vx", "vy", "vz"}},
                         Sig{kBodyQuaternion, {"qw", "qx", "qy", "qz"}}, Sig{kBodyAttitude, {"roll", "pitch", "yaw"}},
                         Sig{kBodyAngularVelocity, {"wx", "wy", "wz"}}})
      if (gather(traj, p, s.comps, buf, units))
        fn(std::string(kBodies) + "/" + b.name + "/" + s.name, std::vector<hsize_t>{n, static_cast<hsize_t>(s.comps.size())}, buf,
           units);
  }
  for (const Line& l : model.lines)
    for (const char* s : {kLineLength, kLineTension})
      if (gather(traj, l.name + ".", {s}, buf, units))
        fn(std::string(kLines) + "/" + l.name + "/" + s, std::vector<hsize_t>{n}, buf, units);
  for (const char* s : {kEnergyKinetic, kEnergyPotential, kEnergyWorkNc})
    if (gather(traj, "energy.", {s}, buf, units)) fn(std::string(kEnergy) + "/" + s, std::vector<hsize_t>{n}, buf, units);
  for (const Parachute& p : model.parachutes)
    for (const char* s : {kParachuteDragArea, kParachuteReefStage, kParachutePhase})
      if (gather(traj, p.name + ".", {s}, buf, units))
        fn(std::string(kParachutes) + "/" + p.name + "/" + s, std::vector<hsize_t>{n}, buf, units);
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
  std::vector<h5::PackedDataset> out;
  forEachSignal(
      model, traj,
      [&](const std::string& path, const std::vector<hsize_t>& dims, const std::vector<double>& data, const std::string& units) {
        out.push_back(h5::packCompressedDoubles(path, dims, data.data(), units, compression));
      });
  return out;
}

void writePackedGroup(hid_t group, const std::vector<h5::PackedDataset>& datasets) {
  for (const auto& d : datasets) h5::writePacked(group, d);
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
