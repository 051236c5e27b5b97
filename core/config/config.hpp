// Loading a model from a TOML file (keys in docs/config.md). Every error is a ConfigError whose text
// reads "<file>:<line>:<col>: <key.path>: expected <X>, found <Y>": the file, the line and column of
// the offending key or value, the key path (array-of-tables entries counted from 0, as in
// "virtual_body[1].mount_deg"), what was expected and what was found. Unknown keys are errors.
#pragma once
#include <string>
#include <vector>

#include "core/loaded_model.hpp"
#include "core/stages.hpp"

namespace ppsim {

LoadedModel loadModelFile(const std::string& path);
LoadedModel loadModelString(const std::string& text, const std::string& name = "<string>");

// Every key the loader accepts, as a dotted path without array indices ("simulation.end_time",
// "virtual_body.mount_deg", "line.from.point"), in the order docs/config.md lists them.
const std::vector<std::string>& configKeys();

// A model file with [[stage]] tables (docs/config.md, "Stages"), or a plain model file (one stage).
StagedModel loadStagedModelFile(const std::string& path);
StagedModel loadStagedModelString(const std::string& text, const std::string& name = "<string>");

}  // namespace ppsim
