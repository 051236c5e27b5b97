# The HDF5 helpers on their own (no core): the study writer and ppsim_analysis both use them.
add_library(ppsim_h5 h5.cpp)
add_library(ppsim::h5 ALIAS ppsim_h5)
target_include_directories(ppsim_h5 PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ppsim_h5 PUBLIC hdf5::hdf5 PRIVATE ZLIB::ZLIB)

add_library(ppsim_montecarlo
  distributions.cpp
  dispersion.cpp
  driver.cpp
  key_path.cpp
  merge.cpp
  mpi.cpp
  run_codec.cpp
  run_output.cpp
  sampler.cpp
  study.cpp
  study_file.cpp)
add_library(ppsim::montecarlo ALIAS ppsim_montecarlo)
target_link_libraries(ppsim_montecarlo PUBLIC ppsim::core ppsim::h5 ppsim::analysis Boost::headers OpenMP::OpenMP_CXX)
# Eigen must not start threads of its own inside the driver's OpenMP region.
target_compile_definitions(ppsim_montecarlo PRIVATE EIGEN_DONT_PARALLELIZE)
if(PPSIM_WITH_MPI)
  target_sources(ppsim_montecarlo PRIVATE mpi_driver.cpp)
  target_link_libraries(ppsim_montecarlo PRIVATE MPI::MPI_CXX)
  target_compile_definitions(ppsim_montecarlo PRIVATE PPSIM_HAVE_MPI=1)
endif()
