# Google Benchmark kernels: one right-hand-side evaluation and one RK4 step (bench/README.md).
# The shared test models are compiled in directly (they need no GoogleTest).
# Built with the project's flags: for the build machine's instruction set by default (PPSIM_NATIVE, top-level
# CMakeLists.txt); configure with -DPPSIM_NATIVE=OFF for the portable x86-64 numbers.
add_executable(bench_rhs bench_rhs.cpp
  ${PROJECT_SOURCE_DIR}/tests/support/models.cpp
  ${PROJECT_SOURCE_DIR}/tests/support/builders.cpp)
target_link_libraries(bench_rhs PRIVATE ppsim::core benchmark::benchmark)

# Where the steps of a staged drop go, and the stiffest modes of its RHS (bench/README.md, "Stiff phases").
add_executable(hcads_steps hcads_steps.cpp)
target_link_libraries(hcads_steps PRIVATE ppsim::config)
