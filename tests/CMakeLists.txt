include(GoogleTest)

# With the precompiled header below, GCC 12 inlines std::string concatenation (`"c" + std::to_string(i)`) further and reports
# false -Warray-bounds positives inside it (GCC bug 105651); the tests' own code only.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  add_compile_options(-Wno-array-bounds)
endif()

# The validation data nobody here wrote (MSC ADAMS, NASA NESC): the files the tests read, copied into
# tests/data/validation/ (provenance: adams/README.md and nesc/README.md there). A clone is self-contained.
set(PPSIM_TEST_DATA_DIR "${PROJECT_SOURCE_DIR}/tests/data/validation")
# A corrupted copy fails the suite: the files must be the bytes upstream published (SHA256SUMS there).
add_test(NAME ValidationData.Sha256sums COMMAND sha256sum --check --strict SHA256SUMS
         WORKING_DIRECTORY ${PPSIM_TEST_DATA_DIR})

# The tests' own code at -O1 in a Release build: the code under test (the libraries, the CLI) keeps -O3 and the native
# instruction set, and a test file compiles about 20 % faster (tests/core/test_lines.cpp 11.4-12.9 s of CPU at -O3,
# 9.4-10.6 s at -O1; bench/README.md, "CI time"). The independent Newton-Euler formulation (support/newton_euler.cpp)
# integrates whole runs itself, so it keeps -O3 (and its own compile, without the tests' precompiled header).
if(CMAKE_BUILD_TYPE STREQUAL "Release")
  add_compile_options(-O1)
  set_source_files_properties(support/newton_euler.cpp PROPERTIES COMPILE_OPTIONS -O3 SKIP_PRECOMPILE_HEADERS ON)
endif()

add_library(ppsim_test_support STATIC support/models.cpp support/newton_euler.cpp support/builders.cpp)
# OpenMP for all: the tests of montecarlo/ compile with it, and one precompiled header needs one set of flags.
target_link_libraries(ppsim_test_support PUBLIC ppsim::config GTest::gtest OpenMP::OpenMP_CXX)
target_compile_definitions(ppsim_test_support PUBLIC
  PPSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PPSIM_TEST_DATA_DIR="${PPSIM_TEST_DATA_DIR}"
  PPSIM_BINARY_DIR="${PROJECT_BINARY_DIR}")

# One precompiled header for every test: GoogleTest, GoogleMock, Eigen and toml++ cost 5-8 s of parsing in
# each test file otherwise (a third of a clean build).
target_precompile_headers(ppsim_test_support PRIVATE <gtest/gtest.h> <gmock/gmock.h> <Eigen/Dense> <toml++/toml.h>
                          <string> <vector> <cmath>)

# ctest -j starts the tests in descending COST. A fresh build tree (CI) has no measured costs yet, and would
# start the long tests in the order they are declared: some of the longest last, with one core idle at the
# end. So the executables whose tests take a long time (seconds under ASan + UBSan) say so.
set(PPSIM_TEST_COST_test_newton_euler 60)
set(PPSIM_TEST_COST_test_mc_cli 40)
set(PPSIM_TEST_COST_test_damaged_files 40)
set(PPSIM_TEST_COST_test_malformed_corpus 30)
set(PPSIM_TEST_COST_test_conservation 30)
set(PPSIM_TEST_COST_test_case_b 15)
set(PPSIM_TEST_COST_test_events 14)
set(PPSIM_TEST_COST_test_lines 13)
set(PPSIM_TEST_COST_test_cli 12)
set(PPSIM_TEST_COST_test_shards 12)
set(PPSIM_TEST_COST_test_stages 12)
set(PPSIM_TEST_COST_test_calibrate 12)

function(ppsim_add_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE ppsim_test_support GTest::gtest_main)
  target_precompile_headers(${name} REUSE_FROM ppsim_test_support)
  set(cost 0)
  if(DEFINED PPSIM_TEST_COST_${name})
    set(cost ${PPSIM_TEST_COST_${name}})
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 COST ${cost})
endfunction()

# One executable per test file, in folders that mirror the layers (DESIGN.md).
foreach(t aero apparent_mass body_aero case_b closed_form conservation contact cvode deployment dopri5 dynamics environment events hcads
          inflation_thrust integrator kinematics_fd lines newton_euler parachute stages validation)
  ppsim_add_test(test_${t} core/test_${t}.cpp)
endforeach()
foreach(t config config_units)
  ppsim_add_test(test_${t} config/test_${t}.cpp)
endforeach()
foreach(t config config_units lines parachute deployment case_b inflation_thrust)
  target_link_libraries(test_${t} PRIVATE GTest::gmock)
endforeach()
# Failure modes of canopies and events (issue 17 §1).
ppsim_add_test(test_failure_modes core/test_failure_modes.cpp)
target_link_libraries(test_failure_modes PRIVATE GTest::gmock)
# Filling by distance (issue 13 §3).
ppsim_add_test(test_fill_distance core/test_fill_distance.cpp)
target_link_libraries(test_fill_distance PRIVATE GTest::gmock)
# The dispersion driver (montecarlo/) and the statistics (analysis/).
ppsim_add_test(test_statistics analysis/test_statistics.cpp)
target_link_libraries(test_statistics PRIVATE ppsim::analysis)
foreach(t sampling dispersion montecarlo shards)
  ppsim_add_test(test_${t} montecarlo/test_${t}.cpp)
  target_link_libraries(test_${t} PRIVATE ppsim::montecarlo ppsim::analysis GTest::gmock)
endforeach()
# The study file's layout (montecarlo/io/): openStudy, the names against docs/output.md; and the report's
# generated copy of the names (analysis/report/ppsim_report/layout.py) is up to date.
ppsim_add_test(test_study_layout io/test_study_layout.cpp)
target_link_libraries(test_study_layout PRIVATE ppsim::io ppsim::analysis GTest::gmock)
add_test(NAME Layout.PythonIsGenerated COMMAND ${CMAKE_COMMAND} -DGENERATOR=$<TARGET_FILE:write_layout_py>
         -DCOMMITTED=${PROJECT_SOURCE_DIR}/analysis/report/ppsim_report/layout.py -DOUT=${CMAKE_CURRENT_BINARY_DIR}/layout.py
         -P ${CMAKE_CURRENT_SOURCE_DIR}/io/check_layout_py.cmake)
# The command line end to end (app/).
ppsim_add_test(test_cli cli/test_cli.cpp)
add_dependencies(test_cli ppsim)
# The process-wide settings (app/process.cpp, compiled in: app/ is no library).
ppsim_add_test(test_process cli/test_process.cpp ${PROJECT_SOURCE_DIR}/app/process.cpp)
target_link_libraries(test_process PRIVATE ppsim::io)
# The fuzzers' kept inputs (tests/fuzz/regressions/), through the fuzzers' own entry functions.
ppsim_add_test(test_fuzz_regressions fuzz/test_fuzz_regressions.cpp)
target_link_libraries(test_fuzz_regressions PRIVATE ppsim::montecarlo)
foreach(t mc_cli cluster_cli damaged_files malformed_corpus)
  ppsim_add_test(test_${t} cli/test_${t}.cpp)
  target_link_libraries(test_${t} PRIVATE ppsim::montecarlo ppsim::analysis GTest::gmock)
  add_dependencies(test_${t} ppsim)
endforeach()
# The mpirun tests of test_cluster_cli exist only in a build with MPI.
if(PPSIM_WITH_MPI)
  target_compile_definitions(test_cluster_cli PRIVATE PPSIM_MPIEXEC="${MPIEXEC_EXECUTABLE}")
endif()

# The hot path must not allocate: every heap allocation in the test's brackets is counted
# (support/alloc_counter replaces operator new and malloc in this binary only).
add_executable(test_no_malloc core/test_no_malloc.cpp support/alloc_counter.cpp support/models.cpp support/builders.cpp)
target_link_libraries(test_no_malloc PRIVATE ppsim::config GTest::gtest_main)
gtest_discover_tests(test_no_malloc DISCOVERY_TIMEOUT 60)

# `ppsim calibrate` (analysis/calibrate, app/cmd_calibrate): recovery, coverage, identifiability, bounds, bad input.
ppsim_add_test(test_calibrate analysis/test_calibrate.cpp)
target_link_libraries(test_calibrate PRIVATE ppsim::calibrate)
target_compile_definitions(test_calibrate PRIVATE PPSIM_CALIBRATE_RELPATH="${PPSIM_CALIBRATE_RELPATH}")
add_dependencies(test_calibrate ppsim)

# `ppsim compare` and `ppsim check` (analysis/compare, check, baseline; app/cmd_compare, cmd_check).
foreach(t compare check requirements sobol)
  ppsim_add_test(test_${t} analysis/test_${t}.cpp)
  target_link_libraries(test_${t} PRIVATE ppsim::analysis ppsim::montecarlo Boost::headers GTest::gmock)
  add_dependencies(test_${t} ppsim)
endforeach()
# ppsim report (analysis/report/, run with Debian's python3): its statistics helpers, synthetic studies with
# the cases real ones rarely have, and real studies of ppsim mc end to end.
set(PPSIM_REPORT_TESTS ${PROJECT_SOURCE_DIR}/analysis/report/tests)
add_test(NAME Report.PythonStatistics COMMAND /usr/bin/python3 -m unittest -v test_stats WORKING_DIRECTORY ${PPSIM_REPORT_TESTS})
add_test(NAME Report.SyntheticFull COMMAND /usr/bin/python3 -m unittest -v test_synthetic.FullStudies
         WORKING_DIRECTORY ${PPSIM_REPORT_TESTS})
add_test(NAME Report.SyntheticDegenerate COMMAND /usr/bin/python3 -m unittest -v test_synthetic.DegenerateStudies
         WORKING_DIRECTORY ${PPSIM_REPORT_TESTS})
# analysis/inflation_sigma.py (a key time's spread against its input's: configs/hcads.md).
add_test(NAME Report.InflationSigma COMMAND /usr/bin/python3 -m unittest -v test_inflation_sigma
         WORKING_DIRECTORY ${PPSIM_REPORT_TESTS})
# test_report.sh in its three independent parts, one test each, so that they run side by side.
foreach(part Sling Hcads Sobol BadInput)
  string(TOLOWER ${part} arg)
  if(part STREQUAL "BadInput")
    set(arg bad)
  endif()
  add_test(NAME Report.CommandLine.${part} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_report.sh $<TARGET_FILE:ppsim>
           ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/report_cli_${arg} ${arg})
endforeach()
set_tests_properties(Report.PythonStatistics Report.InflationSigma Report.SyntheticFull Report.SyntheticDegenerate Report.CommandLine.Sling
                     Report.CommandLine.Hcads Report.CommandLine.Sobol Report.CommandLine.BadInput
                     PROPERTIES TIMEOUT 300 ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)
set_tests_properties(Report.CommandLine.Sling Report.CommandLine.Hcads PROPERTIES COST 70)
set_tests_properties(Report.SyntheticFull Report.SyntheticDegenerate PROPERTIES COST 10)

# The HCADS study end to end (issue 5): ppsim mc -> compare -> check -> report on 8 runs.
add_test(NAME Hcads.StudyEndToEnd COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_hcads_study.sh $<TARGET_FILE:ppsim>
         ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/hcads_study)
set_tests_properties(Hcads.StudyEndToEnd PROPERTIES TIMEOUT 600 ENVIRONMENT PYTHONDONTWRITEBYTECODE=1 COST 60)

# No executable makes the loader search the current directory for its libraries (CMakeLists.txt, the RUNPATH).
add_test(NAME Build.RunpathHasNoEmptyEntry COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/build/check_runpath.sh
         $<TARGET_FILE:ppsim> $<TARGET_FILE:ppsim_calibrate_exe> $<TARGET_FILE:test_view>)
# ppsim starts without the shared HDF5's 35 libraries when the static one was found (CMakeLists.txt), and without
# Ceres Solver's 18: only ppsim-calibrate, which `ppsim calibrate` execs, links Ceres (app/CMakeLists.txt).
if(PPSIM_HDF5_STATIC_LIBRARY AND PPSIM_SZIP_LIBRARY AND PPSIM_STATIC_HDF5 AND PPSIM_HDF5_STATIC_LINKS)
  set(_ppsim_static_hdf5 ON)
else()
  set(_ppsim_static_hdf5 OFF)
endif()
add_test(NAME Build.PpsimLinksHdf5Statically COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/build/check_needed.sh
         ${_ppsim_static_hdf5} $<TARGET_FILE:ppsim> $<TARGET_FILE:test_view> --ceres $<TARGET_FILE:ppsim_calibrate_exe>)

# The layers of DESIGN.md: every #include goes downward (scripts/check_layers), and the check catches what it must.
add_test(NAME Layers.IncludesGoDownward COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/check_layers ${PROJECT_SOURCE_DIR})
add_test(NAME Layers.CheckCatchesViolations COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/check_layers --self-test)

# `ppsim view` (analysis/view_data, view_page; app/cmd_view): the parachutes' trajectory signals, the data export,
# the command's bad input.
ppsim_add_test(test_view analysis/test_view.cpp)
target_link_libraries(test_view PRIVATE ppsim::analysis GTest::gmock)
add_dependencies(test_view ppsim)
# The page in headless Chromium (tests/cli/test_view_browser.py; exit 77 = skipped, only where Chromium cannot
# start). Once, in the plain build: the sanitizer build (PPSIM_SANITIZE, scripts/test's second pass) leaves it out,
# since it tests the page and the browser, which the instrumented C++ does not change.
if(NOT PPSIM_SANITIZE)
  add_test(NAME View.HeadlessChromium COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_view_browser.py
           $<TARGET_FILE:ppsim> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/view_browser)
  set_tests_properties(View.HeadlessChromium PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 COST 20)
endif()

# find_package(ppsim) from the install tree: a tiny consumer built and run against it. Not in sanitizer builds:
# the instrumented static libraries need the sanitizer runtime, which the package does not hand to a consumer.
if(NOT PPSIM_SANITIZE)
  add_test(NAME Install.FindPackageConsumer COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/test_install.sh ${PROJECT_BINARY_DIR}
           ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/install_test)
  set_tests_properties(Install.FindPackageConsumer PROPERTIES TIMEOUT 300 COST 30)
endif()

# Left out of scripts/test's sanitizer pass (ctest -LE asan_skip in build-asan/), run in build/ only. They run
# no C++ of ours (the Python tests of the report, the layer check, the data's checksums), or spend their time
# in Python subprocesses: ppsim report is Python (Report.CommandLine.*), and Hcads.StudyEndToEnd's mc, compare
# and check are the code test_hcads, test_dispersion, test_montecarlo, test_mc_cli, test_compare and test_check
# run under the sanitizers. Together about 65 s of the pass's CPU (session 8's run) for little the sanitizers see.
set_tests_properties(ValidationData.Sha256sums Layers.IncludesGoDownward Layers.CheckCatchesViolations
                     Report.PythonStatistics Report.InflationSigma Report.SyntheticFull Report.SyntheticDegenerate
                     Report.CommandLine.Sling Report.CommandLine.Hcads Report.CommandLine.Sobol
                     Report.CommandLine.BadInput Hcads.StudyEndToEnd PROPERTIES LABELS asan_skip)
