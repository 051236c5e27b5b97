# ppsim::analysis: statistics of studies (moments, quantiles, standard errors, bootstrap, envelopes), the
# drop-test comparison and the regression check, read from study files through ppsim::io (DESIGN.md); the
# baseline TOML through ppsim::config's located reader. report/ holds the report's figures (Python).
add_library(ppsim_analysis
  baseline.cpp
  check.cpp
  compare.cpp
  statistics.cpp
  study_statistics.cpp
  study_view.cpp)
add_library(ppsim::analysis ALIAS ppsim_analysis)
set_target_properties(ppsim_analysis PROPERTIES EXPORT_NAME analysis)
target_link_libraries(ppsim_analysis PUBLIC ppsim::io ppsim::config PRIVATE OpenMP::OpenMP_CXX Boost::headers)
add_subdirectory(calibrate)
