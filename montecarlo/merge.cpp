#include "montecarlo/merge.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <map>
#include <memory>

#include "core/errors.hpp"
#include "montecarlo/io/file_lock.hpp"
#include "montecarlo/io/h5.hpp"
#include "montecarlo/study.hpp"
#include "montecarlo/study_file.hpp"
#include "montecarlo/io/run_output.hpp"

namespace ppsim {

namespace {

// The /meta fields the shards of one study share: the attribute, what to call it, whether its value is
// short enough to print.
struct Field {
  const char* attr;
  const char* what;
  bool show;
};
constexpr Field kFields[] = {
    {layout::kMetaPpsimVersion, "ppsim version", true},
    {layout::kMetaConfigText, "model config (its text)", false},
    {layout::kMetaDispersionText, "dispersion file (its text)", false},
    {layout::kMetaSeedText, "seed", true},
    {layout::kMetaRunsText, "runs", true},
    {layout::kMetaSampling, "sampling method", true},
    {layout::kMetaNominalRun, "nominal_run", true},
    {layout::kMetaKeepTrajectories, "--keep-trajectories", true},
    {layout::kMetaTrajectoryInterval, "trajectory interval (--trajectory-rate)", true},
    {layout::kMetaTrajectoryCompression, "--compression", true},
    {layout::kMetaShardCount, "shard count (N of --shard k/N)", true},
};

struct Shard {
  std::string path;
  h5::Handle file;
  std::map<std::string, std::string> meta;  // by /meta attribute; seed as its number
  std::size_t k = 1, n = 1;                 // a whole study is shard 1 of 1
  std::vector<std::uint8_t> codes;
};

Shard openShard(const std::string& path) {
  using namespace layout;
  Shard s;
  s.path = path;
  s.file = openStudy(path, StudyAccess::ReadOnly, " to merge");
  const hid_t f = s.file.id();
  h5::Handle meta = h5::openGroup(f, kMeta);
  const hid_t m = meta.id();
  for (const Field& fl : kFields) {
    const std::string a = fl.attr;
    if (a == kMetaShardCount) continue;
    if (a == kMetaTrajectoryCompression) {  // a study made before --compression: shuffled and deflated (rle)
      s.meta[a] = h5::hasAttribute(m, a) ? h5::readStringAttribute(m, a) : h5::compressionName(h5::Compression::Rle);
      continue;
    }
    if (!h5::hasAttribute(m, a))
      throw ConfigError(path +
                        ": expected a study shard to merge (a file of ppsim mc … --shard k/N), found a study without /meta " + a);
    if (a == kMetaTrajectoryInterval) {
      char buf[40];
      std::snprintf(buf, sizeof buf, "%.17g", h5::readDoubleAttribute(m, a));
      s.meta[a] = buf;
    } else {
      s.meta[a] = h5::readStringAttribute(m, a);
    }
  }
  for (const char* a : {kMetaConfigPath, kMetaDispersionPath, kMetaSessions})
    s.meta[a] = h5::hasAttribute(m, a) ? h5::readStringAttribute(m, a) : "";
  s.meta[kMetaSeed] = std::to_string(h5::readU64Attribute(m, kMetaSeed));
  if (h5::hasAttribute(m, kMetaShardCount)) {
    s.k = h5::readU64Attribute(m, kMetaShardIndex);
    s.n = h5::readU64Attribute(m, kMetaShardCount);
  }
  s.meta[kMetaShardCount] = std::to_string(s.n);
  s.codes = h5::readU8(f, kStatusCode);
  return s;
}

std::string shardName(const Shard& s) {
  return s.n == 1 ? std::string("a whole study (no --shard)") : "shard " + std::to_string(s.k) + "/" + std::to_string(s.n);
}

// The runs of one shard file as the study file's writer takes them (trajectories apart).
std::vector<RunResult> readRuns(const Shard& s, const StudyDefinition& def) {
  const hid_t f = s.file.id();
  const std::size_t N = def.runs, M = def.output_names.size();
  const std::vector<std::string> reasons = h5::readStrings(f, layout::kStatusReason);
  const std::vector<double> wall = h5::readDoubles(f, layout::kStatusWallTime), end = h5::readDoubles(f, layout::kStatusEndTime);
  const std::vector<std::int64_t> steps = h5::readI64(f, layout::kStatusSteps);
  // The evaluation counts (absent from a shard of a ppsim without them: 0).
  const auto readCount = [&](const char* table) {
    return h5::exists(f, table) ? h5::readI64(f, table) : std::vector<std::int64_t>(N, 0);
  };
  const std::vector<std::int64_t> rhs = readCount(layout::kStatusRhsEvaluations),
                                  other = readCount(layout::kStatusOtherEvaluations);
  const std::vector<std::string> names = h5::readStrings(f, layout::kKeyTimeNames);
  std::vector<hsize_t> dims;
  const std::vector<double> outputs = h5::readDoubles(f, layout::kOutputValues, &dims);
  if (dims.size() != 2 || dims[0] != N || dims[1] != M || h5::readStrings(f, layout::kOutputNames) != def.output_names)
    throw ConfigError(s.path +
                      ": expected the outputs this ppsim computes for the study, found others in /outputs (made by "
                      "another ppsim version?)");
  const std::size_t E = names.size();
  std::vector<double> times, pos, vel;
  if (E > 0) {
    times = h5::readDoubles(f, layout::kKeyTimeTime);
    pos = h5::readDoubles(f, layout::kKeyTimePosition);
    vel = h5::readDoubles(f, layout::kKeyTimeVelocity);
  }
  std::vector<RunResult> runs;
  for (std::size_t i = 0; i < N; ++i) {
    if (s.codes[i] == static_cast<std::uint8_t>(RunCode::NotRun)) continue;
    RunResult r;
    r.index = i;
    r.ok = s.codes[i] == static_cast<std::uint8_t>(RunCode::Ok);
    r.reason = reasons[i];
    r.wall_time = wall[i];
    r.end_time = end[i];
    r.steps = static_cast<long>(steps[i]);
    r.rhs_evaluations = static_cast<long>(rhs[i]);
    r.other_evaluations = static_cast<long>(other[i]);
    r.stream = runStreamId(def, i);
    r.outputs.assign(outputs.begin() + static_cast<std::ptrdiff_t>(i * M),
                     outputs.begin() + static_cast<std::ptrdiff_t>((i + 1) * M));
    for (std::size_t c = 0; c < E; ++c) {
      const double t = times[i * E + c];
      if (std::isnan(t)) continue;
      KeyTime kt;
      kt.name = names[c];
      kt.time = t;
      for (int j = 0; j < 3; ++j) {
        kt.position[j] = pos[(i * E + c) * 3 + static_cast<std::size_t>(j)];
        kt.velocity[j] = vel[(i * E + c) * 3 + static_cast<std::size_t>(j)];
      }
      r.key_times.push_back(std::move(kt));
    }
    runs.push_back(std::move(r));
  }
  return runs;
}

// Removes the partial files of a merge that did not finish.
struct PartialGuard {
  std::string partial;
  bool done = false;
  ~PartialGuard() {
    if (done) return;
    std::error_code ec;
    std::filesystem::remove(partial, ec);
    std::filesystem::remove(partial + ".partial", ec);
  }
};

}  // namespace

std::string describeRuns(const std::vector<std::size_t>& runs, std::size_t limit) {
  std::string out;
  std::size_t stretches = 0;
  for (std::size_t a = 0; a < runs.size();) {
    std::size_t b = a;
    while (b + 1 < runs.size() && runs[b + 1] == runs[b] + 1) ++b;
    if (stretches == limit) {
      out += ", … (" + std::to_string(runs.size()) + " in all)";
      break;
    }
    out += (stretches ? ", " : "") + std::to_string(runs[a]) + (b > a ? "-" + std::to_string(runs[b]) : "");
    ++stretches;
    a = b + 1;
  }
  return out;
}

namespace {

// The shards are of one study: every field as in the first file, made by this ppsim.
void requireOneStudy(const std::vector<Shard>& shards) {
  const Shard& first = shards.front();
  for (const Shard& s : shards)
    for (const Field& fl : kFields) {
      const std::string &a = first.meta.at(fl.attr), &b = s.meta.at(fl.attr);
      if (a == b) continue;
      std::string msg =
          "cannot merge " + first.path + " and " + s.path + ": they are not shards of one study, their " + fl.what + " differs";
      if (fl.show) msg += " (" + a + " in " + first.path + ", " + b + " in " + s.path + ")";
      msg +=
          "; merge only the shards of one study (ppsim mc with the same config, dispersions, --seed, --runs, --shard k/N "
          "count and ppsim version)";
      throw ConfigError(msg);
    }
  const std::string& version = first.meta.at(layout::kMetaPpsimVersion);
  if (version != PPSIM_VERSION)
    throw ConfigError("cannot merge " + first.path + ": its shards were made by ppsim " + version + " and this is ppsim " +
                      PPSIM_VERSION +
                      " (the merge draws the inputs again and computes the statistics: "
                      "merge with the ppsim that made the shards)");
}

// Which file holds each run (-1: none), checking that the shards are disjoint: each shard index once, each
// run in one file, and only in its own shard. `by_index`: shard k -> its file.
std::vector<int> runHolders(const std::vector<Shard>& shards, std::map<std::size_t, std::size_t>& by_index) {
  for (std::size_t j = 0; j < shards.size(); ++j) {
    const Shard& s = shards[j];
    if (s.k < 1 || s.k > s.n) throw ConfigError(s.path + ": expected a shard k/N with 1 <= k <= N, found " + shardName(s));
    const auto [it, fresh] = by_index.emplace(s.k, j);
    if (!fresh)
      throw ConfigError("cannot merge " + shards[it->second].path + " and " + s.path + ": both are " + shardName(s) +
                        " (overlapping run sets; each shard once)");
  }
  const std::size_t N = shards.front().codes.size();
  std::vector<int> holder(N, -1);
  for (std::size_t j = 0; j < shards.size(); ++j) {
    const Shard& s = shards[j];
    if (s.codes.size() != N)
      throw ConfigError(s.path + ": expected " + std::to_string(N) + " runs in /" + layout::kStatusCode + ", found " +
                        std::to_string(s.codes.size()));
    for (std::size_t i = 0; i < N; ++i) {
      if (s.codes[i] == static_cast<std::uint8_t>(RunCode::NotRun)) continue;
      if (s.n > 1 && i % s.n != s.k - 1)
        throw ConfigError(s.path + ": holds run " + std::to_string(i) + ", which is not in its " + shardName(s) +
                          " (run i is in shard k when i mod N = k - 1)");
      if (holder[i] >= 0)
        throw ConfigError("cannot merge " + shards[static_cast<std::size_t>(holder[i])].path + " and " + s.path +
                          ": both hold run " + std::to_string(i) + " (overlapping run sets)");
      holder[i] = static_cast<int>(j);
    }
  }
  return holder;
}

// The study again, from the text the shards hold; its inputs must be theirs.
StudyDefinition remakeStudy(const std::vector<Shard>& shards, std::vector<double>& inputs) {
  using namespace layout;
  const auto& m = shards.front().meta;
  StudyDefinition def =
      makeStudyFromStrings(m.at(kMetaConfigText), m.at(kMetaConfigPath), m.at(kMetaDispersionText), m.at(kMetaDispersionPath),
                           std::stoull(m.at(kMetaSeed)), std::stoull(m.at(kMetaRunsText)));
  inputs = drawAllInputs(def);
  for (const Shard& s : shards) {
    const std::vector<double> stored = h5::readDoubles(s.file.id(), kInputValues);
    if (stored.size() != inputs.size() || !std::equal(stored.begin(), stored.end(), inputs.begin(), [](double a, double b) {
          return a == b || (std::isnan(a) && std::isnan(b));
        }))
      throw ConfigError(s.path + ": expected the inputs this ppsim draws for the study, found different ones in /" +
                        kInputValues);
  }
  return def;
}

// What the merge will hold; refuses a merge that lacks runs unless allow_incomplete.
MergeReport planMerge(const std::vector<Shard>& shards, const std::vector<int>& holder,
                      const std::map<std::size_t, std::size_t>& by_index, const MergeOptions& opt) {
  using namespace layout;
  const Shard& first = shards.front();
  const std::size_t N = holder.size(), n = first.n;
  MergeReport rep;
  rep.runs = N;
  rep.shards = n;
  for (std::size_t k = 1; k <= n; ++k)
    if (!by_index.count(k)) rep.missing_shards.push_back(k);
  for (std::size_t i = 0; i < N; ++i)
    if (holder[i] < 0) rep.missing_runs.push_back(i);
  rep.complete = rep.missing_runs.empty();
  rep.config_path = first.meta.at(kMetaConfigPath);
  rep.dispersion_path = first.meta.at(kMetaDispersionPath);
  rep.seed_text = first.meta.at(kMetaSeedText);
  rep.keep_trajectories = first.meta.at(kMetaKeepTrajectories);
  rep.compression = first.meta.at(kMetaTrajectoryCompression);
  if (!rep.complete && !opt.allow_incomplete) {
    std::string msg = "cannot merge into " + opt.out + ": the shards lack " + std::to_string(rep.missing_runs.size()) +
                      " of the " + std::to_string(N) + " runs";
    if (!rep.missing_shards.empty())
      msg += " (no file of shard " + describeRuns(rep.missing_shards) + " of " + std::to_string(n) + ")";
    msg += ": runs " + describeRuns(rep.missing_runs) +
           ". Finish the shards (ppsim mc … --shard k/N --resume), or pass --allow-incomplete to write an incomplete study "
           "and complete it with ppsim mc … --resume on the merged file";
    throw ConfigError(msg);
  }
  if (std::filesystem::exists(opt.out) && !opt.force)
    throw ConfigError(opt.out + ": expected a new merged file, found an existing one (use --force to replace it)");
  return rep;
}

// /meta of the merged file: its sessions (the merge's and each shard's) and where it came from.
void writeMergeMeta(hid_t file, const std::vector<Shard>& shards, const std::string& now) {
  using namespace layout;
  std::string sessions = "merged " + now + " from " + std::to_string(shards.size()) + " file(s): ";
  std::string from;
  for (const Shard& s : shards) {
    sessions += (from.empty() ? "" : ", ") + s.path + " (" + s.meta.at(kMetaSessions) + ")";
    from += (from.empty() ? "" : "\n") + s.path;
  }
  h5::Handle meta = h5::openGroup(file, kMeta);
  h5::writeStringAttribute(meta.id(), kMetaSessions, sessions);
  h5::writeStringAttribute(meta.id(), kMetaMergedFrom, from);
  h5::writeU64Attribute(meta.id(), kMetaMergedShardCount, shards.front().n);
}

// The runs of the shards, in shard order, into `file`: one batch per shard, the kept trajectories copied as
// stored (compressed chunks and all; only the run's own group changes).
void copyRuns(StudyFile& file, const std::vector<Shard>& shards, const StudyDefinition& def, MergeReport& rep) {
  std::vector<std::size_t> order(shards.size());
  for (std::size_t j = 0; j < order.size(); ++j) order[j] = j;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return shards[a].k < shards[b].k; });
  for (std::size_t j : order) {
    const Shard& s = shards[j];
    std::vector<RunResult> runs = readRuns(s, def);
    for (const RunResult& r : runs) (r.ok ? rep.ok : rep.failed) += 1;
    for (const RunResult& r : runs) {
      const std::string g = layout::trajectoryGroup(r.index);
      if (!h5::exists(s.file.id(), g) || h5::listGroup(s.file.id(), g).empty()) continue;
      if (h5::exists(file.id(), g)) h5::removeLink(file.id(), g);
      h5::copyObject(s.file.id(), g, file.id(), g);
    }
    file.writeBatch(runs);
  }
}

}  // namespace

MergeReport mergeShards(const MergeOptions& opt) {
  if (opt.inputs.empty()) throw ConfigError("ppsim merge: expected at least one shard file, found none");
  const h5::FileLock lock = h5::FileLock::acquire(opt.out);  // a merge into a study being written is refused
  std::vector<Shard> shards;
  for (const std::string& p : opt.inputs) shards.push_back(openShard(p));
  requireOneStudy(shards);
  std::map<std::size_t, std::size_t> by_index;
  const std::vector<int> holder = runHolders(shards, by_index);
  std::vector<double> inputs;
  const StudyDefinition def = remakeStudy(shards, inputs);
  MergeReport rep = planMerge(shards, holder, by_index, opt);

  const Shard& first = shards.front();
  StudyFileSettings fs;
  const std::string& keep = first.meta.at(layout::kMetaKeepTrajectories);
  fs.keep_trajectories = keep == layout::kKeepAll ? -1 : std::stol(keep);
  {
    h5::Handle meta = h5::openGroup(first.file.id(), layout::kMeta);
    fs.trajectory_interval = h5::readDoubleAttribute(meta.id(), layout::kMetaTrajectoryInterval);
  }
  if (!h5::compressionFromName(first.meta.at(layout::kMetaTrajectoryCompression), fs.compression)) {
    throw ConfigError(first.path + ": expected /meta " + layout::kMetaTrajectoryCompression + " none, rle or deflate, found \"" +
                      first.meta.at(layout::kMetaTrajectoryCompression) + "\"");
  }
  const int threads = opt.threads > 0 ? opt.threads : omp_get_max_threads();
  fs.threads = threads;
  struct ThreadsGuard {
    int old = omp_get_max_threads();
    ~ThreadsGuard() { omp_set_num_threads(old); }
  } threads_guard;
  omp_set_num_threads(threads);

  PartialGuard guard{opt.out + ".partial"};
  std::filesystem::remove(guard.partial);
  const std::string now = isoNow();
  std::unique_ptr<StudyFile> file = StudyFile::create(guard.partial, def, inputs, fs, now);
  writeMergeMeta(file->id(), shards, now);
  copyRuns(*file, shards, def, rep);
  if (rep.complete) file->finish(isoNow(), opt.finish_step);
  file.reset();
  if (std::rename(guard.partial.c_str(), opt.out.c_str()) != 0)
    throw std::runtime_error("cannot rename " + guard.partial + " to " + opt.out);
  guard.done = true;
  return rep;
}

}  // namespace ppsim
