// Phases: durations between key times (the phase durations of the paper's Fig. 18), declared in the
// model file as [[phase]] tables (docs/config.md, "Phases"; parsed by loadPhases in config_table.hpp).
// Not physics: a phase only reads the key times a run recorded, so `ppsim run`, the study statistics
// and the comparison with drop tests share this one rule. Header-only, so analysis/ (which does not
// link the core) uses it too.
#pragma once
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace ppsim {

struct Phase {
  std::string name;
  std::vector<std::string> start, end;  // event names; with several, start_last / end_last pick the firing
  bool start_last = false;              // false: the first (earliest) of them; true: the last
  bool end_last = false;
};

// The time of the first (or last) firing of `events` in one run's key times (names[k] fired at
// times[k], NaN if it did not); NaN when any of them did not fire or is not among `names`.
inline double pickTime(const std::vector<std::string>& events, bool last, const std::vector<std::string>& names,
                       const double* times) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  double t = kNaN;
  for (const std::string& e : events) {
    double te = kNaN;
    for (std::size_t k = 0; k < names.size(); ++k)
      if (names[k] == e) te = times[k];
    if (!std::isfinite(te)) return kNaN;
    if (!std::isfinite(t) || (last ? te > t : te < t)) t = te;
  }
  return t;
}

// t(end) − t(start) [s]; NaN when an event the phase names did not fire.
inline double phaseDuration(const Phase& p, const std::vector<std::string>& names, const double* times) {
  return pickTime(p.end, p.end_last, names, times) - pickTime(p.start, p.start_last, names, times);
}

// "a,b,c" and back, for the study file's /phases/start and /phases/end.
inline std::string joinEvents(const std::vector<std::string>& events) {
  std::string out;
  for (const auto& e : events) out += (out.empty() ? "" : ",") + e;
  return out;
}
inline std::vector<std::string> splitEvents(const std::string& joined) {
  std::vector<std::string> out;
  std::size_t at = 0;
  while (at < joined.size()) {
    std::size_t c = joined.find(',', at);
    if (c == std::string::npos) c = joined.size();
    if (c > at) out.push_back(joined.substr(at, c - at));
    at = c + 1;
  }
  return out;
}

}  // namespace ppsim
