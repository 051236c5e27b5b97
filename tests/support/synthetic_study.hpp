// A study file made directly, with exactly what `ppsim compare` and `ppsim check` read (/meta, /status/code,
// /keytimes/names and time, optionally /phases and /outputs; and one input, as every study has
// /inputs/values: ppsim::openStudy) and a real /statistics (and /phases/duration)
// written by analysis::writeStudyStatistics, so a test controls every value.
#pragma once
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "analysis/study_statistics.hpp"
#include "montecarlo/io/h5.hpp"
#include "montecarlo/io/study_layout.hpp"

namespace ppsim::test {

// The definition only, as `ppsim mc` writes it: /phases/duration is computed from /keytimes/time with
// /statistics (analysis::writeStudyStatistics).
struct SyntheticPhase {
  std::string name, start, start_pick = "first", end, end_pick = "first";  // start/end: event names joined by ","
};

struct SyntheticStudy {
  std::vector<std::string> events;
  std::vector<std::vector<double>> times;  // per event, per run (NaN: not reached)
  std::vector<std::uint8_t> status;        // per run: RunCode 1 ok, 2 failed (empty: all ok)
  std::vector<SyntheticPhase> phases;
  std::vector<std::string> outputs, output_units;
  std::vector<std::vector<double>> output_values;  // per output, per run
  bool statistics = true;                          // false: an interrupted study
  std::size_t filler_doubles = 0;                  // a dataset of this many doubles, to make the file big
  std::string seed = "7";
  std::string dispersion_text;  // /meta dispersion_text (its [[requirement]]s are evaluated); "" none
  std::string sampling;         // /meta sampling ("saltelli": Sobol indices); "" none
  bool nominal_run = false;     // /meta nominal_run
  std::vector<std::string> inputs{"synthetic.x"};
  std::vector<std::vector<double>> input_values;  // per input, per run (empty: run index)

  std::size_t runs() const { return times.empty() ? 0 : times.front().size(); }
  void addEvent(const std::string& name, const std::vector<double>& t) {
    events.push_back(name);
    times.push_back(t);
  }
};

inline void writeSyntheticStudy(const std::string& path, const SyntheticStudy& s) {
  using namespace layout;
  const std::size_t N = s.runs(), E = s.events.size();
  h5::Handle fapl = h5::makeFileAccess(), fcpl = h5::makeFileCreate();
  h5::Handle f(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, fcpl.id(), fapl.id()), H5Fclose);
  if (f.id() < 0) throw std::runtime_error("cannot create " + path);
  {
    h5::Handle meta = h5::makeGroup(f.id(), kMeta);
    h5::writeStringAttribute(meta.id(), kMetaPpsimVersion, "test");
    h5::writeStringAttribute(meta.id(), kMetaKind, kStudyKind);
    h5::writeStringAttribute(meta.id(), kMetaConfigPath, "synthetic.toml");
    h5::writeStringAttribute(meta.id(), kMetaDispersionPath, "synthetic.disp.toml");
    h5::writeStringAttribute(meta.id(), kMetaSeedText, s.seed);
    h5::writeStringAttribute(meta.id(), kMetaRunsText, std::to_string(N));
    h5::writeStringAttribute(meta.id(), kMetaCreated, "2000-01-01T00:00:00Z");
    h5::writeStringAttribute(meta.id(), kMetaComplete, s.statistics ? kTrue : kFalse);
    if (!s.dispersion_text.empty()) h5::writeStringAttribute(meta.id(), kMetaDispersionText, s.dispersion_text);
    if (!s.sampling.empty()) h5::writeStringAttribute(meta.id(), kMetaSampling, s.sampling);
    h5::writeStringAttribute(meta.id(), kMetaNominalRun, s.nominal_run ? kTrue : kFalse);
  }
  {
    h5::makeGroup(f.id(), kInputs);
    h5::writeStrings(f.id(), kInputNames, s.inputs);
    const std::size_t P = s.inputs.size();
    std::vector<double> x(N * P);
    for (std::size_t r = 0; r < N; ++r)
      for (std::size_t j = 0; j < P; ++j) x[r * P + j] = s.input_values.empty() ? static_cast<double>(r) : s.input_values[j][r];
    h5::writeDoubles(f.id(), kInputValues, {N, P}, x.data(), "1");
  }
  {
    h5::makeGroup(f.id(), kStatus);
    const auto ok = static_cast<std::uint8_t>(RunCode::Ok);
    std::vector<std::uint8_t> code = s.status.empty() ? std::vector<std::uint8_t>(N, ok) : s.status;
    h5::createTable(f.id(), kStatusCode, h5::Type::U8, N, 0, "1");
    h5::writeRows(f.id(), kStatusCode, h5::Type::U8, 0, N, code.data());
  }
  {
    h5::makeGroup(f.id(), kKeyTimes);
    h5::writeStrings(f.id(), kKeyTimeNames, s.events);
    std::vector<double> t(N * E);
    for (std::size_t r = 0; r < N; ++r)
      for (std::size_t e = 0; e < E; ++e) t[r * E + e] = s.times[e][r];
    h5::writeDoubles(f.id(), kKeyTimeTime, {N, E}, t.data(), "s");
  }
  if (!s.phases.empty()) {
    h5::makeGroup(f.id(), kPhases);
    std::vector<std::string> names, start, start_pick, end, end_pick;
    for (const SyntheticPhase& p : s.phases) {
      names.push_back(p.name);
      start.push_back(p.start);
      start_pick.push_back(p.start_pick);
      end.push_back(p.end);
      end_pick.push_back(p.end_pick);
    }
    h5::writeStrings(f.id(), kPhaseNames, names);
    h5::writeStrings(f.id(), kPhaseStart, start);
    h5::writeStrings(f.id(), kPhaseStartPick, start_pick);
    h5::writeStrings(f.id(), kPhaseEnd, end);
    h5::writeStrings(f.id(), kPhaseEndPick, end_pick);
    h5::createTable(f.id(), kPhaseDuration, h5::Type::F64, N, s.phases.size(), "s");
  }
  if (!s.outputs.empty()) {
    h5::makeGroup(f.id(), kOutputs);
    h5::writeStrings(f.id(), kOutputNames, s.outputs);
    h5::writeStrings(f.id(), kOutputUnits, s.output_units);
    const std::size_t M = s.outputs.size();
    std::vector<double> v(N * M);
    for (std::size_t r = 0; r < N; ++r)
      for (std::size_t m = 0; m < M; ++m) v[r * M + m] = s.output_values[m][r];
    h5::writeDoubles(f.id(), kOutputValues, {N, M}, v.data(), kPerColumnUnits);
  }
  if (s.filler_doubles > 0) {
    h5::Handle g = h5::makeGroup(f.id(), "trajectories_filler");
    std::vector<double> x(s.filler_doubles);
    for (std::size_t i = 0; i < x.size(); ++i) x[i] = static_cast<double>(i);
    h5::writeDoubles(g.id(), "x", {x.size()}, x.data(), "1");
  }
  if (s.statistics) analysis::writeStudyStatistics(f.id(), nullptr);
  H5Fflush(f.id(), H5F_SCOPE_GLOBAL);
}

}  // namespace ppsim::test
