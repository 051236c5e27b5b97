// A model ready to simulate: the constant Model, the settings, the initial conditions and the state they
// give, and the config's path and text for provenance. core/config/ makes one from a TOML file.
#pragma once
#include <string>

#include "core/initial.hpp"
#include "core/model.hpp"
#include "core/simulator.hpp"
#include "core/state.hpp"

namespace ppsim {

struct LoadedModel {
  Model model;
  SimulationSettings settings;
  InitialConditions initial;
  State initial_state;
  std::string path;  // file name as given
  std::string text;  // the config text, for provenance in outputs
};

}  // namespace ppsim
