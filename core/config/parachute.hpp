// Internal to the config loader: the [[parachute]] section (docs/config.md), read by loadModelTable.
#pragma once
#include <map>
#include <string>
#include <vector>

#include "core/config/reader.hpp"
#include "core/model.hpp"

namespace ppsim::cfg {

extern const std::vector<std::string> kParachuteKeys;  // [[parachute]]
extern const std::vector<std::string> kReefKeys;       // [[parachute.reef]]

// Reads every [[parachute]] of `top` into m.parachutes. `bindex` maps body names to their index in
// m.bodies (which must be read already). Throws ConfigError with file, line and key.
void readParachutes(const Reader& top, const std::string& file, Model& m, const std::map<std::string, int>& bindex);

}  // namespace ppsim::cfg
