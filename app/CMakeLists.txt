add_executable(ppsim main.cpp process.cpp cmd_run.cpp cmd_mc.cpp cmd_compare.cpp cmd_check.cpp cmd_report.cpp cmd_merge.cpp cmd_view.cpp
                     cmd_calibrate.cpp)
target_link_libraries(ppsim PRIVATE ppsim::core ppsim::montecarlo ppsim::analysis ppsim::calibrate CLI11::CLI11)
# CLI11 is header-only and takes ~9 s to parse: once for all the subcommand files.
target_precompile_headers(ppsim PRIVATE <CLI/CLI.hpp>)
# ppsim report runs the plotting script of the source tree (override at run time: PPSIM_REPORT_SCRIPT).
target_compile_definitions(ppsim PRIVATE PPSIM_REPORT_SCRIPT_DEFAULT="${PROJECT_SOURCE_DIR}/analysis/report/make_report.py")
