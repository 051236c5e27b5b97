// MPI for `ppsim mc` (montecarlo/mpi_driver.cpp), in a build with PPSIM_WITH_MPI. A process started by an
// MPI launcher (mpirun, mpiexec, srun with PMI/PMIx) initialises MPI when a Session is made; one started
// by hand does not, and is a plain single process (no MPI "singleton" start-up). Without MPI in the build
// every process is rank 0 of 1.
#pragma once

namespace ppsim::mpi {

// Whether this build has MPI.
bool available();
// Whether the environment says an MPI launcher started this process (OMPI_COMM_WORLD_SIZE, PMIX_RANK,
// PMI_RANK or PMI_SIZE is set).
bool launched();
// The rank and the number of ranks the launcher's environment gives (OMPI_COMM_WORLD_RANK / _SIZE, PMIX_RANK,
// PMI_RANK / PMI_SIZE), MPI or not: 0 and 1 when it gives none.
int launcherRank();
int launcherSize();

// MPI_Init_thread (MPI_THREAD_FUNNELED: only the main thread calls MPI) if available() and launched(),
// MPI_Finalize when it ends. At most one lives at a time.
class Session {
 public:
  Session();
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

 private:
  [[maybe_unused]] bool initialised_ = false;  // read only in the MPI build
};

// The rank of this process and the size of MPI_COMM_WORLD (0 and 1 without a Session).
int worldRank();
int worldSize();
// Ends every rank of the job (MPI_Abort) with `code`; without MPI, std::exit(code).
[[noreturn]] void abortJob(int code);

}  // namespace ppsim::mpi
