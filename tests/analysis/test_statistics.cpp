// ppsim_analysis: moments, type-7 quantiles, standard errors, bootstrap intervals and envelopes,
// against hand-computed values and against the sampling distributions they claim to describe.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <random>
#include <string>

#include "analysis/statistics.hpp"

using namespace ppsim::analysis;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Standard normal numbers from a fixed seed, by Box–Muller on a portable generator (independent of the
// code under test).
std::vector<double> normals(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 g(seed);
  auto u = [&] { return (static_cast<double>(g() >> 11) + 0.5) * 0x1.0p-53; };
  std::vector<double> x;
  while (x.size() < n) {
    const double r = std::sqrt(-2 * std::log(u())), a = 2 * M_PI * u();
    x.push_back(r * std::cos(a));
    if (x.size() < n) x.push_back(r * std::sin(a));
  }
  return x;
}

}  // namespace

TEST(Statistics, MomentsOfASmallSampleByHand) {
  // 1, 2, 4, 7 and two NaN (not reached): mean 3.5, deviations −2.5, −1.5, 0.5, 3.5,
  // s² = (6.25 + 2.25 + 0.25 + 12.25)/3 = 7, m4 = (39.0625 + 5.0625 + 0.0625 + 150.0625)/4 = 48.5625.
  const Moments m = computeMoments({1.0, kNaN, 2.0, 4.0, kNaN, 7.0});
  EXPECT_EQ(m.n, 4u);
  EXPECT_DOUBLE_EQ(m.mean, 3.5);
  EXPECT_DOUBLE_EQ(m.std, std::sqrt(7.0));
  EXPECT_DOUBLE_EQ(m.min, 1.0);
  EXPECT_DOUBLE_EQ(m.max, 7.0);
  EXPECT_DOUBLE_EQ(m.m4, 48.5625);
  EXPECT_DOUBLE_EQ(standardErrorOfMean(m), std::sqrt(7.0) / 2.0);
  // Var(s²) = (m4 − s⁴ (n−3)/(n−1))/n = (48.5625 − 49/3)/4.
  EXPECT_DOUBLE_EQ(standardErrorOfStd(m), std::sqrt((48.5625 - 49.0 / 3.0) / 4.0) / (2 * std::sqrt(7.0)));
  EXPECT_EQ(computeMoments({kNaN}).n, 0u);
  EXPECT_TRUE(std::isnan(computeMoments({1.0}).std));
}

TEST(Statistics, QuantilesInterpolateLikeNumpy) {
  // numpy.quantile([1, 2, 4, 7, 11], p) (linear): p = 0.1 → 1.4, 0.5 → 4, 0.9 → 9.4, 0.00135 → 1.0054, 1 → 11.
  const std::vector<double> v{1, 2, 4, 7, 11};
  EXPECT_NEAR(quantileSorted(v, 0.1), 1.4, 1e-15);
  EXPECT_DOUBLE_EQ(quantileSorted(v, 0.5), 4.0);
  EXPECT_NEAR(quantileSorted(v, 0.9), 9.4, 1e-14);
  EXPECT_NEAR(quantileSorted(v, 0.00135), 1.0054, 1e-15);
  EXPECT_DOUBLE_EQ(quantileSorted(v, 1.0), 11.0);
  EXPECT_TRUE(std::isnan(quantileSorted({}, 0.5)));
}

TEST(Statistics, StandardErrorsMatchTheSpreadOverRepeatedSamples) {
  // 400 samples of n = 200 standard normals: the standard deviation of the 400 means and of the 400 standard
  // deviations against the average standard errors. The spread of 400 values is known to ±7 % (±2 SE of a
  // standard deviation from 400 values: 2/√(2·399)), so ±15 % is safe.
  constexpr std::size_t reps = 400, n = 200;
  std::vector<double> means, stds, se_means, se_stds;
  for (std::size_t r = 0; r < reps; ++r) {
    const Moments m = computeMoments(normals(n, 1000 + r));
    means.push_back(m.mean);
    stds.push_back(m.std);
    se_means.push_back(standardErrorOfMean(m));
    se_stds.push_back(standardErrorOfStd(m));
  }
  const Moments spread_mean = computeMoments(means), spread_std = computeMoments(stds);
  const double se_mean = computeMoments(se_means).mean, se_std = computeMoments(se_stds).mean;
  EXPECT_NEAR(spread_mean.std / se_mean, 1.0, 0.15);
  EXPECT_NEAR(spread_std.std / se_std, 1.0, 0.15);
  // For normal data SE(s) ≈ σ/√(2(n−1)).
  EXPECT_NEAR(se_std, 1.0 / std::sqrt(2.0 * (n - 1)), 0.1 / std::sqrt(2.0 * (n - 1)));
}

TEST(Statistics, BootstrapIntervalOfTheMedianHasTheAsymptoticWidth) {
  // The median of n normals has standard error σ √(π/(2n)); a 95 % interval is ±1.96 of that.
  constexpr std::size_t n = 2000;
  std::vector<double> x = normals(n, 7);
  std::sort(x.begin(), x.end());
  BootstrapOptions opt;
  opt.resamples = 2000;
  const auto ci = bootstrapQuantileIntervals(x, {0.5, 0.025}, opt);
  const double half = 0.5 * (ci[0][1] - ci[0][0]);
  const double expected = 1.959964 * std::sqrt(M_PI / (2.0 * n));
  EXPECT_NEAR(half / expected, 1.0, 0.2) << ci[0][0] << " .. " << ci[0][1];
  const double med = quantileSorted(x, 0.5);
  EXPECT_LT(ci[0][0], med);
  EXPECT_GT(ci[0][1], med);
  // A fixed seed: the same interval every time.
  EXPECT_EQ(bootstrapQuantileIntervals(x, {0.5}, opt)[0], ci[0]);
}

TEST(Statistics, BootstrapIntervalsCoverTheTrueQuantileNinetyFivePercentOfTheTime) {
  // 300 samples of n = 1000 standard normals: the 95 % intervals of the median and of the 2.5 % point
  // (true values 0 and −1.959964) must each cover the truth in 95 % of them, ± 4 binomial standard
  // errors (√(0.95 · 0.05 / 300) = 1.3 %).
  constexpr int reps = 300;
  int hit_median = 0, hit_tail = 0;
  for (int r = 0; r < reps; ++r) {
    std::vector<double> x = normals(1000, 5000 + static_cast<std::uint64_t>(r));
    std::sort(x.begin(), x.end());
    BootstrapOptions opt;
    opt.resamples = 400;
    opt.seed = static_cast<std::uint64_t>(r);
    const auto ci = bootstrapQuantileIntervals(x, {0.5, 0.025}, opt);
    hit_median += ci[0][0] <= 0.0 && 0.0 <= ci[0][1];
    hit_tail += ci[1][0] <= -1.959964 && -1.959964 <= ci[1][1];
  }
  const double band = 4 * std::sqrt(0.95 * 0.05 / reps);
  EXPECT_NEAR(hit_median / double(reps), 0.95, band);
  EXPECT_NEAR(hit_tail / double(reps), 0.95, band);
  RecordProperty("coverage_median", std::to_string(hit_median / double(reps)));
  RecordProperty("coverage_2.5pct", std::to_string(hit_tail / double(reps)));
}

TEST(Statistics, BootstrapByCountsEqualsSortingTheResample) {
  // The counting shortcut must give exactly what sorting each resample would: check one resample
  // reproduced by hand with the same generator sequence (SplitMix64, documented in statistics.cpp).
  const std::vector<double> x{0.5, 1.0, 1.5, 3.0, 8.0};
  BootstrapOptions opt;
  opt.resamples = 2;     // the percentile interval of two values is their range
  opt.confidence = 0.0;  // … and at confidence 0 both ends are their midpoint
  const auto ci = bootstrapQuantileIntervals(x, {0.5}, opt);
  // Reproduce: SplitMix64 from opt.seed, 5 indices per resample, below(n) = ⌊(z >> 11) 2^-53 n⌋.
  std::uint64_t s = opt.seed;
  auto next = [&] {
    std::uint64_t z = (s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  };
  std::vector<double> medians;
  for (int b = 0; b < 2; ++b) {
    std::vector<double> r;
    for (int i = 0; i < 5; ++i) r.push_back(x[static_cast<std::size_t>(static_cast<double>(next() >> 11) * 0x1.0p-53 * 5.0)]);
    std::sort(r.begin(), r.end());
    medians.push_back(r[2]);
  }
  const double mid = 0.5 * (medians[0] + medians[1]);
  EXPECT_DOUBLE_EQ(ci[0][0], mid);
  EXPECT_DOUBLE_EQ(ci[0][1], mid);
}

TEST(Statistics, SummaryAndRunsForATargetError) {
  const Summary s = summarize(normals(1000, 3));
  EXPECT_EQ(s.moments.n, 1000u);
  for (std::size_t l = 0; l + 1 < kQuantileLevels.size(); ++l) EXPECT_LT(s.quantiles[l], s.quantiles[l + 1]);
  for (std::size_t l = 0; l < kQuantileLevels.size(); ++l) {
    EXPECT_LE(s.ci_low[l], s.quantiles[l]);
    EXPECT_GE(s.ci_high[l], s.quantiles[l]);
  }
  // SE = s/√n = target ⇔ n = (s/target)²: σ = 2, target 0.1 → 400 runs.
  EXPECT_DOUBLE_EQ(runsForStandardError(2.0, 0.1), 400.0);
  EXPECT_DOUBLE_EQ(runsForStandardError(2.0, 0.3), std::ceil(400.0 / 9.0));
}

TEST(Statistics, EnvelopeOverRunsOfDifferentLength) {
  // Three runs, four samples; the third run stopped after two samples.
  const std::vector<double> v{0, 1, 2,    3,  //
                              2, 3, 4,    5,  //
                              4, 5, kNaN, kNaN};
  const Envelope e = computeEnvelope(v, 3, 4);
  EXPECT_EQ(e.n, (std::vector<double>{3, 3, 2, 2}));
  EXPECT_DOUBLE_EQ(e.mean[0], 2.0);
  EXPECT_DOUBLE_EQ(e.std[0], 2.0);
  EXPECT_DOUBLE_EQ(e.mean[3], 4.0);
  const std::size_t L = kQuantileLevels.size();
  EXPECT_DOUBLE_EQ(e.quantiles[0 * L + 2], 2.0);  // median of 0, 2, 4
  EXPECT_DOUBLE_EQ(e.quantiles[3 * L + 2], 4.0);  // median of 3, 5
}

TEST(Statistics, EnvelopeBySelectionIsTheSortedRuleToTheBit) {
  // computeEnvelope selects the order statistics in place (selectQuantiles) instead of sorting each sample:
  // against the sort-based rule (quantileSorted on the sorted finite values, computeMoments on the column) on
  // columns of every length from 0 to 300 runs, with NaN, ties, a constant column and a single value. Exact
  // equality: the selected ranks hold the values a sort puts there and the moments sum in the same order.
  std::mt19937_64 g(42);
  for (std::size_t runs : {0u, 1u, 2u, 3u, 4u, 7u, 100u, 199u, 200u, 300u, 1000u, 2001u}) {
    const std::size_t samples = 6;
    std::vector<double> v(runs * samples);
    for (std::size_t r = 0; r < runs; ++r)
      for (std::size_t k = 0; k < samples; ++k) {
        const double u = static_cast<double>(g() >> 11) * 0x1.0p-53;
        double x = 100.0 * (u - 0.3);
        if (k == 1) x = std::round(x / 20.0);  // many ties
        if (k == 2) x = 3.25;                  // constant
        if (k == 3 && g() % 4 == 0) x = kNaN;  // not reached
        if (k == 4 && r > 0) x = kNaN;         // one value
        if (k == 5) x = -x;
        v[r * samples + k] = x;
      }
    const Envelope e = computeEnvelope(v, runs, samples);
    const std::size_t L = kQuantileLevels.size();
    for (std::size_t k = 0; k < samples; ++k) {
      std::vector<double> col, finite;
      for (std::size_t r = 0; r < runs; ++r) {
        col.push_back(v[r * samples + k]);
        if (std::isfinite(col.back())) finite.push_back(col.back());
      }
      std::sort(finite.begin(), finite.end());
      const Moments m = computeMoments(col);
      EXPECT_EQ(e.n[k], static_cast<double>(m.n)) << runs << " runs, sample " << k;
      EXPECT_EQ(std::isnan(e.mean[k]), std::isnan(m.mean));
      if (!std::isnan(m.mean)) {
        EXPECT_EQ(e.mean[k], m.mean) << runs << " runs, sample " << k;
      }
      if (!std::isnan(m.std)) {
        EXPECT_EQ(e.std[k], m.std) << runs << " runs, sample " << k;
      }
      for (std::size_t l = 0; l < L; ++l) {
        const double want = quantileSorted(finite, kQuantileLevels[l]);
        if (std::isnan(want))
          EXPECT_TRUE(std::isnan(e.quantiles[k * L + l]));
        else
          EXPECT_EQ(e.quantiles[k * L + l], want) << runs << " runs, sample " << k << ", level " << kQuantileLevels[l];
      }
    }
  }
}

TEST(Statistics, EnvelopeBySampleIsTheRunMajorKernelToTheBit) {
  // The study's envelopes gather each sample's runs side by side (computeEnvelopeBySample); the same values
  // laid out run-major (computeEnvelope, which transposes them into that kernel) give the same numbers exactly
  // (n, mean, std, every quantile), NaN and ties included, for several run counts, while the output's memory is
  // reused from a larger call to a smaller one (every entry rewritten, none left from the larger call).
  std::mt19937_64 g(7);
  Envelope by_sample;
  for (std::size_t runs : {300u, 0u, 1u, 5u, 200u}) {
    const std::size_t samples = 9;
    std::vector<double> run_major(runs * samples), sample_major(runs * samples);
    for (std::size_t r = 0; r < runs; ++r)
      for (std::size_t k = 0; k < samples; ++k) {
        double x = static_cast<double>(g() >> 11) * 0x1.0p-53 - 0.5;
        if (k == 1) x = std::round(8.0 * x);
        if (k == 2 && g() % 3 == 0) x = kNaN;
        if (k == 3 && r % 2 == 1) x = std::numeric_limits<double>::infinity();  // not finite: left out as NaN is
        run_major[r * samples + k] = x;
        sample_major[k * runs + r] = x;
      }
    const Envelope e = computeEnvelope(run_major, runs, samples);
    computeEnvelopeBySample(sample_major.data(), runs, samples, by_sample);
    const auto same = [](const std::vector<double>& a, const std::vector<double>& b) {
      if (a.size() != b.size()) return false;
      for (std::size_t i = 0; i < a.size(); ++i)
        if (!(a[i] == b[i] || (std::isnan(a[i]) && std::isnan(b[i])))) return false;
      return true;
    };
    EXPECT_TRUE(same(e.n, by_sample.n)) << runs;
    EXPECT_TRUE(same(e.mean, by_sample.mean)) << runs;
    EXPECT_TRUE(same(e.std, by_sample.std)) << runs;
    EXPECT_TRUE(same(e.quantiles, by_sample.quantiles)) << runs;
  }
}

namespace {

// computeEnvelopeOfRuns of `run` (component c of sample i at i·comps + c; an empty run: without the signal)
// against computeEnvelope of each component laid out run-major, every number to the bit (NaN as NaN, −0 as −0).
void expectEnvelopeOfRunsToTheBit(const std::vector<std::vector<double>>& run, std::size_t samples, std::size_t comps,
                                  const std::string& what) {
  const std::size_t runs = run.size(), L = kQuantileLevels.size();
  std::vector<const double*> data(runs, nullptr);
  std::vector<std::size_t> sizes(runs, 0);
  for (std::size_t k = 0; k < runs; ++k)
    if (!run[k].empty()) {
      data[k] = run[k].data();
      sizes[k] = run[k].size();
    }
  std::vector<double> n(samples, -1.0), mean(samples * comps, -1.0), sd(samples * comps, -1.0), q(samples * comps * L, -1.0);
  computeEnvelopeOfRuns(data.data(), sizes.data(), runs, samples, comps, n.data(), mean.data(), sd.data(), q.data());
  const auto bits = [](double a, double b) {
    return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b) || (std::isnan(a) && std::isnan(b));
  };
  std::size_t wrong = 0;
  for (std::size_t c = 0; c < comps; ++c) {
    std::vector<double> run_major(runs * samples, kNaN);
    for (std::size_t k = 0; k < runs; ++k)
      for (std::size_t i = 0; i < samples; ++i)
        if (i * comps + c < sizes[k]) run_major[k * samples + i] = run[k][i * comps + c];
    const Envelope e = computeEnvelope(run_major, runs, samples);
    for (std::size_t i = 0; i < samples; ++i) {
      const std::size_t j = i * comps + c;
      if (c + 1 == comps) {
        EXPECT_EQ(n[i], e.n[i]) << what << ", sample " << i;
      }
      EXPECT_TRUE(bits(mean[j], e.mean[i])) << what << ", sample " << i << ", c " << c;
      EXPECT_TRUE(bits(sd[j], e.std[i])) << what << ", sample " << i << ", c " << c;
      for (std::size_t l = 0; l < L; ++l)
        if (!bits(q[j * L + l], e.quantiles[i * L + l]) && ++wrong <= 10)
          ADD_FAILURE() << what << ", sample " << i << ", c " << c << ", level " << l << ": " << q[j * L + l] << " instead of "
                        << e.quantiles[i * L + l];
    }
  }
  EXPECT_EQ(wrong, 0u) << what;
}

}  // namespace

TEST(Statistics, EnvelopeOfRunsInPlaceIsTheRunMajorKernelToTheBit) {
  // The study's envelopes read each run's samples where they lie (computeEnvelopeOfRuns: one array per run,
  // component c of sample i at i·comps + c). Against computeEnvelope on each component laid out run-major (NaN
  // past a run's end and for a run without the signal): the same n, mean, std and quantiles exactly, for 1, 2, 3
  // and 4 components (one gather for all: a block of 8 samples, or fewer at the end), runs of different lengths (one
  // ending inside a sample's components), a run without the signal, NaN, infinities and ties; to the bit
  // (expectEnvelopeOfRunsToTheBit).
  std::mt19937_64 g(11);
  for (std::size_t comps : {1u, 2u, 3u, 4u})
    for (std::size_t runs : {0u, 1u, 2u, 7u, 150u}) {
      const std::size_t samples = 23;
      std::vector<std::vector<double>> run(runs);
      for (std::size_t k = 0; k < runs; ++k) {
        if (runs > 2 && k == 1) continue;  // without the signal
        std::size_t size = samples * comps;
        if (k % 3 == 2) size = (g() % samples) * comps;  // stopped early
        if (k == 4) size = 10 * comps + comps / 2;       // stopped inside a sample
        run[k].resize(size);
        for (std::size_t j = 0; j < size; ++j) {
          double x = static_cast<double>(g() >> 11) * 0x1.0p-53 - 0.5;
          if (j / comps == 5) x = std::round(4.0 * x);  // ties
          if (j / comps == 6 && g() % 3 == 0) x = kNaN;
          if (j / comps == 7 && k % 2 == 1) x = -std::numeric_limits<double>::infinity();
          run[k][j] = x;
        }
      }
      expectEnvelopeOfRunsToTheBit(run, samples, comps, std::to_string(comps) + " components, " + std::to_string(runs) + " runs");
    }
}

TEST(Statistics, EnvelopeOfRunsByThePreviousOrderIsTheSelectionToTheBit) {
  // computeEnvelopeOfRuns sorts each sample's values from the runs' order at the sample before (insertion sort,
  // a full sort past a budget of moves) instead of selecting the ranks afresh. Against the selection (computeEnvelope),
  // to the bit, over 70 samples (several blocks of 8, the order carried from block to block): smooth random walks
  // that swap a few runs a sample, an order that reverses (x → −x) and one that is shuffled (both past the budget),
  // ties, NaN that comes and goes, runs that end early (one inside a sample's components) or have not the signal,
  // and columns of −0 and +0 (equal, but the selection's zero is the one to return).
  std::mt19937_64 g(2026);
  const auto u = [&] { return static_cast<double>(g() >> 11) * 0x1.0p-53; };
  const std::size_t samples = 70;
  for (std::size_t comps : {1u, 3u})
    for (std::size_t runs : {0u, 1u, 2u, 3u, 9u, 64u, 301u}) {
      std::vector<std::vector<double>> run(runs);
      std::vector<double> walk(runs * comps);
      for (double& x : walk) x = u();
      for (std::size_t k = 0; k < runs; ++k) {
        if (runs > 3 && k == 2) continue;  // without the signal
        std::size_t size = samples * comps;
        if (runs > 3 && k % 5 == 4) size = (g() % samples) * comps;  // stopped early
        if (runs > 3 && k == 3) size = 33 * comps + comps / 2;       // stopped inside a sample
        run[k].resize(size);
      }
      for (std::size_t i = 0; i < samples; ++i)
        for (std::size_t c = 0; c < comps; ++c) {
          const std::size_t j = i * comps + c;
          for (std::size_t k = 0; k < runs; ++k) {
            double& wk = walk[k * comps + c];
            wk += 0.02 * (u() - 0.5);  // a few neighbours swap places
            double x = wk;
            if (i >= 20 && i < 30) x = -wk;                                 // the order reverses at 20 and back at 30
            if (i == 40) x = u();                                           // shuffled
            if (i >= 44 && i < 47) x = std::round(8.0 * wk);                // ties
            if (i >= 50 && i < 53 && (k + i) % 4 == 0) x = kNaN;            // not reached at some samples, then back
            if (i == 55 || i == 56) x = (g() % 2 ? -0.0 : 0.0);             // zeros of both signs
            if (i == 57) x = -0.0;                                          // one sign only
            if (i == 58) x = (g() % 3 == 0 ? (g() % 2 ? -0.0 : 0.0) : wk);  // zeros among the values
            if (i == 60 && k % 2 == 1) x = std::numeric_limits<double>::infinity();
            if (j < run[k].size()) run[k][j] = x;
          }
        }
      expectEnvelopeOfRunsToTheBit(run, samples, comps, std::to_string(comps) + " components, " + std::to_string(runs) + " runs");
    }
}

TEST(Statistics, EnvelopeOfRunsReturnsTheSelectionsZero) {
  // −0 and +0 compare equal: sorting from the previous order (here the runs' reverse order, the values at the
  // samples before decreasing with the run) puts another of them at a rank than the selection on the values in
  // run order does. The type-7 rule's a + f(b − a) gives the same number for either (statistics.cpp says why):
  // columns of zeros of both signs, alone (every rank a zero, f = 0 at the median of an odd count) or with
  // negative values (a zero and a value at the ranks), return the selection's numbers to the bit.
  std::mt19937_64 g(5);
  for (std::size_t runs : {2u, 3u, 4u, 5u, 17u, 200u, 301u}) {
    const std::size_t samples = 40;
    std::vector<std::vector<double>> run(runs, std::vector<double>(samples));
    for (std::size_t k = 0; k < runs; ++k)
      for (std::size_t i = 0; i < samples; ++i) {
        double x = -static_cast<double>(k) - 0.01 * static_cast<double>(i);  // decreasing with the run
        if (i % 3 == 1) x = (g() % 2 ? -0.0 : 0.0);
        if (i % 3 == 2 && g() % 2) x = (g() % 2 ? -0.0 : 0.0);
        run[k][i] = x;
      }
    expectEnvelopeOfRunsToTheBit(run, samples, 1, std::to_string(runs) + " runs");
  }
}
