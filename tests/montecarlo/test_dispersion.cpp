// Dispersion files (montecarlo/dispersion.cpp, docs/dispersions.md) and key paths into a model config.
// Malformed files: every file in tests/configs/bad_dispersion/ is a dispersion of
// tests/configs/mc/bungee.toml with one defect on the line marked "# defect"; loading it must throw a
// ConfigError "<file>:<line>:<col>: <key.path>: expected <X>, found <Y>" with the line and column of
// that line, and the file must load once the line is replaced by its fix.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "core/config/table.hpp"
#include "core/errors.hpp"
#include "montecarlo/dispersion.hpp"
#include "montecarlo/key_path.hpp"
#include "montecarlo/study.hpp"
#include "tests/support/files.hpp"

using namespace ppsim;
using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

namespace {

const std::string kSrc = PPSIM_SOURCE_DIR;
const std::string kBadDir = kSrc + "/tests/configs/bad_dispersion/";
const std::string kModelPath = kSrc + "/tests/configs/mc/bungee.toml";

const toml::table& model() {
  static const toml::table t = toml::parse(test::slurp(kModelPath), kModelPath);
  return t;
}

// A model with arrays of tables to match names in.
const char* kCluster = R"(
[simulation]
end_time = 1.0
[environment.wind]
profile = [[0.0, 1.0, 0.0], [100.0, 5.0, 1.0]]
[[virtual_body]]
name = "payload"
type = "cartesian"
[[virtual_body]]
name = "riser1"
parent = "payload"
type = "cable"
q = [0.0, 10.0, 5.0]
[[body]]
name = "payload"
virtual_body = "payload"
mass = 1000.0
position = [0.0, 100.0, 0.0]
[[body]]
name = "main1"
virtual_body = "riser1"
mass = 20.0
[[body]]
name = "main2"
virtual_body = "riser1"
mass = 21
com = [0.0, 1.0, 0.0]
[[body]]
name = "drogue"
virtual_body = "riser1"
mass = 2.0
com = [0.0, 2.0, 0.0]
)";

}  // namespace

TEST(KeyPath, WildcardsGiveOneParameterPerMatchNamedConcretely) {
  const toml::table t = toml::parse(kCluster);
  const auto keys = resolveKeyPath(t, "body[main*].mass");
  ASSERT_EQ(keys.size(), 2u);
  EXPECT_EQ(keys[0].name, "body[main1].mass");
  EXPECT_EQ(keys[1].name, "body[main2].mass");
  EXPECT_EQ(keys[0].value, 20.0);
  EXPECT_EQ(keys[1].value, 21.0);
  EXPECT_TRUE(keys[1].integer);
  EXPECT_EQ(keys[0].generic, "body.mass");
  EXPECT_EQ(resolveKeyPath(t, "body[*].mass").size(), 4u);
  EXPECT_EQ(resolveKeyPath(t, "body[main?].mass").size(), 2u);
  EXPECT_EQ(resolveKeyPath(t, "body[?ain1].mass")[0].name, "body[main1].mass");
  // Elements: by index, by position in an array of tables, every element of a vector.
  EXPECT_EQ(resolveKeyPath(t, "body[payload].position[1]")[0].value, 100.0);
  EXPECT_EQ(resolveKeyPath(t, "body[3].mass")[0].value, 2.0);
  EXPECT_EQ(resolveKeyPath(t, "environment.wind.profile[1][2]")[0].value, 1.0);
  EXPECT_EQ(resolveKeyPath(t, "environment.wind.profile[1][2]")[0].component, 2);
  const auto q = resolveKeyPath(t, "virtual_body[riser1].q[*]");
  ASSERT_EQ(q.size(), 3u);
  EXPECT_EQ(q[1].name, "virtual_body[riser1].q[1]");
  EXPECT_EQ(q[1].vgc_type, "cable");
  EXPECT_TRUE(globMatch("a*b?c", "axxbyc"));
  EXPECT_FALSE(globMatch("a*b?c", "axxbc"));
}

TEST(KeyPath, SettingAValueChangesOnlyThatNumber) {
  toml::table t = toml::parse(kCluster);
  const auto k = resolveKeyPath(t, "environment.wind.profile[1][2]")[0];
  setKeyValue(t, k.steps, 2.5);
  EXPECT_EQ(resolveKeyPath(t, "environment.wind.profile[1][2]")[0].value, 2.5);
  EXPECT_EQ(resolveKeyPath(t, "environment.wind.profile[1][1]")[0].value, 5.0);
  const auto m = resolveKeyPath(t, "body[main2].mass")[0];
  setKeyValue(t, m.steps, 22.5);
  EXPECT_EQ(resolveKeyPath(t, "body[main2].mass")[0].value, 22.5);
  EXPECT_EQ(resolveKeyPath(t, "body[main1].mass")[0].value, 20.0);
  EXPECT_NO_THROW((void)loadModelTable(t, "", "set"));
}

TEST(Dispersion, UnitsComeFromTheKeyOrTheFile) {
  const toml::table t = toml::parse(kCluster);
  const std::string disp = R"(
[[dispersion]]
path = "body[main*].mass"
distribution = "normal"
sigma = 0.1
relative = true
[[dispersion]]
path = "virtual_body[riser1].q[*]"
distribution = "normal"
sigma = 1.0
[[dispersion]]
path = "environment.wind.profile[1][*]"
distribution = "normal"
sigma = 0.5
[[dispersion]]
path = "body[main2].com[0]"
distribution = "normal"
sigma = 0.5
unit = "mm"
)";
  const DispersionSpec s = loadDispersionString(disp, "d.toml", t);
  ASSERT_EQ(s.parameters.size(), 2u + 3u + 3u + 1u);
  EXPECT_EQ(s.units(), (std::vector<std::string>{"kg", "kg", "deg", "m", "deg", "m", "m/s", "m/s", "mm"}));
  EXPECT_EQ(s.parameters[1].name, "body[main2].mass");
}

TEST(Dispersion, RelativeSamplesMultiplyTheNominalAndAbsoluteOnesReplaceIt) {
  const toml::table t = toml::parse(kCluster);
  const std::string disp = R"(
[[dispersion]]
path = "body[main*].mass"
distribution = "uniform"
min = 0.9
max = 1.1
relative = true
[[dispersion]]
path = "body[payload].mass"
distribution = "normal"
sigma = 10.0
)";
  const DispersionSpec s = loadDispersionString(disp, "d.toml", t);
  // u = 0.25 of uniform(0.9, 1.1) is 0.95: 0.95 × each canopy's own nominal; u = Φ(1) is mean + σ.
  const auto v = s.values({0.25, 0.25, normalCdf(1.0)});
  EXPECT_DOUBLE_EQ(v[0], 0.95 * 20.0);
  EXPECT_DOUBLE_EQ(v[1], 0.95 * 21.0);
  EXPECT_NEAR(v[2], 1010.0, 1e-9);
  EXPECT_EQ(s.nominalValues(), (std::vector<double>{20.0, 21.0, 1000.0}));
}

// A model with a string key (a parachute's failure mode), a boolean (an event's enabled) and numbers.
const char* kChoices = R"(
[simulation]
integrator = "dopri5"
[[parachute]]
name = "main1"
failure = "none"
partial_fraction = 0.5
[[parachute]]
name = "main2"
failure = "none"
[[event]]
name = "cutter"
enabled = true
delay = 3.0
)";

TEST(Choices, CategoricalKeepsTheFileOrderAndSetsStringsBooleansAndNumbers) {
  const toml::table t = toml::parse(kChoices);
  const std::string disp = R"(
[sampling]
method = "sobol"
[[dispersion]]
path = "parachute[main*].failure"
distribution = "categorical"
choices = { none = 0.93, skip_reef = 0.05, no_inflation = 0.02 }
[[dispersion]]
path = "event[cutter].enabled"
distribution = "bernoulli"
p = 0.99
[[dispersion]]
path = "parachute[main1].partial_fraction"
distribution = "categorical"
choices = { "0.25" = 1, "0.75" = 3 }
[[dispersion]]
path = "event[cutter].delay"
distribution = "bernoulli"
p = 0.1
)";
  const DispersionSpec s = loadDispersionString(disp, "d.toml", t);
  ASSERT_EQ(s.parameters.size(), 5u);
  const auto& c = std::get<Categorical>(s.parameters[0].distribution);
  EXPECT_EQ(c.labels, (std::vector<std::string>{"none", "skip_reef", "no_inflation"}));  // as written, not sorted
  EXPECT_EQ(c.weights, (std::vector<double>{0.93, 0.05, 0.02}));
  EXPECT_EQ(s.parameters[0].kind, KeyKind::String);
  EXPECT_EQ(s.parameters[0].unit, "1");
  EXPECT_EQ(s.parameters[2].kind, KeyKind::Boolean);
  EXPECT_EQ(s.parameters[2].labels(), (std::vector<std::string>{"false", "true"}));
  EXPECT_EQ(s.parameters[4].labels(), (std::vector<std::string>{"0", "1"}));  // a bernoulli of a number: 0 or 1
  EXPECT_TRUE(s.parameters[3].labels() == (std::vector<std::string>{"0.25", "0.75"}));
  EXPECT_EQ(s.parameters[4].unit, "s");
  // Nominal: the likeliest choice of each.
  EXPECT_EQ(s.nominalValues(), (std::vector<double>{0.0, 0.0, 1.0, 1.0, 0.0}));
  // u past the cumulative 0.93, 0.98: skip_reef, then no_inflation; u <= 0.01: cutter disabled.
  const std::vector<double> v = s.values({0.95, 0.99, 0.005, 0.1, 0.95});
  EXPECT_EQ(v, (std::vector<double>{1.0, 2.0, 0.0, 0.0, 1.0}));
  EXPECT_EQ(s.parameters[1].labelOf(v[1]), "no_inflation");
  toml::table run = t;
  s.apply(run, v);
  EXPECT_EQ(resolveKeyPath(run, "parachute[main1].failure")[0].text, "skip_reef");
  EXPECT_EQ(resolveKeyPath(run, "parachute[main2].failure")[0].text, "no_inflation");
  EXPECT_EQ(resolveKeyPath(run, "event[cutter].enabled")[0].kind, KeyKind::Boolean);
  EXPECT_EQ(resolveKeyPath(run, "event[cutter].enabled")[0].value, 0.0);
  EXPECT_EQ(resolveKeyPath(run, "parachute[main1].partial_fraction")[0].value, 0.25);
  EXPECT_EQ(resolveKeyPath(run, "event[cutter].delay")[0].value, 1.0);
}

TEST(Choices, KeysOfAnotherKindAreLocatedErrors) {
  const toml::table t = toml::parse(kChoices);
  const auto load = [&](const std::string& d) { return [d, &t] { (void)loadDispersionString(d, "d.toml", t); }; };
  EXPECT_THAT(
      load("[[dispersion]]\npath = \"event[cutter].enabled\"\ndistribution = \"uniform\"\nmin = 0\nmax = 1\n"),
      ThrowsMessage<ConfigError>(HasSubstr("d.toml:3:16: dispersion[0].distribution: expected \"bernoulli\" or "
                                           "\"categorical\" for the boolean key event[cutter].enabled, found \"uniform\"")));
  EXPECT_THAT(
      load("[[dispersion]]\npath = \"event[cutter].enabled\"\ndistribution = \"categorical\"\nchoices = { yes = 1 }\n"),
      ThrowsMessage<ConfigError>(HasSubstr("expected the choices true and false for the boolean key event[cutter].enabled")));
  EXPECT_THAT(load("[[dispersion]]\npath = \"parachute[main1].failure\"\ndistribution = \"bernoulli\"\np = 0.5\n"),
              ThrowsMessage<ConfigError>(HasSubstr("expected \"categorical\" for the string key parachute[main1].failure")));
  EXPECT_THAT(load("[[dispersion]]\npath = \"event[cutter].delay\"\ndistribution = \"categorical\"\nrelative = true\n"
                   "choices = { \"1\" = 1 }\n"),
              ThrowsMessage<ConfigError>(HasSubstr("dispersion[0].relative: expected relative = false for a categorical")));
  EXPECT_THAT(load("[[dispersion]]\npath = \"parachute[main1].failure\"\ndistribution = \"categorical\"\nchoices = []\n"),
              ThrowsMessage<ConfigError>(HasSubstr("dispersion[0].choices: expected an inline table of choices")));
  EXPECT_THAT(load("[[dispersion]]\npath = \"parachute[main1].failure\"\ndistribution = \"categorical\"\n"
                   "choices = { none = 0, skip_reef = 0 }\n"),
              ThrowsMessage<ConfigError>(HasSubstr("expected weights with a positive sum")));
}

TEST(Choices, AChoiceTheModelRejectsIsBadInputBeforeAnyRun) {
  // The bungee model on rk4's fixed step (rtol and friends are dopri5's), so that both integrators load.
  std::string model = test::slurp(kModelPath);
  model.replace(model.find("rtol"), model.find("output_interval") - model.find("rtol"), "step = 1e-3\n");
  const std::string disp =
      "[[dispersion]]\npath = \"simulation.integrator\"\ndistribution = \"categorical\"\n"
      "choices = { dopri5 = 0.9, rk5 = 0.1 }\n";
  EXPECT_THAT([&] { (void)makeStudyFromStrings(model, "bungee.toml", disp, "d.toml", 1, 10); },
              ThrowsMessage<ConfigError>(AllOf(HasSubstr("d.toml: dispersion[0]: the choice simulation.integrator = \"rk5\" "
                                                         "does not load as a model"),
                                               HasSubstr("simulation.integrator"))));
  const std::string ok =
      "[[dispersion]]\npath = \"simulation.integrator\"\ndistribution = \"categorical\"\n"
      "choices = { dopri5 = 0.9, rk4 = 0.1 }\n";
  EXPECT_NO_THROW((void)makeStudyFromStrings(model, "bungee.toml", ok, "d.toml", 1, 10));
}

TEST(Dispersion, EveryKeyIsDocumented) {
  const std::string docs = test::slurp(kSrc + "/docs/dispersions.md");
  ASSERT_FALSE(docs.empty());
  for (const auto& k : dispersionKeys())
    EXPECT_NE(docs.find("`" + k + "`"), std::string::npos) << k << " is not in docs/dispersions.md";
}

TEST(Dispersion, ShippedExamplesLoad) {
  const toml::table sling = toml::parse(test::slurp(kSrc + "/configs/examples/sling_swing.toml"));
  EXPECT_NO_THROW((void)loadDispersionFile(kSrc + "/configs/examples/sling_swing.disp.toml", sling));
  EXPECT_NO_THROW((void)loadDispersionFile(kSrc + "/tests/configs/mc/bungee.disp.toml", model()));
  // The failure study: the shipped dispersions plus one categorical failure mode per main (a column each).
  const toml::table hcads = toml::parse(test::slurp(kSrc + "/configs/hcads.toml"));
  const DispersionSpec failures = loadDispersionFile(kSrc + "/configs/hcads_failures.toml", hcads);
  const DispersionSpec shipped = loadDispersionFile(kSrc + "/configs/hcads_dispersion.toml", hcads);
  ASSERT_EQ(failures.parameters.size(), shipped.parameters.size() + 4);
  for (std::size_t j = 0; j < 4; ++j) {
    EXPECT_EQ(failures.parameters[j].name, "stage[descent].parachute[main" + std::to_string(j + 1) + "].failure");
    EXPECT_EQ(std::get<Categorical>(failures.parameters[j].distribution).weights, (std::vector<double>{0.93, 0.02, 0.05}));
  }
  for (std::size_t j = 0; j < shipped.parameters.size(); ++j) {
    EXPECT_EQ(failures.parameters[j + 4].name, shipped.parameters[j].name);
    EXPECT_EQ(describe(failures.parameters[j + 4].distribution), describe(shipped.parameters[j].distribution));
  }
  EXPECT_EQ(failures.method, shipped.method);
}

TEST(Dispersion, AnInvalidNominalIsBadInput) {
  EXPECT_THAT([&] { (void)makeStudy(kModelPath, kSrc + "/tests/configs/mc/nominal_invalid.disp.toml", 1, 10); },
              ThrowsMessage<ConfigError>(AllOf(HasSubstr("nominal_invalid.disp.toml: the nominal run"),
                                               HasSubstr("body[0].mass: expected a positive number [kg], found -1"))));
}

// --- Malformed dispersion files ---

namespace {

struct BadCase {
  std::string file, at, key, expected, found, fix;
};
void PrintTo(const BadCase& c, std::ostream* os) { *os << c.file; }

const std::vector<BadCase>& badCases() {
  static const std::vector<BadCase> cases{
      // Unknown parameter paths.
      {"unknown_path", "\"body", "dispersion[0].path", "a key of body[jumper] (mass, name, position, velocity, virtual_body)",
       "'mas', which is not there (did you mean 'mass'?)", "path = \"body[jumper].mass\""},
      {"unknown_entry", "\"body", "dispersion[0].path", "an entry of [[body]] whose name matches \"jumpr\" (names: jumper)",
       "none (did you mean 'jumper'?)", "path = \"body[jumper].mass\""},
      {"no_match", "\"line", "dispersion[0].path", "an entry of [[line]] whose name matches \"bridle_*\" (names: cord)", "none",
       "path = \"line[cord].stiffness\""},
      {"path_not_number", "\"body", "dispersion[0].path", "a path that ends at a number",
       "body[jumper].position, which holds an array of 3 element(s) (add an index, e.g. body[jumper].position[0])",
       "path = \"body[jumper].position[1]\""},
      {"index_out_of_range", "\"body", "dispersion[0].path", "an index below 3 into body[jumper].velocity", "[3]",
       "path = \"body[jumper].velocity[2]\""},
      {"duplicate_parameter", "\"body", "dispersion[1].path", "a parameter that no other [[dispersion]] sets",
       "\"body[jumper].mass\", already set by dispersion[0]", "path = \"line[*].length\""},
      {"relative_zero_nominal", "true", "dispersion[0].relative",
       "a parameter with a nonzero nominal value for relative = true (the sample multiplies it)",
       "body[jumper].velocity[0] = 0 in the model config", "relative = false"},
      // Distributions.
      {"negative_sigma", "-0.5", "dispersion[0].sigma", "a number >= 0 [kg]", "-0.5", "sigma = 0.5"},
      {"bounds_reversed", "0.9", "dispersion[0].max", "a number above min = 1.1 [1, a multiple of the nominal 1000 N/m]", "0.9",
       "max = 1.2"},
      {"truncated_bounds_reversed", "-2.0", "dispersion[0].max_sigma", "an upper bound above the lower bound 5.4 [m]", "4.6",
       "max_sigma = 3.0"},
      {"truncated_no_bound", "[[dispersion]]", "dispersion[0]",
       "at least one bound (min, max, min_sigma or max_sigma) on a truncated_normal", "none", "[[dispersion]]\nmax = 6.0"},
      {"mode_outside", "6.0", "dispersion[0].mode", "a mode between min = 4.5 and max = 5.5 [m]", "6", "mode = 5.0"},
      {"unknown_distribution", "\"gaussian\"", "dispersion[0].distribution",
       "one of \"constant\" | \"normal\" | \"truncated_normal\"", "\"gaussian\"", "distribution = \"normal\""},
      {"unknown_key", "sigam", "dispersion[0].sigam", "one of the keys path, distribution, relative, unit",
       "an unknown key 'sigam' (did you mean 'sigma'?)", "sigma = 0.5"},
      {"key_of_other_distribution", "min", "dispersion[0].min", "one of the keys path, distribution, relative, unit, mean, sigma",
       "an unknown key 'min'", ""},
      // Choices (bernoulli, categorical).
      {"continuous_on_string", "\"normal\"", "dispersion[0].distribution",
       "\"categorical\" for the string key simulation.integrator (a string takes one of its choices)", "\"normal\"",
       "distribution = \"categorical\"\nchoices = { dopri5 = 0.5, rk4 = 0.5 }"},
      {"bernoulli_p_out_of_range", "1.5", "dispersion[0].p", "a probability in [0, 1]", "1.5", "p = 0.5"},
      {"categorical_negative_weight", "-0.1", "dispersion[0].choices.rk4", "a weight >= 0", "the number -0.1",
       "choices = { dopri5 = 0.9, rk4 = 0.1 }"},
      {"categorical_label_not_number", "{", "dispersion[0].choices", "numbers as the choices of the number key line[cord].length",
       "\"short\"", "choices = { \"4.5\" = 0.5, \"5.5\" = 0.5 }"},
      {"unknown_method", "\"halton\"", "sampling.method", "one of \"random\" | \"lhs\" | \"sobol\"", "\"halton\"",
       "method = \"sobol\""},
      // Correlations.
      {"matrix_not_psd", "[[1.0", "correlation[0].matrix", "a positive semi-definite correlation matrix (every eigenvalue >= 0)",
       "eigenvalues (-0.8", "matrix = [[1.0, 0.5, 0.5], [0.5, 1.0, 0.0], [0.5, 0.0, 1.0]]"},
      {"matrix_not_symmetric", "0.5", "correlation[0].matrix[0][1]", "a symmetric matrix (element [1][0] = 0.4)", "0.5",
       "matrix = [[1.0, 0.5], [0.5, 1.0]]"},
      {"matrix_wrong_size", "[[1.0", "correlation[0].matrix",
       "a 2 x 2 matrix, one row and column per parameter (body[jumper].mass, line[cord].stiffness)", "an array of 3 element(s)",
       "matrix = [[1.0, 0.5], [0.5, 1.0]]"},
      {"diagonal_not_one", "2.0", "correlation[0].matrix[0][0]", "1 on the diagonal of a correlation matrix", "2",
       "matrix = [[1.0, 0.5], [0.5, 1.0]]"},
      {"correlation_unknown_parameter", "\"line[cord].length\"", "correlation[0].parameters[1]",
       "the name of a dispersed parameter (body[jumper].mass, line[cord].stiffness)", "\"line[cord].length\"",
       "parameters = [\"body[jumper].mass\", \"line[cord].stiffness\"]"},
  };
  return cases;
}

class BadDispersion : public ::testing::TestWithParam<BadCase> {};

}  // namespace

TEST_P(BadDispersion, ThrowsALocatedMessage) {
  const BadCase& c = GetParam();
  const std::string path = kBadDir + c.file + ".toml";
  const auto lines = test::splitLines(test::slurp(path));
  const std::vector<int> marked = test::markedLines(lines, "# defect");
  ASSERT_EQ(marked.size(), 1u) << "not one line marked # defect";
  const int line = marked[0];
  const auto at = lines[static_cast<std::size_t>(line - 1)].find(c.at);
  ASSERT_NE(at, std::string::npos) << "'" << c.at << "' is not on the defect line";
  const int col = static_cast<int>(at) + 1;
  const std::string head =
      path + ":" + std::to_string(line) + ":" + std::to_string(col) + ": " + c.key + ": expected " + c.expected;
  EXPECT_THAT([&] { (void)loadDispersionFile(path, model()); },
              ThrowsMessage<ConfigError>(AllOf(HasSubstr(head), HasSubstr(", found " + c.found))));
}

TEST_P(BadDispersion, LoadsOnceTheDefectIsFixed) {
  const BadCase& c = GetParam();
  const std::string path = kBadDir + c.file + ".toml";
  std::string fixed;
  for (const auto& l : test::splitLines(test::slurp(path))) fixed += (l.find("# defect") != std::string::npos ? c.fix : l) + "\n";
  EXPECT_NO_THROW((void)loadDispersionString(fixed, path, model())) << fixed;
}

INSTANTIATE_TEST_SUITE_P(Files, BadDispersion, ::testing::ValuesIn(badCases()),
                         [](const ::testing::TestParamInfo<BadCase>& p) { return p.param.file; });

TEST(BadDispersions, EveryFileHasACase) {
  std::set<std::string> files, cases;
  for (const auto& e : std::filesystem::directory_iterator(kBadDir))
    if (e.path().extension() == ".toml") files.insert(e.path().stem().string());
  for (const auto& c : badCases()) EXPECT_TRUE(cases.insert(c.file).second) << "two cases for " << c.file;
  EXPECT_EQ(files, cases);
}
