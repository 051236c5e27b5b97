#include "montecarlo/study_file.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <numeric>

#include "core/errors.hpp"
#include "montecarlo/io/run_output.hpp"

namespace ppsim {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const char* kPerColumn = "per column: see the units dataset beside this one";

void requireSame(hid_t meta, const std::string& path, const char* attr, const std::string& now, const std::string& what) {
  const std::string then = h5::readStringAttribute(meta, attr);
  if (then != now)
    throw ConfigError(path + ": expected a study made with the same " + what + " to resume, found a different one (" + attr +
                      " differs); start a new study with --force or another --out");
}

// Consecutive stretches [first, last] of sorted run indices.
std::vector<std::pair<std::size_t, std::size_t>> stretches(const std::vector<RunResult>& batch) {
  std::vector<std::pair<std::size_t, std::size_t>> out;
  for (std::size_t k = 0; k < batch.size(); ++k) {
    if (!out.empty() && batch[k].index == batch[out.back().second].index + 1)
      out.back().second = k;
    else
      out.push_back({k, k});
  }
  return out;
}

std::string sessionText(const char* what, const std::string& utc, const StudyFileSettings& s) {
  std::string t = std::string(what) + " " + utc + " with ";
  if (s.ranks > 1) t += std::to_string(s.ranks) + " MPI rank(s) x ";
  t += std::to_string(s.threads) + " thread(s)";
  if (s.shards > 0) t += ", shard " + shardText(s.shard, s.shards);
  return t;
}

}  // namespace

std::string shardText(std::size_t shard, std::size_t shards) {
  return shards == 0 ? std::string() : std::to_string(shard) + "/" + std::to_string(shards);
}

std::unique_ptr<StudyFile> StudyFile::create(const std::string& path, const StudyDefinition& def,
                                             const std::vector<double>& inputs, const StudyFileSettings& settings,
                                             const std::string& created_utc) {
  const std::string partial = path + ".partial";
  const hsize_t N = def.runs, P = def.spec.parameters.size(), M = def.output_names.size();
  {
    h5::Handle fapl = h5::makeFileAccess(), fcpl = h5::makeFileCreate();
    h5::Handle f(H5Fcreate(partial.c_str(), H5F_ACC_TRUNC, fcpl.id(), fapl.id()), H5Fclose);
    if (f.id() < 0) throw std::runtime_error("HDF5: cannot create " + partial);
    {
      h5::Handle meta = h5::makeGroup(f.id(), "meta");
      h5::writeStringAttribute(meta.id(), "ppsim_version", PPSIM_VERSION);
      h5::writeStringAttribute(meta.id(), "kind", "dispersion study");
      h5::writeStringAttribute(meta.id(), "config_path", def.config_path);
      h5::writeStringAttribute(meta.id(), "config_text", def.config_text);
      h5::writeStringAttribute(meta.id(), "dispersion_path", def.spec.path);
      h5::writeStringAttribute(meta.id(), "dispersion_text", def.spec.text);
      h5::writeU64Attribute(meta.id(), "seed", def.seed);
      h5::writeU64Attribute(meta.id(), "runs", def.runs);
      h5::writeStringAttribute(meta.id(), "seed_text", std::to_string(def.seed));
      h5::writeStringAttribute(meta.id(), "runs_text", std::to_string(def.runs));
      h5::writeStringAttribute(meta.id(), "sampling", samplingMethodName(def.spec.method));
      h5::writeStringAttribute(meta.id(), "nominal_run", def.spec.nominal_run ? "true" : "false");
      h5::writeU64Attribute(meta.id(), "threads", static_cast<std::uint64_t>(settings.threads));
      h5::writeU64Attribute(meta.id(), "ranks", static_cast<std::uint64_t>(settings.ranks));
      if (settings.shards > 0) {
        h5::writeStringAttribute(meta.id(), "shard", shardText(settings.shard, settings.shards));
        h5::writeU64Attribute(meta.id(), "shard_index", settings.shard);
        h5::writeU64Attribute(meta.id(), "shard_count", settings.shards);
        h5::writeStringAttribute(meta.id(), "shard_rule", "run i is in shard k of N when i mod N = k - 1 (k from 1)");
      }
      h5::writeStringAttribute(meta.id(), "keep_trajectories",
                               settings.keep_trajectories < 0 ? "all" : std::to_string(settings.keep_trajectories));
      h5::writeDoubleAttribute(meta.id(), "trajectory_interval_s", settings.trajectory_interval);
      h5::writeStringAttribute(meta.id(), "created_utc", created_utc);
      h5::writeStringAttribute(meta.id(), "sessions", sessionText("created", created_utc, settings));
      h5::writeStringAttribute(meta.id(), "complete", "false");
      h5::writeStringAttribute(meta.id(), "attitude_convention",
                               "quaternion (w,x,y,z) body->global; attitude = (roll about X, pitch about Z, yaw about Y), "
                               "R = Ry(yaw) Rz(pitch) Rx(roll); X release heading, Y up, Z = X x Y");
    }
    {
      h5::Handle g = h5::makeGroup(f.id(), "inputs");
      std::vector<std::string> patterns, dists;
      std::vector<double> config_values, relative;
      for (const auto& p : def.spec.parameters) {
        patterns.push_back(p.pattern);
        dists.push_back((p.relative ? "relative: value = config_value * X, X ~ " : "X ~ ") + describe(p.distribution));
        config_values.push_back(p.config_value);
        relative.push_back(p.relative ? 1.0 : 0.0);
      }
      h5::writeStrings(g.id(), "names", def.spec.names());
      h5::writeStrings(g.id(), "units", def.spec.units());
      h5::writeStrings(g.id(), "paths", patterns);
      h5::writeStrings(g.id(), "distributions", dists);
      h5::writeDoubles(g.id(), "config_values", {P}, config_values.data(), kPerColumn);
      h5::writeDoubles(g.id(), "relative", {P}, relative.data(), "1");
      h5::writeDoubles(g.id(), "values", {N, P}, inputs.data(), kPerColumn);
    }
    {
      h5::Handle g = h5::makeGroup(f.id(), "status");
      h5::createTable(g.id(), "code", h5::Type::U8, N, 0, "1");
      {
        h5::Handle d = h5::openDataset(g.id(), "code");
        h5::writeStringAttribute(d.id(), "meaning", "0 not run (yet), 1 ok, 2 failed (see reason)");
      }
      h5::createTable(g.id(), "reason", h5::Type::String, N, 0, "1");
      h5::createTable(g.id(), "wall_time", h5::Type::F64, N, 0, "s");
      h5::createTable(g.id(), "end_time", h5::Type::F64, N, 0, "s");
      h5::createTable(g.id(), "steps", h5::Type::I64, N, 0, "1");
      h5::createTable(g.id(), "stream", h5::Type::U64, N, 0, "1");
      std::vector<std::int64_t> index(N);
      std::iota(index.begin(), index.end(), 0);
      h5::createTable(g.id(), "index", h5::Type::I64, N, 0, "1");
      h5::writeRows(g.id(), "index", h5::Type::I64, 0, N, index.data());
      std::vector<std::uint64_t> streams(N);
      for (std::size_t i = 0; i < N; ++i) streams[i] = runStreamId(def, i);
      h5::writeRows(g.id(), "stream", h5::Type::U64, 0, N, streams.data());
    }
    {
      h5::Handle g = h5::makeGroup(f.id(), "outputs");
      h5::writeStrings(g.id(), "names", def.output_names);
      h5::writeStrings(g.id(), "units", def.output_units);
      h5::createTable(g.id(), "values", h5::Type::F64, N, M, kPerColumn);
    }
    {
      // One column per event of the model (config order); a name only a run reports would add a column.
      std::vector<std::string> names;
      for (const Event& e : def.view.model.events) names.push_back(e.name);
      const hsize_t E = names.size();
      h5::Handle g = h5::makeGroup(f.id(), "keytimes");
      h5::createGrowingStrings(g.id(), "names");
      h5::appendStrings(g.id(), "names", names);
      h5::createTable(g.id(), "time", h5::Type::F64, N, E, "s", true);
      h5::createTable(g.id(), "position", h5::Type::F64, N, E, "m", true, 1024, 3);
      h5::createTable(g.id(), "velocity", h5::Type::F64, N, E, "m/s", true, 1024, 3);
      h5::Handle p = h5::openDataset(g.id(), "position");
      h5::writeStringAttribute(p.id(), "meaning",
                               "the mass centre of the event's body at the firing, global; NaN if it has none");
    }
    if (!def.phases.empty()) {
      // The definitions only; the durations are derived from /keytimes with /statistics.
      std::vector<std::string> names, start, start_pick, end, end_pick;
      for (const Phase& p : def.phases) {
        names.push_back(p.name);
        start.push_back(joinEvents(p.start));
        start_pick.push_back(p.start_last ? "last" : "first");
        end.push_back(joinEvents(p.end));
        end_pick.push_back(p.end_last ? "last" : "first");
      }
      h5::Handle g = h5::makeGroup(f.id(), "phases");
      h5::writeStringAttribute(g.id(), "meaning",
                               "duration = t(end) - t(start); with several events, the first or last firing (start_pick, "
                               "end_pick); NaN where an event did not fire");
      h5::writeStrings(g.id(), "names", names);
      h5::writeStrings(g.id(), "start", start);
      h5::writeStrings(g.id(), "start_pick", start_pick);
      h5::writeStrings(g.id(), "end", end);
      h5::writeStrings(g.id(), "end_pick", end_pick);
      h5::createTable(g.id(), "duration", h5::Type::F64, N, names.size(), "s");
    }
    {
      // The groups of the kept runs exist from the start, so that writing a run's trajectory changes only
      // its own group: a kill in the middle of a batch cannot touch what earlier batches wrote.
      h5::Handle g = h5::makeGroup(f.id(), "trajectories");
      h5::writeDoubleAttribute(g.id(), "interval_s", settings.trajectory_interval);
      const std::size_t kept =
          settings.keep_trajectories < 0 ? N : std::min<std::size_t>(N, static_cast<std::size_t>(settings.keep_trajectories));
      for (std::size_t i = 0; i < kept; ++i) h5::makeGroup(g.id(), std::to_string(i));
    }
    if (H5Fflush(f.id(), H5F_SCOPE_GLOBAL) < 0) throw std::runtime_error("HDF5: cannot flush " + partial);
  }
  if (std::rename(partial.c_str(), path.c_str()) != 0) throw std::runtime_error("cannot rename " + partial + " to " + path);
  std::unique_ptr<StudyFile> sf(new StudyFile());
  sf->path_ = path;
  sf->def_ = &def;
  h5::Handle fapl = h5::makeFileAccess();
  sf->file_ = h5::Handle(H5Fopen(path.c_str(), H5F_ACC_RDWR, fapl.id()), H5Fclose);
  if (sf->file_.id() < 0) throw std::runtime_error("HDF5: cannot reopen " + path);
  sf->keytime_names_ = h5::readStrings(sf->file_.id(), "keytimes/names");
  return sf;
}

std::unique_ptr<StudyFile> StudyFile::reopen(const std::string& path, const StudyDefinition& def,
                                             const std::vector<double>& inputs, const StudyFileSettings& settings,
                                             const std::string& resumed_utc) {
  std::unique_ptr<StudyFile> sf(new StudyFile());
  sf->path_ = path;
  sf->def_ = &def;
  h5::Handle fapl = h5::makeFileAccess();
  H5E_BEGIN_TRY { sf->file_ = h5::Handle(H5Fopen(path.c_str(), H5F_ACC_RDWR, fapl.id()), H5Fclose); }
  H5E_END_TRY;
  if (sf->file_.id() < 0)
    throw ConfigError(path + ": expected a study file to resume, found a file HDF5 cannot open (start again with --force)");
  const hid_t f = sf->file_.id();
  if (!h5::exists(f, "meta") || !h5::exists(f, "status/code") || !h5::exists(f, "inputs/values"))
    throw ConfigError(path + ": expected a study file to resume (with /meta, /inputs and /status), found another kind of file");
  {
    h5::Handle meta = h5::openGroup(f, "meta");
    requireSame(meta.id(), path, "config_text", def.config_text, "model config");
    requireSame(meta.id(), path, "dispersion_text", def.spec.text, "dispersion file");
    requireSame(meta.id(), path, "seed_text", std::to_string(def.seed), "--seed");
    requireSame(meta.id(), path, "runs_text", std::to_string(def.runs), "--runs");
    {
      const std::string then = h5::hasAttribute(meta.id(), "shard") ? h5::readStringAttribute(meta.id(), "shard") : "";
      const std::string now = shardText(settings.shard, settings.shards);
      if (then != now)
        throw ConfigError(path + ": expected a study made with the same --shard to resume, found " +
                          (then.empty() ? std::string("a whole study (no --shard)") : "shard " + then) + " where this is " +
                          (now.empty() ? std::string("a whole study") : "shard " + now));
    }
    requireSame(meta.id(), path, "keep_trajectories",
                settings.keep_trajectories < 0 ? "all" : std::to_string(settings.keep_trajectories), "--keep-trajectories");
    if (h5::readDoubleAttribute(meta.id(), "trajectory_interval_s") != settings.trajectory_interval)
      throw ConfigError(path +
                        ": expected a study made with the same --trajectory-rate to resume, found a different one "
                        "(trajectory_interval_s differs); start a new study with --force or another --out");
    std::vector<hsize_t> dims;
    const std::vector<double> stored = h5::readDoubles(f, "inputs/values", &dims);
    if (stored.size() != inputs.size() || !std::equal(stored.begin(), stored.end(), inputs.begin(), [](double a, double b) {
          return a == b || (std::isnan(a) && std::isnan(b));
        }))
      throw ConfigError(path +
                        ": expected the inputs this ppsim draws for the study, found different ones in /inputs/values "
                        "(made by another ppsim version?); start again with --force");
    const std::string sessions = h5::readStringAttribute(meta.id(), "sessions");
    h5::writeStringAttribute(meta.id(), "sessions", sessions + "; " + sessionText("resumed", resumed_utc, settings));
    h5::writeU64Attribute(meta.id(), "threads", static_cast<std::uint64_t>(settings.threads));
    h5::writeU64Attribute(meta.id(), "ranks", static_cast<std::uint64_t>(settings.ranks));
  }
  sf->keytime_names_ = h5::readStrings(f, "keytimes/names");
  sf->flush();
  return sf;
}

StudyFile::~StudyFile() {
  if (file_.id() >= 0) H5Fflush(file_.id(), H5F_SCOPE_GLOBAL);
}

void StudyFile::flush() {
  if (H5Fflush(file_.id(), H5F_SCOPE_GLOBAL) < 0) throw std::runtime_error("HDF5: cannot flush " + path_);
}

std::vector<RunCode> StudyFile::codes() const {
  const std::vector<std::uint8_t> c = h5::readU8(file_.id(), "status/code");
  std::vector<RunCode> out;
  for (std::uint8_t x : c) out.push_back(static_cast<RunCode>(x));
  return out;
}

void StudyFile::writeBatch(std::vector<RunResult>& batch) {
  if (batch.empty()) return;
  const hid_t f = file_.id();
  std::sort(batch.begin(), batch.end(), [](const RunResult& a, const RunResult& b) { return a.index < b.index; });
  // New key-time names grow the table by columns (NaN-filled: earlier runs did not reach them).
  std::vector<std::string> added;
  for (const RunResult& r : batch)
    for (const KeyTime& kt : r.key_times)
      if (std::find(keytime_names_.begin(), keytime_names_.end(), kt.name) == keytime_names_.end()) {
        keytime_names_.push_back(kt.name);
        added.push_back(kt.name);
      }
  if (!added.empty()) {
    for (const char* t : {"keytimes/time", "keytimes/position", "keytimes/velocity"})
      h5::growColumns(f, t, keytime_names_.size());
    h5::appendStrings(f, "keytimes/names", added);
  }
  for (const RunResult& r : batch) {
    if (!r.has_trajectory) continue;
    h5::Handle grp = h5::makeGroup(f, "trajectories/" + std::to_string(r.index));
    for (const std::string& child : h5::listGroup(grp.id(), "."))
      h5::removeLink(grp.id(), child);  // left by an interrupted batch
    writePackedGroup(grp.id(), r.packed);
  }
  const std::size_t M = def_->output_names.size(), E = keytime_names_.size();
  for (const auto& [a, b] : stretches(batch)) {
    const hsize_t row0 = batch[a].index, n = b - a + 1;
    std::vector<double> outputs, times, pos, vel, wall, end;
    std::vector<std::int64_t> steps;
    std::vector<std::string> reasons;
    for (std::size_t k = a; k <= b; ++k) {
      const RunResult& r = batch[k];
      outputs.insert(outputs.end(), r.outputs.begin(), r.outputs.end());
      outputs.resize(outputs.size() + (M - r.outputs.size()), kNaN);
      std::vector<double> row(E, kNaN), prow(3 * E, kNaN), vrow(3 * E, kNaN);
      for (const KeyTime& kt : r.key_times) {
        const auto c =
            static_cast<std::size_t>(std::find(keytime_names_.begin(), keytime_names_.end(), kt.name) - keytime_names_.begin());
        row[c] = kt.time;
        for (int j = 0; j < 3; ++j) {
          prow[3 * c + static_cast<std::size_t>(j)] = kt.position[j];
          vrow[3 * c + static_cast<std::size_t>(j)] = kt.velocity[j];
        }
      }
      times.insert(times.end(), row.begin(), row.end());
      pos.insert(pos.end(), prow.begin(), prow.end());
      vel.insert(vel.end(), vrow.begin(), vrow.end());
      wall.push_back(r.wall_time);
      end.push_back(r.end_time);
      steps.push_back(r.steps);
      reasons.push_back(r.reason);
    }
    h5::writeRows(f, "outputs/values", h5::Type::F64, row0, n, outputs.data());
    if (E > 0) {
      h5::writeRows(f, "keytimes/time", h5::Type::F64, row0, n, times.data());
      h5::writeRows(f, "keytimes/position", h5::Type::F64, row0, n, pos.data());
      h5::writeRows(f, "keytimes/velocity", h5::Type::F64, row0, n, vel.data());
    }
    h5::writeRows(f, "status/wall_time", h5::Type::F64, row0, n, wall.data());
    h5::writeRows(f, "status/end_time", h5::Type::F64, row0, n, end.data());
    h5::writeRows(f, "status/steps", h5::Type::I64, row0, n, steps.data());
    h5::writeStringRows(f, "status/reason", row0, reasons);
  }
  flush();  // the data is on disk before any run is marked done
  for (const auto& [a, b] : stretches(batch)) {
    std::vector<std::uint8_t> code;
    for (std::size_t k = a; k <= b; ++k) code.push_back(static_cast<std::uint8_t>(batch[k].ok ? RunCode::Ok : RunCode::Failed));
    h5::writeRows(f, "status/code", h5::Type::U8, batch[a].index, code.size(), code.data());
  }
  closeAndReopen();  // flushes, and empties the metadata cache (which never evicts)
}

void StudyFile::closeAndReopen() {
  flush();
  file_ = h5::Handle();
  h5::Handle fapl = h5::makeFileAccess();
  file_ = h5::Handle(H5Fopen(path_.c_str(), H5F_ACC_RDWR, fapl.id()), H5Fclose);
  if (file_.id() < 0) throw std::runtime_error("HDF5: cannot reopen " + path_);
}

void StudyFile::finish(const std::string& finished_utc, const StudyFinishStep& step) {
  const hid_t f = file_.id();
  // The model's events keep their config order; names that only runs reported (none today: every key time
  // is an event of the model) follow, by the first run that reached them, then by time in it, then by name.
  const std::size_t E = keytime_names_.size(), N = def_->runs, E0 = std::min(def_->view.model.events.size(), E);
  if (E > E0 + 1) {
    const std::vector<double> t = h5::readDoubles(f, "keytimes/time");
    struct Key {
      std::size_t first_run;
      double time;
      std::string name;
      std::size_t col;
    };
    std::vector<Key> keys;
    for (std::size_t c = E0; c < E; ++c) {
      Key k{N, 0.0, keytime_names_[c], c};
      for (std::size_t r = 0; r < N; ++r)
        if (std::isfinite(t[r * E + c])) {
          k.first_run = r;
          k.time = t[r * E + c];
          break;
        }
      keys.push_back(k);
    }
    std::sort(keys.begin(), keys.end(), [](const Key& a, const Key& b) {
      if (a.first_run != b.first_run) return a.first_run < b.first_run;
      if (a.time != b.time) return a.time < b.time;
      return a.name < b.name;
    });
    std::vector<std::size_t> order(E);
    for (std::size_t c = 0; c < E; ++c) order[c] = c < E0 ? c : keys[c - E0].col;
    bool moved = false;
    for (std::size_t c = 0; c < E; ++c) moved = moved || order[c] != c;
    if (moved) {
      std::vector<std::string> names;
      for (std::size_t c = 0; c < E; ++c) names.push_back(keytime_names_[order[c]]);
      for (const auto& [table, width] :
           {std::pair<const char*, std::size_t>{"keytimes/time", 1}, {"keytimes/position", 3}, {"keytimes/velocity", 3}}) {
        const std::vector<double> v = h5::readDoubles(f, table);
        std::vector<double> p(v.size());
        for (std::size_t r = 0; r < N; ++r)
          for (std::size_t c = 0; c < E; ++c)
            for (std::size_t j = 0; j < width; ++j) p[(r * E + c) * width + j] = v[(r * E + order[c]) * width + j];
        h5::writeRows(f, table, h5::Type::F64, 0, N, p.data());
      }
      h5::writeStringRows(f, "keytimes/names", 0, names);
      keytime_names_ = names;
    }
  }
  flush();
  if (step) step(f);
  h5::Handle meta = h5::openGroup(f, "meta");
  h5::writeStringAttribute(meta.id(), "finished_utc", finished_utc);
  h5::writeStringAttribute(meta.id(), "complete", "true");
  flush();
}

}  // namespace ppsim
