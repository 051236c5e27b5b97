# ppsim::core, the deterministic runtime (DESIGN.md): model, state, kinematics, Kane assembly and the
# articulated-body path, force elements, parachutes, environment, events, stages, integrators, simulator.
# It links Eigen and SUNDIALS CVODE (cvode.cpp) only; the TOML loader is the layer above it (core/config/, ppsim::config).
add_library(ppsim_core
  adaptive.cpp
  aero.cpp
  apparent_mass.cpp
  contact.cpp
  cvode.cpp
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
set_target_properties(ppsim_core PROPERTIES EXPORT_NAME core)
target_include_directories(ppsim_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:include>)
target_link_libraries(ppsim_core PUBLIC Eigen3::Eigen PRIVATE ${SUNDIALS_LIBRARIES})
target_include_directories(ppsim_core PRIVATE ${SUNDIALS_INCLUDE_DIR})
target_precompile_headers(ppsim_core PRIVATE <Eigen/Dense> <string> <vector>)
# EIGEN_RUNTIME_NO_MALLOC: Eigen checks a flag before each heap allocation, so tests/test_no_malloc can forbid them
# (one branch per allocation, and the hot path makes none). PUBLIC: every TU that sees Eigen agrees on it.
target_compile_definitions(ppsim_core PUBLIC PPSIM_VERSION="${PROJECT_VERSION}" EIGEN_RUNTIME_NO_MALLOC)
# A program built against the installed libraries must use the same instruction set: Eigen's fixed-size types are
# aligned for it (16 bytes for SSE2, 64 for AVX-512), so a different -march would change the layout of our structs.
if(PPSIM_NATIVE AND PPSIM_COMPILER_HAS_MARCH_NATIVE)
  target_compile_options(ppsim_core INTERFACE $<INSTALL_INTERFACE:-march=native>)
endif()

add_subdirectory(config)
