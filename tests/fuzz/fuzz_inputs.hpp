// The two inputs the fuzzers (fuzz_config.cpp, fuzz_dispersion.cpp) and their regression test
// (test_fuzz_regressions.cpp) give the loaders: the text of a model, and the text of a dispersion file for
// tests/configs/mc/bungee.toml. A loader may accept the text or throw ConfigError; anything else (another
// exception, a crash, a sanitizer report, a hang) is a finding.
#pragma once
#include <fstream>
#include <sstream>
#include <string>

#include "core/config/config.hpp"
#include "montecarlo/study.hpp"

namespace ppsim::fuzz {

// A model: loaded with its stages, as `ppsim run` loads it.
inline void loadModelText(const std::string& text) { (void)loadStagedModelString(text, "fuzz.toml"); }

// A dispersion file of the bungee model: the study made from it (the nominal run's model, the output
// view) and the inputs of 4 runs drawn, as `ppsim mc` does before its first run.
inline void loadDispersionText(const std::string& text) {
  static const std::string model = [] {
    std::ifstream in(std::string(PPSIM_SOURCE_DIR) + "/tests/configs/mc/bungee.toml");
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }();
  const StudyDefinition def = makeStudyFromStrings(model, "bungee.toml", text, "fuzz.disp.toml", 1, 4);
  (void)drawAllInputs(def);
}

}  // namespace ppsim::fuzz
