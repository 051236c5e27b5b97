cmake_minimum_required(VERSION 3.22)
project(ppsim VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
# The executables' RUNPATH: the directories of the shared libraries they link from outside the loader's default path
# (OpenMPI's, HDF5's serial build), the same in the build tree as once installed. Otherwise CMake pads the build tree's
# RUNPATH with a trailing ':' (room to rewrite it at install), and that empty entry makes the loader search the current
# directory for every library: some 275 failed opens at each start, and a libz.so.1 there would be loaded
# (test Build.RunpathHasNoEmptyEntry).
set(CMAKE_BUILD_WITH_INSTALL_RPATH ON)
set(CMAKE_INSTALL_RPATH_USE_LINK_PATH ON)

option(PPSIM_BUILD_TESTS "Build the GoogleTest suites" ON)
option(PPSIM_BUILD_BENCH "Build the Google Benchmark kernels" ON)
option(PPSIM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion -Wswitch)
# GCC 12 reports false -Wrestrict and -Wstringop-overflow positives inside std::string concatenation
# (GCC bugs 105329, 105651), the latter once a precompiled header changes what it inlines.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  add_compile_options(-Wno-restrict -Wno-stringop-overflow)
endif()
# The right-hand side is arithmetic on 6-vectors and 6 × 6 blocks: AVX2/AVX-512 and FMA make one evaluation of the
# Fig. 14b tree about 20 % faster than SSE2 (bench/bench_rhs). The binary then runs only on CPUs with the build
# machine's instruction set: turn it off for one build shared by different machines (a heterogeneous cluster).
option(PPSIM_NATIVE "Compile for the instruction set of the build machine (-march=native)" ON)
if(PPSIM_NATIVE)
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=native PPSIM_COMPILER_HAS_MARCH_NATIVE)
  if(PPSIM_COMPILER_HAS_MARCH_NATIVE)
    add_compile_options(-march=native)
    # GCC 12's AVX-512 intrinsics (_mm512_undefined_pd) give false -Wmaybe-uninitialized positives wherever Eigen
    # inlines them (GCC bug 105593, fixed in GCC 13).
    if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
      add_compile_options(-Wno-maybe-uninitialized)
    endif()
  endif()
endif()
# The UBSan checks a sanitizer build leaves out, as a comma-separated list (scripts/test: "alignment,null,object-size,
# pointer-overflow"). Given here rather than in CMAKE_CXX_FLAGS: GCC applies -fsanitize and -fno-sanitize in their
# order on the command line, and CMAKE_CXX_FLAGS come before -fsanitize=undefined, which would turn them back on.
set(PPSIM_SANITIZE_SKIP "" CACHE STRING "UBSan checks left out of the PPSIM_SANITIZE build (-fno-sanitize=...)")
if(PPSIM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  if(PPSIM_SANITIZE_SKIP)
    add_compile_options(-fno-sanitize=${PPSIM_SANITIZE_SKIP})
  endif()
  add_link_options(-fsanitize=address,undefined)
  # The instrumented code makes GCC report false -Wmaybe-uninitialized positives inside libstdc++'s <regex>
  # (std::regex in tests/cli/test_mc_cli.cpp, test_cluster_cli.cpp); the other builds keep the warning.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_compile_options(-Wno-maybe-uninitialized)
  endif()
endif()

# The fuzzers of the loaders (tests/fuzz/, scripts/fuzz): clang's libFuzzer, with ASan and UBSan.
option(PPSIM_FUZZ "Build the libFuzzer targets fuzz_config and fuzz_dispersion (clang)" OFF)
if(PPSIM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "PPSIM_FUZZ needs clang (libFuzzer): configure with CXX=clang++-14 (scripts/fuzz)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(tomlplusplus 3 REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(CLI11 REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(Boost 1.70 REQUIRED)
find_package(ZLIB REQUIRED)
# The executables link HDF5's static library (Debian's libhdf5-dev ships it): the shared libhdf5_serial needs 35
# other shared libraries (libcurl for its S3 driver, and through it TLS, Kerberos, LDAP, ...) that ppsim never calls
# but every process loads and relocates at start: 13 ms of CPU of the 25 a `ppsim` start cost (bench/README.md,
# "Session 11, start-up"). The static archive brings only the objects ppsim calls (libsz, libz, libm besides).
# The installed package (find_package(ppsim)) keeps hdf5::hdf5, whichever library its consumer's HDF5 gives.
option(PPSIM_STATIC_HDF5 "Link the executables with HDF5's static library where it exists" ON)
add_library(ppsim_hdf5 INTERFACE)
set_target_properties(ppsim_hdf5 PROPERTIES EXPORT_NAME hdf5)
set(PPSIM_HDF5_LINKED "hdf5::hdf5 (shared)")
if(PPSIM_STATIC_HDF5 AND HDF5_C_LIBRARY_hdf5)
  get_filename_component(_ppsim_hdf5_dir "${HDF5_C_LIBRARY_hdf5}" DIRECTORY)
  get_filename_component(_ppsim_hdf5_name "${HDF5_C_LIBRARY_hdf5}" NAME_WE)
  find_library(PPSIM_HDF5_STATIC_LIBRARY NAMES ${_ppsim_hdf5_name}.a PATHS "${_ppsim_hdf5_dir}" NO_DEFAULT_PATH)
  find_library(PPSIM_SZIP_LIBRARY NAMES sz)
endif()
# The archive's own dependencies are those of Debian's serial build (libsz, libz, libdl, libm): a program linked
# with them must build here, or the shared library is used (another HDF5 build may need others).
if(PPSIM_STATIC_HDF5 AND PPSIM_HDF5_STATIC_LIBRARY AND PPSIM_SZIP_LIBRARY)
  include(CheckCSourceCompiles)
  set(CMAKE_REQUIRED_INCLUDES ${HDF5_INCLUDE_DIRS})
  set(CMAKE_REQUIRED_LIBRARIES ${PPSIM_HDF5_STATIC_LIBRARY} ${PPSIM_SZIP_LIBRARY} ${ZLIB_LIBRARIES} ${CMAKE_DL_LIBS} m)
  check_c_source_compiles("#include <hdf5.h>\nint main(void) { return H5open() < 0; }" PPSIM_HDF5_STATIC_LINKS)
  unset(CMAKE_REQUIRED_INCLUDES)
  unset(CMAKE_REQUIRED_LIBRARIES)
endif()
if(PPSIM_STATIC_HDF5 AND PPSIM_HDF5_STATIC_LIBRARY AND PPSIM_SZIP_LIBRARY AND PPSIM_HDF5_STATIC_LINKS)
  set(PPSIM_HDF5_LINKED "${PPSIM_HDF5_STATIC_LIBRARY}")
  target_include_directories(ppsim_hdf5 INTERFACE $<BUILD_INTERFACE:${HDF5_INCLUDE_DIRS}>)
  target_link_libraries(ppsim_hdf5 INTERFACE $<BUILD_INTERFACE:${PPSIM_HDF5_STATIC_LIBRARY}> $<BUILD_INTERFACE:${PPSIM_SZIP_LIBRARY}>
                                             $<BUILD_INTERFACE:ZLIB::ZLIB> $<BUILD_INTERFACE:${CMAKE_DL_LIBS}> $<BUILD_INTERFACE:m>
                                             $<INSTALL_INTERFACE:hdf5::hdf5>)
else()
  target_link_libraries(ppsim_hdf5 INTERFACE hdf5::hdf5)
endif()
message(STATUS "ppsim: HDF5 ${PPSIM_HDF5_LINKED}")
# SUNDIALS CVODE (Debian libsundials-dev) for integrator = "cvode" (core/cvode.cpp). Found by its libraries: the
# Debian package's SUNDIALSConfig.cmake names targets of every optional module (PETSc, hypre) it was built with.
find_path(SUNDIALS_INCLUDE_DIR cvode/cvode.h)
foreach(lib sundials_cvode sundials_nvecserial sundials_sunlinsoldense sundials_sunmatrixdense)
  find_library(SUNDIALS_${lib}_LIBRARY ${lib})
  if(NOT SUNDIALS_${lib}_LIBRARY OR NOT SUNDIALS_INCLUDE_DIR)
    message(FATAL_ERROR "SUNDIALS ${lib} not found (Debian: libsundials-dev; scripts/setup installs it)")
  endif()
  list(APPEND SUNDIALS_LIBRARIES ${SUNDIALS_${lib}_LIBRARY})
endforeach()
# Ceres Solver (Debian libceres-dev) for `ppsim calibrate`, linked by ppsim::calibrate alone and so by the program
# ppsim-calibrate that ppsim execs for that command (app/CMakeLists.txt), not by ppsim.
find_package(Ceres REQUIRED)
# MPI (OpenMPI or another) for `mpirun -np N ppsim mc …`: on by default when CMake finds it. Its C interface: the
# C++ bindings (libmpi_cxx, deprecated since MPI 2.2) are not used, and not loaded at each start.
find_package(MPI COMPONENTS C QUIET)
option(PPSIM_WITH_MPI "Build ppsim mc with MPI (distributed studies)" ${MPI_C_FOUND})
if(PPSIM_WITH_MPI AND NOT MPI_C_FOUND)
  message(FATAL_ERROR "PPSIM_WITH_MPI is ON but no MPI for C was found (Debian: libopenmpi-dev openmpi-bin)")
endif()
message(STATUS "ppsim: MPI ${PPSIM_WITH_MPI}")

# The layers, each linking only downward (DESIGN.md; scripts/check_layers enforces the includes):
# core -> config -> io -> montecarlo -> analysis -> calibrate (analysis/calibrate) -> app.
add_subdirectory(core)
add_subdirectory(montecarlo)
add_subdirectory(analysis)
add_subdirectory(app)

# install() and export(): find_package(ppsim) in a program that embeds the simulator (tests/install/ builds one).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS ppsim_core ppsim_config ppsim_hdf5 ppsim_io ppsim_montecarlo ppsim_analysis ppsim_calibrate EXPORT ppsimTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS ppsim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS ppsim_calibrate_exe RUNTIME DESTINATION ${PPSIM_CALIBRATE_LIBEXEC_DIR})
install(DIRECTORY core montecarlo analysis DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.hpp" PATTERN "report" EXCLUDE)
install(DIRECTORY analysis/report/ DESTINATION ${CMAKE_INSTALL_DATADIR}/ppsim/report
        PATTERN "tests" EXCLUDE PATTERN "__pycache__" EXCLUDE)
set(PPSIM_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/ppsim)
install(EXPORT ppsimTargets NAMESPACE ppsim:: DESTINATION ${PPSIM_CMAKE_DIR})
export(EXPORT ppsimTargets NAMESPACE ppsim:: FILE ${PROJECT_BINARY_DIR}/ppsimTargets.cmake)
configure_package_config_file(cmake/ppsimConfig.cmake.in ${PROJECT_BINARY_DIR}/ppsimConfig.cmake
                              INSTALL_DESTINATION ${PPSIM_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/ppsimConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/ppsimConfig.cmake ${PROJECT_BINARY_DIR}/ppsimConfigVersion.cmake
        DESTINATION ${PPSIM_CMAKE_DIR})

if(PPSIM_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(PPSIM_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(PPSIM_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
