add_subdirectory(io)

# ppsim::montecarlo: dispersions, sampling, one run of a study, the OpenMP / MPI driver, resume, merge. It writes the
# study file through ppsim::io and never includes analysis/: the statistics of a finished study are a step the
# caller hands to the driver and to merge (StudyOptions::finish_step, MergeOptions::finish_step; the app passes
# analysis::writeStudyStatistics), so they are written inside the file before it is marked complete.
add_library(ppsim_montecarlo
  distributions.cpp
  dispersion.cpp
  driver.cpp
  key_path.cpp
  merge.cpp
  mpi.cpp
  run_codec.cpp
  sample_store.cpp
  sampler.cpp
  study.cpp
  study_file.cpp)
add_library(ppsim::montecarlo ALIAS ppsim_montecarlo)
set_target_properties(ppsim_montecarlo PROPERTIES EXPORT_NAME montecarlo)
target_link_libraries(ppsim_montecarlo PUBLIC ppsim::config ppsim::io Boost::headers OpenMP::OpenMP_CXX)
# Eigen must not start threads of its own inside the driver's OpenMP region.
target_compile_definitions(ppsim_montecarlo PRIVATE EIGEN_DONT_PARALLELIZE)
if(PPSIM_WITH_MPI)
  target_sources(ppsim_montecarlo PRIVATE mpi_driver.cpp)
  target_link_libraries(ppsim_montecarlo PRIVATE MPI::MPI_C)
  # mpi.h without its C++ bindings (OpenMPI, MPICH).
  target_compile_definitions(ppsim_montecarlo PRIVATE PPSIM_HAVE_MPI=1 OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
endif()
