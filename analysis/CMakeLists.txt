# ppsim::analysis: statistics of studies (moments, quantiles, standard errors, bootstrap, envelopes), the
# drop-test comparison and the regression check, read from study files through ppsim::io (DESIGN.md); the
# baseline TOML through ppsim::config's located reader. report/ holds the report's figures (Python).
add_library(ppsim_analysis
  baseline.cpp
  check.cpp
  compare.cpp
  requirements.cpp
  sobol.cpp
  statistics.cpp
  study_statistics.cpp
  study_tables.cpp
  study_view.cpp
  view_data.cpp
  view_page.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/view_page_template.cpp)
add_library(ppsim::analysis ALIAS ppsim_analysis)
set_target_properties(ppsim_analysis PROPERTIES EXPORT_NAME analysis)
target_link_libraries(ppsim_analysis PUBLIC ppsim::io ppsim::config ppsim::montecarlo PRIVATE OpenMP::OpenMP_CXX Boost::headers)
# `ppsim view`'s page (view/page.html) is compiled in as one string; three.js is inlined at run time.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/view/page.html PPSIM_VIEW_PAGE)
configure_file(view/page_template.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/view_page_template.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/view/page.html)
set_source_files_properties(${CMAKE_CURRENT_BINARY_DIR}/view_page_template.cpp PROPERTIES COMPILE_OPTIONS -Wno-overlength-strings)
add_subdirectory(calibrate)
