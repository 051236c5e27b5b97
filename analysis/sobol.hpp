// Variance-based sensitivity: first-order and total Sobol indices from a Saltelli sample (sampling.method =
// "saltelli", montecarlo/sampler.hpp; docs/dispersions.md says when to use them rather than rank correlations).
//
// With N blocks of f_A, f_B and f_{A_B^(i)} (i = 1 … P) and V the variance of the 2N values f_A, f_B:
//   first order (Saltelli et al. 2010, Comput. Phys. Commun. 181, Table 2 (b)):
//       S_i  = (1/N) Σ_j f_B(j) (f_{A_B^(i)}(j) − f_A(j)) / V
//   total (Jansen 1999; Saltelli et al. 2010, Table 2 (f)):
//       ST_i = (1/(2N)) Σ_j (f_A(j) − f_{A_B^(i)}(j))² / V
// f is centred by the mean of f_A and f_B first (as SALib does): S_i's expectation is unchanged, its variance
// no longer grows with the mean of f (a constant c adds c (f_AB − f_A) to each of its terms).
// Percentile bootstrap intervals resample the N blocks with replacement (all P + 2 values of a block together).
#pragma once
#include <hdf5.h>

#include <array>
#include <cstddef>
#include <vector>

#include "analysis/statistics.hpp"

namespace ppsim::analysis {

struct SobolIndices {
  std::size_t blocks = 0;                                 // N
  double variance = 0.0;                                  // V
  std::vector<double> first, total;                       // [P]; NaN when V = 0 or N < 2
  std::vector<std::array<double, 2>> first_ci, total_ci;  // [P] {low, high}
};

// `y`: N blocks of P + 2 values, row-major: f_A, f_B, f_{A_B^(1)}, …, f_{A_B^(P)} (all finite).
SobolIndices computeSobolIndices(const std::vector<double>& y, std::size_t parameters, const BootstrapOptions& opt = {});

// /statistics/sobol of a study sampled with "saltelli" (layout: docs/output.md): the indices of every key time,
// phase and output over the blocks whose P + 2 runs are all ok and reach it. Nothing for other samplings.
// Returns the number of quantities written.
std::size_t writeSobolIndices(hid_t file, const BootstrapOptions& opt = {});

}  // namespace ppsim::analysis
