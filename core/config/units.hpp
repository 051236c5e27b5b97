// The unit of each numeric config key, as the HDF5 `units` attributes write it ("kg", "N/m", "m/s^2",
// "deg", "1"): what the dispersion driver labels a dispersed parameter with. The table agrees with the
// unit column of docs/config.md (tests/config/test_config_units.cpp checks both ways).
#pragma once
#include <string>

namespace ppsim {

// `key` is a dotted key path without array indices, as configKeys() lists it ("body.mass",
// "environment.wind.profile"). `component` is the index of the element inside the value (the last array
// index of a concrete path: 1 in "virtual_body[riser].q[1]"), or -1 for the whole value; it matters where
// the components differ: environment.wind.profile rows (height m, vx m/s, vz m/s) and a virtual body's
// q / qdot, whose units follow its `vgc_type` ("cable": deg, m, deg; "euler": deg; "cartesian": m).
// A part inside a [[stage]] ("stage.body.mass") has the unit of the same key outside.
// Returns "" for a key that holds no number (names, choices, booleans, tables) or that is unknown.
std::string findConfigUnit(const std::string& key, int component = -1, const std::string& vgc_type = "");

}  // namespace ppsim
