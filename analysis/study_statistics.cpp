#include "analysis/study_statistics.hpp"

#include "analysis/sobol.hpp"

#include "core/phases.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "montecarlo/io/h5.hpp"
#include "montecarlo/io/study_layout.hpp"
#include "montecarlo/sample_store.hpp"

namespace ppsim::analysis {

namespace {

constexpr auto kOk = static_cast<std::uint8_t>(RunCode::Ok), kFailed = static_cast<std::uint8_t>(RunCode::Failed);

std::string safeName(std::string s) {
  std::replace(s.begin(), s.end(), '/', '_');
  return s;
}

void writeSummary(hid_t parent, const std::string& name, const std::string& unit, const Summary& s) {
  using namespace layout;
  h5::Handle g = h5::makeGroup(parent, safeName(name));
  const Moments& m = s.moments;
  h5::writeScalar(g.id(), kSummaryN, static_cast<double>(m.n), "1");
  h5::writeScalar(g.id(), kSummaryMean, m.mean, unit);
  h5::writeScalar(g.id(), kSummaryStd, m.std, unit);
  h5::writeScalar(g.id(), kSummaryMin, m.min, unit);
  h5::writeScalar(g.id(), kSummaryMax, m.max, unit);
  h5::writeScalar(g.id(), kSummarySeMean, s.se_mean, unit);
  h5::writeScalar(g.id(), kSummarySeStd, s.se_std, unit);
  const hsize_t L = kQuantileLevels.size();
  h5::writeDoubles(g.id(), kSummaryQuantiles, {L}, s.quantiles.data(), unit);
  std::vector<double> ci;
  for (std::size_t l = 0; l < L; ++l) ci.insert(ci.end(), {s.ci_low[l], s.ci_high[l]});
  h5::writeDoubles(g.id(), kSummaryQuantileCi, {L, 2}, ci.data(), unit);
}

// A table of the file: its group, its column names, units (nullptr: all "s") and values [N, C].
struct Table {
  const char* group;
  const char* names;
  const char* units;
  const char* values;
};
constexpr Table kKeyTimeTable{layout::kKeyTimes, layout::kKeyTimeNames, nullptr, layout::kKeyTimeTime};
constexpr Table kPhaseTable{layout::kPhases, layout::kPhaseNames, nullptr, layout::kPhaseDuration};
constexpr Table kOutputTable{layout::kOutputs, layout::kOutputNames, layout::kOutputUnits, layout::kOutputValues};

// Summaries of the columns of an (N × C) table over the rows whose status is ok.
std::vector<ColumnSummary> summarizeTable(hid_t file, const Table& table, const std::vector<std::uint8_t>& status,
                                          const BootstrapOptions& bootstrap) {
  std::vector<ColumnSummary> out;
  if (!h5::exists(file, table.names)) return out;
  const std::string group = table.group;
  const std::vector<std::string> names = h5::readStrings(file, table.names);
  std::vector<std::string> units(names.size(), "s");
  if (table.units && h5::exists(file, table.units)) units = h5::readStrings(file, table.units);
  const std::string values_path = table.values;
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
    b.seed = bootstrap.seed ^ nameHash(group + "/" + names[c]);
    out[c] = {names[c], units[c], summarize(col, b)};
  }
  return out;
}

// /phases/duration [N,F] from /keytimes/time and the /phases definitions, every run (NaN where an event
// did not fire, or the run has not run).
void writePhaseDurations(hid_t file) {
  using namespace layout;
  if (!h5::exists(file, kPhaseNames)) return;
  std::vector<Phase> phases;
  {
    const auto names = h5::readStrings(file, kPhaseNames), start = h5::readStrings(file, kPhaseStart),
               start_pick = h5::readStrings(file, kPhaseStartPick), end = h5::readStrings(file, kPhaseEnd),
               end_pick = h5::readStrings(file, kPhaseEndPick);
    for (std::size_t k = 0; k < names.size(); ++k)
      phases.push_back(
          {names[k], splitEvents(start[k]), splitEvents(end[k]), start_pick[k] == kPickLast, end_pick[k] == kPickLast});
  }
  const std::vector<std::string> events = h5::readStrings(file, kKeyTimeNames);
  std::vector<hsize_t> dims;
  const std::vector<double> t = h5::readDoubles(file, kKeyTimeTime, &dims);
  const std::size_t N = dims.empty() ? 0 : dims[0], E = dims.size() > 1 ? dims[1] : 0, F = phases.size();
  const std::vector<std::string> used(events.begin(), events.begin() + static_cast<std::ptrdiff_t>(std::min(E, events.size())));
  std::vector<double> d(N * F);
  for (std::size_t r = 0; r < N; ++r)
    for (std::size_t k = 0; k < F; ++k) d[r * F + k] = phaseDuration(phases[k], used, t.data() + r * E);
  if (N > 0 && F > 0) h5::writeRows(file, kPhaseDuration, h5::Type::F64, 0, N, d.data());
}

// The dataset paths below a kept run, relative to it ("bodies/platform/position"), that have an envelope
// (SampleStore::isEnvelopeSignal: the store holds those): quaternions and the parachutes' codes (reef stage,
// phase: categories, not quantities to average) left out.
void listSignals(hid_t loc, const std::string& prefix, std::vector<std::string>& out) {
  for (const std::string& name : h5::listGroup(loc, prefix.empty() ? "." : prefix)) {
    const std::string path = prefix.empty() ? name : prefix + "/" + name;
    if (h5::isGroup(loc, path))
      listSignals(loc, path, out);
    else if (SampleStore::isEnvelopeSignal(name))
      out.push_back(path);
  }
}

// Every kept run's samples are taken from the store of the runs this process wrote (montecarlo/sample_store.hpp)
// where they lie, else read from the file: each dataset once (its run's group opened once for all its signals, and
// only for a run not held), into one buffer reused over the runs and signals. The envelope kernel gathers each
// sample's runs from those places (computeEnvelopeOfRuns), without a copy of the held runs or a sample-major
// transpose. Either way the kernel sees the same doubles in the same order. The time grid is the longest run's,
// found by the datasets' shapes, so only that `t` is read.
void writeEnvelopes(hid_t file, const SampleStore* store, const std::vector<std::uint8_t>& status, StudyStatistics& st) {
  using namespace layout;
  if (!h5::exists(file, kTrajectories)) return;
  std::vector<std::size_t> runs;
  {
    h5::Handle all = h5::openGroup(file, kTrajectories);
    for (const std::string& r : h5::listGroup(all.id(), ".")) {
      const std::size_t i = std::stoul(r);
      if (i < status.size() && status[i] == kOk && h5::exists(all.id(), r + "/" + kTrajectoryTime)) runs.push_back(i);
    }
  }
  std::sort(runs.begin(), runs.end());
  if (runs.empty()) return;
  const std::size_t K = runs.size();
  std::vector<const std::vector<SampleStore::Dataset>*> held(K, nullptr);
  std::vector<h5::Handle> groups(K);
  for (std::size_t k = 0; k < K; ++k) {
    if (store) held[k] = store->find(runs[k]);
    // The first run's group lists the signals, held or not.
    if (!held[k] || k == 0) groups[k] = h5::openGroup(file, trajectoryGroup(runs[k]));
  }
  h5::Handle env = h5::makeGroup(file, kStatisticsEnvelopes);
  // The common grid t_k = t_0 + k·dt: the longest run's (the first of them).
  std::size_t longest = 0, T = 0;
  for (std::size_t k = 0; k < K; ++k) {
    std::size_t n = 0;
    if (held[k]) {
      const SampleStore::Dataset* p = SampleStore::dataset(*held[k], kTrajectoryTime);
      n = p && !p->dims.empty() ? static_cast<std::size_t>(p->dims[0]) : 0;
    } else {
      const std::vector<hsize_t> d = h5::shapeOf(groups[k].id(), kTrajectoryTime);
      n = d.empty() ? 0 : static_cast<std::size_t>(d[0]);
    }
    if (n > T) {
      T = n;
      longest = k;
    }
  }
  std::vector<double> t;
  if (T > 0) {
    if (held[longest]) {
      const SampleStore::Dataset* p = SampleStore::dataset(*held[longest], kTrajectoryTime);
      t.assign(p->values, p->values + p->size);
    } else {
      t = h5::readDoubles(file, trajectoryGroup(runs[longest]) + "/" + kTrajectoryTime);
    }
  }
  h5::writeDoubles(env.id(), kEnvelopeTime, {T}, t.data(), "s");
  std::vector<double> run_index;
  for (std::size_t r : runs) run_index.push_back(static_cast<double>(r));
  h5::writeDoubles(env.id(), kEnvelopeRuns, {K}, run_index.data(), "1");
  std::vector<std::string> signals;
  listSignals(groups.front().id(), "", signals);
  const std::size_t L = kQuantileLevels.size();
  std::vector<std::size_t> start(K), sizes(K);
  std::vector<const double*> data(K);
  std::vector<char> present(K);
  std::vector<double> staged, n, mean, sd, q;
  for (const std::string& sig : signals) {
    std::size_t comps = 1;
    std::string unit = "1";
    // A held run's samples are read where the store has them; the others' datasets opened and read once each,
    // one after the other into one buffer (kept for the next signal).
    staged.clear();
    for (std::size_t k = 0; k < K; ++k) {
      start[k] = staged.size();
      data[k] = nullptr;
      sizes[k] = 0;
      if (held[k]) {
        const SampleStore::Dataset* p = SampleStore::dataset(*held[k], sig);
        present[k] = p != nullptr;
        if (!p) continue;
        comps = p->dims.size() > 1 ? p->dims[1] : 1;
        if (k == 0) unit = p->units;
        data[k] = p->values;
        sizes[k] = p->size;
        continue;
      }
      present[k] = h5::exists(groups[k].id(), sig);
      if (!present[k]) continue;
      const h5::Handle d = h5::openDataset(groups[k].id(), sig);
      const std::vector<hsize_t> dims = h5::shapeOfDataset(d.id());
      std::size_t size = 1;
      for (hsize_t x : dims) size *= static_cast<std::size_t>(x);
      comps = dims.size() > 1 ? dims[1] : 1;  // the last run's, as every run's read before
      if (k == 0) unit = h5::readStringAttribute(d.id(), kUnits);
      staged.resize(start[k] + size);
      sizes[k] = size;
      if (size > 0) h5::readDoublesInto(d.id(), "/" + trajectoryGroup(runs[k]) + "/" + sig, staged.data() + start[k]);
    }
    for (std::size_t k = 0; k < K; ++k)  // the staged runs' places, now that the buffer no longer moves
      if (!held[k] && present[k]) data[k] = staged.data() + start[k];
    // Component c of sample i of run k at data[k][i·comps + c] (NaN past a run's end or without the signal).
    n.resize(T);
    mean.resize(T * comps);
    sd.resize(T * comps);
    q.resize(T * comps * L);
    computeEnvelopeOfRuns(data.data(), sizes.data(), K, T, comps, n.data(), mean.data(), sd.data(), q.data());
    h5::Handle g = h5::makeGroup(env.id(), sig);
    const bool vec = comps > 1;
    h5::writeDoubles(g.id(), kSummaryN, {T}, n.data(), "1");
    h5::writeDoubles(g.id(), kSummaryMean, vec ? std::vector<hsize_t>{T, comps} : std::vector<hsize_t>{T}, mean.data(), unit);
    h5::writeDoubles(g.id(), kSummaryStd, vec ? std::vector<hsize_t>{T, comps} : std::vector<hsize_t>{T}, sd.data(), unit);
    h5::writeDoubles(g.id(), kSummaryQuantiles, vec ? std::vector<hsize_t>{T, comps, L} : std::vector<hsize_t>{T, L}, q.data(),
                     unit);
    ++st.envelope_signals;
  }
  st.envelope_runs = K;
}

}  // namespace

StudyStatistics writeStudyStatistics(hid_t file, const SampleStore* samples, const BootstrapOptions& bootstrap) {
  StudyStatistics st;
  using namespace layout;
  const std::vector<std::uint8_t> status = h5::readU8(file, kStatusCode);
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
  st.keytimes = summarizeTable(file, kKeyTimeTable, status, bootstrap);
  st.phases = summarizeTable(file, kPhaseTable, status, bootstrap);
  st.outputs = summarizeTable(file, kOutputTable, status, bootstrap);
  if (h5::exists(file, kStatistics)) h5::removeLink(file, kStatistics);
  h5::Handle stats = h5::makeGroup(file, kStatistics);
  h5::writeStringAttribute(stats.id(), kStatisticsOver, "the runs with status ok; NaN (not reached) entries left out");
  h5::writeStringAttribute(stats.id(), kStatisticsQuantileMethod,
                           "linear interpolation between order statistics (Hyndman-Fan type 7, numpy's default)");
  h5::writeDoubleAttribute(stats.id(), kStatisticsBootstrapResamples, bootstrap.resamples);
  h5::writeDoubleAttribute(stats.id(), kStatisticsBootstrapConfidence, bootstrap.confidence);
  h5::writeU64Attribute(stats.id(), kStatisticsBootstrapSeed, bootstrap.seed);
  h5::writeDoubles(file, kStatisticsQuantileLevels, {kQuantileLevels.size()}, kQuantileLevels.data(), "1");
  h5::writeScalar(file, kStatisticsRunsOk, static_cast<double>(st.ok), "1");
  h5::writeScalar(file, kStatisticsRunsFailed, static_cast<double>(st.failed), "1");
  {
    h5::Handle g = h5::makeGroup(file, kStatisticsKeyTimes);
    for (const ColumnSummary& c : st.keytimes) writeSummary(g.id(), c.name, c.unit, c.summary);
  }
  if (h5::exists(file, kPhases)) {
    h5::Handle g = h5::makeGroup(file, kStatisticsPhases);
    for (const ColumnSummary& c : st.phases) writeSummary(g.id(), c.name, c.unit, c.summary);
  }
  {
    h5::Handle g = h5::makeGroup(file, kStatisticsOutputs);
    for (const ColumnSummary& c : st.outputs) writeSummary(g.id(), c.name, c.unit, c.summary);
  }
  st.requirements = evaluateStudyRequirements(file);
  writeRequirements(file, st.requirements);
  st.sobol_quantities = writeSobolIndices(file, bootstrap);
  writeEnvelopes(file, samples, status, st);
  return st;
}

}  // namespace ppsim::analysis
