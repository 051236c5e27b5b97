// `ppsim compare`: a study's envelopes of each key time and phase duration against drop-test values
// (docs/compare_check.md). The test file is data/hcads/README.md's CSV; the result goes to the study
// file's /comparison (layout: docs/output.md, docs/compare_check.md).
#pragma once
#include <cstddef>
#include <string>
#include <vector>

#include "analysis/study_view.hpp"

namespace ppsim::analysis {

// --- The drop-test CSV ---

// One comma-separated field of a line, trimmed of blanks; column: 1-based position of its first character.
struct CsvField {
  std::string text;
  int column = 1;
};
// The fields of one CSV line (no quoting), as every ppsim CSV reader splits them.
std::vector<CsvField> splitCsvLine(const std::string& line);

struct TestValue {
  std::string drop_id, event;
  double time = 0.0;  // s
  int line = 0;       // in the file, for messages
};

struct TestData {
  std::string path;
  std::vector<TestValue> values;   // file order
  std::vector<std::string> drops;  // drop ids in order of first appearance
  bool illustrative = false;       // a comment line contains "ILLUSTRATIVE" (any case)
  bool value_column = false;       // the header names `value` (any finite number) instead of `time_s`
};

// Lines starting with '#' (after blanks) are comments, blank lines are skipped; then one header line naming
// the columns drop_id, event, time_s (in any order, each once; `value` may stand for time_s: then a row's
// number may be negative, e.g. a scalar output of ppsim calibrate), then one row per (drop, event). Fields
// are split at commas and trimmed; there is no quoting. Bad input throws ppsim::ConfigError
// "<path>:<line>: <what>: expected <X>, found <Y>": an unknown or missing column, a row with another
// number of fields, an empty drop_id or event, a time that is not a finite number, a (drop, event) pair
// given twice, no data rows.
TestData parseTestCsv(const std::string& text, const std::string& path);
TestData readTestCsv(const std::string& path);

// --- Statistics of one quantity against one value ---

// The three envelopes of a sample (over its finite values), with the statistics.hpp definitions that
// /statistics uses (std with n − 1, type-7 quantiles at kQuantileLevels[0] and [4]).
struct ScalarEnvelope {
  std::size_t n = 0;
  double mean = 0.0, std = 0.0;
  double lo_3sigma = 0.0, hi_3sigma = 0.0;  // mean ∓ 3σ
  double q_lo = 0.0, q_hi = 0.0;            // 0.135 % and 99.865 % quantiles
  double min = 0.0, max = 0.0;
  std::vector<double> sorted;  // the finite values, ascending
};
ScalarEnvelope computeScalarEnvelope(const std::vector<double>& values);

// z = (v − mean)/σ; σ = 0: 0 when v = mean, ±∞ otherwise; NaN when σ is unknown (n < 2).
double zScore(const ScalarEnvelope& e, double v);
// Percentile rank of v among the sample: 100·(#below + ½·#equal)/n [%] (the mid-rank: the median of a
// sample has 50 %, a value below every run 0 %, above every run 100 %); NaN when n = 0.
double percentileRank(const std::vector<double>& sorted, double v);
// Closed intervals: lo ≤ v ≤ hi. False when a bound is NaN (an envelope the study cannot give).
bool inside(double v, double lo, double hi);

// --- A whole comparison ---

struct ComparedQuantity {
  std::string label;  // an event name, or "phase:<name>" (/comparison/quantity)
  std::string unit;
  ScalarEnvelope envelope;
};

struct ComparisonRow {
  std::size_t quantity = 0;  // index into Comparison::quantities
  std::string drop_id;
  double test_value = 0.0;
  double z = 0.0, percentile = 0.0;
  bool inside_3sigma = false, inside_quantiles = false, inside_minmax = false;
};

struct Comparison {
  std::string tests_path;
  bool illustrative = false;
  std::vector<ComparedQuantity> quantities;  // those with at least one row, in study order
  std::vector<ComparisonRow> rows;           // grouped by quantity, drops in file order
  std::vector<std::string> warnings;         // test events the study does not have (not errors)
  std::vector<std::string> notes;            // phases a drop lacks an event of
  std::size_t outside_3sigma = 0, outside_quantiles = 0, outside_minmax = 0;
  // "all inside" or "<k> outside", over the quantile envelope (the one --strict gates).
  std::string verdict() const;
};

// One row per (test drop, quantity) pair that both have: each test event that is a key time of the study,
// and each phase of the study whose events the drop has every one of (the drop's duration from its own
// event times, with the study's /phases definitions). ConfigError when no pair is left.
Comparison compareStudy(const StudyView& study, const TestData& tests);

// Writes `c` to `study_path`:/comparison, replacing a previous one (layout in docs/compare_check.md).
// Kill-safe: the study is copied to <study_path>.partial, the copy is written and closed, and renamed over
// the study; a crash at any moment leaves the old file or the new one, never a mixture.
void writeComparison(const std::string& study_path, const Comparison& c, const std::string& created_utc);

}  // namespace ppsim::analysis
