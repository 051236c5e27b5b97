add_library(ppsim_core
  aero.cpp
  config_phases.cpp
  config.cpp
  config_body_aero.cpp
  config_events.cpp
  config_stages.cpp
  config_contact.cpp
  contact.cpp
  config_parachute.cpp
  config_units.cpp
  config_deployment.cpp
  data.cpp
  deployment.cpp
  dopri5.cpp
  dynamics.cpp
  environment.cpp
  events.cpp
  forces.cpp
  initial.cpp
  integrator.cpp
  kinematics.cpp
  math.cpp
  model.cpp
  parachute.cpp
  run.cpp
  simulator.cpp
  stages.cpp)
add_library(ppsim::core ALIAS ppsim_core)
target_include_directories(ppsim_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ppsim_core PUBLIC Eigen3::Eigen tomlplusplus::tomlplusplus)
target_precompile_headers(ppsim_core PRIVATE <Eigen/Dense> <string> <vector>)
# EIGEN_RUNTIME_NO_MALLOC: Eigen checks a flag before each heap allocation, so tests/test_no_malloc can forbid them
# (one branch per allocation, and the hot path makes none). PUBLIC: every TU that sees Eigen agrees on it.
target_compile_definitions(ppsim_core PUBLIC PPSIM_VERSION="${PROJECT_VERSION}" EIGEN_RUNTIME_NO_MALLOC)
