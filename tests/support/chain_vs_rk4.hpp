// Test helper: the 3-body cable chain (two-sided lines, a random state with slowed rates) run by RK4 at the
// paper's step h = 1e-4 and by another integrator, both sampled every 0.05 s for 1 s, and the largest position
// difference between the two on the shared output grid. The adaptive integrators' tests hold their run to it.
#pragma once
#include <algorithm>
#include <cmath>
#include <gtest/gtest.h>

#include "core/simulator.hpp"
#include "tests/support/models.hpp"

namespace ppsim::test {

struct ChainAgainstRk4 {
  double worst_position = 0.0;  // [m] max over rows and position columns
  std::size_t rows = 0, rk4_rows = 0;
  long steps = 0, rejected = 0, rk4_steps = 0;
};

// `other`'s end_time and output_interval are set to 1 s and 0.05 s. Each row's times are checked to agree (1e-12 s).
inline ChainAgainstRk4 runChainAgainstRk4(SimulationSettings other) {
  Model m = makeCableChain(3);
  for (auto& l : m.lines) l.tension_only = false;
  State s0 = makeRandomState(m, 4);
  s0.t = 0.0;
  s0.qd *= 0.25;
  SimulationSettings rk;
  rk.end_time = other.end_time = 1.0;
  rk.output_interval = other.output_interval = 0.05;
  Trajectory a, b;
  Simulator ra(m, rk, s0), rb(m, other, s0);
  ra.run(&a);
  rb.run(&b);
  ChainAgainstRk4 out{0.0, b.rows(), a.rows(), rb.acceptedSteps(), rb.rejectedSteps(), ra.acceptedSteps()};
  for (std::size_t r = 0; r < std::min(a.rows(), b.rows()); ++r) {
    EXPECT_NEAR(b.at(r, 0), a.at(r, 0), 1e-12);
    for (std::size_t c = 1; c < a.names.size(); ++c)
      if (a.units[c] == "m") out.worst_position = std::max(out.worst_position, std::abs(a.at(r, c) - b.at(r, c)));
  }
  return out;
}

}  // namespace ppsim::test
