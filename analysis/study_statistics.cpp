#include "analysis/study_statistics.hpp"

#include "core/phases.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "montecarlo/io/h5.hpp"

namespace ppsim::analysis {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::uint8_t kOk = 1, kFailed = 2;

// FNV-1a: a fixed, portable hash that gives every column its own bootstrap stream.
std::uint64_t fnv1a(const std::string& s) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : s) h = (h ^ c) * 0x100000001b3ULL;
  return h;
}

std::string safeName(std::string s) {
  std::replace(s.begin(), s.end(), '/', '_');
  return s;
}

void writeSummary(hid_t parent, const std::string& name, const std::string& unit, const Summary& s) {
  h5::Handle g = h5::makeGroup(parent, safeName(name));
  const Moments& m = s.moments;
  h5::writeScalar(g.id(), "n", static_cast<double>(m.n), "1");
  h5::writeScalar(g.id(), "mean", m.mean, unit);
  h5::writeScalar(g.id(), "std", m.std, unit);
  h5::writeScalar(g.id(), "min", m.min, unit);
  h5::writeScalar(g.id(), "max", m.max, unit);
  h5::writeScalar(g.id(), "se_mean", s.se_mean, unit);
  h5::writeScalar(g.id(), "se_std", s.se_std, unit);
  const hsize_t L = kQuantileLevels.size();
  h5::writeDoubles(g.id(), "quantiles", {L}, s.quantiles.data(), unit);
  std::vector<double> ci;
  for (std::size_t l = 0; l < L; ++l) ci.insert(ci.end(), {s.ci_low[l], s.ci_high[l]});
  h5::writeDoubles(g.id(), "quantile_ci", {L, 2}, ci.data(), unit);
}

// Summaries of the columns of an (N × C) table over the rows whose status is ok.
std::vector<ColumnSummary> summarizeTable(hid_t file, const std::string& group, const std::vector<std::uint8_t>& status,
                                          const BootstrapOptions& bootstrap) {
  std::vector<ColumnSummary> out;
  if (!h5::exists(file, group + "/names")) return out;
  const std::vector<std::string> names = h5::readStrings(file, group + "/names");
  std::vector<std::string> units(names.size(), "s");
  if (h5::exists(file, group + "/units")) units = h5::readStrings(file, group + "/units");
  std::string values_path = group + "/time";
  for (const char* v : {"/values", "/duration"})
    if (h5::exists(file, group + v)) values_path = group + v;
  std::vector<hsize_t> dims;
  const std::vector<double> v = h5::readDoubles(file, values_path, &dims);
  const std::size_t N = dims.empty() ? 0 : dims[0], C = dims.size() > 1 ? dims[1] : 0;
  const std::size_t cols = std::min(C, names.size());
  out.resize(cols);
  // Columns are independent, each with its own bootstrap stream: spread over threads.
#pragma omp parallel for schedule(dynamic, 1)
  for (std::size_t c = 0; c < cols; ++c) {
    std::vector<double> col;
    for (std::size_t r = 0; r < N; ++r)
      if (status[r] == kOk) col.push_back(v[r * C + c]);
    BootstrapOptions b = bootstrap;
    b.seed = bootstrap.seed ^ fnv1a(group + "/" + names[c]);
    out[c] = {names[c], units[c], summarize(col, b)};
  }
  return out;
}

// /phases/duration [N,F] from /keytimes/time and the /phases definitions, every run (NaN where an event
// did not fire, or the run has not run).
void writePhaseDurations(hid_t file) {
  if (!h5::exists(file, "phases/names")) return;
  std::vector<Phase> phases;
  {
    const auto names = h5::readStrings(file, "phases/names"), start = h5::readStrings(file, "phases/start"),
               start_pick = h5::readStrings(file, "phases/start_pick"), end = h5::readStrings(file, "phases/end"),
               end_pick = h5::readStrings(file, "phases/end_pick");
    for (std::size_t k = 0; k < names.size(); ++k)
      phases.push_back({names[k], splitEvents(start[k]), splitEvents(end[k]), start_pick[k] == "last", end_pick[k] == "last"});
  }
  const std::vector<std::string> events = h5::readStrings(file, "keytimes/names");
  std::vector<hsize_t> dims;
  const std::vector<double> t = h5::readDoubles(file, "keytimes/time", &dims);
  const std::size_t N = dims.empty() ? 0 : dims[0], E = dims.size() > 1 ? dims[1] : 0, F = phases.size();
  const std::vector<std::string> used(events.begin(), events.begin() + static_cast<std::ptrdiff_t>(std::min(E, events.size())));
  std::vector<double> d(N * F);
  for (std::size_t r = 0; r < N; ++r)
    for (std::size_t k = 0; k < F; ++k) d[r * F + k] = phaseDuration(phases[k], used, t.data() + r * E);
  if (N > 0 && F > 0) h5::writeRows(file, "phases/duration", h5::Type::F64, 0, N, d.data());
}

// The dataset paths below a kept run, relative to it ("bodies/platform/position"), quaternions left out.
void listSignals(hid_t loc, const std::string& prefix, std::vector<std::string>& out) {
  for (const std::string& name : h5::listGroup(loc, prefix.empty() ? "." : prefix)) {
    const std::string path = prefix.empty() ? name : prefix + "/" + name;
    if (h5::isGroup(loc, path))
      listSignals(loc, path, out);
    else if (name != "t" && name != "quaternion")
      out.push_back(path);
  }
}

void writeEnvelopes(hid_t file, hid_t stats, const std::vector<std::uint8_t>& status, StudyStatistics& st) {
  if (!h5::exists(file, "trajectories")) return;
  std::vector<std::string> runs;
  for (const std::string& r : h5::listGroup(file, "trajectories")) {
    const std::size_t i = std::stoul(r);
    if (i < status.size() && status[i] == kOk && h5::exists(file, "trajectories/" + r + "/t")) runs.push_back(r);
  }
  std::sort(runs.begin(), runs.end(), [](const std::string& a, const std::string& b) { return std::stoul(a) < std::stoul(b); });
  if (runs.empty()) return;
  h5::Handle env = h5::makeGroup(stats, "envelopes");
  // The common grid t_k = t_0 + k·dt: the longest run's.
  std::vector<double> t;
  for (const std::string& r : runs) {
    std::vector<double> tr = h5::readDoubles(file, "trajectories/" + r + "/t");
    if (tr.size() > t.size()) t = std::move(tr);
  }
  const std::size_t T = t.size(), K = runs.size();
  h5::writeDoubles(env.id(), "t", {T}, t.data(), "s");
  std::vector<double> run_index;
  for (const std::string& r : runs) run_index.push_back(static_cast<double>(std::stoul(r)));
  h5::writeDoubles(env.id(), "runs", {K}, run_index.data(), "1");
  std::vector<std::string> signals;
  {
    h5::Handle first = h5::openGroup(file, "trajectories/" + runs.front());
    listSignals(first.id(), "", signals);
  }
  const std::size_t L = kQuantileLevels.size();
  for (const std::string& sig : signals) {
    std::vector<std::vector<double>> data(K);
    std::size_t comps = 1;
    std::string unit = "1";
    for (std::size_t k = 0; k < K; ++k) {
      const std::string path = "trajectories/" + runs[k] + "/" + sig;
      if (!h5::exists(file, path)) continue;
      std::vector<hsize_t> dims;
      data[k] = h5::readDoubles(file, path, &dims);
      comps = dims.size() > 1 ? dims[1] : 1;
      if (k == 0) {
        h5::Handle d = h5::openDataset(file, path);
        unit = h5::readStringAttribute(d.id(), "units");
      }
    }
    std::vector<double> n(T), mean(T * comps), sd(T * comps), q(T * comps * L);
    std::vector<double> values(K * T);
    for (std::size_t c = 0; c < comps; ++c) {
      for (std::size_t k = 0; k < K; ++k)
        for (std::size_t i = 0; i < T; ++i) {
          const std::size_t at = i * comps + c;
          values[k * T + i] = at < data[k].size() ? data[k][at] : kNaN;
        }
      const Envelope e = computeEnvelope(values, K, T);
      for (std::size_t i = 0; i < T; ++i) {
        n[i] = e.n[i];
        mean[i * comps + c] = e.mean[i];
        sd[i * comps + c] = e.std[i];
        for (std::size_t l = 0; l < L; ++l) q[(i * comps + c) * L + l] = e.quantiles[i * L + l];
      }
    }
    h5::Handle g = h5::makeGroup(env.id(), sig);
    const bool vec = comps > 1;
    h5::writeDoubles(g.id(), "n", {T}, n.data(), "1");
    h5::writeDoubles(g.id(), "mean", vec ? std::vector<hsize_t>{T, comps} : std::vector<hsize_t>{T}, mean.data(), unit);
    h5::writeDoubles(g.id(), "std", vec ? std::vector<hsize_t>{T, comps} : std::vector<hsize_t>{T}, sd.data(), unit);
    h5::writeDoubles(g.id(), "quantiles", vec ? std::vector<hsize_t>{T, comps, L} : std::vector<hsize_t>{T, L}, q.data(), unit);
    ++st.envelope_signals;
  }
  st.envelope_runs = K;
}

}  // namespace

StudyStatistics writeStudyStatistics(hid_t file, const BootstrapOptions& bootstrap) {
  StudyStatistics st;
  const std::vector<std::uint8_t> status = h5::readU8(file, "status/code");
  st.runs = status.size();
  for (std::uint8_t s : status) {
    if (s == kOk)
      ++st.ok;
    else if (s == kFailed)
      ++st.failed;
    else
      ++st.not_run;
  }
  writePhaseDurations(file);
  st.keytimes = summarizeTable(file, "keytimes", status, bootstrap);
  st.phases = summarizeTable(file, "phases", status, bootstrap);
  st.outputs = summarizeTable(file, "outputs", status, bootstrap);
  if (h5::exists(file, "statistics")) h5::removeLink(file, "statistics");
  h5::Handle stats = h5::makeGroup(file, "statistics");
  h5::writeStringAttribute(stats.id(), "over", "the runs with status ok; NaN (not reached) entries left out");
  h5::writeStringAttribute(stats.id(), "quantile_method",
                           "linear interpolation between order statistics (Hyndman-Fan type 7, numpy's default)");
  h5::writeDoubleAttribute(stats.id(), "bootstrap_resamples", bootstrap.resamples);
  h5::writeDoubleAttribute(stats.id(), "bootstrap_confidence", bootstrap.confidence);
  h5::writeU64Attribute(stats.id(), "bootstrap_seed", bootstrap.seed);
  h5::writeDoubles(stats.id(), "quantile_levels", {kQuantileLevels.size()}, kQuantileLevels.data(), "1");
  h5::writeScalar(stats.id(), "runs_ok", static_cast<double>(st.ok), "1");
  h5::writeScalar(stats.id(), "runs_failed", static_cast<double>(st.failed), "1");
  {
    h5::Handle g = h5::makeGroup(stats.id(), "keytimes");
    for (const ColumnSummary& c : st.keytimes) writeSummary(g.id(), c.name, c.unit, c.summary);
  }
  if (h5::exists(file, "phases")) {
    h5::Handle g = h5::makeGroup(stats.id(), "phases");
    for (const ColumnSummary& c : st.phases) writeSummary(g.id(), c.name, c.unit, c.summary);
  }
  {
    h5::Handle g = h5::makeGroup(stats.id(), "outputs");
    for (const ColumnSummary& c : st.outputs) writeSummary(g.id(), c.name, c.unit, c.summary);
  }
  writeEnvelopes(file, stats.id(), status, st);
  return st;
}

}  // namespace ppsim::analysis
