// Loads a model file, simulates it and writes the run's HDF5 file, through the installed ppsim libraries only.
// Usage: consumer MODEL.toml OUT.h5; prints "consumer: ok <end time> <key times>", exit 0 when the run reached
// its end time or an event that ends it, 1 otherwise, 2 for a config error (as ppsim run).
#include <cstdio>

#include "core/config/config.hpp"
#include "core/errors.hpp"
#include "core/run.hpp"
#include "core/stages.hpp"
#include "montecarlo/io/run_output.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: consumer MODEL.toml OUT.h5\n");
    return 2;
  }
  try {
    const ppsim::StagedModel sm = ppsim::loadStagedModelFile(argv[1]);
    const ppsim::LoadedModel lm = ppsim::makeOutputView(sm);
    const ppsim::RunOutcome out = ppsim::simulateStaged(sm);
    if (!out.ok) {
      std::fprintf(stderr, "consumer: the run failed at t = %g s: %s\n", out.end_time, out.reason.c_str());
      return 1;
    }
    ppsim::RunRecord rec;
    rec.steps = out.steps;
    rec.key_times = out.key_times;
    ppsim::writeRunHdf5(argv[2], lm, out.trajectory, rec, sm.phases);
    std::printf("consumer: ok %.6f %zu\n", out.end_time, out.key_times.size());
    return 0;
  } catch (const ppsim::ConfigError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
}
