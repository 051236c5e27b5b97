#include "montecarlo/mpi.hpp"

#include <cstdio>
#include <cstdlib>
#include <initializer_list>

#ifdef PPSIM_HAVE_MPI
#include <mpi.h>
#endif

namespace ppsim::mpi {

bool available() {
#ifdef PPSIM_HAVE_MPI
  return true;
#else
  return false;
#endif
}

bool launched() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
    if (std::getenv(v) != nullptr) return true;
  return false;
}

namespace {
int envInt(std::initializer_list<const char*> names, int fallback) {
  for (const char* v : names)
    if (const char* s = std::getenv(v)) return std::atoi(s);
  return fallback;
}
}  // namespace

int launcherRank() { return envInt({"OMPI_COMM_WORLD_RANK", "PMIX_RANK", "PMI_RANK"}, 0); }
int launcherSize() { return envInt({"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"}, 1); }

#ifdef PPSIM_HAVE_MPI

Session::Session() {
  int already = 0;
  MPI_Initialized(&already);
  if (already || !launched()) return;
  int provided = 0;
  if (MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS) {
    std::fputs("ppsim: error: MPI_Init_thread failed\n", stderr);
    std::exit(1);
  }
  if (provided < MPI_THREAD_FUNNELED) {
    std::fputs("ppsim: error: the MPI library does not provide MPI_THREAD_FUNNELED\n", stderr);
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
  initialised_ = true;
}

Session::~Session() {
  if (initialised_) MPI_Finalize();
}

namespace {
bool active() {
  int init = 0, fin = 0;
  MPI_Initialized(&init);
  MPI_Finalized(&fin);
  return init && !fin;
}
}  // namespace

int worldRank() {
  if (!active()) return 0;
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}

int worldSize() {
  if (!active()) return 1;
  int n = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &n);
  return n;
}

void abortJob(int code) {
  std::fflush(stdout);
  std::fflush(stderr);
  if (active()) MPI_Abort(MPI_COMM_WORLD, code);
  std::exit(code);
}

#else

Session::Session() = default;
Session::~Session() = default;
int worldRank() { return 0; }
int worldSize() { return 1; }
void abortJob(int code) {
  std::fflush(stdout);
  std::fflush(stderr);
  std::exit(code);
}

#endif

}  // namespace ppsim::mpi
