// Every input the fuzzers (scripts/fuzz) ever crashed or hung on, kept in tests/fuzz/regressions/{config,
// dispersion}/ once fixed, given to its loader again in every build: it loads, or it is refused with a
// ConfigError; no other exception (a crash would end the test). Also the seed files, as a smoke check
// that the fuzzers' entry functions accept the shipped configs.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "core/errors.hpp"
#include "tests/fuzz/fuzz_inputs.hpp"
#include "tests/support/files.hpp"

namespace {

const std::string kSrc = PPSIM_SOURCE_DIR;

std::vector<std::string> filesIn(const std::string& dir) {
  std::vector<std::string> out;
  if (std::filesystem::is_directory(dir))
    for (const auto& e : std::filesystem::directory_iterator(dir))
      if (e.is_regular_file() && e.path().filename() != "README.md") out.push_back(e.path().string());
  return out;
}

// "loaded", "refused: <message>", or the other exception's text.
template <class Load>
std::string outcome(Load load, const std::string& text) {
  try {
    load(text);
    return "loaded";
  } catch (const ppsim::ConfigError& e) {
    return std::string("refused: ") + e.what();
  } catch (const std::exception& e) {
    return std::string("OTHER EXCEPTION: ") + e.what();
  }
}

}  // namespace

TEST(FuzzRegressions, EveryKeptModelInputLoadsOrIsRefused) {
  for (const std::string& f : filesIn(kSrc + "/tests/fuzz/regressions/config")) {
    const std::string r = outcome(ppsim::fuzz::loadModelText, ppsim::test::slurp(f));
    EXPECT_EQ(r.rfind("OTHER EXCEPTION", 0), std::string::npos) << f << ": " << r;
  }
}

TEST(FuzzRegressions, EveryKeptDispersionInputLoadsOrIsRefused) {
  for (const std::string& f : filesIn(kSrc + "/tests/fuzz/regressions/dispersion")) {
    const std::string r = outcome(ppsim::fuzz::loadDispersionText, ppsim::test::slurp(f));
    EXPECT_EQ(r.rfind("OTHER EXCEPTION", 0), std::string::npos) << f << ": " << r;
  }
}

TEST(FuzzRegressions, TheEntryFunctionsLoadTheShippedFiles) {
  EXPECT_EQ(outcome(ppsim::fuzz::loadModelText, ppsim::test::slurp(kSrc + "/configs/hcads.toml")), "loaded");
  EXPECT_EQ(outcome(ppsim::fuzz::loadDispersionText, ppsim::test::slurp(kSrc + "/tests/configs/mc/bungee.disp.toml")),
            "loaded");
  EXPECT_EQ(outcome(ppsim::fuzz::loadDispersionText, "[[dispersion]]\npath = \"nowhere\"\n").rfind("refused: ", 0), 0u);
}
