# libFuzzer targets of the config and dispersion loaders (clang only: configure with -DPPSIM_FUZZ=ON and
# CXX=clang++-14; scripts/fuzz does it). The code under test is built with -fsanitize=fuzzer-no-link plus
# ASan and UBSan (top-level CMakeLists.txt); each target adds libFuzzer's main.
foreach(kind config dispersion)
  add_executable(fuzz_${kind} fuzz_main.cpp)
  target_link_libraries(fuzz_${kind} PRIVATE ppsim::montecarlo)
  target_link_options(fuzz_${kind} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(fuzz_${kind} PRIVATE PPSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
target_compile_definitions(fuzz_dispersion PRIVATE FUZZ_DISPERSION)
