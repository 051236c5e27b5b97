# Statistics of studies, the test-data comparison and the regression check: reads HDF5 files, does not
# link the core (DESIGN.md). It uses two header-only parts of core/ (errors.hpp: ConfigError, the CLI's
# exit 2; config_reader.hpp: the config's error messages, for the baseline TOML), hence Eigen and TOML++.
add_library(ppsim_analysis
  baseline.cpp
  check.cpp
  compare.cpp
  statistics.cpp
  study_statistics.cpp
  study_view.cpp)
add_library(ppsim::analysis ALIAS ppsim_analysis)
target_include_directories(ppsim_analysis PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ppsim_analysis PUBLIC ppsim::h5
  PRIVATE OpenMP::OpenMP_CXX Boost::headers Eigen3::Eigen tomlplusplus::tomlplusplus)
