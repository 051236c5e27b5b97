include(GoogleTest)

# The validation data nobody here wrote lives beside the repository: ../shared/validation.
get_filename_component(PPSIM_VALIDATION_DIR "${PROJECT_SOURCE_DIR}/../shared/validation" ABSOLUTE)

add_library(ppsim_test_support STATIC support/models.cpp support/newton_euler.cpp support/builders.cpp)
target_link_libraries(ppsim_test_support PUBLIC ppsim::core GTest::gtest)
target_compile_definitions(ppsim_test_support PUBLIC
  PPSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PPSIM_VALIDATION_DIR="${PPSIM_VALIDATION_DIR}"
  PPSIM_BINARY_DIR="${PROJECT_BINARY_DIR}")

function(ppsim_add_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE ppsim_test_support GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

foreach(t dynamics kinematics_fd closed_form conservation newton_euler validation config integrator cli environment dopri5 aero body_aero events stages
          contact lines parachute deployment case_b hcads)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_${t}.cpp)
    ppsim_add_test(test_${t} test_${t}.cpp)
  endif()
endforeach()

foreach(t config lines parachute deployment case_b)
  if(TARGET test_${t})
    target_link_libraries(test_${t} PRIVATE GTest::gmock)
  endif()
endforeach()
# The dispersion driver and the statistics (montecarlo/, analysis/).
ppsim_add_test(test_config_units test_config_units.cpp)
target_link_libraries(test_config_units PRIVATE GTest::gmock)
ppsim_add_test(test_statistics test_statistics.cpp)
target_link_libraries(test_statistics PRIVATE ppsim::analysis)
foreach(t sampling dispersion montecarlo mc_cli)
  ppsim_add_test(test_${t} test_${t}.cpp)
  target_link_libraries(test_${t} PRIVATE ppsim::montecarlo GTest::gmock)
endforeach()
add_dependencies(test_mc_cli ppsim)
if(TARGET test_cli)
  add_dependencies(test_cli ppsim)
endif()

# The hot path must not allocate: the core rebuilt with Eigen's malloc guard.
get_target_property(PPSIM_CORE_SOURCES ppsim_core SOURCES)
list(TRANSFORM PPSIM_CORE_SOURCES PREPEND ${PROJECT_SOURCE_DIR}/core/)
add_library(ppsim_core_nomalloc STATIC ${PPSIM_CORE_SOURCES})
target_include_directories(ppsim_core_nomalloc PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ppsim_core_nomalloc PUBLIC Eigen3::Eigen tomlplusplus::tomlplusplus)
target_compile_definitions(ppsim_core_nomalloc PUBLIC EIGEN_RUNTIME_NO_MALLOC PPSIM_VERSION="${PROJECT_VERSION}")
add_executable(test_no_malloc test_no_malloc.cpp support/models.cpp support/builders.cpp)
target_link_libraries(test_no_malloc PRIVATE ppsim_core_nomalloc GTest::gtest_main)
gtest_discover_tests(test_no_malloc DISCOVERY_TIMEOUT 60)
