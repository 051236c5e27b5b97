// Internal to the config loader: the [[deployment]] section (docs/config.md, core/deployment.hpp), read by
// loadModelTable once the initial state is known (the default start_length is the cable's initial d).
#pragma once
#include <string>
#include <vector>

#include "core/config/config.hpp"
#include "core/config/reader.hpp"

namespace ppsim::cfg {

const std::vector<std::string>& deploymentKeys();  // [[deployment]]

// Reads every [[deployment]] of `top` into out.model.deployments and checks them (finalizeDeployments).
// Needs out.model finalized (bodies, lines, parachutes, the tree) and out.initial_state. Throws ConfigError
// with file, line and key.
void readDeployments(const Reader& top, const std::string& file, LoadedModel& out);

}  // namespace ppsim::cfg
