// Statistics of a Monte Carlo study: moments, quantiles, standard errors, bootstrap confidence
// intervals and envelopes over time. Plain functions on vectors of doubles (no core, no HDF5), so the
// same code serves a study just finished, a resumed one and a file made elsewhere.
//
// Conventions (docs/output.md):
// - NaN entries are "not reached / not available" and are dropped before anything is computed; n counts
//   the rest.
// - std is the sample standard deviation (divisor n − 1).
// - Quantiles interpolate linearly between order statistics (Hyndman & Fan type 7, numpy's default):
//   with the sorted values x_0 ≤ … ≤ x_{n−1}, q(p) = x_k + (h − k)(x_{k+1} − x_k), h = (n − 1)p, k = ⌊h⌋.
// - Standard errors: SE(mean) = s/√n; SE(std) from the delta method without assuming normality,
//   Var(s²) ≈ (m4 − s⁴ (n − 3)/(n − 1))/n, SE(s) = √Var(s²)/(2s), with m4 the sample fourth central moment
//   (for normal data this is s/√(2(n − 1)) to first order).
// - Bootstrap: percentile intervals from B resamples with replacement, drawn from a fixed seed, so a
//   file's statistics never change between two computations.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace ppsim::analysis {

// 0.135 %, 2.5 %, 50 %, 97.5 %, 99.865 %: the ±3σ and ±2σ (95 %) points of a normal distribution and the median.
inline constexpr std::array<double, 5> kQuantileLevels{0.00135, 0.025, 0.5, 0.975, 0.99865};

struct Moments {
  std::size_t n = 0;
  double mean = 0.0, std = 0.0, min = 0.0, max = 0.0;  // NaN when n is too small (std needs n >= 2)
  double m4 = 0.0;                                     // fourth central moment (divisor n)
};

// Two-pass moments of the finite values of x.
Moments computeMoments(const std::vector<double>& x);
Moments computeMoments(const double* x, std::size_t size);
double standardErrorOfMean(const Moments& m);
double standardErrorOfStd(const Moments& m);

// Type-7 quantile of already sorted finite values (p in [0, 1]); NaN if empty.
double quantileSorted(const std::vector<double>& sorted, double p);
// The type-7 quantiles at levels[0 … L) (L <= kQuantileLevels.size()) of the n finite values v (reordered in
// place), into out: the numbers quantileSorted gives on the sorted values, by selection (nth_element at the
// ranks the rule reads) in O(n) each, without allocating.
void selectQuantiles(double* v, std::size_t n, const double* levels, std::size_t L, double* out);

struct BootstrapOptions {
  int resamples = 1000;
  double confidence = 0.95;  // two-sided, percentile interval
  std::uint64_t seed = 0x5eed0b007ULL;
};

// Percentile bootstrap intervals of the quantiles at `levels` of the sorted finite values. Each resample
// is drawn as counts over the sorted values (the same multiset as sorting a resample, in O(n)).
// Returns, per level, {low, high}.
std::vector<std::array<double, 2>> bootstrapQuantileIntervals(const std::vector<double>& sorted,
                                                              const std::vector<double>& levels, const BootstrapOptions& opt);

// Everything the study writes for one scalar (a key time or an output), over its finite values.
struct Summary {
  Moments moments;
  double se_mean = 0.0, se_std = 0.0;
  std::array<double, kQuantileLevels.size()> quantiles{};
  std::array<double, kQuantileLevels.size()> ci_low{}, ci_high{};  // bootstrap intervals of the quantiles
};
Summary summarize(const std::vector<double>& x, const BootstrapOptions& opt = {});

// FNV-1a of a name: a fixed, portable hash that gives each column (quantity) its own bootstrap stream.
std::uint64_t nameHash(const std::string& name);

// Runs needed for SE(mean) = target: ⌈(s/target)²⌉ (0 if s = 0, NaN if s is unknown).
double runsForStandardError(double std, double target);

// The envelope of one signal over runs at each sample time: `values` holds `runs` rows of `samples`
// values each (row-major); NaN where a run has no sample. Per sample: n, mean, std and the quantiles
// at kQuantileLevels (quantiles row-major, samples × levels).
struct Envelope {
  std::vector<double> n, mean, std, quantiles;
};
Envelope computeEnvelope(const std::vector<double>& values, std::size_t runs, std::size_t samples);
// The same of `values` sample-major (`samples` rows of `runs` values: each sample's values side by side, the
// layout the study's envelopes gather into), into `e` (its memory reused). computeEnvelope transposes and calls it.
void computeEnvelopeBySample(const double* values, std::size_t runs, std::size_t samples, Envelope& e);
// The envelope of one signal whose runs lie where they are, each its own array (the study's envelopes, from the
// sample store without a copy): run k's sizes[k] doubles at data[k] (nullptr: the run has not the signal),
// component c of sample i at i·comps + c, NaN past a run's end. Each sample's K values are gathered straight
// from the runs into the thread's column, in run order (a block of samples at a time, each run's values for the
// block read side by side). The quantiles are read from the sample's values sorted from the runs' order at the
// sample before (insertion sort, a full sort past a bound: O(n + inversions) for smooth signals) instead of
// selected; every number is the one computeEnvelopeBySample gives on the sample-major layout of the same values,
// to the bit. Writes n [samples] (the count of the last component), mean and std [samples × comps] and
// quantiles [samples × comps × L], every entry.
void computeEnvelopeOfRuns(const double* const* data, const std::size_t* sizes, std::size_t runs, std::size_t samples,
                           std::size_t comps, double* n, double* mean, double* std, double* quantiles);

}  // namespace ppsim::analysis
