#include "analysis/compare.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include "analysis/statistics.hpp"
#include "core/config/reader.hpp"
#include "core/errors.hpp"
#include "montecarlo/io/h5.hpp"
#include "montecarlo/io/study_layout.hpp"

namespace ppsim::analysis {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const std::vector<std::string> kColumns{"drop_id", "event", "time_s"};

using Field = CsvField;

}  // namespace

std::vector<CsvField> splitCsvLine(const std::string& line) {
  std::vector<Field> out;
  std::size_t start = 0;
  while (true) {
    std::size_t end = line.find(',', start);
    if (end == std::string::npos) end = line.size();
    const std::string raw = line.substr(start, end - start);
    const std::size_t b = raw.find_first_not_of(" \t");
    Field f;
    f.column = static_cast<int>(start + (b == std::string::npos ? 0 : b)) + 1;
    if (b != std::string::npos) f.text = raw.substr(b, raw.find_last_not_of(" \t") - b + 1);
    out.push_back(f);
    if (end == line.size()) break;
    start = end + 1;
  }
  return out;
}

namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

[[noreturn]] void fail(const std::string& path, int line, int column, const std::string& what, const std::string& expected,
                       const std::string& found) {
  throw ConfigError(path + ":" + std::to_string(line) + ":" + std::to_string(column) + ": " + what + ": expected " + expected +
                    ", found " + found);
}

std::string joinLines(const std::vector<int>& lines) {
  std::string s;
  for (int l : lines) s += (s.empty() ? "" : ", ") + std::to_string(l);
  return s;
}

}  // namespace

TestData parseTestCsv(const std::string& text, const std::string& path) {
  TestData td;
  td.path = path;
  std::istringstream in(text);
  std::string line;
  int lineno = 0, header_line = 0;
  std::vector<int> col_of;  // field index -> 0 drop_id, 1 event, 2 time_s
  std::map<std::pair<std::string, std::string>, int> seen;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::size_t b = line.find_first_not_of(" \t");
    if (b == std::string::npos) continue;
    if (line[b] == '#') {
      if (lower(line).find("illustrative") != std::string::npos) td.illustrative = true;
      continue;
    }
    const std::vector<Field> fields = splitCsvLine(line);
    if (header_line == 0) {
      header_line = lineno;
      std::vector<bool> have(kColumns.size(), false);
      for (const Field& f : fields) {
        // `value` in place of `time_s`: a quantity of any sign (ppsim calibrate's scalar outputs).
        if (f.text == "value") td.value_column = true;
        const auto it = std::find(kColumns.begin(), kColumns.end(), f.text == "value" ? std::string("time_s") : f.text);
        if (it == kColumns.end())
          fail(path, lineno, f.column, "header", "the columns " + cfg::join(kColumns, ", ", false) + " (in any order)",
               "an unknown column " + cfg::inQuotes(f.text) + cfg::didYouMean(f.text, kColumns));
        const auto c = static_cast<std::size_t>(it - kColumns.begin());
        if (have[c]) fail(path, lineno, f.column, "header", "each column once", "a second column " + cfg::inQuotes(f.text));
        have[c] = true;
        col_of.push_back(static_cast<int>(c));
      }
      for (std::size_t c = 0; c < kColumns.size(); ++c)
        if (!have[c])
          fail(path, lineno, 1, "header", "the columns " + cfg::join(kColumns, ", ", false) + " (in any order)",
               "no column " + kColumns[c]);
      continue;
    }
    if (fields.size() != col_of.size())
      fail(path, lineno, 1, "row",
           std::to_string(col_of.size()) + " comma-separated fields (as the header on line " + std::to_string(header_line) + ")",
           std::to_string(fields.size()));
    TestValue v;
    v.line = lineno;
    for (std::size_t i = 0; i < fields.size(); ++i) {
      const Field& f = fields[i];
      switch (col_of[i]) {
        case 0:
          if (f.text.empty()) fail(path, lineno, f.column, "drop_id", "a drop name", "an empty field");
          v.drop_id = f.text;
          break;
        case 1:
          if (f.text.empty()) fail(path, lineno, f.column, "event", "an event name (a key time of the model)", "an empty field");
          v.event = f.text;
          break;
        default: {
          const char* column = td.value_column ? "value" : "time_s";
          const std::string expected = td.value_column ? "a finite number (SI units)" : "a number >= 0 [s]";
          if (f.text.empty()) fail(path, lineno, f.column, column, expected, "an empty field");
          char* end = nullptr;
          const double t = std::strtod(f.text.c_str(), &end);
          if (end != f.text.c_str() + f.text.size() || !std::isfinite(t))
            fail(path, lineno, f.column, column, expected, cfg::inQuotes(f.text));
          if (t < 0.0 && !td.value_column) fail(path, lineno, f.column, column, expected, cfg::num(t));
          v.time = t;
        }
      }
    }
    const auto [it, fresh] = seen.emplace(std::make_pair(v.drop_id, v.event), lineno);
    if (!fresh)
      fail(path, lineno, 1, v.drop_id + "," + v.event, "one row per (drop_id, event) pair",
           "a second row (the first is on line " + std::to_string(it->second) + ")");
    if (std::find(td.drops.begin(), td.drops.end(), v.drop_id) == td.drops.end()) td.drops.push_back(v.drop_id);
    td.values.push_back(std::move(v));
  }
  if (header_line == 0)
    fail(path, std::max(lineno, 1), 1, "header", "a header line drop_id,event,time_s", "none (only comments, or nothing)");
  if (td.values.empty()) fail(path, header_line, 1, "header", "at least one data row after it", "none");
  return td;
}

TestData readTestCsv(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": expected a readable test-data CSV file, found none");
  std::stringstream ss;
  ss << in.rdbuf();
  return parseTestCsv(ss.str(), path);
}

ScalarEnvelope computeScalarEnvelope(const std::vector<double>& values) {
  ScalarEnvelope e;
  const Moments m = computeMoments(values);
  for (double v : values)
    if (std::isfinite(v)) e.sorted.push_back(v);
  std::sort(e.sorted.begin(), e.sorted.end());
  e.n = m.n;
  e.mean = m.n > 0 ? m.mean : kNaN;
  e.std = m.n > 1 ? m.std : kNaN;
  e.lo_3sigma = e.mean - 3.0 * e.std;
  e.hi_3sigma = e.mean + 3.0 * e.std;
  e.q_lo = quantileSorted(e.sorted, kQuantileLevels.front());
  e.q_hi = quantileSorted(e.sorted, kQuantileLevels.back());
  e.min = m.n > 0 ? m.min : kNaN;
  e.max = m.n > 0 ? m.max : kNaN;
  return e;
}

double zScore(const ScalarEnvelope& e, double v) {
  if (!std::isfinite(e.std)) return kNaN;
  const double d = v - e.mean;
  if (e.std == 0.0) return d == 0.0 ? 0.0 : std::copysign(std::numeric_limits<double>::infinity(), d);
  return d / e.std;
}

double percentileRank(const std::vector<double>& sorted, double v) {
  if (sorted.empty()) return kNaN;
  const auto lo = std::lower_bound(sorted.begin(), sorted.end(), v), hi = std::upper_bound(sorted.begin(), sorted.end(), v);
  const double below = static_cast<double>(lo - sorted.begin()), equal = static_cast<double>(hi - lo);
  return 100.0 * (below + 0.5 * equal) / static_cast<double>(sorted.size());
}

bool inside(double v, double lo, double hi) { return lo <= v && v <= hi; }

std::string Comparison::verdict() const {
  return outside_quantiles == 0 ? "all inside" : std::to_string(outside_quantiles) + " outside";
}

Comparison compareStudy(const StudyView& study, const TestData& tests) {
  Comparison c;
  c.tests_path = tests.path;
  c.illustrative = tests.illustrative;
  // drop -> event -> time
  std::map<std::string, std::map<std::string, double>> by_drop;
  for (const TestValue& v : tests.values) by_drop[v.drop_id][v.event] = v.time;
  const auto addRows = [&](const StudyQuantity& q, const std::vector<std::pair<std::string, double>>& values) {
    if (values.empty()) return;
    ComparedQuantity cq{q.label(), q.unit, computeScalarEnvelope(q.values)};
    const ScalarEnvelope& e = cq.envelope;
    for (const auto& [drop, v] : values) {
      ComparisonRow r;
      r.quantity = c.quantities.size();
      r.drop_id = drop;
      r.test_value = v;
      r.z = zScore(e, v);
      r.percentile = percentileRank(e.sorted, v);
      r.inside_3sigma = inside(v, e.lo_3sigma, e.hi_3sigma);
      r.inside_quantiles = inside(v, e.q_lo, e.q_hi);
      r.inside_minmax = inside(v, e.min, e.max);
      c.outside_3sigma += !r.inside_3sigma;
      c.outside_quantiles += !r.inside_quantiles;
      c.outside_minmax += !r.inside_minmax;
      c.rows.push_back(std::move(r));
    }
    c.quantities.push_back(std::move(cq));
  };
  for (const StudyQuantity& q : study.quantities) {
    if (q.kind != QuantityKind::KeyTime) continue;
    std::vector<std::pair<std::string, double>> values;
    for (const std::string& d : tests.drops)
      if (const auto it = by_drop[d].find(q.name); it != by_drop[d].end()) values.emplace_back(d, it->second);
    addRows(q, values);
  }
  // Test events the study does not know: one warning per event, with its lines.
  std::vector<std::string> unknown;
  std::map<std::string, std::vector<int>> unknown_lines;
  for (const TestValue& v : tests.values)
    if (!study.find(QuantityKind::KeyTime, v.event)) {
      if (unknown_lines[v.event].empty()) unknown.push_back(v.event);
      unknown_lines[v.event].push_back(v.line);
    }
  for (const std::string& e : unknown)
    c.warnings.push_back(tests.path + " (line" + (unknown_lines[e].size() > 1 ? "s " : " ") + joinLines(unknown_lines[e]) +
                         "): event " + cfg::inQuotes(e) + " is not a key time of the study: skipped");
  for (const Phase& p : study.phases) {
    const StudyQuantity* q = study.find(QuantityKind::Phase, p.name);
    if (!q) continue;
    std::vector<std::pair<std::string, double>> values;
    std::vector<std::string> lacking;
    for (const std::string& d : tests.drops) {
      const auto& times = by_drop[d];
      std::vector<std::string> missing;
      for (const std::vector<std::string>* events : {&p.start, &p.end})
        for (const std::string& e : *events)
          if (!times.count(e) && std::find(missing.begin(), missing.end(), e) == missing.end()) missing.push_back(e);
      std::vector<std::string> names;
      std::vector<double> t;
      for (const auto& [e, te] : times) names.push_back(e), t.push_back(te);
      const double dur = phaseDuration(p, names, t.data());  // core/phases.hpp: the study's own rule
      if (std::isfinite(dur))
        values.emplace_back(d, dur);
      else
        lacking.push_back(d + " (no " + cfg::join(missing, ", ", false) + ")");
    }
    addRows(*q, values);
    if (!lacking.empty()) c.notes.push_back("phase " + p.name + ": not compared for " + cfg::join(lacking, ", ", false));
  }
  if (c.rows.empty())
    throw ConfigError(tests.path + ": expected test values of key times the study " + study.info.path +
                      " has, found none (every event of the file is unknown to the study)");
  return c;
}

void writeComparison(const std::string& study_path, const Comparison& c, const std::string& created_utc) {
  const std::string partial = study_path + ".partial";
  namespace fs = std::filesystem;
  struct RemoveOnFailure {
    const std::string& p;
    bool done = false;
    ~RemoveOnFailure() {
      if (!done) std::remove(p.c_str());
    }
  } guard{partial};
  fs::copy_file(study_path, partial, fs::copy_options::overwrite_existing);
  {
    h5::Handle f(H5Fopen(partial.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
    if (f.id() < 0) h5::fail("open " + partial);
    using namespace layout;
    if (h5::exists(f.id(), kComparison)) h5::removeLink(f.id(), kComparison);
    h5::Handle g = h5::makeGroup(f.id(), kComparison);
    h5::writeStringAttribute(g.id(), kComparisonTestsPath, c.tests_path);
    h5::writeStringAttribute(g.id(), kComparisonCreated, created_utc);
    h5::writeStringAttribute(g.id(), kComparisonIllustrative, c.illustrative ? kTrue : kFalse);
    h5::writeStringAttribute(g.id(), kComparisonVerdict, c.verdict());
    h5::writeStringAttribute(g.id(), kComparisonEnvelope, "quantile 0.135-99.865 %");
    h5::writeStringAttribute(g.id(), kComparisonZ, "(test_value - mean) / std, over the ok runs (std with n - 1)");
    h5::writeStringAttribute(g.id(), kComparisonPercentile, "100 (#runs below + 0.5 #runs equal) / n");
    h5::writeStringAttribute(g.id(), kComparisonQuantileMethod,
                             "linear interpolation between order statistics (Hyndman-Fan type 7)");
    std::string warnings;
    for (const std::string& w : c.warnings) warnings += (warnings.empty() ? "" : "\n") + w;
    h5::writeStringAttribute(g.id(), kComparisonWarnings, warnings);
    const hsize_t R = c.rows.size();
    std::vector<std::string> quantity, drop;
    std::vector<double> n, tv, mean, sd, z, pct, lo3, hi3, qlo, qhi, mn, mx;
    std::vector<std::uint8_t> in3, inq, inm;
    for (const ComparisonRow& r : c.rows) {
      const ComparedQuantity& q = c.quantities[r.quantity];
      const ScalarEnvelope& e = q.envelope;
      quantity.push_back(q.label);
      drop.push_back(r.drop_id);
      n.push_back(static_cast<double>(e.n));
      tv.push_back(r.test_value);
      mean.push_back(e.mean);
      sd.push_back(e.std);
      z.push_back(r.z);
      pct.push_back(r.percentile);
      lo3.push_back(e.lo_3sigma);
      hi3.push_back(e.hi_3sigma);
      qlo.push_back(e.q_lo);
      qhi.push_back(e.q_hi);
      mn.push_back(e.min);
      mx.push_back(e.max);
      in3.push_back(r.inside_3sigma);
      inq.push_back(r.inside_quantiles);
      inm.push_back(r.inside_minmax);
    }
    h5::writeStrings(g.id(), kComparisonQuantity, quantity);
    h5::writeStrings(g.id(), kComparisonDropId, drop);
    h5::writeDoubles(g.id(), kComparisonN, {R}, n.data(), "1");
    for (const auto& [name, data] : {std::pair<const char*, const std::vector<double>*>{kComparisonTestValue, &tv},
                                     {kComparisonMean, &mean},
                                     {kComparisonStd, &sd},
                                     {kComparisonLo3Sigma, &lo3},
                                     {kComparisonHi3Sigma, &hi3},
                                     {kComparisonQuantileLo, &qlo},
                                     {kComparisonQuantileHi, &qhi},
                                     {kComparisonMin, &mn},
                                     {kComparisonMax, &mx}})
      h5::writeDoubles(g.id(), name, {R}, data->data(), "s");
    h5::writeDoubles(g.id(), kComparisonZ, {R}, z.data(), "1");
    h5::writeDoubles(g.id(), kComparisonPercentile, {R}, pct.data(), "%");
    for (const auto& [name, data] : {std::pair<const char*, const std::vector<std::uint8_t>*>{kComparisonInside3Sigma, &in3},
                                     {kComparisonInsideQuantiles, &inq},
                                     {kComparisonInsideMinMax, &inm}}) {
      h5::createTable(g.id(), name, h5::Type::U8, R, 0, "1");
      h5::writeRows(g.id(), name, h5::Type::U8, 0, R, data->data());
    }
    if (H5Fflush(f.id(), H5F_SCOPE_GLOBAL) < 0) h5::fail("flush " + partial);
  }
  if (std::rename(partial.c_str(), study_path.c_str()) != 0)
    throw std::runtime_error("cannot rename " + partial + " to " + study_path);
  guard.done = true;
}

}  // namespace ppsim::analysis
