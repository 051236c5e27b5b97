# ppsim::config: TOML -> Model / staged model (docs/config.md), one file per section, every error located.
# It sits on the runtime (ppsim::core) and is the only layer that reads model files.
add_library(ppsim_config
  body_aero.cpp
  contact.cpp
  deployment.cpp
  events.cpp
  loader.cpp
  locate.cpp
  parachute.cpp
  phases.cpp
  stages.cpp
  units.cpp)
add_library(ppsim::config ALIAS ppsim_config)
set_target_properties(ppsim_config PROPERTIES EXPORT_NAME config)
target_link_libraries(ppsim_config PUBLIC ppsim::core tomlplusplus::tomlplusplus)
target_precompile_headers(ppsim_config PRIVATE <Eigen/Dense> <toml++/toml.h> <string> <vector>)
