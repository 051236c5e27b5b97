add_executable(ppsim main.cpp process.cpp cmd_run.cpp cmd_mc.cpp cmd_compare.cpp cmd_check.cpp cmd_report.cpp cmd_merge.cpp cmd_view.cpp
                     cmd_calibrate.cpp)
target_link_libraries(ppsim PRIVATE ppsim::core ppsim::montecarlo ppsim::analysis CLI11::CLI11)
# CLI11 is header-only and takes ~9 s to parse: once for all the subcommand files.
target_precompile_headers(ppsim PRIVATE <CLI/CLI.hpp>)
# ppsim report runs the plotting script of the source tree (override at run time: PPSIM_REPORT_SCRIPT).
target_compile_definitions(ppsim PRIVATE PPSIM_REPORT_SCRIPT_DEFAULT="${PROJECT_SOURCE_DIR}/analysis/report/make_report.py")

# ppsim-calibrate: `ppsim calibrate`, the only program that links Ceres Solver (ppsim::calibrate) and so loads its
# chain of shared libraries (glog, gflags, SuiteSparse, LAPACK, BLAS, gfortran); ppsim execs it (app/cmd_calibrate.cpp,
# README.md "Start-up"). It lives in LIBEXECDIR/ppsim, found from ppsim's own directory by a relative path that is the
# same in the build tree (build/bin/ppsim, build/libexec/ppsim/ppsim-calibrate) and in the install tree.
include(GNUInstallDirs)
set(PPSIM_CALIBRATE_LIBEXEC_DIR "${CMAKE_INSTALL_LIBEXECDIR}/ppsim" PARENT_SCOPE)
file(RELATIVE_PATH _ppsim_calibrate_relpath "${CMAKE_INSTALL_FULL_BINDIR}" "${CMAKE_INSTALL_FULL_LIBEXECDIR}/ppsim/ppsim-calibrate")
set(PPSIM_CALIBRATE_RELPATH "${_ppsim_calibrate_relpath}" PARENT_SCOPE)  # tests/analysis/test_calibrate.cpp
get_filename_component(_ppsim_calibrate_build_dir "${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/${_ppsim_calibrate_relpath}" DIRECTORY)
add_executable(ppsim_calibrate_exe calibrate_main.cpp process.cpp)
set_target_properties(ppsim_calibrate_exe PROPERTIES OUTPUT_NAME ppsim-calibrate RUNTIME_OUTPUT_DIRECTORY "${_ppsim_calibrate_build_dir}")
target_link_libraries(ppsim_calibrate_exe PRIVATE ppsim::calibrate ppsim::analysis ppsim::montecarlo OpenMP::OpenMP_CXX CLI11::CLI11)
target_compile_definitions(ppsim PRIVATE PPSIM_CALIBRATE_RELPATH="${_ppsim_calibrate_relpath}")
# Building ppsim builds the program its calibrate command runs.
add_dependencies(ppsim ppsim_calibrate_exe)
