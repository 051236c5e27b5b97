// Requirements (analysis/requirements.hpp): the Clopper–Pearson bounds against the binomial tail they invert
// (summed here term by term), the verdicts and the runs needed at their edges (the zero-failure "success run"
// formula), the counting of failed and not-reached runs, located errors, the study's /statistics/requirements,
// and `ppsim check` with requirements (exit 1 when one is not met).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "analysis/requirements.hpp"
#include "core/errors.hpp"
#include "montecarlo/study.hpp"
#include "tests/support/cli_run.hpp"
#include "tests/support/synthetic_study.hpp"

using namespace ppsim;
using namespace ppsim::analysis;
using ppsim::test::CliResult;
using ppsim::test::runPpsim;
using ppsim::test::tempPath;
using ::testing::HasSubstr;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr auto kOk = static_cast<std::uint8_t>(RunCode::Ok), kFailed = static_cast<std::uint8_t>(RunCode::Failed);

// P(X <= k) for X ~ Binomial(n, p), summed term by term in logs (independent of Boost's incomplete beta).
double binomialCdf(std::size_t k, std::size_t n, double p) {
  double sum = 0.0;
  const auto N = static_cast<double>(n);
  for (std::size_t j = 0; j <= k; ++j) {
    const auto i = static_cast<double>(j);
    const double log_term =
        std::lgamma(N + 1.0) - std::lgamma(i + 1.0) - std::lgamma(N - i + 1.0) + i * std::log(p) + (N - i) * std::log1p(-p);
    sum += std::exp(log_term);
  }
  return sum;
}

Requirement one(const std::string& toml) {
  const auto reqs = parseRequirements(toml, "r.toml", true);
  EXPECT_EQ(reqs.size(), 1u);
  return reqs.at(0);
}

RequirementResult run(const Requirement& q, std::size_t n, std::size_t k) {
  std::vector<double> v(n, 1.0);
  for (std::size_t i = 0; i < k; ++i) v[i] = 100.0;  // outside max = 9
  return evaluateRequirement(q, std::vector<std::uint8_t>(n, kOk), v);
}

}  // namespace

// Clopper & Pearson (1934): U solves P(X <= k | n, U) = 1 − c, L solves P(X >= k | n, L) = 1 − c.
TEST(ClopperPearson, TheBoundsInvertTheBinomialTail) {
  for (const auto& [k, n] : std::vector<std::pair<std::size_t, std::size_t>>{{0, 10}, {1, 10}, {3, 40}, {7, 200}, {39, 40}}) {
    for (double c : {0.9, 0.95, 0.99}) {
      const double U = clopperPearsonUpper(k, n, c);
      EXPECT_NEAR(binomialCdf(k, n, U), 1.0 - c, 1e-9) << k << " of " << n << " at " << c;
      if (k > 0) {
        const double L = clopperPearsonLower(k, n, c);
        EXPECT_NEAR(1.0 - binomialCdf(k - 1, n, L), 1.0 - c, 1e-9) << k << " of " << n << " at " << c;
        EXPECT_LT(L, static_cast<double>(k) / static_cast<double>(n));
      }
      EXPECT_GT(U, static_cast<double>(k) / static_cast<double>(n));
    }
  }
  // The edges: no violation, 1 − (1 − c)^(1/n) (closed form); all violations, 1 and (1 − c)^(1/n).
  EXPECT_NEAR(clopperPearsonUpper(0, 50, 0.9), 1.0 - std::pow(0.1, 1.0 / 50), 1e-12);
  EXPECT_EQ(clopperPearsonLower(0, 50, 0.9), 0.0);
  EXPECT_EQ(clopperPearsonUpper(50, 50, 0.9), 1.0);
  EXPECT_NEAR(clopperPearsonLower(50, 50, 0.9), std::pow(0.1, 1.0 / 50), 1e-12);
}

// P = 0.997 at c = 0.9 with no violation needs n >= ln(0.1)/ln(0.997) = 766.4 runs (the success-run theorem).
TEST(Requirements, ZeroViolationsAreMetFromTheSuccessRunNumberOn) {
  const Requirement q = one("[[requirement]]\nquantity = \"landing.speed\"\nmax = 9.0\nprobability = 0.997\nconfidence = 0.9\n");
  const double n_min = std::ceil(std::log(0.1) / std::log(0.997));
  ASSERT_EQ(n_min, 767.0);
  RequirementResult r = run(q, 200, 0);
  EXPECT_EQ(r.verdict, RequirementVerdict::NotEnoughRuns);
  EXPECT_EQ(r.runs_needed, n_min);
  EXPECT_EQ(run(q, 766, 0).verdict, RequirementVerdict::NotEnoughRuns);
  EXPECT_EQ(run(q, 767, 0).verdict, RequirementVerdict::Met);
  EXPECT_EQ(run(q, 767, 0).runs_needed, 0.0);
}

TEST(Requirements, ManyViolationsAreNotMetAndTheRunsNeededDecideIt) {
  const Requirement q = one("[[requirement]]\nquantity = \"landing.speed\"\nmax = 9.0\nprobability = 0.9\nconfidence = 0.95\n");
  // 5 of 20 (25 %) against the allowed 10 %: the lower bound L_0.95(5, 20) = 0.104 > 0.1.
  RequirementResult r = run(q, 20, 5);
  EXPECT_EQ(r.verdict, RequirementVerdict::NotMet);
  EXPECT_GT(r.lower, 0.1);
  // 2 of 10: undecided; at the observed 20 %, the runs needed are the first n' whose lower bound passes 10 %.
  r = run(q, 10, 2);
  ASSERT_EQ(r.verdict, RequirementVerdict::NotEnoughRuns);
  const auto n = static_cast<std::size_t>(r.runs_needed);
  ASSERT_GT(n, 10u);
  const auto k_at = [](std::size_t m) { return static_cast<std::size_t>(std::llround(0.2 * static_cast<double>(m))); };
  EXPECT_GT(clopperPearsonLower(k_at(n), n, 0.95), 0.1);
  EXPECT_EQ(run(q, n, k_at(n)).verdict, RequirementVerdict::NotMet);
  // The two-sided interval at 95 %: the one-sided bounds at 97.5 %.
  EXPECT_DOUBLE_EQ(r.ci_high, clopperPearsonUpper(2, 10, 0.975));
  EXPECT_DOUBLE_EQ(r.ci_low, clopperPearsonLower(2, 10, 0.975));
  // Without a probability: a hard bound.
  const Requirement hard = one("[[requirement]]\nquantity = \"landing.speed\"\nmax = 9.0\n");
  EXPECT_EQ(run(hard, 5, 0).verdict, RequirementVerdict::Met);
  EXPECT_EQ(run(hard, 5, 1).verdict, RequirementVerdict::NotMet);
}

TEST(Requirements, FailedAndNotReachedRunsAreViolationsUnlessExcluded) {
  const std::vector<std::uint8_t> status{kOk, kOk, kFailed, kOk, 0};
  const std::vector<double> v{1.0, 20.0, kNaN, kNaN, kNaN};
  RequirementResult r = evaluateRequirement(one("[[requirement]]\nquantity = \"x\"\nmin = 0\nmax = 9.0\n"), status, v);
  EXPECT_EQ(r.runs, 4u);  // the run that has not run is excluded always
  EXPECT_EQ(r.violations, 3u);
  EXPECT_EQ(r.outside, 1u);
  EXPECT_EQ(r.failed, 1u);
  EXPECT_EQ(r.not_reached, 1u);
  EXPECT_EQ(r.excluded, 1u);
  r = evaluateRequirement(
      one("[[requirement]]\nquantity = \"x\"\nmax = 9.0\nfailed_runs = \"exclude\"\nnot_reached = \"exclude\"\n"), status, v);
  EXPECT_EQ(r.runs, 2u);
  EXPECT_EQ(r.violations, 1u);
  EXPECT_EQ(r.excluded, 3u);
}

TEST(Requirements, BadTablesNameFileLineAndKey) {
  const auto error = [](const std::string& text) {
    try {
      parseRequirements(text, "r.toml", true);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(error("[[requirement]]\nquantity = \"x\"\n"), HasSubstr("r.toml:1:1: requirement[0]: expected a bound"));
  EXPECT_THAT(error("[[requirement]]\nquantity = \"x\"\nmax = 1\nprobability = 1.5\n"),
              HasSubstr("r.toml:4:15: requirement[0].probability: expected a number in (0, 1), found 1.5"));
  EXPECT_THAT(error("[[requirement]]\nquantity = \"x\"\nwithin = 1\nmax = 2\n"),
              HasSubstr("requirement[0].within: expected either within or min/max, not both"));
  EXPECT_THAT(error("[[requirement]]\nquantity = \"a - b - c\"\nmax = 1\n"),
              HasSubstr("requirement[0].quantity: expected one quantity name, or two joined by \" - \""));
  EXPECT_THAT(error("[[requirement]]\nquantity = \"x\"\nmax = 1\nfailed_runs = \"ignore\"\n"),
              HasSubstr("requirement[0].failed_runs: expected one of \"violation\" | \"exclude\""));
  EXPECT_THAT(error("[[requirement]]\nquantity = \"x\"\nmaximum = 1\n"), HasSubstr("an unknown key 'maximum'"));
  EXPECT_THAT(error("[sampling]\n"), HasSubstr("an unknown key 'sampling'"));
  EXPECT_THAT(error("# nothing\n"), HasSubstr("expected at least one [[requirement]] table"));
  // A dispersion file's other tables are left to the dispersion loader.
  EXPECT_EQ(
      parseRequirements("[sampling]\nmethod = \"lhs\"\n[[requirement]]\nquantity = \"x\"\nmax = 1\n", "d.toml", false).size(),
      1u);
  std::vector<Requirement> reqs = parseRequirements("[[requirement]]\nquantity = \"landing_speed\"\nmax = 1\n", "d.toml", false);
  try {
    resolveRequirements(reqs, {"landing"}, {"descent"}, {"landing.speed"});
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(),
                HasSubstr("d.toml:1:1: requirement[0].quantity: expected a key time, phase (\"phase:<name>\") or output of "
                          "the study, found \"landing_speed\" (did you mean 'landing.speed'?)"));
  }
}

TEST(Requirements, NamesResolveToKeyTimesPhasesAndOutputs) {
  std::vector<Requirement> reqs = parseRequirements(
      "[[requirement]]\nquantity = \"main1_full - main4_full\"\nwithin = 0.5\n"
      "[[requirement]]\nquantity = \"phase:descent\"\nmax = 3\n"
      "[[requirement]]\nquantity = \"landing.speed\"\nmax = 9\nname = \"landing speed\"\n",
      "d.toml", true);
  resolveRequirements(reqs, {"main1_full", "main4_full"}, {"descent"}, {"landing.speed"});
  EXPECT_EQ(reqs[0].terms.size(), 2u);
  EXPECT_EQ(reqs[0].terms[1].name, "main4_full");
  EXPECT_EQ(reqs[0].boundText(), "|main1_full - main4_full| <= 0.5");
  EXPECT_EQ(reqs[1].terms[0].kind, QuantityKind::Phase);
  EXPECT_EQ(reqs[1].terms[0].name, "descent");
  EXPECT_EQ(reqs[2].terms[0].kind, QuantityKind::Output);
  EXPECT_EQ(reqs[2].name, "landing speed");
}

namespace {

// 100 runs: a landing speed 8 + 0.02 i (i = 0 … 99, so 50 runs above 9), two key times 0.3 s apart (one run
// 0.6 s), run 7 failed. The dispersion text holds two requirements.
std::string requirementStudy() {
  test::SyntheticStudy s;
  const std::size_t N = 100;
  std::vector<double> a(N), b(N), speed(N);
  for (std::size_t i = 0; i < N; ++i) {
    a[i] = 10.0 + (i == 3 ? 0.6 : 0.3);
    b[i] = 10.0;
    speed[i] = 8.0 + 0.02 * static_cast<double>(i);
  }
  s.addEvent("main1_full", a);
  s.addEvent("main4_full", b);
  s.outputs = {"landing.speed"};
  s.output_units = {"m/s"};
  s.output_values = {speed};
  s.status.assign(N, kOk);
  s.status[7] = kFailed;
  s.dispersion_text =
      "[[requirement]]\nname = \"lead-lag\"\nquantity = \"main1_full - main4_full\"\nwithin = 0.5\nprobability = 0.9\n"
      "[[requirement]]\nquantity = \"landing.speed\"\nmax = 9.0\nprobability = 0.9\nconfidence = 0.9\n";
  const std::string path = tempPath("req_study.h5");
  test::writeSyntheticStudy(path, s);
  return path;
}

}  // namespace

TEST(Requirements, TheStudysStatisticsHoldThemAndCheckExitsOneWhenOneIsNotMet) {
  const std::string path = requirementStudy();
  {
    const h5::Handle f = openStudy(path, StudyAccess::ReadOnly);
    const std::string g = std::string(layout::kStatisticsRequirements) + "/";
    EXPECT_EQ(h5::readStrings(f.id(), g + layout::kRequirementName),
              (std::vector<std::string>{"lead-lag", "landing.speed <= 9"}));
    const std::vector<double> k = h5::readDoubles(f.id(), g + layout::kRequirementViolations);
    EXPECT_EQ(k, (std::vector<double>{2.0, 50.0}));  // lead-lag: run 3 (0.6 s) and the failed run 7
    const std::vector<double> n = h5::readDoubles(f.id(), g + layout::kRequirementRuns);
    EXPECT_EQ(n, (std::vector<double>{100.0, 100.0}));
    // Speeds above 9: i = 51 … 99 (49 runs; 8 + 0.02·50 = 9 is inside) and the failed run 7.
    EXPECT_EQ(h5::readDoubles(f.id(), g + layout::kRequirementOutside)[1], 49.0);
    EXPECT_EQ(h5::readStrings(f.id(), g + layout::kRequirementVerdict), (std::vector<std::string>{"met", "NOT MET"}));
    EXPECT_NEAR(h5::readDoubles(f.id(), g + layout::kRequirementUpper)[0], clopperPearsonUpper(2, 100, 0.95), 1e-15);
  }
  CliResult r = runPpsim("check " + path);
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("lead-lag"));
  EXPECT_THAT(r.out, HasSubstr("2 of 100 runs violate it (1 outside, 1 failed, 0 not reached)"));
  EXPECT_THAT(r.out, HasSubstr("-> NOT MET"));
  EXPECT_THAT(r.out, HasSubstr("requirements: 2, 1 NOT MET (exit 1)"));
  // A requirements file of its own, checked beside the study's: met, and bad names exit 2.
  const std::string extra = tempPath("extra.toml");
  test::writeText(extra, "[[requirement]]\nquantity = \"main4_full\"\nmin = 9\nmax = 11\n");
  r = runPpsim("check " + path + " --requirements " + extra);
  EXPECT_THAT(r.out, HasSubstr("requirements: 3, 2 NOT MET (exit 1)"));  // a hard bound, and the failed run 7
  test::writeText(extra, "[[requirement]]\nquantity = \"main4_full\"\nmin = 9\nmax = 11\nfailed_runs = \"exclude\"\n");
  r = runPpsim("check " + path + " --requirements " + extra);
  EXPECT_THAT(r.out, HasSubstr("0 of 99 runs violate it"));
  EXPECT_THAT(r.out, HasSubstr("requirements: 3, 1 NOT MET (exit 1)"));
  test::writeText(extra, "[[requirement]]\nquantity = \"main5_full\"\nmax = 11\n");
  r = runPpsim("check " + path + " --requirements " + extra);
  EXPECT_EQ(r.code, 2) << r.out << r.err;
  EXPECT_THAT(r.err, HasSubstr("extra.toml:1:1: requirement[0].quantity: expected a key time"));
}

// The shipped requirements of the HCADS studies name quantities of the HCADS model (key times, outputs), as
// `ppsim mc` checks a dispersion file's before it runs.
TEST(Requirements, TheShippedHcadsRequirementsNameQuantitiesOfTheModel) {
  const std::string src = PPSIM_SOURCE_DIR;
  const StudyDefinition def = makeStudy(src + "/configs/hcads.toml", src + "/configs/hcads_dispersion.toml", 1, 2);
  std::vector<Requirement> reqs = readRequirementsFile(src + "/configs/hcads_requirements.toml");
  std::vector<std::string> events, phases;
  for (const Event& e : def.view.model.events) events.push_back(e.name);
  for (const Phase& p : def.phases) phases.push_back(p.name);
  resolveRequirements(reqs, events, phases, def.output_names);
  ASSERT_EQ(reqs.size(), 7u);
  EXPECT_EQ(reqs[0].terms[0].kind, QuantityKind::Output);   // landing.speed
  EXPECT_EQ(reqs[6].terms[1].kind, QuantityKind::KeyTime);  // main4_full
  for (const Requirement& q : reqs) EXPECT_TRUE(q.probability.has_value()) << q.name;
}

// `ppsim mc` checks a dispersion file's requirements against the model before any run: a name that is not a
// key time, phase or output of it is bad input, located, and no study file is made.
TEST(Requirements, McRefusesAnUnknownQuantityBeforeItRuns) {
  const std::string src = PPSIM_SOURCE_DIR, disp = tempPath("req.disp.toml"), out = tempPath("req_refused.h5");
  std::filesystem::remove(out);
  test::writeText(disp, test::slurp(src + "/tests/configs/mc/bungee.disp.toml") +
                            "\n[[requirement]]\nquantity = \"cord.peak_tensoin\"\nmax = 2000\n");
  const CliResult r = runPpsim("mc " + src + "/tests/configs/mc/bungee_fast.toml --dispersions " + disp +
                               " --runs 4 --seed 1 --out " + out + " -q");
  EXPECT_EQ(r.code, 2) << r.out << r.err;
  EXPECT_THAT(r.err, HasSubstr("req.disp.toml:34:1: requirement[0].quantity: expected a key time, phase (\"phase:<name>\") or "
                               "output of the study, found \"cord.peak_tensoin\" (did you mean 'cord.peak_tension'?)"));
  EXPECT_FALSE(std::filesystem::exists(out));
}
