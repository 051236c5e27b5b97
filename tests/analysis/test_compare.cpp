// `ppsim compare`: the envelope statistics against hand-computed values (z, percentile rank, the quantile and
// 3σ edges), the drop-test CSV and its errors, phase durations of a drop, /comparison in the study file, and
// the command: exit codes, --strict, warnings, illustrative data, a study that is not complete, and a study
// file that stays whole when the command is killed at any moment.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include "analysis/compare.hpp"
#include "analysis/statistics.hpp"
#include "core/errors.hpp"
#include "montecarlo/io/h5.hpp"
#include "tests/support/cli_run.hpp"
#include "tests/support/study_compare.hpp"
#include "tests/support/synthetic_study.hpp"

extern char** environ;

using namespace ppsim;
using namespace ppsim::analysis;
using ppsim::test::CliResult;
using ppsim::test::OpenFile;
using ppsim::test::runPpsim;
using ppsim::test::tempPath;
using ::testing::HasSubstr;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
const std::string kSrc = PPSIM_SOURCE_DIR;

StudyQuantity keyTime(const std::string& name, std::vector<double> v) {
  StudyQuantity q;
  q.kind = QuantityKind::KeyTime;
  q.name = name;
  q.unit = "s";
  q.values = std::move(v);
  return q;
}

TestData tests(const std::vector<std::tuple<std::string, std::string, double>>& rows) {
  TestData td;
  td.path = "tests.csv";
  int line = 2;
  for (const auto& [d, e, t] : rows) {
    td.values.push_back({d, e, t, line++});
    if (std::find(td.drops.begin(), td.drops.end(), d) == td.drops.end()) td.drops.push_back(d);
  }
  return td;
}

// 0, 1, …, 200: mean 100, s² = Σ(i − 100)²/200 = 2·(100·101·201/6)/200 = 3383.5; type-7 quantiles
// q(p) = 200 p: q(0.00135) = 0.27, q(0.99865) = 199.73.
std::vector<double> ramp201() {
  std::vector<double> v;
  for (int i = 0; i <= 200; ++i) v.push_back(i);
  return v;
}

}  // namespace

// --- The statistics of one value against a sample ---

TEST(CompareStats, ZScoreAndPercentileRankEqualHandComputedValues) {
  const ScalarEnvelope e = computeScalarEnvelope({1, 2, 3, 4, 5});
  // mean 3, s² = (4 + 1 + 0 + 1 + 4)/4 = 2.5.
  EXPECT_EQ(e.n, 5u);
  EXPECT_DOUBLE_EQ(e.mean, 3.0);
  EXPECT_DOUBLE_EQ(e.std, std::sqrt(2.5));
  EXPECT_DOUBLE_EQ(zScore(e, 4.5), 1.5 / std::sqrt(2.5));  // 0.9486833
  EXPECT_DOUBLE_EQ(zScore(e, 3.0), 0.0);
  EXPECT_DOUBLE_EQ(zScore(e, 0.0), -3.0 / std::sqrt(2.5));
  // 100·(#below + ½·#equal)/n.
  EXPECT_DOUBLE_EQ(percentileRank(e.sorted, 3.0), 50.0);                  // (2 + 0.5)/5
  EXPECT_DOUBLE_EQ(percentileRank(e.sorted, 4.5), 80.0);                  // 4/5
  EXPECT_DOUBLE_EQ(percentileRank(e.sorted, 5.0), 90.0);                  // (4 + 0.5)/5
  EXPECT_DOUBLE_EQ(percentileRank(e.sorted, 0.5), 0.0);                   // below every run
  EXPECT_DOUBLE_EQ(percentileRank(e.sorted, 6.0), 100.0);                 // above every run
  const ScalarEnvelope ties = computeScalarEnvelope({2, 1, 3, 2, kNaN});  // NaN (not reached) left out
  EXPECT_EQ(ties.n, 4u);
  EXPECT_DOUBLE_EQ(percentileRank(ties.sorted, 2.0), 50.0);  // (1 + 0.5·2)/4
  EXPECT_DOUBLE_EQ(percentileRank(ties.sorted, 1.0), 12.5);  // (0 + 0.5)/4
  EXPECT_TRUE(std::isnan(percentileRank({}, 1.0)));
}

TEST(CompareStats, TheEnvelopesOfARampAreItsHandComputedQuantilesAndMoments) {
  const ScalarEnvelope e = computeScalarEnvelope(ramp201());
  const double s = std::sqrt(3383.5);
  EXPECT_DOUBLE_EQ(e.mean, 100.0);
  EXPECT_DOUBLE_EQ(e.std, s);
  EXPECT_DOUBLE_EQ(e.lo_3sigma, 100.0 - 3.0 * s);
  EXPECT_DOUBLE_EQ(e.hi_3sigma, 100.0 + 3.0 * s);
  EXPECT_NEAR(e.q_lo, 0.27, 1e-12);
  EXPECT_NEAR(e.q_hi, 199.73, 1e-12);
  EXPECT_EQ(e.min, 0.0);
  EXPECT_EQ(e.max, 200.0);
}

TEST(CompareStats, AValueOnAnEnvelopeEdgeIsInsideAndTheNextDoubleOutside) {
  StudyView sv;
  sv.info.path = "study.h5";
  sv.quantities.push_back(keyTime("t", ramp201()));
  const ScalarEnvelope e = computeScalarEnvelope(sv.quantities[0].values);
  const auto below = [](double x) { return std::nextafter(x, -kInf); };
  const auto above = [](double x) { return std::nextafter(x, kInf); };
  const TestData td = tests({{"q_lo", "t", e.q_lo},
                             {"q_lo-", "t", below(e.q_lo)},
                             {"q_hi", "t", e.q_hi},
                             {"q_hi+", "t", above(e.q_hi)},
                             {"lo3", "t", e.lo_3sigma},
                             {"hi3", "t", e.hi_3sigma},
                             {"hi3+", "t", above(e.hi_3sigma)},
                             {"min", "t", 0.0},
                             {"max", "t", 200.0},
                             {"max+", "t", above(200.0)}});
  const Comparison c = compareStudy(sv, td);
  ASSERT_EQ(c.rows.size(), 10u);
  struct Want {
    bool in3, inq, inm;
  };
  // The ramp's 3σ band [−74.5, 274.5] holds the whole ramp, so beyond max is still inside 3σ.
  const std::vector<Want> want{{true, true, true},   {true, false, true},  {true, true, true},    {true, false, true},
                               {true, false, false}, {true, false, false}, {false, false, false}, {true, false, true},
                               {true, false, true},  {true, false, false}};
  for (std::size_t i = 0; i < want.size(); ++i) {
    SCOPED_TRACE(c.rows[i].drop_id);
    EXPECT_EQ(c.rows[i].inside_3sigma, want[i].in3);
    EXPECT_EQ(c.rows[i].inside_quantiles, want[i].inq);
    EXPECT_EQ(c.rows[i].inside_minmax, want[i].inm);
  }
  EXPECT_EQ(c.outside_quantiles, 8u);
  EXPECT_EQ(c.outside_3sigma, 1u);
  EXPECT_EQ(c.outside_minmax, 4u);
  EXPECT_EQ(c.verdict(), "8 outside");
  // The z of an edge: ±3 (to round-off).
  EXPECT_NEAR(c.rows[4].z, -3.0, 1e-12);
  EXPECT_NEAR(c.rows[5].z, 3.0, 1e-12);
}

TEST(CompareStats, ZeroSpreadAndTooFewRunsGiveDefinedAnswers) {
  const ScalarEnvelope flat = computeScalarEnvelope({2.0, 2.0, 2.0});
  EXPECT_EQ(flat.std, 0.0);
  EXPECT_EQ(zScore(flat, 2.0), 0.0);
  EXPECT_EQ(zScore(flat, 2.5), kInf);
  EXPECT_EQ(zScore(flat, 1.5), -kInf);
  EXPECT_TRUE(inside(2.0, flat.q_lo, flat.q_hi));
  const ScalarEnvelope one = computeScalarEnvelope({2.0});
  EXPECT_TRUE(std::isnan(one.std));
  EXPECT_TRUE(std::isnan(zScore(one, 2.0)));
  EXPECT_FALSE(inside(2.0, one.lo_3sigma, one.hi_3sigma));  // no σ: no 3σ envelope
  EXPECT_TRUE(inside(2.0, one.q_lo, one.q_hi));
  const ScalarEnvelope none = computeScalarEnvelope({kNaN, kNaN});
  EXPECT_EQ(none.n, 0u);
  EXPECT_FALSE(inside(2.0, none.q_lo, none.q_hi));
  EXPECT_FALSE(inside(2.0, none.min, none.max));
}

TEST(CompareStats, TheEnvelopesEqualTheStudysStatistics) {
  // The same numbers as /statistics (analysis::writeStudyStatistics on the same file), bit for bit.
  std::mt19937_64 rng(11);
  std::normal_distribution<double> normal(1.5, 0.1);
  test::SyntheticStudy s;
  std::vector<double> a(57), b(57);
  for (double& x : a) x = normal(rng);
  for (double& x : b) x = normal(rng) + 1.0;
  b[3] = kNaN;  // a run that did not reach the event
  s.addEvent("a", a);
  s.addEvent("b", b);
  s.status.assign(57, 1);
  s.status[10] = 2;  // a failed run: left out of both
  const std::string path = tempPath("s.h5");
  test::writeSyntheticStudy(path, s);
  const StudyView sv = readStudyView(path);
  OpenFile f(path);
  for (const std::string name : {"a", "b"}) {
    SCOPED_TRACE(name);
    const ScalarEnvelope e = computeScalarEnvelope(sv.find(QuantityKind::KeyTime, name)->values);
    const std::string g = "statistics/keytimes/" + name + "/";
    EXPECT_EQ(static_cast<double>(e.n), h5::readDoubles(f.id(), g + "n")[0]);
    EXPECT_EQ(e.mean, h5::readDoubles(f.id(), g + "mean")[0]);
    EXPECT_EQ(e.std, h5::readDoubles(f.id(), g + "std")[0]);
    EXPECT_EQ(e.min, h5::readDoubles(f.id(), g + "min")[0]);
    EXPECT_EQ(e.max, h5::readDoubles(f.id(), g + "max")[0]);
    const std::vector<double> q = h5::readDoubles(f.id(), g + "quantiles");
    EXPECT_EQ(e.q_lo, q.front());
    EXPECT_EQ(e.q_hi, q.back());
  }
  EXPECT_EQ(sv.find(QuantityKind::KeyTime, "b")->values.size(), 55u);
}

// --- Phases of a drop ---

TEST(ComparePhases, ADropsDurationUsesTheFirstOrLastFiringOfItsEvents) {
  // The cluster's lead–lag (start: the first of m1…m3 to fire, end: the last) and a deployment ending at the
  // first of them, of one drop, against a study whose durations are known.
  StudyView sv;
  sv.info.path = "study.h5";
  for (const char* e : {"open", "m1", "m2", "m3", "m4"}) sv.quantities.push_back(keyTime(e, {1.0, 2.0}));
  sv.phases.push_back({"lead_lag", {"m1", "m2", "m3"}, {"m1", "m2", "m3"}, false, true});
  sv.phases.push_back({"deploy", {"open"}, {"m1", "m2", "m3"}, false, false});
  sv.phases.push_back({"deploy4", {"open"}, {"m1", "m2", "m3", "m4"}, false, false});
  for (const Phase& p : sv.phases) {
    StudyQuantity q = keyTime(p.name, {0.1, 0.2, 0.3});
    q.kind = QuantityKind::Phase;
    sv.quantities.push_back(q);
  }
  const Comparison c = compareStudy(sv, tests({{"T1", "m1", 3.2}, {"T1", "m2", 3.0}, {"T1", "m3", 3.5}, {"T1", "open", 1.0}}));
  std::map<std::string, double> got;
  for (const ComparisonRow& r : c.rows) got[c.quantities[r.quantity].label] = r.test_value;
  EXPECT_DOUBLE_EQ(got.at("phase:lead_lag"), 3.5 - 3.0);  // last − first
  EXPECT_DOUBLE_EQ(got.at("phase:deploy"), 3.0 - 1.0);    // the first main to stretch
  EXPECT_EQ(got.count("phase:deploy4"), 0u);              // the drop has no m4
  ASSERT_EQ(c.notes.size(), 1u);
  EXPECT_EQ(c.notes[0], "phase deploy4: not compared for T1 (no m4)");
}

TEST(ComparePhases, AStudysPhasesAreComparedWithEachDropsDurations) {
  test::SyntheticStudy s;
  s.addEvent("open", {1.0, 1.1, 0.9, 1.0});
  s.addEvent("m1", {3.0, 3.2, 3.1, 3.0});
  s.addEvent("m2", {3.1, 3.0, 3.3, 3.2});
  s.phases.push_back({"deploy", "open", "first", "m1,m2", "first"});    // 2.0, 1.9, 2.2, 2.0
  s.phases.push_back({"lead_lag", "m1,m2", "first", "m1,m2", "last"});  // 0.1, 0.2, 0.2, 0.2
  const std::string path = tempPath("s.h5");
  test::writeSyntheticStudy(path, s);
  const StudyView sv = readStudyView(path);
  ASSERT_EQ(sv.phases.size(), 2u);
  EXPECT_EQ(sv.phases[0].end, (std::vector<std::string>{"m1", "m2"}));
  EXPECT_TRUE(sv.phases[1].end_last);
  const Comparison c = compareStudy(sv, tests({{"T1", "open", 1.0}, {"T1", "m1", 3.3}, {"T1", "m2", 3.1}, {"T2", "open", 1.0}}));
  std::map<std::string, double> got;
  for (const ComparisonRow& r : c.rows) got[c.quantities[r.quantity].label + "/" + r.drop_id] = r.test_value;
  EXPECT_DOUBLE_EQ(got.at("phase:deploy/T1"), 3.1 - 1.0);
  EXPECT_DOUBLE_EQ(got.at("phase:lead_lag/T1"), 3.3 - 3.1);
  EXPECT_EQ(got.count("phase:deploy/T2"), 0u);  // T2 has no m1, m2
  ASSERT_EQ(c.notes.size(), 2u);
  EXPECT_THAT(c.notes[0], HasSubstr("phase deploy: not compared for T2 (no m1, m2)"));
  // The phase's envelope is over the study's /phases/duration (derived from its key times).
  EXPECT_NEAR(c.quantities[c.rows.back().quantity].envelope.max, 0.2, 1e-12);
  EXPECT_NEAR(c.quantities[c.rows.back().quantity].envelope.min, 0.1, 1e-12);
}

TEST(ComparePhases, AStudyWithoutPhasesHasNone) {
  test::SyntheticStudy s;
  s.addEvent("open", {1.0, 1.1});
  const std::string path = tempPath("s.h5");
  test::writeSyntheticStudy(path, s);
  EXPECT_TRUE(readStudyView(path).phases.empty());
}

// --- The CSV ---

TEST(CompareCsv, TheShippedDropTestsParseAndSayTheyAreIllustrative) {
  const TestData td = readTestCsv(kSrc + "/data/hcads/drop_tests.csv");
  EXPECT_TRUE(td.illustrative);
  EXPECT_EQ(td.drops, (std::vector<std::string>{"T1", "T2", "T3"}));
  ASSERT_GE(td.values.size(), 21u);  // seven events or more of each drop
  EXPECT_EQ(td.values[0].drop_id, "T1");
  EXPECT_EQ(td.values[0].line, 7);  // after five comment lines and the header
  for (const TestValue& v : td.values) EXPECT_TRUE(v.time >= 0.0 && v.time < 100.0) << v.event;
}

TEST(CompareCsv, ColumnsInAnyOrderBlanksAndWindowsLineEnds) {
  const TestData td = parseTestCsv("time_s , event,drop_id\r\n\r\n 1.5e0, a , D1\r\n# a comment\r\n2,b,D1\r\n", "x.csv");
  ASSERT_EQ(td.values.size(), 2u);
  EXPECT_EQ(td.values[0].drop_id, "D1");
  EXPECT_EQ(td.values[0].event, "a");
  EXPECT_EQ(td.values[0].time, 1.5);
  EXPECT_EQ(td.values[1].line, 5);
  EXPECT_FALSE(td.illustrative);
  EXPECT_TRUE(parseTestCsv("# Illustrative values\ndrop_id,event,time_s\nD,a,1\n", "x.csv").illustrative);
}

struct BadCsv {
  std::string file;      // stem in tests/data/compare/bad/
  int column;            // of the message
  std::string what;      // the column or part it names
  std::string expected;  // the start of the "expected ..." part
  std::string found;     // the start of the "found ..." part
};
void PrintTo(const BadCsv& c, std::ostream* os) { *os << c.file; }

const std::vector<BadCsv>& badCsvs() {
  static const std::vector<BadCsv> cases{
      {"unknown_column", 15, "header", "the columns drop_id, event, time_s (in any order)",
       "an unknown column \"time_ms\" (did you mean 'time_s'?)"},
      {"missing_column", 1, "header", "the columns drop_id, event, time_s", "no column event"},
      {"duplicate_column", 22, "header", "each column once", "a second column \"event\""},
      {"not_a_number", 18, "time_s", "a number >= 0 [s]", "\"0.27s\""},
      {"negative_time", 18, "time_s", "a number >= 0 [s]", "-0.27"},
      {"duplicate_pair", 1, "T1,pilot_stretch", "one row per (drop_id, event) pair", "a second row (the first is on line 3)"},
      {"field_count", 1, "row", "3 comma-separated fields (as the header on line 2)", "2"},
      {"empty_event", 4, "event", "an event name", "an empty field"},
      {"no_rows", 1, "header", "at least one data row after it", "none"},
  };
  return cases;
}

class BadTestCsv : public ::testing::TestWithParam<BadCsv> {};

TEST_P(BadTestCsv, ThrowsAMessageNamingFileLineAndWhatWasExpected) {
  const BadCsv& c = GetParam();
  const std::string path = kSrc + "/tests/data/compare/bad/" + c.file + ".csv";
  // The defect is on the first line after the "# defect" comment that is not a comment.
  std::istringstream in(test::slurp(path));
  int line = 0, defect = 0;
  bool marked = false;
  for (std::string l; std::getline(in, l);) {
    ++line;
    if (l.rfind("# defect", 0) == 0)
      marked = true;
    else if (marked && defect == 0 && !l.empty() && l[0] != '#')
      defect = line;
  }
  ASSERT_GT(defect, 0) << "no # defect line in " << path;
  const std::string head =
      path + ":" + std::to_string(defect) + ":" + std::to_string(c.column) + ": " + c.what + ": expected " + c.expected;
  EXPECT_THAT([&] { (void)readTestCsv(path); },
              ThrowsMessage<ConfigError>(AllOf(HasSubstr(head), HasSubstr(", found " + c.found))));
}

INSTANTIATE_TEST_SUITE_P(Files, BadTestCsv, ::testing::ValuesIn(badCsvs()),
                         [](const ::testing::TestParamInfo<BadCsv>& p) { return p.param.file; });

TEST(BadTestCsvs, EveryFileHasACase) {
  std::set<std::string> files, cases;
  for (const auto& e : std::filesystem::directory_iterator(kSrc + "/tests/data/compare/bad"))
    if (e.path().extension() == ".csv") files.insert(e.path().stem().string());
  for (const auto& c : badCsvs()) EXPECT_TRUE(cases.insert(c.file).second) << "two cases for " << c.file;
  EXPECT_EQ(files, cases);
}

TEST(CompareCsv, AnEmptyOrMissingFileIsBadInput) {
  EXPECT_THAT([] { (void)parseTestCsv("# only a comment\n", "e.csv"); },
              ThrowsMessage<ConfigError>(HasSubstr("e.csv:1:1: header: expected a header line drop_id,event,time_s")));
  EXPECT_THAT([] { (void)readTestCsv("/nonexistent/t.csv"); },
              ThrowsMessage<ConfigError>(HasSubstr("/nonexistent/t.csv: expected a readable")));
}

// --- The command ---

namespace {

// Three events over 201 runs: a = the ramp 0 … 200 (its envelopes are hand-computed above), b = 10 + ramp/100,
// c never reached; one failed run left out.
std::string rampStudy(const std::string& name, std::size_t filler = 0) {
  test::SyntheticStudy s;
  std::vector<double> a = ramp201(), b, c(202, kNaN);
  a.push_back(-1000.0);  // the failed run's value, which must not count
  for (double x : a) b.push_back(10.0 + x / 100.0);
  s.addEvent("a", a);
  s.addEvent("b", b);
  s.addEvent("c", c);
  s.status.assign(202, 1);
  s.status[201] = 2;
  s.filler_doubles = filler;
  const std::string path = tempPath(name);
  test::writeSyntheticStudy(path, s);
  return path;
}

// Equal element by element, NaN equal to NaN.
bool sameDoubles(const std::vector<double>& a, const std::vector<double>& b) {
  return std::equal(a.begin(), a.end(), b.begin(), b.end(),
                    [](double x, double y) { return x == y || (std::isnan(x) && std::isnan(y)); });
}

std::string csv(const std::string& name, const std::string& rows, const std::string& comment = "# test values\n") {
  const std::string path = tempPath(name);
  test::writeText(path, comment + "drop_id,event,time_s\n" + rows);
  return path;
}

}  // namespace

TEST(CompareCli, PrintsTheTableAndStoresTheComparisonInTheStudy) {
  const std::string study = rampStudy("s.h5");
  const std::string t = csv("t.csv", "D1,a,50\nD1,b,10.5\nD2,a,199.9\nD2,b,12.5\n");
  const CliResult r = runPpsim("compare " + study + " " + t);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("a [s]: n = 201 (of 201 ok runs), mean 100.0000, σ 58.1679"));
  EXPECT_THAT(
      r.out,
      HasSubstr(
          "    D2               199.9000     +1.72       99.5 %   in    OUT       in       <== OUTSIDE the quantile envelope\n"));
  EXPECT_THAT(r.out, HasSubstr("verdict: 2 outside (2 of 4 test values outside the quantile envelope"));
  OpenFile f(study);
  ASSERT_GE(f.id(), 0);
  EXPECT_EQ(h5::readStrings(f.id(), "comparison/quantity"), (std::vector<std::string>{"a", "a", "b", "b"}));
  EXPECT_EQ(h5::readStrings(f.id(), "comparison/drop_id"), (std::vector<std::string>{"D1", "D2", "D1", "D2"}));
  EXPECT_EQ(h5::readDoubles(f.id(), "comparison/test_value"), (std::vector<double>{50, 199.9, 10.5, 12.5}));
  const std::vector<double> pct = h5::readDoubles(f.id(), "comparison/percentile");
  EXPECT_DOUBLE_EQ(pct[0], 100.0 * (50 + 0.5) / 201);  // 50 below, 1 equal
  EXPECT_DOUBLE_EQ(pct[1], 100.0 * 200 / 201);         // 200 below
  EXPECT_DOUBLE_EQ(pct[3], 100.0);                     // above every run
  const std::vector<double> z = h5::readDoubles(f.id(), "comparison/z");
  EXPECT_DOUBLE_EQ(z[0], -50.0 / std::sqrt(3383.5));
  EXPECT_NEAR(h5::readDoubles(f.id(), "comparison/q_lo")[0], 0.27, 1e-12);
  EXPECT_NEAR(h5::readDoubles(f.id(), "comparison/q_hi")[2], 10.0 + 1.9973, 1e-12);
  EXPECT_EQ(h5::readU8(f.id(), "comparison/inside_quantiles"), (std::vector<std::uint8_t>{1, 0, 1, 0}));
  EXPECT_EQ(h5::readU8(f.id(), "comparison/inside_3sigma"), (std::vector<std::uint8_t>{1, 1, 1, 1}));
  EXPECT_EQ(h5::readU8(f.id(), "comparison/inside_minmax"), (std::vector<std::uint8_t>{1, 1, 1, 0}));
  h5::Handle g = h5::openGroup(f.id(), "comparison");
  EXPECT_EQ(h5::readStringAttribute(g.id(), "verdict"), "2 outside");
  EXPECT_EQ(h5::readStringAttribute(g.id(), "envelope"), "quantile 0.135-99.865 %");
  EXPECT_EQ(h5::readStringAttribute(g.id(), "illustrative"), "false");
  EXPECT_EQ(h5::readStringAttribute(g.id(), "tests_path"), t);
  EXPECT_EQ(h5::readStringAttribute(h5::openDataset(f.id(), "comparison/percentile").id(), "units"), "%");
  EXPECT_EQ(h5::readStringAttribute(h5::openDataset(f.id(), "comparison/z").id(), "units"), "1");
  EXPECT_EQ(h5::readStringAttribute(h5::openDataset(f.id(), "comparison/mean").id(), "units"), "s");
  // The study itself is unchanged.
  EXPECT_EQ(h5::readDoubles(f.id(), "keytimes/time").size(), 202u * 3u);
  EXPECT_FALSE(std::filesystem::exists(study + ".partial"));
}

TEST(CompareCli, StrictExitsOneOnlyWhenAValueIsOutsideTheQuantileEnvelope) {
  const std::string study = rampStudy("s.h5");
  // Outside ±3σ? No: 199.9 is inside 3σ and min–max but outside the quantiles, which --strict gates.
  EXPECT_EQ(runPpsim("compare " + study + " " + csv("out.csv", "D1,a,199.9\n") + " --strict").code, 1);
  EXPECT_EQ(runPpsim("compare " + study + " " + csv("out2.csv", "D1,a,199.9\n")).code, 0);
  const CliResult in = runPpsim("compare " + study + " " + csv("in.csv", "D1,a,199.7\nD1,b,10.003\n") + " --strict");
  EXPECT_EQ(in.code, 0) << in.out;
  EXPECT_THAT(in.out, HasSubstr("verdict: all inside"));
}

TEST(CompareCli, AnEventTheStudyLacksIsAWarningAndARepeatedCompareReplacesTheLastOne) {
  const std::string study = rampStudy("s.h5");
  const std::string t = csv("t.csv", "D1,a,50\nD1,zz,1\nD2,zz,2\n");
  CliResult r = runPpsim("compare " + study + " " + t);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("warning: " + t + " (lines 4, 5): event \"zz\" is not a key time of the study: skipped"));
  // An event no ok run reached: its row is outside every envelope.
  r = runPpsim("compare " + study + " " + csv("t2.csv", "D9,c,1\n"));
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("c [s]: n = 0 (of 201 ok runs)"));
  OpenFile f(study);
  EXPECT_EQ(h5::readStrings(f.id(), "comparison/drop_id"), (std::vector<std::string>{"D9"}));
  EXPECT_EQ(h5::readU8(f.id(), "comparison/inside_minmax"), (std::vector<std::uint8_t>{0}));
  // Nothing of the CSV is in the study: bad input.
  r = runPpsim("compare " + study + " " + csv("t3.csv", "D1,zz,1\n"));
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("found none (every event of the file is unknown to the study)"));
}

TEST(CompareCli, IllustrativeTestDataAreSaidToBeIllustrative) {
  const std::string study = rampStudy("s.h5");
  const CliResult r = runPpsim("compare " + study + " " + csv("t.csv", "D1,a,50\n", "# ILLUSTRATIVE DATA - NOT MEASUREMENTS\n"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("## ILLUSTRATIVE TEST DATA, NOT MEASUREMENTS"));
  EXPECT_THAT(r.out, HasSubstr("[ILLUSTRATIVE test data, not measurements]"));
  OpenFile f(study);
  EXPECT_EQ(h5::readStringAttribute(h5::openGroup(f.id(), "comparison").id(), "illustrative"), "true");
}

TEST(CompareCli, TheShippedHcadsTestDataAgainstAStudyOfItsEvents) {
  // The shipped file's seven events, dispersed ±10 % about the shipped nominal values (T2 / 1.03).
  const TestData td = readTestCsv(kSrc + "/data/hcads/drop_tests.csv");
  test::SyntheticStudy s;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.9, 1.1);
  for (const TestValue& v : td.values) {
    if (v.drop_id != "T2") continue;
    std::vector<double> t(300);
    for (double& x : t) x = v.time / 1.03 * u(rng);
    s.addEvent(v.event, t);
  }
  const std::string study = tempPath("s.h5");
  test::writeSyntheticStudy(study, s);
  const CliResult r = runPpsim("compare " + study + " " + kSrc + "/data/hcads/drop_tests.csv");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("ILLUSTRATIVE TEST DATA"));
  EXPECT_THAT(r.out, HasSubstr("pilot_stretch [s]: n = 300"));
  OpenFile f(study);
  EXPECT_EQ(h5::readStrings(f.id(), "comparison/quantity").size(), td.values.size());
}

TEST(CompareCli, BadInputExitsTwoAndLeavesTheStudyAlone) {
  const std::string study = rampStudy("s.h5");
  const std::string before = test::slurp(study);
  const std::string bad = kSrc + "/tests/data/compare/bad/not_a_number.csv";
  CliResult r = runPpsim("compare " + study + " " + bad);
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr(bad + ":5:18: time_s: expected a number >= 0 [s], found \"0.27s\""));
  EXPECT_EQ(test::slurp(study), before);
  EXPECT_FALSE(std::filesystem::exists(study + ".partial"));
  r = runPpsim("compare " + tempPath("none.h5") + " " + bad);
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("expected a study file (made by ppsim mc), found no such file"));
  r = runPpsim("compare " + bad + " " + bad);
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("found a file HDF5 cannot open"));
  EXPECT_EQ(runPpsim("compare " + study).code, 2);  // a missing argument
}

TEST(CompareCli, AStudyWithoutStatisticsExitsTwoAndSaysToResumeIt) {
  test::SyntheticStudy s;
  s.addEvent("a", {1.0, 2.0, 3.0});
  s.statistics = false;
  const std::string study = tempPath("s.h5");
  test::writeSyntheticStudy(study, s);
  const CliResult r = runPpsim("compare " + study + " " + csv("t.csv", "D1,a,2\n"));
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("expected a complete study, found one without /statistics"));
  EXPECT_THAT(r.err, HasSubstr("--resume"));
}

TEST(CompareCli, AKilledCompareLeavesTheOldStudyOrTheNewOneNeverAMixture) {
  // A 40 MB study, so that the copy and the write take a while; kill -9 at moments spread over the command.
  const std::string study = rampStudy("s.h5", 5'000'000);
  const std::vector<std::string> t{csv("t1.csv", "D1,a,50\n"), csv("t2.csv", "D1,a,60\nD2,b,11\n")};
  const std::vector<std::vector<std::string>> drops_of{{"D1"}, {"D1", "D2"}};
  const auto start = std::chrono::steady_clock::now();
  ASSERT_EQ(runPpsim("compare " + study + " -q " + t[0]).code, 0);
  const double whole =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();  // only to spread the kills
  std::vector<double> keytimes;
  {
    OpenFile f(study);
    keytimes = h5::readDoubles(f.id(), "keytimes/time");
  }
  const int attempts = 12;
  int unchanged = 0, replaced = 0;
  std::size_t now = 0;  // the CSV whose comparison the file holds
  for (int attempt = 0; attempt < attempts; ++attempt) {
    const std::size_t next = 1 - now;
    std::vector<std::string> args{test::ppsimPath(), "compare", "-q", study, t[next]};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    pid_t pid = -1;
    ASSERT_EQ(posix_spawn(&pid, args[0].c_str(), &fa, nullptr, argv.data(), environ), 0);
    posix_spawn_file_actions_destroy(&fa);
    std::this_thread::sleep_for(std::chrono::duration<double>(whole * attempt / (attempts - 2)));
    kill(pid, SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
    // The study opens, its runs are whole, and /comparison is the old one or the new one, complete.
    OpenFile f(study);
    ASSERT_GE(f.id(), 0) << "attempt " << attempt;
    EXPECT_TRUE(sameDoubles(h5::readDoubles(f.id(), "keytimes/time"), keytimes));
    const std::vector<std::string> drops = h5::readStrings(f.id(), "comparison/drop_id");
    ASSERT_TRUE(drops == drops_of[now] || drops == drops_of[next]) << "attempt " << attempt << ": " << drops.size() << " rows";
    EXPECT_EQ(h5::readDoubles(f.id(), "comparison/test_value").size(), drops.size());
    EXPECT_EQ(h5::readU8(f.id(), "comparison/inside_minmax").size(), drops.size());
    if (drops == drops_of[next]) {
      ++replaced;
      now = next;
    } else {
      ++unchanged;
    }
  }
  std::printf("  [ kills ] %d kills over %.0f ms: %d left the old /comparison, %d the new one\n", attempts, 1e3 * whole,
              unchanged, replaced);
  std::filesystem::remove(study);  // 40 MB
  std::filesystem::remove(study + ".partial");
}

TEST(CompareCli, ARealStudyThroughMcCompareAndCheck) {
  // A real `ppsim mc` study of the bungee model: compare's envelopes equal its /statistics, and a
  // baseline written from it passes.
  const std::string study = tempPath("mc.h5"), baseline = tempPath("b.toml");
  CliResult r =
      runPpsim("mc " + kSrc + "/tests/configs/mc/bungee_events.toml --dispersions " + kSrc +
               "/tests/configs/mc/bungee.disp.toml --runs 24 --seed 9 --threads 1 --keep-trajectories 2 -q --out " + study);
  ASSERT_EQ(r.code, 0) << r.err;
  r = runPpsim("compare " + study + " " +
               csv("t.csv", "D1,cord_taut,1.0\nD2,cord_taut,1.01\nD1,heavy_load,1.15\nD1,three_metres_down,0.78\n"));
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  OpenFile f(study);
  const std::vector<std::string> q = h5::readStrings(f.id(), "comparison/quantity");
  // Three key times (D1 and D2 for cord_taut) and the model's two phases for D1.
  EXPECT_EQ(q, (std::vector<std::string>{"cord_taut", "cord_taut", "three_metres_down", "heavy_load",
                                         "phase:taut_after_three_metres", "phase:to_heavy_load"}));
  const std::vector<double> tv = h5::readDoubles(f.id(), "comparison/test_value"),
                            mean = h5::readDoubles(f.id(), "comparison/mean"), sd = h5::readDoubles(f.id(), "comparison/std"),
                            qhi = h5::readDoubles(f.id(), "comparison/q_hi");
  EXPECT_NEAR(tv[4], 1.0 - 0.78, 1e-15);
  EXPECT_NEAR(tv[5], 1.15 - 0.78, 1e-15);  // from the first of cord_taut and three_metres_down
  for (std::size_t i = 0; i < q.size(); ++i) {
    const std::string g = q[i].rfind("phase:", 0) == 0 ? "statistics/phases/" + q[i].substr(6) : "statistics/keytimes/" + q[i];
    EXPECT_EQ(mean[i], h5::readDoubles(f.id(), g + "/mean")[0]) << g;
    EXPECT_EQ(sd[i], h5::readDoubles(f.id(), g + "/std")[0]) << g;
    EXPECT_EQ(qhi[i], h5::readDoubles(f.id(), g + "/quantiles")[4]) << g;
  }
  r = runPpsim("check " + study + " --baseline " + baseline + " --write-baseline");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  r = runPpsim("check " + study + " --baseline " + baseline);
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("0 MOVED, 0 NEW, 0 MISSING -> no regression"));
}
