// Loading a model from a parsed TOML document, for callers that change the document first (the
// dispersion driver sets sampled values by key path, then loads). Kept apart from config.hpp so that
// only those callers see toml++.
#pragma once
#include <string>

#include <toml++/toml.h>

#include "core/config/config.hpp"
#include "core/phases.hpp"

namespace ppsim {

// As loadModelString; `text` is stored as the provenance text, `name` names the file in messages.
// A value the caller set has no source position of its own; its message still names the key and what
// was expected.
LoadedModel loadModelTable(const toml::table& root, const std::string& text, const std::string& name);

struct StagedModel;
// As loadStagedModelString (core/stages.hpp), from a parsed document: a plain model file is one stage.
StagedModel loadStagedModelTable(const toml::table& root, const std::string& text, const std::string& name);

// The [[phase]] tables of a model file's root (docs/config.md, "Phases"). Each event name must be one of
// `events` (every stage's events); ConfigError with file:line:col, key and what was expected otherwise.
std::vector<Phase> loadPhases(const toml::table& root, const std::string& file, const std::vector<std::string>& events);

// The top-level keys that describe a model's parts (virtual_body, body, line, …): what a [[stage]] holds.
const std::vector<std::string>& modelSectionKeys();

}  // namespace ppsim
