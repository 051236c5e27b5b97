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

// /meta keep_trajectories: the number of kept runs, or "all".
std::string keepText(long keep_trajectories) {
  return keep_trajectories < 0 ? layout::kKeepAll : std::to_string(keep_trajectories);
}

// The parts of a new study file (StudyFile::create), in the order they are written.

void writeMeta(hid_t f, const StudyDefinition& def, const StudyFileSettings& settings, const std::string& created_utc) {
  using namespace layout;
  h5::Handle meta = h5::makeGroup(f, kMeta);
  const hid_t m = meta.id();
  h5::writeStringAttribute(m, kMetaPpsimVersion, PPSIM_VERSION);
  h5::writeStringAttribute(m, kMetaKind, kStudyKind);
  h5::writeStringAttribute(m, kMetaConfigPath, def.config_path);
  h5::writeStringAttribute(m, kMetaConfigText, def.config_text);
  h5::writeStringAttribute(m, kMetaDispersionPath, def.spec.path);
  h5::writeStringAttribute(m, kMetaDispersionText, def.spec.text);
  h5::writeU64Attribute(m, kMetaSeed, def.seed);
  h5::writeU64Attribute(m, kMetaRuns, def.runs);
  h5::writeStringAttribute(m, kMetaSeedText, std::to_string(def.seed));
  h5::writeStringAttribute(m, kMetaRunsText, std::to_string(def.runs));
  h5::writeStringAttribute(m, kMetaSampling, samplingMethodName(def.spec.method));
  h5::writeStringAttribute(m, kMetaNominalRun, def.spec.nominal_run ? kTrue : kFalse);
  h5::writeU64Attribute(m, kMetaThreads, static_cast<std::uint64_t>(settings.threads));
  h5::writeU64Attribute(m, kMetaRanks, static_cast<std::uint64_t>(settings.ranks));
  if (settings.shards > 0) {
    h5::writeStringAttribute(m, kMetaShard, shardText(settings.shard, settings.shards));
    h5::writeU64Attribute(m, kMetaShardIndex, settings.shard);
    h5::writeU64Attribute(m, kMetaShardCount, settings.shards);
    h5::writeStringAttribute(m, kMetaShardRule, "run i is in shard k of N when i mod N = k - 1 (k from 1)");
  }
  h5::writeStringAttribute(m, kMetaKeepTrajectories, keepText(settings.keep_trajectories));
  h5::writeDoubleAttribute(m, kMetaTrajectoryInterval, settings.trajectory_interval);
  h5::writeStringAttribute(m, kMetaTrajectoryCompression, h5::compressionName(settings.compression));
  h5::writeStringAttribute(m, kMetaCreated, created_utc);
  h5::writeStringAttribute(m, kMetaSessions, sessionText("created", created_utc, settings));
  h5::writeStringAttribute(m, kMetaComplete, kFalse);
  h5::writeStringAttribute(m, kMetaAttitudeConvention, kAttitudeConvention);
}

// ["a", "b"] with JSON's escapes of '"', '\\' and control characters; "" for no labels.
std::string jsonStringArray(const std::vector<std::string>& items) {
  if (items.empty()) return "";
  std::string out = "[";
  for (std::size_t k = 0; k < items.size(); ++k) {
    out += k ? ", \"" : "\"";
    for (const char c : items[k]) {
      if (c == '"' || c == '\\') {
        out += '\\';
        out += c;
      } else if (static_cast<unsigned char>(c) < 0x20) {
        char buf[8];
        std::snprintf(buf, sizeof buf, "\\u%04x", c);
        out += buf;
      } else {
        out += c;
      }
    }
    out += '"';
  }
  return out + "]";
}

void writeInputs(hid_t f, const StudyDefinition& def, const std::vector<double>& inputs) {
  using namespace layout;
  const hsize_t N = def.runs, P = def.spec.parameters.size();
  std::vector<std::string> patterns, dists;
  std::vector<double> config_values, relative;
  std::vector<std::string> labels;
  for (const auto& p : def.spec.parameters) {
    labels.push_back(jsonStringArray(p.labels()));
    patterns.push_back(p.pattern);
    dists.push_back((p.relative ? "relative: value = config_value * X, X ~ " : "X ~ ") + describe(p.distribution));
    config_values.push_back(p.config_value);
    relative.push_back(p.relative ? 1.0 : 0.0);
  }
  h5::makeGroup(f, kInputs);
  h5::writeStrings(f, kInputNames, def.spec.names());
  h5::writeStrings(f, kInputUnits, def.spec.units());
  h5::writeStrings(f, kInputPaths, patterns);
  h5::writeStrings(f, kInputDistributions, dists);
  h5::writeDoubles(f, kInputConfigValues, {P}, config_values.data(), kPerColumnUnits);
  h5::writeDoubles(f, kInputRelative, {P}, relative.data(), "1");
  h5::writeDoubles(f, kInputValues, {N, P}, inputs.data(), kPerColumnUnits);
  h5::writeStrings(f, kInputLabels, labels);
  const std::vector<double> nominal = def.spec.nominalValues();
  h5::writeDoubles(f, kInputNominalValues, {P}, nominal.data(), kPerColumnUnits);
}

// /status/rhs_evaluations and other_evaluations (docs/output.md), with what they count.
void createEvaluationTables(hid_t f, hsize_t N) {
  using namespace layout;
  h5::createTable(f, kStatusRhsEvaluations, h5::Type::I64, N, 0, "1");
  h5::createTable(f, kStatusOtherEvaluations, h5::Type::I64, N, 0, "1");
  h5::Handle r = h5::openDataset(f, kStatusRhsEvaluations);
  h5::writeStringAttribute(r.id(), kMeaning, "evaluations of the model's right-hand side the integrator made (all stages)");
  h5::Handle o = h5::openDataset(f, kStatusOtherEvaluations);
  h5::writeStringAttribute(o.id(), kMeaning,
                           "other evaluations of the model: event location on the interpolant and output samples; "
                           "0 for a run written by a ppsim without the count");
}

void createStatus(hid_t f, const StudyDefinition& def) {
  using namespace layout;
  const hsize_t N = def.runs;
  h5::makeGroup(f, kStatus);
  h5::createTable(f, kStatusCode, h5::Type::U8, N, 0, "1");
  {
    h5::Handle d = h5::openDataset(f, kStatusCode);
    h5::writeStringAttribute(d.id(), kMeaning, "0 not run (yet), 1 ok, 2 failed (see reason)");
  }
  h5::createTable(f, kStatusReason, h5::Type::String, N, 0, "1");
  h5::createTable(f, kStatusWallTime, h5::Type::F64, N, 0, "s");
  h5::createTable(f, kStatusEndTime, h5::Type::F64, N, 0, "s");
  h5::createTable(f, kStatusSteps, h5::Type::I64, N, 0, "1");
  createEvaluationTables(f, N);
  h5::createTable(f, kStatusStream, h5::Type::U64, N, 0, "1");
  std::vector<std::int64_t> index(N);
  std::iota(index.begin(), index.end(), 0);
  h5::createTable(f, kStatusIndex, h5::Type::I64, N, 0, "1");
  h5::writeRows(f, kStatusIndex, h5::Type::I64, 0, N, index.data());
  std::vector<std::uint64_t> streams(N);
  for (std::size_t i = 0; i < N; ++i) streams[i] = runStreamId(def, i);
  h5::writeRows(f, kStatusStream, h5::Type::U64, 0, N, streams.data());
}

void createOutputs(hid_t f, const StudyDefinition& def) {
  using namespace layout;
  h5::makeGroup(f, kOutputs);
  h5::writeStrings(f, kOutputNames, def.output_names);
  h5::writeStrings(f, kOutputUnits, def.output_units);
  h5::createTable(f, kOutputValues, h5::Type::F64, def.runs, def.output_names.size(), kPerColumnUnits);
}

void createKeyTimes(hid_t f, const StudyDefinition& def) {
  using namespace layout;
  // One column per event of the model (config order); a name only a run reports would add a column.
  std::vector<std::string> names;
  for (const Event& e : def.view.model.events) names.push_back(e.name);
  const hsize_t N = def.runs, E = names.size();
  h5::makeGroup(f, kKeyTimes);
  h5::createGrowingStrings(f, kKeyTimeNames);
  h5::appendStrings(f, kKeyTimeNames, names);
  h5::createTable(f, kKeyTimeTime, h5::Type::F64, N, E, "s", true);
  h5::createTable(f, kKeyTimePosition, h5::Type::F64, N, E, "m", true, 1024, 3);
  h5::createTable(f, kKeyTimeVelocity, h5::Type::F64, N, E, "m/s", true, 1024, 3);
  h5::Handle p = h5::openDataset(f, kKeyTimePosition);
  h5::writeStringAttribute(p.id(), kMeaning, "the mass centre of the event's body at the firing, global; NaN if it has none");
}

void createPhases(hid_t f, const StudyDefinition& def) {
  using namespace layout;
  if (def.phases.empty()) return;
  // The definitions only; the durations are derived from /keytimes with /statistics.
  std::vector<std::string> names, start, start_pick, end, end_pick;
  for (const Phase& p : def.phases) {
    names.push_back(p.name);
    start.push_back(joinEvents(p.start));
    start_pick.push_back(p.start_last ? kPickLast : kPickFirst);
    end.push_back(joinEvents(p.end));
    end_pick.push_back(p.end_last ? kPickLast : kPickFirst);
  }
  h5::Handle g = h5::makeGroup(f, kPhases);
  h5::writeStringAttribute(g.id(), kMeaning,
                           "duration = t(end) - t(start); with several events, the first or last firing (start_pick, "
                           "end_pick); NaN where an event did not fire");
  h5::writeStrings(f, kPhaseNames, names);
  h5::writeStrings(f, kPhaseStart, start);
  h5::writeStrings(f, kPhaseStartPick, start_pick);
  h5::writeStrings(f, kPhaseEnd, end);
  h5::writeStrings(f, kPhaseEndPick, end_pick);
  h5::createTable(f, kPhaseDuration, h5::Type::F64, def.runs, names.size(), "s");
}

// The groups of the kept runs exist from the start, so that writing a run's trajectory changes only its own
// group: a kill in the middle of a batch cannot touch what earlier batches wrote.
void createTrajectoryGroups(hid_t f, const StudyDefinition& def, const StudyFileSettings& settings) {
  using namespace layout;
  const std::size_t N = def.runs;
  h5::Handle g = h5::makeGroup(f, kTrajectories);
  h5::writeDoubleAttribute(g.id(), kTrajectoriesInterval, settings.trajectory_interval);
  const std::size_t kept =
      settings.keep_trajectories < 0 ? N : std::min<std::size_t>(N, static_cast<std::size_t>(settings.keep_trajectories));
  for (std::size_t i = 0; i < kept; ++i) h5::makeGroup(g.id(), std::to_string(i));
}

}  // namespace

std::string shardText(std::size_t shard, std::size_t shards) {
  return shards == 0 ? std::string() : std::to_string(shard) + "/" + std::to_string(shards);
}

std::unique_ptr<StudyFile> StudyFile::create(const std::string& path, const StudyDefinition& def,
                                             const std::vector<double>& inputs, const StudyFileSettings& settings,
                                             const std::string& created_utc) {
  const std::string partial = path + ".partial";
  {
    h5::silenceDiagnostics();
    h5::Handle fapl = h5::makeFileAccess(), fcpl = h5::makeFileCreate();
    h5::Handle f(H5Fcreate(partial.c_str(), H5F_ACC_TRUNC, fcpl.id(), fapl.id()), H5Fclose);
    if (f.id() < 0) h5::fail("create " + partial);
    writeMeta(f.id(), def, settings, created_utc);
    writeInputs(f.id(), def, inputs);
    createStatus(f.id(), def);
    createOutputs(f.id(), def);
    createKeyTimes(f.id(), def);
    createPhases(f.id(), def);
    createTrajectoryGroups(f.id(), def, settings);
    if (H5Fflush(f.id(), H5F_SCOPE_GLOBAL) < 0) h5::fail("flush " + partial);
  }
  if (std::rename(partial.c_str(), path.c_str()) != 0) throw std::runtime_error("cannot rename " + partial + " to " + path);
  std::unique_ptr<StudyFile> sf(new StudyFile());
  sf->path_ = path;
  sf->def_ = &def;
  sf->samples_ = std::make_unique<SampleStore>(settings.sample_store_bytes);
  h5::Handle fapl = h5::makeFileAccess();
  sf->file_ = h5::Handle(H5Fopen(path.c_str(), H5F_ACC_RDWR, fapl.id()), H5Fclose);
  if (sf->file_.id() < 0) h5::fail("reopen " + path);
  sf->keytime_names_ = h5::readStrings(sf->file_.id(), layout::kKeyTimeNames);
  return sf;
}

std::unique_ptr<StudyFile> StudyFile::reopen(const std::string& path, const StudyDefinition& def,
                                             const std::vector<double>& inputs, const StudyFileSettings& settings,
                                             const std::string& resumed_utc) {
  std::unique_ptr<StudyFile> sf(new StudyFile());
  sf->path_ = path;
  sf->def_ = &def;
  sf->samples_ = std::make_unique<SampleStore>(settings.sample_store_bytes);
  try {
    sf->file_ = openStudy(path, StudyAccess::ReadWrite, " to resume");
  } catch (const ConfigError& e) {
    throw ConfigError(std::string(e.what()) + " (start again with --force)");
  }
  const hid_t f = sf->file_.id();
  {
    h5::Handle meta = h5::openGroup(f, layout::kMeta);
    requireSame(meta.id(), path, layout::kMetaConfigText, def.config_text, "model config");
    requireSame(meta.id(), path, layout::kMetaDispersionText, def.spec.text, "dispersion file");
    requireSame(meta.id(), path, layout::kMetaSeedText, std::to_string(def.seed), "--seed");
    requireSame(meta.id(), path, layout::kMetaRunsText, std::to_string(def.runs), "--runs");
    {
      const std::string then =
          h5::hasAttribute(meta.id(), layout::kMetaShard) ? h5::readStringAttribute(meta.id(), layout::kMetaShard) : "";
      const std::string now = shardText(settings.shard, settings.shards);
      if (then != now)
        throw ConfigError(path + ": expected a study made with the same --shard to resume, found " +
                          (then.empty() ? std::string("a whole study (no --shard)") : "shard " + then) + " where this is " +
                          (now.empty() ? std::string("a whole study") : "shard " + now));
    }
    requireSame(meta.id(), path, layout::kMetaKeepTrajectories, keepText(settings.keep_trajectories), "--keep-trajectories");
    {
      // A study made before --compression stored its trajectories shuffled and deflated (rle).
      const std::string then = h5::hasAttribute(meta.id(), layout::kMetaTrajectoryCompression)
                                   ? h5::readStringAttribute(meta.id(), layout::kMetaTrajectoryCompression)
                                   : h5::compressionName(h5::Compression::Rle);
      const std::string now = h5::compressionName(settings.compression);
      if (then != now)
        throw ConfigError(path + ": expected a study made with the same --compression to resume, found --compression " + then +
                          " where this is --compression " + now + "; resume with --compression " + then);
    }
    if (h5::readDoubleAttribute(meta.id(), layout::kMetaTrajectoryInterval) != settings.trajectory_interval)
      throw ConfigError(path +
                        ": expected a study made with the same --trajectory-rate to resume, found a different one "
                        "(trajectory_interval_s differs); start a new study with --force or another --out");
    std::vector<hsize_t> dims;
    const std::vector<double> stored = h5::readDoubles(f, layout::kInputValues, &dims);
    if (stored.size() != inputs.size() || !std::equal(stored.begin(), stored.end(), inputs.begin(), [](double a, double b) {
          return a == b || (std::isnan(a) && std::isnan(b));
        }))
      throw ConfigError(path +
                        ": expected the inputs this ppsim draws for the study, found different ones in /inputs/values "
                        "(made by another ppsim version?); start again with --force");
    const std::string sessions = h5::readStringAttribute(meta.id(), layout::kMetaSessions);
    h5::writeStringAttribute(meta.id(), layout::kMetaSessions, sessions + "; " + sessionText("resumed", resumed_utc, settings));
    h5::writeU64Attribute(meta.id(), layout::kMetaThreads, static_cast<std::uint64_t>(settings.threads));
    h5::writeU64Attribute(meta.id(), layout::kMetaRanks, static_cast<std::uint64_t>(settings.ranks));
  }
  // A study begun by a ppsim without the evaluation counts gets their tables (its earlier runs read 0).
  if (!h5::exists(f, layout::kStatusRhsEvaluations)) createEvaluationTables(f, def.runs);
  sf->keytime_names_ = h5::readStrings(f, layout::kKeyTimeNames);
  sf->flush();
  return sf;
}

StudyFile::~StudyFile() {
  if (file_.id() >= 0) H5Fflush(file_.id(), H5F_SCOPE_GLOBAL);
}

void StudyFile::flush() {
  if (H5Fflush(file_.id(), H5F_SCOPE_GLOBAL) < 0) h5::fail("flush " + path_);
}

std::vector<RunCode> StudyFile::codes() const {
  const std::vector<std::uint8_t> c = h5::readU8(file_.id(), layout::kStatusCode);
  std::vector<RunCode> out;
  for (std::uint8_t x : c) out.push_back(static_cast<RunCode>(x));
  return out;
}

// An upper bound of the bytes a batch adds to the file: twice its raw table rows (for the tables' chunk
// granularity), its trajectories' compressed chunks as they are (written as stored) plus 512 bytes each,
// 4 KiB of metadata per trajectory dataset and group (measured: 3.2 KiB per dataset, for 11 datasets of
// 0.6 KiB of chunks each, tests/configs/mc/bungee_fast.toml), and 1 MiB for the flush's metadata.
std::uint64_t StudyFile::batchBytes(const std::vector<RunResult>& batch) const {
  const std::size_t columns = def_->output_names.size() + 7 * keytime_names_.size() + 8;
  std::uint64_t bytes = std::uint64_t{1} << 20;
  for (const RunResult& r : batch) {
    bytes += 2 * (8 * (columns + 3 * r.key_times.size()) + r.reason.size() + 64);
    if (!r.packed.empty()) bytes += 4096;
    for (const h5::PackedDataset& d : r.packed) {
      bytes += 4096;
      for (const auto& c : d.chunks) bytes += c.size() + 512;
    }
  }
  return bytes;
}

void StudyFile::writeBatch(std::vector<RunResult>& batch) {
  if (batch.empty()) return;
  h5::silenceDiagnostics();  // this thread's HDF5 error stack (the writer may be any worker thread)
  const hid_t f = file_.id();
  h5::reserveSpace(f, path_, batchBytes(batch));  // a full disk stops here, before the file is touched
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
    for (const char* t : {layout::kKeyTimeTime, layout::kKeyTimePosition, layout::kKeyTimeVelocity})
      h5::growColumns(f, t, keytime_names_.size());
    h5::appendStrings(f, layout::kKeyTimeNames, added);
  }
  for (const RunResult& r : batch) {
    if (!r.has_trajectory) continue;
    h5::Handle grp = h5::makeGroup(f, layout::trajectoryGroup(r.index));
    for (const std::string& child : h5::listGroup(grp.id(), "."))
      h5::removeLink(grp.id(), child);  // left by an interrupted batch
    writePackedGroup(grp.id(), r.packed);
  }
  const std::size_t M = def_->output_names.size(), E = keytime_names_.size();
  for (const auto& [a, b] : stretches(batch)) {
    const hsize_t row0 = batch[a].index, n = b - a + 1;
    std::vector<double> outputs, times, pos, vel, wall, end;
    std::vector<std::int64_t> steps, rhs, other;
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
      rhs.push_back(r.rhs_evaluations);
      other.push_back(r.other_evaluations);
      reasons.push_back(r.reason);
    }
    h5::writeRows(f, layout::kOutputValues, h5::Type::F64, row0, n, outputs.data());
    if (E > 0) {
      h5::writeRows(f, layout::kKeyTimeTime, h5::Type::F64, row0, n, times.data());
      h5::writeRows(f, layout::kKeyTimePosition, h5::Type::F64, row0, n, pos.data());
      h5::writeRows(f, layout::kKeyTimeVelocity, h5::Type::F64, row0, n, vel.data());
    }
    h5::writeRows(f, layout::kStatusWallTime, h5::Type::F64, row0, n, wall.data());
    h5::writeRows(f, layout::kStatusEndTime, h5::Type::F64, row0, n, end.data());
    h5::writeRows(f, layout::kStatusSteps, h5::Type::I64, row0, n, steps.data());
    h5::writeRows(f, layout::kStatusRhsEvaluations, h5::Type::I64, row0, n, rhs.data());
    h5::writeRows(f, layout::kStatusOtherEvaluations, h5::Type::I64, row0, n, other.data());
    h5::writeStringRows(f, layout::kStatusReason, row0, reasons);
  }
  flush();  // the data is on disk before any run is marked done
  for (const auto& [a, b] : stretches(batch)) {
    std::vector<std::uint8_t> code;
    for (std::size_t k = a; k <= b; ++k) code.push_back(static_cast<std::uint8_t>(batch[k].ok ? RunCode::Ok : RunCode::Failed));
    h5::writeRows(f, layout::kStatusCode, h5::Type::U8, batch[a].index, code.size(), code.data());
  }
  closeAndReopen();  // flushes, and empties the metadata cache (which never evicts)
  // The batch is on disk: its runs' kept samples are copied to the store the envelopes take them from.
  for (const RunResult& r : batch)
    if (r.ok && r.has_trajectory) samples_->keep(r.index, r.packed);
}

void StudyFile::closeAndReopen() {
  flush();
  file_ = h5::Handle();
  h5::Handle fapl = h5::makeFileAccess();
  file_ = h5::Handle(H5Fopen(path_.c_str(), H5F_ACC_RDWR, fapl.id()), H5Fclose);
  if (file_.id() < 0) h5::fail("reopen " + path_);
}

void StudyFile::finish(const std::string& finished_utc, const StudyFinishStep& step) {
  h5::silenceDiagnostics();
  const hid_t f = file_.id();
  // The model's events keep their config order; names that only runs reported (none today: every key time
  // is an event of the model) follow, by the first run that reached them, then by time in it, then by name.
  const std::size_t E = keytime_names_.size(), N = def_->runs, E0 = std::min(def_->view.model.events.size(), E);
  if (E > E0 + 1) {
    const std::vector<double> t = h5::readDoubles(f, layout::kKeyTimeTime);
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
      for (const auto& [table, width] : {std::pair<const char*, std::size_t>{layout::kKeyTimeTime, 1},
                                         {layout::kKeyTimePosition, 3},
                                         {layout::kKeyTimeVelocity, 3}}) {
        const std::vector<double> v = h5::readDoubles(f, table);
        std::vector<double> p(v.size());
        for (std::size_t r = 0; r < N; ++r)
          for (std::size_t c = 0; c < E; ++c)
            for (std::size_t j = 0; j < width; ++j) p[(r * E + c) * width + j] = v[(r * E + order[c]) * width + j];
        h5::writeRows(f, table, h5::Type::F64, 0, N, p.data());
      }
      h5::writeStringRows(f, layout::kKeyTimeNames, 0, names);
      keytime_names_ = names;
    }
  }
  flush();
  if (step) {
    // The statistics and envelopes: room for half the file again (they are a few quantiles of its tables
    // and of one kept trajectory's samples each), at least 8 MiB.
    hsize_t size = 0;
    if (H5Fget_filesize(f, &size) < 0) h5::fail("get the size of " + path_);
    h5::reserveSpace(f, path_, (std::uint64_t{8} << 20) + size / 2);
    step(f, samples_.get());
  }
  h5::Handle meta = h5::openGroup(f, layout::kMeta);
  h5::writeStringAttribute(meta.id(), layout::kMetaFinished, finished_utc);
  h5::writeStringAttribute(meta.id(), layout::kMetaComplete, layout::kTrue);
  flush();
}

}  // namespace ppsim
