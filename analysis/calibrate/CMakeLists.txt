# ppsim::calibrate: `ppsim calibrate` (docs/calibrate.md), model parameters fitted to drop tests with Ceres Solver.
# A layer of its own above ppsim::analysis (it reads the drop-test CSV through analysis/compare and runs
# simulations through montecarlo/study), so that Ceres is linked only where it is used (scripts/check_layers).
add_library(ppsim_calibrate calibrate.cpp calib_output.cpp fit_spec.cpp)
add_library(ppsim::calibrate ALIAS ppsim_calibrate)
set_target_properties(ppsim_calibrate PROPERTIES EXPORT_NAME calibrate)
target_link_libraries(ppsim_calibrate PUBLIC ppsim::analysis ppsim::montecarlo PRIVATE Ceres::ceres OpenMP::OpenMP_CXX)
# Eigen must not start threads of its own inside the Jacobian's OpenMP region.
target_compile_definitions(ppsim_calibrate PRIVATE EIGEN_DONT_PARALLELIZE)
