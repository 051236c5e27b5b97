#include "analysis/study_tables.hpp"

#include <algorithm>
#include <limits>

#include "montecarlo/io/h5.hpp"
#include "montecarlo/io/study_layout.hpp"

namespace ppsim::analysis {

const std::vector<std::string>& StudyTables::names(QuantityKind kind) const {
  return kind == QuantityKind::KeyTime ? events : kind == QuantityKind::Phase ? phases : outputs;
}

std::vector<double> StudyTables::column(QuantityKind kind, const std::string& name) const {
  const std::vector<std::string>& n = names(kind);
  const std::vector<double>& v = kind == QuantityKind::KeyTime ? time : kind == QuantityKind::Phase ? duration : output;
  const auto c = static_cast<std::size_t>(std::find(n.begin(), n.end(), name) - n.begin());
  const std::size_t C = runs > 0 ? v.size() / runs : 0;
  std::vector<double> out(runs, std::numeric_limits<double>::quiet_NaN());
  if (c < C)
    for (std::size_t i = 0; i < runs; ++i) out[i] = v[i * C + c];
  return out;
}

StudyTables readStudyTables(hid_t file) {
  using namespace layout;
  StudyTables t;
  t.status = h5::readU8(file, kStatusCode);
  t.runs = t.status.size();
  const auto read = [&](const char* names, const char* values, std::vector<std::string>& n, std::vector<double>& v) {
    if (!h5::exists(file, names) || !h5::exists(file, values)) return;
    n = h5::readStrings(file, names);
    v = h5::readDoubles(file, values);
    if (t.runs > 0 && v.size() < t.runs * n.size()) n.resize(v.size() / t.runs);
  };
  read(kKeyTimeNames, kKeyTimeTime, t.events, t.time);
  read(kPhaseNames, kPhaseDuration, t.phases, t.duration);
  read(kOutputNames, kOutputValues, t.outputs, t.output);
  return t;
}

}  // namespace ppsim::analysis
