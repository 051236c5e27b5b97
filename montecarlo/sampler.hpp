// Uniform numbers for the runs of a study. Every number of run i is a function of (master seed, i) and,
// for the stratified methods, of the number of sampled rows M: never of the thread that runs it or of
// the order in which runs finish (STYLE §17).
//
// - RunStream(seed, i): run i's own pseudo-random stream, a 64-bit Mersenne twister seeded by
//   std::seed_seq{seed, i} (both split in 32-bit halves). seed_seq and mt19937_64 are specified exactly by
//   the C++ standard, and the conversion to (0, 1) is ours, so a stream is the same on every platform.
// - "random": row k of run i holds the first d numbers of RunStream(seed, i).
// - "lhs" (Latin hypercube): column j of the M rows is ((π_j(k) + v_kj)/M), with π_j a permutation of
//   0 … M−1 shuffled (Fisher–Yates) by a stream of its own seeded by (seed, M, j), and v_kj the numbers of
//   RunStream(seed, i): each of the M strata [m/M, (m+1)/M) of every column holds exactly one row.
// - "sobol": row k is point k of Boost.Random's Sobol sequence (Joe–Kuo directions, Gray-code order, the
//   all-zero point counted as point 0, so rows 0 … 2^m − 1 form a whole net), randomised by a random digital shift: the 64-bit
//   integer of column j is XOR-ed with a word s_j drawn from a stream seeded by (seed, "sobol"). The shift keeps the net
//   structure (every dyadic box of a (t, m, s)-net still holds its share of points) and makes each point uniform on (0, 1)^d, so
//   estimates are unbiased and independent shifts (seeds) give error bars.
// - "saltelli" (Saltelli 2010, the scheme of the Sobol indices): the rows come in blocks of d + 2. Block b takes
//   point b of the digitally shifted Sobol sequence in 2d dimensions (as "sobol" does in d): its first d numbers are
//   row b of the matrix A, its last d row b of B. Row (d + 2) b of the sample is A_b, row (d + 2) b + 1 is B_b, and
//   row (d + 2) b + 2 + i is A_B^(i)_b: A_b with column i taken from B_b. N blocks are N (d + 2) rows; a row
//   depends on its block's point alone, never on N.
#pragma once
#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace ppsim {

enum class SamplingMethod { Random, LatinHypercube, Sobol, Saltelli };
const char* samplingMethodName(SamplingMethod m);

class RunStream {
 public:
  RunStream(std::uint64_t seed, std::uint64_t run);
  double uniform();                         // in (0, 1): (k + ½)·2^-53 from the top 53 bits
  std::uint64_t bits();                     // 64 random bits
  std::uint64_t id() const { return id_; }  // a 64-bit fingerprint of the stream (its first word), for /status

 private:
  std::mt19937_64 eng_;
  std::uint64_t id_ = 0;
};

// The seed of run i's Dryden turbulence (environment.wind.turbulence.seed): the first word of a stream
// seeded by std::seed_seq{seed, i, "TURBULEN"}, reduced below 9e15 (the config key's range). A function of
// (seed, i) alone, independent of the parameters' numbers.
std::uint64_t turbulenceSeed(std::uint64_t seed, std::uint64_t run);

class Sampler {
 public:
  // `rows`: the number of sampled (non-nominal) runs M; `dims`: numbers per row d.
  Sampler(SamplingMethod method, std::uint64_t seed, std::size_t rows, std::size_t dims);
  // Row k (0 <= k < rows) of the unit sample, for run `run` (whose stream supplies the pseudo-random part).
  std::vector<double> row(std::size_t k, std::uint64_t run) const;
  SamplingMethod method() const { return method_; }

 private:
  SamplingMethod method_;
  std::uint64_t seed_;
  std::size_t rows_, dims_;
  std::vector<std::vector<std::uint32_t>> perm_;  // lhs: π_j
  std::vector<std::uint64_t> shift_;              // sobol: s_j (saltelli: 2d of them)
  // The unit point k of the shifted Sobol sequence in shift_.size() dimensions.
  std::vector<double> sobolPoint(std::size_t k) const;
};

}  // namespace ppsim
