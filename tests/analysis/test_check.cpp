// `ppsim check`: the σ-ratio bounds against tabulated F and χ² quantiles, the false-alarm rate of two
// studies of one population (many repetitions, fixed seeds) against the designed rate, shifts that must
// always be caught, the AND with the engineering tolerance, the baseline TOML (round trip, located errors),
// and the command: exit codes 0/1/2, --write-baseline, MOVED / NEW / MISSING.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <random>
#include <set>
#include <sstream>

#include <boost/math/distributions/binomial.hpp>
#include <boost/math/distributions/fisher_f.hpp>

#include "analysis/check.hpp"
#include "core/errors.hpp"
#include "tests/support/cli_run.hpp"
#include "tests/support/synthetic_study.hpp"

using namespace ppsim;
using namespace ppsim::analysis;
using ppsim::test::CliResult;
using ppsim::test::runPpsim;
using ppsim::test::tempPath;
using ::testing::HasSubstr;
using ::testing::Not;

namespace {

const std::string kSrc = PPSIM_SOURCE_DIR;

// Normal samples from a fixed 64-bit stream (Box–Muller on 53-bit uniforms): the same on every platform.
class Normal {
 public:
  explicit Normal(std::uint64_t seed) : rng_(seed) {}
  double operator()() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = (static_cast<double>(rng_() >> 11) + 1.0) * 0x1p-53, u2 = static_cast<double>(rng_() >> 11) * 0x1p-53;
    const double r = std::sqrt(-2.0 * std::log(u1)), a = 2.0 * M_PI * u2;
    spare_ = r * std::sin(a);
    has_spare_ = true;
    return r * std::cos(a);
  }
  std::vector<double> sample(std::size_t n, double mean, double sigma) {
    std::vector<double> x(n);
    for (double& v : x) v = mean + sigma * (*this)();
    return x;
  }

 private:
  std::mt19937_64 rng_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

// The count k such that a Binomial(reps, p) count exceeds it with probability below 1e-6 (and the one it
// falls below with probability below 1e-6): the acceptance band of an observed count.
double binomialUpper(int reps, double p) {
  return boost::math::quantile(boost::math::complement(boost::math::binomial(reps, p), 1e-6));
}
double binomialLower(int reps, double p) { return boost::math::quantile(boost::math::binomial(reps, p), 1e-6); }

}  // namespace

// --- The σ-ratio bounds ---

TEST(CheckStats, SigmaRatioBoundsAreTheTabulatedFQuantiles) {
  // Tabulated upper critical values (NIST/SEMATECH e-Handbook of Statistical Methods, §1.3.6.7.3 and
  // §1.3.6.7.4, 4 significant digits): F_0.95(5, 10) = 3.326, F_0.95(10, 5) = 4.735, F_0.99(10, 10) =
  // 4.849; χ²_0.975(10) = 20.483, χ²_0.025(10) = 3.247. The bounds of s_a/s_b are the square roots of
  // F(n_a − 1, n_b − 1) at (1 ∓ c)/2, and the lower one at dof (d1, d2) is 1/F upper at (d2, d1).
  const double table = 3e-4;  // relative: the tables' rounding to 4 digits
  RatioBounds b = sigmaRatioBounds(6, 11, 0.90);
  EXPECT_NEAR(b.hi * b.hi, 3.326, 3.326 * table);
  EXPECT_NEAR(b.lo * b.lo, 1.0 / 4.735, table / 4.735);
  b = sigmaRatioBounds(11, 11, 0.98);
  EXPECT_NEAR(b.hi * b.hi, 4.849, 4.849 * table);
  EXPECT_NEAR(b.lo * b.lo, 1.0 / 4.849, table / 4.849);
  // A baseline of (nearly) infinitely many runs: F(d, ∞) = χ²(d)/d, the chi-square bounds.
  b = sigmaRatioBounds(11, 1'000'000'000, 0.95);
  EXPECT_NEAR(b.hi * b.hi, 2.0483, 2.0483 * table);
  EXPECT_NEAR(b.lo * b.lo, 0.3247, 0.3247 * table);
  // The reciprocal identity holds to round-off, and the bounds narrow as the runs grow.
  const RatioBounds ab = sigmaRatioBounds(31, 201, 0.999), ba = sigmaRatioBounds(201, 31, 0.999);
  EXPECT_NEAR(ab.lo, 1.0 / ba.hi, 1e-12);
  EXPECT_NEAR(ab.hi, 1.0 / ba.lo, 1e-12);
  const RatioBounds n200 = sigmaRatioBounds(200, 200, 0.999);
  EXPECT_LT(n200.hi, ab.hi);
  EXPECT_NEAR(n200.lo * n200.hi, 1.0, 1e-12);  // equal dof: symmetric in the log
  EXPECT_TRUE(std::isnan(sigmaRatioBounds(1, 200, 0.999).lo));
}

// --- The false-alarm rate and the power ---

TEST(CheckStats, TwoStudiesOfOnePopulationFlagAtMostTheDesignedRate) {
  // 20 000 pairs of independent studies of n = 200 runs each of N(2 s, (0.01 s)²). With the engineering
  // tolerance at 0 the gate is the statistics alone (whose rates do not depend on σ): the mean is flagged with probability
  // P(|Z| > z) = erfc(z/√2) (6.3e-5 at z = 4; slightly more for estimated SEs: t with ~398 dof gives
  // 7.6e-5), σ with probability 1 − c exactly (the F test on normal samples). At z = 2 and c = 0.90 the
  // rates are large enough to show the test calibrated, not just conservative.
  const int reps = 20000;
  const std::size_t n = 200;
  Normal normal(20240601);
  struct Gate {
    const char* name;
    Tolerance tol;
    int mean = 0, sigma = 0, moved = 0;
  };
  std::vector<Gate> gates{{"defaults, statistics only", {4.0, 0.999, 0.0, 0.0}},
                          {"z = 2, c = 0.90, statistics only", {2.0, 0.90, 0.0, 0.0}},
                          {"defaults (abs 10 ms, 5 ms)", Tolerance{}}};
  for (int r = 0; r < reps; ++r) {
    const SampleSummary base = summarizeSample(normal.sample(n, 2.0, 0.01)), now = summarizeSample(normal.sample(n, 2.0, 0.01));
    for (Gate& g : gates) {
      const QuantityCheck c = checkQuantity(base, now, g.tol);
      g.mean += c.mean_significant;
      g.sigma += c.sigma_significant;
      g.moved += c.moved();
    }
  }
  for (const Gate& g : gates) {
    const double pm = std::erfc(g.tol.mean_z / std::sqrt(2.0)), ps = 1.0 - g.tol.sigma_confidence;
    std::printf("  [ rates ] %-34s mean flagged %5d (%.2e, designed %.2e), sigma %5d (%.2e, designed %.2e), MOVED %5d (%.2e)\n",
                g.name, g.mean, g.mean / double(reps), pm, g.sigma, g.sigma / double(reps), ps, g.moved, g.moved / double(reps));
  }
  // Statistics only, shipped limits: at most the designed rate (the 1e-6 upper end of its binomial band).
  EXPECT_LE(gates[0].mean, binomialUpper(reps, std::erfc(4.0 / std::sqrt(2.0))));
  EXPECT_LE(gates[0].sigma, binomialUpper(reps, 0.001));
  EXPECT_LE(gates[0].moved, binomialUpper(reps, std::erfc(4.0 / std::sqrt(2.0)) + 0.001));
  // Calibrated: at z = 2, c = 0.90 the observed rates are the designed ones.
  const double p2 = std::erfc(2.0 / std::sqrt(2.0));
  EXPECT_GE(gates[1].mean, binomialLower(reps, p2));
  EXPECT_LE(gates[1].mean, binomialUpper(reps, p2 * 1.02));  // t(398) rather than normal: 2 % more
  EXPECT_GE(gates[1].sigma, binomialLower(reps, 0.10));
  EXPECT_LE(gates[1].sigma, binomialUpper(reps, 0.10));
  // With the shipped engineering tolerance: the SE of the shift is 1 ms, so a significant mean shift (4 ms)
  // must also exceed abs_mean = 10 ms = 10 SE, and a significant σ ratio (beyond 1.26, 2.6 ms) abs_std = 5 ms:
  // noise alone raised no alarm.
  EXPECT_LE(gates[2].moved, gates[0].moved);
  EXPECT_EQ(gates[2].moved, 0);
}

TEST(CheckStats, AShiftOfSixStandardErrorsBeyondTheToleranceIsAlwaysFlagged) {
  const int reps = 2000;
  const std::size_t n = 200;
  const double sigma = 0.05, se = sigma * std::sqrt(2.0 / n);  // SE of the shift: 5 ms
  const Tolerance tol;                                         // 4 SE, 0.999, 10 ms, 5 ms
  Normal normal(77);
  int up = 0, down = 0, wider = 0, small_moved = 0, small_significant = 0;
  for (int r = 0; r < reps; ++r) {
    const SampleSummary base = summarizeSample(normal.sample(n, 2.0, sigma));
    const double shift = tol.abs_mean + 6.0 * se;  // 40 ms
    up += checkQuantity(base, summarizeSample(normal.sample(n, 2.0 + shift, sigma)), tol).mean_moved();
    down += checkQuantity(base, summarizeSample(normal.sample(n, 2.0 - shift, sigma)), tol).mean_moved();
    // σ doubled: ratio 2 against bounds [0.79, 1.26], |Δσ| = 50 ms against 5 ms.
    wider += checkQuantity(base, summarizeSample(normal.sample(n, 2.0, 2.0 * sigma)), tol).sigma_moved();
    // A shift of 25 SE that is half the engineering tolerance: significant, and not a regression.
    const SampleSummary tight = summarizeSample(normal.sample(n, 2.0, 0.002));
    const QuantityCheck c = checkQuantity(tight, summarizeSample(normal.sample(n, 2.0 + 0.5 * tol.abs_mean, 0.002)), tol);
    small_significant += c.mean_significant;
    small_moved += c.moved();
  }
  std::printf("  [ power ] flagged: +46 ms %d/%d, -46 ms %d/%d, 2 sigma %d/%d; 5 ms at 25 SE: significant %d, MOVED %d\n", up,
              reps, down, reps, wider, reps, small_significant, small_moved);
  EXPECT_EQ(up, reps);
  EXPECT_EQ(down, reps);
  EXPECT_EQ(wider, reps);
  EXPECT_EQ(small_significant, reps);
  EXPECT_EQ(small_moved, 0);
}

TEST(CheckStats, DeterministicQuantitiesAndExactAgreement) {
  const Tolerance tol;
  const SampleSummary zero{200, 0.0, 0.0, 0.0};
  QuantityCheck c = checkQuantity(zero, zero, tol);  // ramp_clear at t = 0 in every run
  EXPECT_EQ(c.shift_se, 0.0);
  EXPECT_EQ(c.ratio, 1.0);
  EXPECT_FALSE(c.moved());
  c = checkQuantity(zero, SampleSummary{200, 0.02, 0.0, 0.0}, tol);  // moved by 20 ms, no noise at all
  EXPECT_TRUE(std::isinf(c.shift_se));
  EXPECT_TRUE(c.mean_moved());
  c = checkQuantity(zero, SampleSummary{200, 0.0, 0.001, 0.001 / std::sqrt(200.0)}, tol);  // σ from 0 to 1 ms
  EXPECT_TRUE(c.sigma_significant);
  EXPECT_FALSE(c.sigma_moved());  // within abs_std
}

// --- The baseline file ---

namespace {

StudyView sampleStudy() {
  StudyView sv;
  sv.info.path = "study.h5";
  sv.info.ppsim_version = "9.9.9";
  sv.info.config_path = "configs/m.toml";
  sv.info.dispersion_path = "configs/m.disp.toml";
  sv.info.seed = "42";
  sv.info.runs_text = "50";
  sv.info.runs = 50;
  sv.info.ok = 49;
  Normal normal(3);
  sv.quantities.push_back({QuantityKind::KeyTime, "pilot_stretch", "s", normal.sample(49, 0.3, 0.01)});
  sv.quantities.push_back({QuantityKind::KeyTime, "never", "s", {}});
  sv.quantities.push_back({QuantityKind::Phase, "pilot_deployment", "s", normal.sample(49, 0.2, 0.02)});
  sv.quantities.push_back({QuantityKind::Output, "riser.peak_tension", "N", normal.sample(49, 1.5e5, 4e3)});
  return sv;
}

}  // namespace

TEST(Baseline, WrittenThenReadGivesTheStudysNumbersExactly) {
  const StudyView sv = sampleStudy();
  const std::string text = formatBaseline(sv, {"riser.peak_tension"}, nullptr, "a test");
  EXPECT_THAT(text, HasSubstr("# made by:     a test\n"));
  EXPECT_THAT(text, HasSubstr("# study:       study.h5 (ppsim 9.9.9"));
  EXPECT_THAT(text, HasSubstr("# config:      configs/m.toml\n"));
  EXPECT_THAT(text, HasSubstr("# seed 42, 50 runs, 49 ok\n"));
  EXPECT_THAT(text, HasSubstr("#   never (0 ok run(s) reached it)"));
  EXPECT_THAT(text, HasSubstr("[outputs.\"riser.peak_tension\"]\nunit = \"N\"\n"));
  const Baseline b = parseBaseline(text, "b.toml");
  ASSERT_EQ(b.entries.size(), 3u);
  EXPECT_EQ(b.entries[0].name, "pilot_stretch");
  EXPECT_EQ(b.entries[1].kind, QuantityKind::Phase);
  EXPECT_EQ(b.entries[2].kind, QuantityKind::Output);
  EXPECT_EQ(b.entries[2].unit, "N");
  for (const BaselineEntry& e : b.entries) {
    SCOPED_TRACE(e.name);
    const SampleSummary s = summarizeSample(sv.find(e.kind, e.name)->values);
    EXPECT_EQ(e.summary.n, s.n);
    EXPECT_EQ(e.summary.mean, s.mean);  // shortest round-trip text: the same double
    EXPECT_EQ(e.summary.std, s.std);
    EXPECT_EQ(e.summary.se_mean, s.se_mean);
  }
  EXPECT_EQ(b.tolerance.mean_z, 4.0);
  EXPECT_EQ(b.tolerance.sigma_confidence, 0.999);
  EXPECT_EQ(b.tolerance.abs_mean, 0.010);
  EXPECT_EQ(b.tolerance.abs_std, 0.005);
  // The output's own tolerances: 1 % of its mean, 10 % of its σ.
  EXPECT_DOUBLE_EQ(b.entries[2].tolerance.abs_mean, 0.01 * std::abs(b.entries[2].summary.mean));
  EXPECT_DOUBLE_EQ(b.entries[2].tolerance.abs_std, 0.1 * b.entries[2].summary.std);
  // The same study against its own baseline: every quantity ok, exactly.
  const CheckReport rep = checkStudy(sv, b);
  EXPECT_EQ(rep.ok, 3u);
  EXPECT_FALSE(rep.regressed());
  for (const CheckRow& r : rep.rows) EXPECT_EQ(r.check.shift, 0.0) << r.name;
}

TEST(Baseline, ARewrittenBaselineKeepsThePreviousTolerancesAndOutputs) {
  const StudyView sv = sampleStudy();
  const Baseline previous = parseBaseline(
      "[tolerance]\nmean_z = 5\nabs_mean = 0.02\n"
      "[keytimes.pilot_stretch]\nn = 10\nmean = 0.31\nstd = 0.01\nabs_std = 0.05\n"
      "[outputs.\"riser.peak_tension\"]\nunit = \"N\"\nn = 10\nmean = 1e5\nstd = 1e3\nabs_mean = 500\nabs_std = 200\n",
      "old.toml");
  const Baseline b = parseBaseline(formatBaseline(sv, {}, &previous, "a test"), "new.toml");
  EXPECT_EQ(b.tolerance.mean_z, 5.0);
  EXPECT_EQ(b.tolerance.abs_mean, 0.02);
  EXPECT_EQ(b.tolerance.abs_std, 0.005);
  ASSERT_EQ(b.entries.size(), 3u);
  EXPECT_EQ(b.entries[0].summary.n, 49u);  // the numbers are the study's
  EXPECT_EQ(b.entries[0].tolerance.abs_std, 0.05);
  EXPECT_EQ(b.entries[0].overrides, (std::vector<std::string>{"abs_std"}));
  EXPECT_EQ(b.entries[2].tolerance.abs_mean, 500.0);
  EXPECT_EQ(b.entries[2].summary.n, 49u);
  EXPECT_THAT(
      [&] { (void)formatBaseline(sv, {"riser.peak_tensoin"}, nullptr, "x"); },
      ThrowsMessage<ConfigError>(HasSubstr("--output: expected an output of the study with at least 2 ok values (did you mean "
                                           "'riser.peak_tension'?), found \"riser.peak_tensoin\"")));
}

TEST(Baseline, MissingNewAndTheUnitOfAnOutput) {
  const StudyView sv = sampleStudy();
  Baseline b = parseBaseline(
      "[keytimes.gone]\nn = 10\nmean = 1\nstd = 0.1\n"
      "[keytimes.never]\nn = 10\nmean = 1\nstd = 0.1\n",
      "b.toml");
  const CheckReport rep = checkStudy(sv, b);
  ASSERT_EQ(rep.rows.size(), 4u);
  EXPECT_EQ(rep.rows[0].verdict, Verdict::Missing);
  EXPECT_EQ(rep.rows[0].why, "not in the study");
  EXPECT_EQ(rep.rows[1].verdict, Verdict::Missing);
  EXPECT_EQ(rep.rows[1].why, "no ok run reached it");
  EXPECT_EQ(rep.rows[2].verdict, Verdict::New);  // pilot_stretch
  EXPECT_EQ(rep.rows[3].verdict, Verdict::New);  // the phase; outputs only when the baseline names them
  EXPECT_EQ(rep.rows[3].label(), "phase:pilot_deployment");
  EXPECT_EQ(rep.missing, 2u);
  EXPECT_EQ(rep.added, 2u);
  EXPECT_TRUE(rep.regressed());
  b = parseBaseline("[outputs.\"riser.peak_tension\"]\nunit = \"kN\"\nn = 10\nmean = 150\nstd = 4\nabs_mean = 1\nabs_std = 1\n",
                    "u.toml");
  EXPECT_THAT([&] { (void)checkStudy(sv, b); },
              ThrowsMessage<ConfigError>(
                  HasSubstr("u.toml:1: outputs.riser.peak_tension.unit: expected the study's unit \"N\", found \"kN\"")));
}

struct BadBaseline {
  std::string file;      // stem in tests/data/check/bad/
  std::string at;        // the message's column is where this first occurs on the "# defect" line
  std::string key;       // the key path the message names (empty: a TOML syntax error)
  std::string expected;  // the start of the "expected ..." part
  std::string found;     // the start of the "found ..." part
};
void PrintTo(const BadBaseline& c, std::ostream* os) { *os << c.file; }

const std::vector<BadBaseline>& badBaselines() {
  static const std::vector<BadBaseline> cases{
      {"unknown_key", "men", "keytimes.pilot_stretch.men", "one of the keys n, mean, std, se_mean, mean_z",
       "an unknown key 'men' (did you mean 'mean'?)"},
      {"n_not_integer", "200.5", "keytimes.pilot_stretch.n", "the number of runs (an integer >= 2)", "the number 200.5"},
      {"n_missing", "[", "keytimes.pilot_stretch.n", "the number of runs (an integer >= 2)", "no value (the key is missing)"},
      {"negative_std", "-0.01", "keytimes.pilot_stretch.std", "a number >= 0 [s]", "-0.01"},
      {"mean_as_string", "\"0.29\"", "phases.pilot_deployment.mean", "a finite number [s]", "the string \"0.29\""},
      {"syntax_error", "", "", "TOML syntax error", ""},
      {"confidence_above_one", "1.5", "tolerance.sigma_confidence", "a confidence between 0 and 1 (exclusive)", "1.5"},
      {"mean_z_zero", "0", "tolerance.mean_z", "a positive number [standard errors]", "0"},
      {"negative_override", "-0.01", "keytimes.pilot_stretch.abs_mean", "a number >= 0 [s]", "-0.01"},
      {"output_without_tolerance", "[", "outputs.\"riser.peak_tension\".abs_mean",
       "the engineering tolerance of the output's mean [N]", "no value (the key is missing)"},
      {"unknown_table", "tolerances", "tolerances", "one of the keys tolerance, keytimes, phases, outputs",
       "an unknown key 'tolerances' (did you mean 'tolerance'?)"},
      {"quantity_not_a_table", "0.29", "keytimes.pilot_stretch", "a table [keytimes.pilot_stretch] with n, mean, std",
       "the number 0.29"},
  };
  return cases;
}

class BadBaselineFile : public ::testing::TestWithParam<BadBaseline> {};

TEST_P(BadBaselineFile, ThrowsAMessageNamingFileLineColumnAndKey) {
  const BadBaseline& c = GetParam();
  const std::string path = kSrc + "/tests/data/check/bad/" + c.file + ".toml";
  const auto lines = test::splitLines(test::slurp(path));
  const std::vector<int> marked = test::markedLines(lines, "# defect");
  ASSERT_FALSE(marked.empty()) << "no line with a # defect comment in " << path;
  const int defect = marked.back();
  const std::size_t column = lines[static_cast<std::size_t>(defect - 1)].find(c.at) + 1;
  if (c.key.empty()) {
    EXPECT_THAT([&] { (void)readBaseline(path); },
                ThrowsMessage<ConfigError>(HasSubstr(path + ":" + std::to_string(defect) + ":")));
    EXPECT_THAT([&] { (void)readBaseline(path); }, ThrowsMessage<ConfigError>(HasSubstr(c.expected)));
    return;
  }
  const std::string head =
      path + ":" + std::to_string(defect) + ":" + std::to_string(column) + ": " + c.key + ": expected " + c.expected;
  EXPECT_THAT([&] { (void)readBaseline(path); },
              ThrowsMessage<ConfigError>(AllOf(HasSubstr(head), HasSubstr(", found " + c.found))));
}

INSTANTIATE_TEST_SUITE_P(Files, BadBaselineFile, ::testing::ValuesIn(badBaselines()),
                         [](const ::testing::TestParamInfo<BadBaseline>& p) { return p.param.file; });

TEST(BadBaselineFiles, EveryFileHasACase) {
  std::set<std::string> files, cases;
  for (const auto& e : std::filesystem::directory_iterator(kSrc + "/tests/data/check/bad"))
    if (e.path().extension() == ".toml") files.insert(e.path().stem().string());
  for (const auto& c : badBaselines()) EXPECT_TRUE(cases.insert(c.file).second) << "two cases for " << c.file;
  EXPECT_EQ(files, cases);
}

// --- The command ---

namespace {

// Two key times and a phase over 200 runs of normal samples, and an output (N).
std::string normalStudy(const std::string& name, std::uint64_t seed, double shift = 0.0, bool statistics = true) {
  Normal normal(seed);
  test::SyntheticStudy s;
  s.addEvent("pilot_stretch", normal.sample(200, 0.30 + shift, 0.01));
  s.addEvent("main_stretch", normal.sample(200, 2.50, 0.05));
  s.phases.push_back({"deploy", "pilot_stretch", "first", "main_stretch", "first"});
  s.outputs = {"riser.peak_tension"};
  s.output_units = {"N"};
  s.output_values = {normal.sample(200, 1.5e5, 4e3)};
  s.statistics = statistics;
  s.seed = std::to_string(seed);
  const std::string path = tempPath(name);
  test::writeSyntheticStudy(path, s);
  return path;
}

// Replaces the value of `key` in the table `[table]` of a baseline text.
std::string edit(std::string text, const std::string& table, const std::string& key, const std::string& value) {
  const std::size_t t = text.find("[" + table + "]\n");
  const std::size_t k = text.find("\n" + key + " = ", t);
  const std::size_t end = text.find('\n', k + 1);
  return text.replace(k + 1, end - k - 1, key + " = " + value);
}

// Adds `line` at the top of the table `[table]`.
std::string addLine(std::string text, const std::string& table, const std::string& line) {
  const std::string head = "[" + table + "]\n";
  return text.insert(text.find(head) + head.size(), line + "\n");
}

}  // namespace

TEST(CheckCli, AWrittenBaselineThenACheckOfTheSameStudyIsAllOk) {
  const std::string study = normalStudy("s.h5", 1), baseline = tempPath("b.toml");
  CliResult r = runPpsim("check " + study + " --baseline " + baseline + " --write-baseline --output riser.peak_tension");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("wrote " + baseline + ": 4 quantities of " + study + " (200 ok runs)"));
  EXPECT_FALSE(std::filesystem::exists(baseline + ".partial"));
  const std::string text = test::slurp(baseline);
  EXPECT_THAT(text, HasSubstr("# made by:     ppsim " PPSIM_VERSION " check --write-baseline, "));
  EXPECT_THAT(text, HasSubstr("# study:       " + study + " (ppsim test, created 2000-01-01T00:00:00Z)"));
  EXPECT_THAT(text, HasSubstr("# config:      synthetic.toml"));
  EXPECT_THAT(text, HasSubstr("# seed 1, 200 runs, 200 ok"));
  r = runPpsim("check " + study + " --baseline " + baseline);
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("summary: 4 quantities: 4 ok, 0 MOVED, 0 NEW, 0 MISSING -> no regression"));
  // Another study of the same population passes too.
  r = runPpsim("check " + normalStudy("s2.h5", 2) + " --baseline " + baseline);
  EXPECT_EQ(r.code, 0) << r.out << r.err;
}

TEST(CheckCli, ABaselineEditedToAnotherMeanIsMovedAndExitsOne) {
  const std::string study = normalStudy("s.h5", 1), baseline = tempPath("b.toml");
  ASSERT_EQ(runPpsim("check " + study + " --baseline " + baseline + " --write-baseline -q").code, 0);
  char earlier[64];  // the baseline's mean 50 ms earlier
  std::snprintf(earlier, sizeof earlier, "%.17g", readBaseline(baseline).entries[1].summary.mean - 0.05);
  test::writeText(baseline, edit(test::slurp(baseline), "keytimes.main_stretch", "mean", earlier));
  CliResult r = runPpsim("check " + study + " --baseline " + baseline);
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("MOVED"));
  EXPECT_THAT(r.out, HasSubstr("summary: 3 quantities: 2 ok, 1 MOVED, 0 NEW, 0 MISSING -> REGRESSION (exit 1)"));
  EXPECT_THAT(r.out, HasSubstr("beyond 0.01 s"));
  r = runPpsim("check " + study + " --baseline " + baseline + " -q");
  EXPECT_EQ(r.code, 1);
  EXPECT_THAT(r.out, HasSubstr("MOVED main_stretch: mean +0.05 s = +10"));
  // Within the engineering tolerance the same statistically significant shift (10 SE) is ok.
  test::writeText(baseline, addLine(test::slurp(baseline), "keytimes.main_stretch", "abs_mean = 0.1"));
  r = runPpsim("check " + study + " --baseline " + baseline);
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_THAT(r.out, HasSubstr("significant but within the tolerance (mean)"));
}

TEST(CheckCli, AShiftedStudyIsCaught) {
  const std::string baseline = tempPath("b.toml");
  ASSERT_EQ(runPpsim("check " + normalStudy("s.h5", 1) + " --baseline " + baseline + " --write-baseline -q").code, 0);
  // The pilot 50 ms later (50 SE of its shift; 10 SE of the phase's): its key time and the phase that starts
  // with it moved, nothing else.
  const CliResult r = runPpsim("check " + normalStudy("shifted.h5", 5, 0.05) + " --baseline " + baseline + " -q");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_THAT(r.out, HasSubstr("MOVED pilot_stretch: mean +0.0"));
  EXPECT_THAT(r.out, HasSubstr("MOVED phase:deploy: mean -0.0"));
  EXPECT_THAT(r.out, HasSubstr("3 quantities: 1 ok, 2 MOVED"));
}

TEST(CheckCli, MissingIsARegressionAndNewIsListed) {
  const std::string study = normalStudy("s.h5", 1), baseline = tempPath("b.toml");
  ASSERT_EQ(runPpsim("check " + study + " --baseline " + baseline + " --write-baseline -q").code, 0);
  std::string text = test::slurp(baseline);
  const std::size_t p = text.find("[phases.deploy]");
  test::writeText(baseline, text.substr(0, p));  // the phase removed: NEW
  CliResult r = runPpsim("check " + study + " --baseline " + baseline);
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_THAT(r.out, HasSubstr("1 NEW, 0 MISSING -> no regression"));
  test::writeText(baseline, text + "\n[keytimes.drogue_stretch]\nn = 200\nmean = 1.9\nstd = 0.04\n");
  r = runPpsim("check " + study + " --baseline " + baseline);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_THAT(r.out, HasSubstr("MISSING"));
  EXPECT_THAT(r.out, HasSubstr("not in the study"));
}

TEST(CheckCli, BadInputExitsTwoNamingFileLineAndKey) {
  const std::string study = normalStudy("s.h5", 1);
  const std::string bad = kSrc + "/tests/data/check/bad/unknown_key.toml";
  CliResult r = runPpsim("check " + study + " --baseline " + bad);
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr(bad + ":4:1: keytimes.pilot_stretch.men: expected one of the keys"));
  // --write-baseline over a malformed baseline: it would lose its tolerances, so it stops.
  const std::string copy = tempPath("bad.toml");
  test::writeText(copy, test::slurp(bad));
  r = runPpsim("check " + study + " --baseline " + copy + " --write-baseline");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("fix it, or remove it to start afresh"));
  EXPECT_EQ(test::slurp(copy), test::slurp(bad));
  r = runPpsim("check " + study + " --baseline " + tempPath("none.toml"));
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("expected a readable baseline file"));
  EXPECT_EQ(runPpsim("check " + study).code, 2);  // --baseline is required
  r = runPpsim("check " + normalStudy("partial.h5", 1, 0.0, false) + " --baseline " + bad);
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("--resume"));
}

TEST(CheckCli, ARewrittenBaselineKeepsTheEditedTolerances) {
  const std::string study = normalStudy("s.h5", 1), baseline = tempPath("b.toml");
  ASSERT_EQ(runPpsim("check " + study + " --baseline " + baseline + " --write-baseline -q").code, 0);
  std::string text = edit(test::slurp(baseline), "tolerance", "abs_mean", "0.02");
  text = edit(text, "keytimes.pilot_stretch", "se_mean", "0.001\nabs_std = 0.5");
  test::writeText(baseline, text);
  const CliResult r = runPpsim("check " + normalStudy("s2.h5", 2) + " --baseline " + baseline + " --write-baseline");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("with the tolerances of the previous baseline"));
  const Baseline b = readBaseline(baseline);
  EXPECT_EQ(b.tolerance.abs_mean, 0.02);
  EXPECT_EQ(b.entries[0].tolerance.abs_std, 0.5);
  EXPECT_NE(b.entries[0].summary.se_mean, 0.001);  // the numbers are the new study's
}

// --- What a check can see (issue 17 §2b) ---

namespace {

// Φ⁻¹(p) by bisection on Φ(x) = erfc(−x/√2)/2 (independent of Boost's normal quantile).
double normalQuantileByBisection(double p) {
  double lo = -10.0, hi = 10.0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

SampleSummary summaryOf(std::size_t n, double std) { return {n, 0.0, std, std / std::sqrt(static_cast<double>(n))}; }

}  // namespace

// The minimal detectable shift of the two-sided z test: (z_{1−α/2} + z_{1−β}) √(s₁²/n₁ + s₂²/n₂), with the
// check's z-limit as z_{1−α/2}.
TEST(CheckPower, TheDetectableShiftIsTheTwoSampleZTestsClosedForm) {
  const SampleSummary base = summaryOf(200, 0.55), now = summaryOf(40, 0.6);
  Tolerance tol;
  for (double power : {0.8, 0.9, 0.95}) {
    const Detectability d = findDetectability(base, now, tol, power);
    const double expected = (4.0 + normalQuantileByBisection(power)) * std::sqrt(0.55 * 0.55 / 200 + 0.6 * 0.6 / 40);
    EXPECT_NEAR(d.shift, expected, 1e-9 * expected);
    EXPECT_TRUE(d.mean_underpowered);  // 0.5 s against the 10 ms tolerance
  }
  // The runs that see the tolerance: the smallest n with (4 + z_0.9)·√(s_b²/n_b + s_a²/n) <= abs_mean.
  tol.abs_mean = 0.6;
  const Detectability d = findDetectability(base, now, tol, 0.9);
  const auto shiftAt = [&](double n) { return (4.0 + normalQuantileByBisection(0.9)) * std::sqrt(0.55 * 0.55 / 200 + 0.36 / n); };
  ASSERT_TRUE(std::isfinite(d.runs_for_tolerance));
  EXPECT_LE(shiftAt(d.runs_for_tolerance), 0.6);
  EXPECT_GT(shiftAt(d.runs_for_tolerance - 1), 0.6);
  EXPECT_LE((4.0 + normalQuantileByBisection(0.9)) * std::sqrt((0.55 * 0.55 + 0.36) / d.runs_both), 0.6);
  EXPECT_GT((4.0 + normalQuantileByBisection(0.9)) * std::sqrt((0.55 * 0.55 + 0.36) / (d.runs_both - 1)), 0.6);
  // A baseline whose own SE is already too large: no study sees the tolerance against it.
  tol.abs_mean = 0.15;
  EXPECT_TRUE(std::isinf(findDetectability(base, now, tol, 0.9).runs_for_tolerance));
}

// At the detectable σ ratio the F test rejects with the stated power: P(F > F_hi/ρ²) = power, with Boost's
// F cdf (not the quantile that made ρ), and the reciprocal rule downwards.
TEST(CheckPower, TheDetectableSigmaRatioIsTheFTestsClosedForm) {
  for (const auto& [na, nb] : std::vector<std::pair<std::size_t, std::size_t>>{{40, 200}, {200, 200}, {10, 1000}}) {
    const RatioBounds b = sigmaRatioBounds(na, nb, 0.999);
    const RatioBounds rho = detectableSigmaRatio(na, nb, 0.999, 0.9);
    const boost::math::fisher_f F(static_cast<double>(na - 1), static_cast<double>(nb - 1));
    EXPECT_NEAR(boost::math::cdf(boost::math::complement(F, b.hi * b.hi / (rho.hi * rho.hi))), 0.9, 1e-9);
    EXPECT_NEAR(boost::math::cdf(F, b.lo * b.lo / (rho.lo * rho.lo)), 0.9, 1e-9);
    EXPECT_GT(rho.hi, b.hi);
    EXPECT_LT(rho.lo, b.lo);
  }
}

// Simulated: two studies whose true mean differs by the detectable shift (σ by the detectable ratio) are
// flagged with the stated power, within the 10⁻⁶ binomial band.
TEST(CheckPower, SimulatedStudiesAtTheDetectableShiftAreFlaggedAtThePower) {
  const int reps = 2000;
  const std::size_t n = 200;
  Tolerance tol;
  tol.abs_mean = tol.abs_std = 0.0;
  const double se = 0.05 * std::sqrt(2.0 / n);
  const double shift = detectableShift(se, tol.mean_z, 0.9);
  const double rho = detectableSigmaRatio(n, n, tol.sigma_confidence, 0.9).hi;
  Normal normal(99);
  int mean_flagged = 0, sigma_flagged = 0;
  for (int r = 0; r < reps; ++r) {
    const SampleSummary b = summarizeSample(normal.sample(n, 2.0, 0.05));
    mean_flagged += checkQuantity(b, summarizeSample(normal.sample(n, 2.0 + shift, 0.05)), tol).mean_significant ? 1 : 0;
    sigma_flagged += checkQuantity(b, summarizeSample(normal.sample(n, 2.0, 0.05 * rho)), tol).sigma_significant ? 1 : 0;
  }
  // The z test with estimated SEs (t with 398 dof) loses a little power against the known-σ closed form.
  EXPECT_GE(mean_flagged, binomialLower(reps, 0.88));
  EXPECT_LE(mean_flagged, binomialUpper(reps, 0.9));
  EXPECT_GE(sigma_flagged, binomialLower(reps, 0.9));
  EXPECT_LE(sigma_flagged, binomialUpper(reps, 0.9));
}

// The case: the mains fill 0.33 s later (0.6 σ). 40 runs pass the gate (under z = 4) but are reported
// underpowered, and --require-power makes that exit 1; 160 runs catch the shift. (Tolerance 0.3 s: the shift
// matters; 0.503 s = (4 + z_0.9)·0.0953 s is what 40 runs see.)
TEST(CheckCli, AnUnderpoweredStudyIsSaidSoAndRequirePowerFailsIt) {
  // Normal samples rescaled to a sample mean of exactly 9.5 s + shift and σ of exactly 0.55 s, so the shift is
  // 0.33/√(0.55²/200 + 0.55²/40) = 3.46 SE with 40 runs and 5.66 SE with 160, whatever the seed.
  const auto study = [](const std::string& name, std::uint64_t seed, std::size_t n, double shift) {
    Normal normal(seed);
    std::vector<double> x = normal.sample(n, 0.0, 1.0);
    const SampleSummary raw = summarizeSample(x);
    for (double& v : x) v = 9.5 + shift + 0.55 * (v - raw.mean) / raw.std;
    test::SyntheticStudy s;
    s.addEvent("main1_full", x);
    const std::string path = tempPath(name);
    test::writeSyntheticStudy(path, s);
    return path;
  };
  const std::string baseline = tempPath("b.toml");
  ASSERT_EQ(runPpsim("check " + study("base.h5", 1, 200, 0.0) + " --baseline " + baseline + " --write-baseline -q").code, 0);
  test::writeText(baseline, addLine(test::slurp(baseline), "keytimes.main1_full", "abs_mean = 0.3"));
  CliResult r = runPpsim("check " + study("s40.h5", 2, 40, 0.33) + " --baseline " + baseline);
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_THAT(r.out, HasSubstr("ok, underpowered"));
  EXPECT_THAT(r.out, HasSubstr("+3.46"));
  EXPECT_THAT(r.out, HasSubstr("underpowered: sees a mean shift of 0.503 s (tolerance 0.3 s); "));
  EXPECT_THAT(r.out, HasSubstr("runs would see the tolerance against this baseline"));
  EXPECT_THAT(r.out, HasSubstr("1 underpowered"));
  r = runPpsim("check " + study("s40.h5", 2, 40, 0.33) + " --baseline " + baseline + " --require-power -q");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_THAT(r.out, HasSubstr("exit 1 (--require-power)"));
  r = runPpsim("check " + study("s160.h5", 3, 160, 0.33) + " --baseline " + baseline + " -q");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_THAT(r.out, HasSubstr("MOVED main1_full"));
}
