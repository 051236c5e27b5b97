// Internal to the config loader: the [[event]] section.
#pragma once
#include <string>
#include <vector>

#include "core/config/reader.hpp"
#include "core/model.hpp"

namespace ppsim {

const std::vector<std::string>& eventKeys();
// Reads every [[event]] of the top table into m.events (after bodies and lines are read).
void readEvents(const cfg::Reader& top, const std::string& file, Model& m);

}  // namespace ppsim
