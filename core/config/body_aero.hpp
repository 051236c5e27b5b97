// Internal to the config loader: a [[body]]'s optional `aero` table (docs/config.md, "[body.aero]"):
// force and moment coefficient tables against the angle of attack, with rate damping (core/aero.hpp).
#pragma once
#include <string>
#include <vector>

#include "core/config/reader.hpp"
#include "core/model.hpp"

namespace ppsim::cfg {

const std::vector<std::string>& bodyAeroKeys();  // body.aero

// Reads body b's `aero` table, if it has one, into m.body_aero. `r` reads the [[body]] table; b is already
// read (its CoM and virtual body). Throws ConfigError with file, line and key.
void readBodyAero(const std::string& file, const Reader& r, const RealBody& b, Model& m);

}  // namespace ppsim::cfg
