// ppsim calibrate (analysis/calibrate): parameters recovered from drops simulated with known values (exactly
// without noise; within 3 standard errors with noise, over several seeds), an unidentifiable parameter named,
// bounds kept, the per-drop reconstructions and their dispersion file, bit-identical fits for 1 and 2 threads,
// and bad input as located errors. The drops are made by an independent path: the model with the true
// values set through a dispersion file of constants, run by the study's executeRun.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "analysis/calibrate/calibrate.hpp"
#include "core/errors.hpp"
#include "tests/support/cli_run.hpp"

using namespace ppsim;
using ppsim::test::slurp;

namespace {

const std::string kSrc = PPSIM_SOURCE_DIR;
const std::string kContact = kSrc + "/tests/configs/calib/contact_pair.toml";
const std::string kReefed = kSrc + "/tests/configs/calib/reefed_drop.toml";

std::string g17(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

struct TrueSet {
  std::vector<std::pair<std::string, double>> values;  // key path, value (parameters and conditions)
};

// The measured quantities of one drop: every event's time and the named outputs, from the model with `set`.
std::vector<std::pair<std::string, double>> simulateDrop(const std::string& model_path, const TrueSet& set,
                                                         const std::vector<std::string>& outputs) {
  std::string disp;
  for (const auto& [path, v] : set.values)
    disp += "[[dispersion]]\npath = \"" + path + "\"\ndistribution = \"constant\"\nvalue = " + g17(v) + "\n";
  const StudyDefinition def = makeStudyFromStrings(slurp(model_path), model_path, disp, "truth.toml", 1, 1);
  const RunResult r = executeRun(def, 0, def.spec.nominalValues(), RunOptions{});
  EXPECT_TRUE(r.ok) << r.reason;
  std::vector<std::pair<std::string, double>> out;
  for (const KeyTime& kt : r.key_times) out.emplace_back(kt.name, kt.time);
  for (const std::string& o : outputs)
    for (std::size_t k = 0; k < def.output_names.size(); ++k)
      if (def.output_names[k] == o) out.emplace_back(o, r.outputs[k]);
  return out;
}

// A drop-test CSV (drop_id,event,value) with Gaussian noise of sigma_time on key times, sigma_other on the rest.
std::string testCsv(const std::vector<std::string>& ids, const std::vector<std::vector<std::pair<std::string, double>>>& drops,
                    double sigma_time = 0.0, double sigma_other = 0.0, unsigned seed = 0) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> z(0.0, 1.0);
  std::string csv = "drop_id,event,value\n";
  for (std::size_t d = 0; d < ids.size(); ++d)
    for (const auto& [name, v] : drops[d]) {
      const double s = name.find('.') == std::string::npos ? sigma_time : sigma_other;
      csv += ids[d] + "," + name + "," + g17(v + s * z(rng)) + "\n";
    }
  return csv;
}

const char* kContactFit = R"(
[[parameter]]
path = "contact[bump].stiffness"
min = 100.0
max = 1e5

[[parameter]]
path = "contact[bump].damping"
min = 0.0
max = 500.0

[[parameter]]
path = "contact[bump].exponent"
min = 1.0
max = 3.0

[[target]]
event = "*"
sigma = 0.002

[[target]]
output = "ball_*.final_speed"
sigma = 0.002

[solver]
function_tolerance = 1e-10
parameter_tolerance = 1e-10
)";

const std::vector<std::string> kSpeeds{"ball_a.final_speed", "ball_b.final_speed"};
const std::vector<double> kApproach{-3.0, -4.0, -5.0};
const std::vector<std::string> kDropIds{"D1", "D2", "D3"};
constexpr double kK = 6500.0, kD = 28.0, kN = 1.35;

std::string conditionsCsv() {
  std::string c = "drop_id,path,value\n";
  for (std::size_t d = 0; d < kDropIds.size(); ++d) c += kDropIds[d] + ",body[ball_b].velocity[1]," + g17(kApproach[d]) + "\n";
  return c;
}

// The three drops (approach speeds kApproach) with the parameter set (K, D, n) of each.
std::vector<std::vector<std::pair<std::string, double>>> contactDrops(const std::vector<std::vector<double>>& sets) {
  std::vector<std::vector<std::pair<std::string, double>>> out;
  for (std::size_t d = 0; d < kApproach.size(); ++d)
    out.push_back(simulateDrop(kContact,
                               {{{"contact[bump].stiffness", sets[d][0]},
                                 {"contact[bump].damping", sets[d][1]},
                                 {"contact[bump].exponent", sets[d][2]},
                                 {"body[ball_b].velocity[1]", kApproach[d]}}},
                               kSpeeds));
  return out;
}
std::vector<std::vector<std::pair<std::string, double>>> contactDrops(double K, double D, double n) {
  return contactDrops({{K, D, n}, {K, D, n}, {K, D, n}});
}

struct Problem {
  StudyDefinition model;
  calib::FitSpec spec;
  calib::Conditions cond;
};

Problem setup(const std::string& model_path, const std::string& fit_text, const std::string& cond_csv) {
  Problem s;
  s.model = calib::loadModelDefinition(model_path);
  s.spec = calib::loadFitString(fit_text, "fit.toml", s.model);
  if (!cond_csv.empty()) s.cond = calib::parseConditionsCsv(cond_csv, "cond.csv", s.model.config_root);
  return s;
}

calib::Calibration run(const Problem& s, const std::string& csv, bool per_drop = false, int threads = 2) {
  const analysis::TestData td = analysis::parseTestCsv(csv, "tests.csv");
  calib::Options o;
  o.per_drop = per_drop;
  o.threads = threads;
  return calib::calibrate(s.model, s.spec, td, s.cond, o);
}

std::string configErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no ConfigError)";
}

}  // namespace

TEST(CalibrateContact, RecoversKDnExactlyFromTheNominalStart) {
  const Problem s = setup(kContact, kContactFit, conditionsCsv());
  ASSERT_EQ(s.spec.targets.size(), 6u);  // 4 events, 2 speeds
  const calib::Calibration c = run(s, testCsv(kDropIds, contactDrops(kK, kD, kN)));
  ASSERT_EQ(c.fits.size(), 1u);
  const calib::FitResult& f = c.fits[0];
  EXPECT_EQ(f.status, "converged") << f.solver_report;
  EXPECT_TRUE(f.identified);
  EXPECT_NEAR(f.value[0] / kK, 1.0, 1e-4);
  EXPECT_NEAR(f.value[1] / kD, 1.0, 1e-4);
  EXPECT_NEAR(f.value[2] / kN, 1.0, 1e-4);
  EXPECT_EQ(f.start, (std::vector<double>{5000.0, 20.0, 1.5}));
  EXPECT_LT(f.cost_history.back(), 1e-8 * f.cost_history.front());
  for (const std::string& v : f.verdict) EXPECT_EQ(v, "identified");
  EXPECT_GT(c.simulations, 0u);
  EXPECT_EQ(c.simulations, f.simulations);
  std::printf("recovery: %d iterations, %zu simulations\n", f.iterations, f.simulations);
}

TEST(CalibrateContact, WithNoiseEachParameterIsWithinThreeStandardErrors) {
  const Problem s = setup(kContact, kContactFit, conditionsCsv());
  const auto drops = contactDrops(kK, kD, kN);
  const std::vector<double> truth{kK, kD, kN};
  int within_one = 0, total = 0;
  for (unsigned seed = 1; seed <= 6; ++seed) {
    const calib::Calibration c = run(s, testCsv(kDropIds, drops, 0.002, 0.002, seed));
    const calib::FitResult& f = c.fits[0];
    ASSERT_EQ(f.status, "converged") << f.solver_report;
    std::printf("seed %u: %d iterations, %zu simulations\n", seed, f.iterations, f.simulations);
    for (std::size_t j = 0; j < 3; ++j) {
      ASSERT_TRUE(std::isfinite(f.std_error[j]));
      EXPECT_LT(f.std_error[j], 0.2 * truth[j]) << "the noise must be small enough for the test to say something";
      EXPECT_LE(std::abs(f.value[j] - truth[j]), 3.0 * f.std_error[j]) << "seed " << seed << " parameter " << j;
      within_one += std::abs(f.value[j] - truth[j]) <= f.std_error[j] ? 1 : 0;
      ++total;
    }
    EXPECT_GT(f.residual_variance, 0.2);  // the noise's σ is the targets' σ: s² near 1
    EXPECT_LT(f.residual_variance, 3.0);
    for (Eigen::Index i = 0; i < 3; ++i) EXPECT_NEAR(f.correlation(i, i), 1.0, 1e-12);
  }
  // About 68 % of the errors fall within one standard error; 18 draws: at least 6 (a binomial 1 % tail).
  EXPECT_GE(within_one, 6) << within_one << " of " << total;
}

TEST(CalibrateContact, ThreadCountDoesNotChangeABit) {
  const Problem s = setup(kContact, kContactFit, conditionsCsv());
  const std::string csv = testCsv(kDropIds, contactDrops(kK, kD, kN), 0.002, 0.002, 3);
  const calib::Calibration a = run(s, csv, false, 1), b = run(s, csv, false, 2);
  EXPECT_EQ(a.fits[0].value, b.fits[0].value);
  EXPECT_EQ(a.fits[0].std_error, b.fits[0].std_error);
  EXPECT_EQ(a.fits[0].cost_history, b.fits[0].cost_history);
  EXPECT_EQ(a.simulations, b.simulations);
}

TEST(CalibrateContact, AParameterThatMovesNoTargetStopsTheFitAndIsNamed) {
  // ball_a's inertia: the spheres never rotate, so no target moves with it.
  const std::string fit =
      std::string(kContactFit) + "\n[[parameter]]\npath = \"body[ball_a].inertia[0]\"\nmin = 1.0\nmax = 10.0\n";
  const Problem s = setup(kContact, fit, conditionsCsv());
  const calib::Calibration c = run(s, testCsv(kDropIds, contactDrops(kK, kD, kN)));
  const calib::FitResult& f = c.fits[0];
  EXPECT_EQ(f.status, "stopped: unidentifiable at the start values");
  EXPECT_FALSE(f.identified);
  EXPECT_FALSE(c.ok());
  EXPECT_EQ(f.verdict[3], "not identified: moves no target");
  for (std::size_t j = 0; j < 3; ++j) EXPECT_EQ(f.verdict[j], "identified");
  ASSERT_EQ(f.null_combinations.size(), 1u);
  EXPECT_NE(f.null_combinations[0].find("body[ball_a].inertia[0]"), std::string::npos);
  EXPECT_EQ(f.value, f.start);  // not fitted
  EXPECT_TRUE(std::isinf(f.std_error[3]));
}

TEST(CalibrateContact, BoundsHoldAndAStartOutsideThemIsAnError) {
  // The true K = 6500 is above max: the fit ends on the bound, every value inside.
  std::string fit = kContactFit;
  fit.replace(fit.find("max = 1e5"), 9, "max = 6000.0");
  fit.replace(fit.find("[solver]"), 8, "[solver]\nmax_iterations = 12");  // the optimum is on the bound: no need to polish
  const Problem s = setup(kContact, fit, conditionsCsv());
  const calib::Calibration c = run(s, testCsv(kDropIds, contactDrops(kK, kD, kN)));
  const calib::FitResult& f = c.fits[0];
  for (std::size_t j = 0; j < 3; ++j) {
    EXPECT_GE(f.value[j], s.spec.parameters[j].lower);
    EXPECT_LE(f.value[j], s.spec.parameters[j].upper);
  }
  EXPECT_EQ(f.value[0], 6000.0);
  EXPECT_NE(f.verdict[0].find("at a bound"), std::string::npos) << f.verdict[0];
  std::string bad = kContactFit;
  bad.replace(bad.find("min = 1.0"), 9, "min = 1.0\nstart = 3.5");
  const std::string e = configErrorOf([&] { (void)setup(kContact, bad, ""); });
  EXPECT_NE(e.find("fit.toml:15:9: parameter[2].start: expected a start value inside [min, max] = [1, 3]"), std::string::npos)
      << e;
}

TEST(CalibrateContact, PerDropRecoversEachOfThreeParameterSets) {
  const std::vector<std::vector<double>> sets{{4000.0, 15.0, 1.3}, {6500.0, 28.0, 1.35}, {9000.0, 40.0, 1.6}};
  const auto drops = contactDrops(sets);
  const Problem s = setup(kContact, kContactFit, conditionsCsv());
  const calib::Calibration c = run(s, testCsv(kDropIds, drops), true);
  ASSERT_EQ(c.fits.size(), 3u);
  for (std::size_t d = 0; d < 3; ++d) {
    EXPECT_EQ(c.fits[d].name, kDropIds[d]);
    EXPECT_EQ(c.fits[d].status, "converged") << c.fits[d].solver_report;
    for (std::size_t j = 0; j < 3; ++j)
      EXPECT_NEAR(c.fits[d].value[j] / sets[d][j], 1.0, 1e-4) << "drop " << d << " parameter " << j;
  }
  // The dispersion file: loads against the model, its means and σ those of the reconstructions.
  const std::string text = calib::dispersionText(c);
  const DispersionSpec disp = loadDispersionString(text, "disp.toml", s.model.config_root);
  ASSERT_EQ(disp.parameters.size(), 3u);
  for (std::size_t j = 0; j < 3; ++j) {
    double mean = 0.0, ss = 0.0;
    for (std::size_t d = 0; d < 3; ++d) mean += c.fits[d].value[j] / 3.0;
    for (std::size_t d = 0; d < 3; ++d) ss += (c.fits[d].value[j] - mean) * (c.fits[d].value[j] - mean);
    const double sd = std::sqrt(ss / 2.0);
    EXPECT_EQ(disp.parameters[j].name, s.spec.parameters[j].name);
    EXPECT_NEAR(ppsim::mean(disp.parameters[j].distribution), mean, 1e-9 * mean);
    EXPECT_NEAR(std::sqrt(variance(disp.parameters[j].distribution)), sd, 1e-9 * sd);
  }
  EXPECT_NE(text.find("# n = 3 drops (D1 "), std::string::npos) << text;
  ASSERT_EQ(disp.groups.size(), 1u);
  EXPECT_EQ(disp.groups[0].columns.size(), 3u);
}

TEST(CalibrateReefed, RecoversTwoFillConstantsAndADragAreaExactly) {
  const char* fit = R"(
[[parameter]]
path = "parachute[main].fill_constant"
min = 1.0
max = 20.0

[[parameter]]
path = "parachute[main].reef[0].fill_constant"
min = 0.5
max = 10.0

[[parameter]]
path = "parachute[main].reef[0].drag_area"
min = 2.0
max = 30.0

[[target]]
event = "*"
sigma = 0.01

[[target]]
output = "payload.final_y"
sigma = 0.01

[[target]]
output = "payload.final_speed"
sigma = 0.01

[solver]
function_tolerance = 1e-10
parameter_tolerance = 1e-10
)";
  const std::vector<std::string> outs{"payload.final_y", "payload.final_speed"};
  std::vector<std::vector<std::pair<std::string, double>>> drops;
  const std::vector<double> release{26.0, 32.0};
  std::string cond = "drop_id,path,value\n";
  for (std::size_t d = 0; d < release.size(); ++d) {
    drops.push_back(simulateDrop(kReefed,
                                 {{{"parachute[main].fill_constant", 7.0},
                                   {"parachute[main].reef[0].fill_constant", 2.5},
                                   {"parachute[main].reef[0].drag_area", 9.5},
                                   {"initial.velocity[0]", release[d]}}},
                                 outs));
    cond += kDropIds[d] + ",initial.velocity[0]," + g17(release[d]) + "\n";
  }
  const Problem s = setup(kReefed, fit, cond);
  const calib::Calibration c = run(s, testCsv({"D1", "D2"}, drops));
  const calib::FitResult& f = c.fits[0];
  EXPECT_EQ(f.status, "converged") << f.solver_report;
  EXPECT_TRUE(f.identified);
  EXPECT_NEAR(f.value[0] / 7.0, 1.0, 1e-4);
  EXPECT_NEAR(f.value[1] / 2.5, 1.0, 1e-4);
  EXPECT_NEAR(f.value[2] / 9.5, 1.0, 1e-4);
  std::printf("reefed recovery: %d iterations, %zu simulations\n", f.iterations, f.simulations);
}

TEST(CalibrateInput, BadInputIsALocatedError) {
  const StudyDefinition model = calib::loadModelDefinition(kContact);
  const auto fitError = [&](const std::string& text) {
    return configErrorOf([&] { (void)calib::loadFitString(text, "fit.toml", model); });
  };
  EXPECT_NE(fitError("[[parameter]]\npath = \"contact[bumpp].stiffness\"\n[[target]]\nevent = \"a_half\"\nsigma = 1.0\n")
                .find("fit.toml:2:8: parameter[0].path: expected"),
            std::string::npos);
  const std::string unknown_event =
      fitError("[[parameter]]\npath = \"contact[bump].stiffness\"\n[[target]]\nevent = \"a_halff\"\nsigma = 1.0\n");
  EXPECT_NE(unknown_event.find("fit.toml:4:9: target[0].event: expected the name of an event of the model (a key time) (a_half"),
            std::string::npos)
      << unknown_event;
  EXPECT_NE(unknown_event.find("did you mean 'a_half'"), std::string::npos);
  EXPECT_NE(fitError("[[parameter]]\npath = \"contact[bump].stiffness\"\n[[target]]\nevent = \"a_half\"\n")
                .find("target[0]: expected exactly one of sigma"),
            std::string::npos);
  // Fewer measurements than parameters: one drop, two targets, three parameters.
  std::string two_targets = kContactFit;
  two_targets.replace(two_targets.find("event = \"*\""), 11, "event = \"a_half\"");
  two_targets.replace(two_targets.find("ball_*"), 6, "ball_a");
  const Problem s = setup(kContact, two_targets, "");
  const std::string few = configErrorOf([&] { (void)run(s, "drop_id,event,value\nD1,a_half,0.2\nD1,ball_a.final_speed,2\n"); });
  EXPECT_NE(
      few.find(
          "fit.toml: fit \"joint\": expected at least as many measurements as parameters (3), found 2 (1 drop(s) × 2 target(s))"),
      std::string::npos)
      << few;
  // A drop with no value for a target.
  const Problem s2 = setup(kContact, kContactFit, "");
  const std::string missing = configErrorOf([&] { (void)run(s2, "drop_id,event,value\nD1,a_half,0.2\n"); });
  EXPECT_NE(missing.find("tests.csv:2:1: drop \"D1\": expected a value for the target \"b_slow\""), std::string::npos) << missing;
  // A NaN in the tests.
  const std::string nan = configErrorOf([&] { (void)analysis::parseTestCsv("drop_id,event,value\nD1,a_half,nan\n", "t.csv"); });
  EXPECT_NE(nan.find("t.csv:2:11: value: expected a finite number"), std::string::npos) << nan;
  // Conditions: an unknown key path, a drop the tests do not have.
  const std::string cond = configErrorOf(
      [&] { (void)calib::parseConditionsCsv("drop_id,path,value\nD1,body[ball_c].mass,3\n", "c.csv", model.config_root); });
  EXPECT_NE(cond.find("c.csv:2:4: path \"body[ball_c].mass\": expected"), std::string::npos) << cond;
}

// --- The command line: exit codes, nothing written on bad input, the written model and dispersion file ---

namespace {

using ppsim::test::runPpsim;
using ppsim::test::tempPath;
using ppsim::test::writeText;

struct CliFiles {
  std::string fit, tests, cond, out;
};

CliFiles contactFiles(const std::vector<std::vector<double>>& sets) {
  CliFiles f{tempPath("fit.toml"), tempPath("tests.csv"), tempPath("cond.csv"), tempPath("calib.h5")};
  writeText(f.fit, kContactFit);
  const auto drops = contactDrops(sets);
  writeText(f.tests, "# ILLUSTRATIVE: simulated drops\n" + testCsv(kDropIds, drops));
  writeText(f.cond, conditionsCsv());
  return f;
}

}  // namespace

TEST(CalibrateCli, BadInputExitsTwoAndWritesNothing) {
  const CliFiles f = contactFiles({{kK, kD, kN}, {kK, kD, kN}, {kK, kD, kN}});
  const std::string base = kContact + " --tests " + f.tests + " --conditions " + f.cond + " --out " + f.out;
  const std::string bad_fit = tempPath("bad_fit.toml");
  writeText(bad_fit, std::string(kContactFit) + "\n[[target]]\nevent = \"splash\"\nsigma = 1.0\n");
  const auto r1 = runPpsim("calibrate " + base + " --fit " + bad_fit);
  EXPECT_EQ(r1.code, 2) << r1.err;
  EXPECT_NE(r1.err.find(bad_fit + ":30:9: target[2].event: expected the name of an event"), std::string::npos) << r1.err;
  const auto r2 = runPpsim("calibrate " + base + " --fit " + f.fit + " --write-dispersions " + tempPath("d.toml"));
  EXPECT_EQ(r2.code, 2);
  EXPECT_NE(r2.err.find("--write-dispersions: expected --per-drop"), std::string::npos) << r2.err;
  const std::string nan_tests = tempPath("nan.csv");
  writeText(nan_tests, "drop_id,event,value\nD1,a_half,NaN\n");
  const auto r3 = runPpsim("calibrate " + kContact + " --tests " + nan_tests + " --fit " + f.fit + " --out " + f.out);
  EXPECT_EQ(r3.code, 2);
  EXPECT_NE(r3.err.find(nan_tests + ":2:11: value: expected a finite number"), std::string::npos) << r3.err;
  EXPECT_FALSE(std::filesystem::exists(f.out));
  EXPECT_FALSE(std::filesystem::exists(f.out + ".partial"));
}

TEST(CalibrateCli, TheFittedModelAndTheDispersionFileWork) {
  // Joint: the written model holds the fitted values (and loads).
  const CliFiles f = contactFiles({{kK, kD, kN}, {kK, kD, kN}, {kK, kD, kN}});
  const std::string fitted = tempPath("fitted.toml");
  const auto r = runPpsim("calibrate " + kContact + " --tests " + f.tests + " --fit " + f.fit + " --conditions " + f.cond +
                          " --out " + f.out + " --write-model " + fitted + " --threads 2");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("ILLUSTRATIVE"), std::string::npos);
  EXPECT_NE(r.out.find("every fit converged, every parameter identified"), std::string::npos) << r.out;
  const StudyDefinition m = calib::loadModelDefinition(fitted);
  EXPECT_NEAR(*m.config_root["contact"][0]["stiffness"].value<double>() / kK, 1.0, 1e-4);
  EXPECT_NEAR(*m.config_root["contact"][0]["exponent"].value<double>() / kN, 1.0, 1e-4);
  EXPECT_NE(slurp(fitted).find("# ILLUSTRATIVE test data"), std::string::npos);
  // Per drop: the dispersion file runs in ppsim mc.
  const CliFiles g = contactFiles({{4000.0, 15.0, 1.3}, {6500.0, 28.0, 1.35}, {9000.0, 40.0, 1.6}});
  const std::string disp = tempPath("calibrated.disp.toml"), study = tempPath("study.h5");
  const auto p = runPpsim("calibrate " + kContact + " --tests " + g.tests + " --fit " + g.fit + " --conditions " + g.cond +
                          " --per-drop --out " + g.out + " --write-dispersions " + disp + " -q");
  ASSERT_EQ(p.code, 0) << p.err;
  const auto mc = runPpsim("mc " + kContact + " --dispersions " + disp + " --runs 5 --seed 2 --out " + study + " --threads 2");
  EXPECT_EQ(mc.code, 0) << mc.out << mc.err;
  EXPECT_TRUE(std::filesystem::exists(study));
  // The report's calibration section: every fit, its parameters and its residuals.
  const std::string dir = ::testing::TempDir() + "/CalibrateCli_calibration_report";
  std::filesystem::remove_all(dir);  // a directory: tempPath removes files only
  const auto rep = runPpsim("report " + study + " -o " + dir + " --calibration " + g.out);
  ASSERT_EQ(rep.code, 0) << rep.err;
  const std::string page = slurp(dir + "/report.html");
  EXPECT_NE(page.find("<h2 id=\"calibration\">Calibration</h2>"), std::string::npos);
  for (const std::string& d : kDropIds)
    EXPECT_NE(page.find("<h3>Fit " + d + " (1 drop(s)): converged</h3>"), std::string::npos) << d;
  EXPECT_NE(page.find("contact[bump].exponent"), std::string::npos);
  EXPECT_NE(page.find("ILLUSTRATIVE"), std::string::npos);
  EXPECT_EQ(runPpsim("report " + study + " -o " + dir + " --calibration " + study).code, 2);  // a study is not a calibration
}

// ppsim itself does not link Ceres: `ppsim calibrate` execs ppsim-calibrate, found at PPSIM_CALIBRATE_RELPATH from
// ppsim's own directory (app/cmd_calibrate.cpp). A ppsim without it (a copy of the executable alone) still lists and
// explains the command, and running it says what is missing, exit 127; a file there that cannot run gives 126.
TEST(CalibrateCli, AMissingOrBrokenCalibrationProgramIsReported) {
  namespace fs = std::filesystem;
  const fs::path root = fs::path(::testing::TempDir()) / "CalibrateCli_program";
  fs::remove_all(root);
  fs::create_directories(root / "bin");
  fs::copy_file(ppsim::test::ppsimPath(), root / "bin/ppsim");
  const std::string ppsim = (fs::canonical(root) / "bin/ppsim").string();
  const auto top = ppsim::test::runShell(ppsim + " --help");
  EXPECT_EQ(top.code, 0) << top.err;
  EXPECT_NE(top.out.find("calibrate"), std::string::npos) << top.out;
  const auto help = ppsim::test::runShell(ppsim + " calibrate --help");
  EXPECT_EQ(help.code, 0) << help.err;
  EXPECT_NE(help.out.find("--write-dispersions"), std::string::npos) << help.out;
  const auto usage = ppsim::test::runShell(ppsim + " calibrate " + kContact + " --threads 0 --tests t.csv --fit f.toml");
  EXPECT_EQ(usage.code, 2) << usage.err;  // the command line is still checked by ppsim itself
  const std::string cmd = ppsim + " calibrate " + kContact + " --tests t.csv --fit f.toml";
  const std::string program = (fs::path(ppsim).parent_path() / PPSIM_CALIBRATE_RELPATH).lexically_normal().string();
  const auto missing = ppsim::test::runShell(cmd);
  EXPECT_EQ(missing.code, 127) << missing.err;
  EXPECT_NE(missing.err.find("ppsim: calibrate: the calibration program " + program + " is missing"), std::string::npos)
      << missing.err;
  fs::create_directories(fs::path(program).parent_path());
  writeText(program, "not a program\n");
  fs::permissions(program, fs::perms::owner_read | fs::perms::owner_write);
  const auto not_executable = ppsim::test::runShell(cmd);
  EXPECT_EQ(not_executable.code, 126) << not_executable.err;
  EXPECT_NE(not_executable.err.find("cannot run the calibration program " + program + ": Permission denied"), std::string::npos)
      << not_executable.err;
  fs::permissions(program, fs::perms::owner_all);
  const auto not_a_program = ppsim::test::runShell(cmd);
  EXPECT_EQ(not_a_program.code, 126) << not_a_program.err;
  EXPECT_NE(not_a_program.err.find("cannot run the calibration program " + program + ": Exec format error"), std::string::npos)
      << not_a_program.err;
  fs::remove_all(root);
}
