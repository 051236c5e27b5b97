#include "analysis/statistics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <span>

namespace ppsim::analysis {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// SplitMix64 (Steele, Lea & Flood 2014): a small, well-mixed, portable generator for the bootstrap.
struct SplitMix64 {
  std::uint64_t s;
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  // Uniform in [0, n): 53 random bits scaled (bias below n·2^-53).
  std::size_t below(std::size_t n) {
    const auto k = static_cast<std::size_t>(static_cast<double>(next() >> 11) * 0x1.0p-53 * static_cast<double>(n));
    return std::min(k, n - 1);
  }
};

std::vector<double> finiteSorted(const std::vector<double>& x) {
  std::vector<double> v;
  v.reserve(x.size());
  for (double e : x)
    if (std::isfinite(e)) v.push_back(e);
  std::sort(v.begin(), v.end());
  return v;
}

}  // namespace

Moments computeMoments(const std::vector<double>& x) { return computeMoments(x.data(), x.size()); }

Moments computeMoments(const double* x, std::size_t size) {
  Moments m;
  double sum = 0.0;
  m.min = std::numeric_limits<double>::infinity();
  m.max = -m.min;
  for (const double e : std::span(x, size))
    if (std::isfinite(e)) {
      ++m.n;
      sum += e;
      m.min = std::min(m.min, e);
      m.max = std::max(m.max, e);
    }
  if (m.n == 0) return {0, kNaN, kNaN, kNaN, kNaN, kNaN};
  m.mean = sum / static_cast<double>(m.n);
  double s2 = 0.0, s4 = 0.0;
  for (const double e : std::span(x, size))
    if (std::isfinite(e)) {
      const double d = e - m.mean, d2 = d * d;
      s2 += d2;
      s4 += d2 * d2;
    }
  const double n = static_cast<double>(m.n);
  if (m.min == m.max) m.mean = m.min, s2 = 0.0, s4 = 0.0;  // equal values: no round-off spread
  m.std = m.n >= 2 ? std::sqrt(s2 / (n - 1.0)) : kNaN;
  m.m4 = s4 / n;
  return m;
}

double standardErrorOfMean(const Moments& m) { return m.n >= 2 ? m.std / std::sqrt(static_cast<double>(m.n)) : kNaN; }

double standardErrorOfStd(const Moments& m) {
  if (m.n < 4) return kNaN;
  if (m.std == 0.0) return 0.0;
  const double n = static_cast<double>(m.n), s2 = m.std * m.std;
  const double var_s2 = std::max(m.m4 - s2 * s2 * (n - 3.0) / (n - 1.0), 0.0) / n;
  return std::sqrt(var_s2) / (2.0 * m.std);
}

double quantileSorted(const std::vector<double>& v, double p) {
  if (v.empty()) return kNaN;
  const double h = (static_cast<double>(v.size()) - 1.0) * p;
  const auto k = static_cast<std::size_t>(std::floor(h));
  if (k + 1 >= v.size()) return v.back();
  return v[k] + (h - static_cast<double>(k)) * (v[k + 1] - v[k]);
}

std::vector<std::array<double, 2>> bootstrapQuantileIntervals(const std::vector<double>& sorted,
                                                              const std::vector<double>& levels, const BootstrapOptions& opt) {
  const std::size_t n = sorted.size(), L = levels.size();
  std::vector<std::array<double, 2>> out(L, {kNaN, kNaN});
  if (n < 2 || opt.resamples < 2) return out;
  SplitMix64 rng{opt.seed};
  std::vector<std::uint32_t> count(n);
  std::vector<std::vector<double>> boot(L, std::vector<double>(static_cast<std::size_t>(opt.resamples)));
  // The ranks whose values each level needs: k and k + 1 of the type-7 rule.
  std::vector<std::size_t> rank(L);
  std::vector<double> frac(L);
  for (std::size_t l = 0; l < L; ++l) {
    const double h = (static_cast<double>(n) - 1.0) * levels[l];
    rank[l] = std::min(static_cast<std::size_t>(std::floor(h)), n - 1);
    frac[l] = h - static_cast<double>(rank[l]);
  }
  // Levels in increasing rank let one sweep over the counts serve all of them.
  std::vector<std::size_t> order(L);
  for (std::size_t l = 0; l < L; ++l) order[l] = l;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t c) { return rank[a] < rank[c]; });
  for (int b = 0; b < opt.resamples; ++b) {
    std::fill(count.begin(), count.end(), 0u);
    for (std::size_t i = 0; i < n; ++i) ++count[rng.below(n)];
    // The value at rank r of the resample is sorted[j] for the first j whose cumulative count exceeds r.
    auto valueAtRank = [&](std::size_t r, std::size_t& j, std::size_t& cum) {
      while (cum + count[j] <= r) cum += count[j++];
      return sorted[j];
    };
    std::size_t j = 0, cum = 0;
    for (std::size_t l : order) {
      const double lo = valueAtRank(rank[l], j, cum);
      std::size_t j2 = j, cum2 = cum;
      const double hi = rank[l] + 1 < n ? valueAtRank(rank[l] + 1, j2, cum2) : lo;
      boot[l][static_cast<std::size_t>(b)] = lo + frac[l] * (hi - lo);
    }
  }
  const double a = 0.5 * (1.0 - opt.confidence);
  for (std::size_t l = 0; l < L; ++l) {
    std::sort(boot[l].begin(), boot[l].end());
    out[l] = {quantileSorted(boot[l], a), quantileSorted(boot[l], 1.0 - a)};
  }
  return out;
}

Summary summarize(const std::vector<double>& x, const BootstrapOptions& opt) {
  Summary s;
  s.moments = computeMoments(x);
  s.se_mean = standardErrorOfMean(s.moments);
  s.se_std = standardErrorOfStd(s.moments);
  const std::vector<double> v = finiteSorted(x);
  for (std::size_t l = 0; l < kQuantileLevels.size(); ++l) s.quantiles[l] = quantileSorted(v, kQuantileLevels[l]);
  const auto ci = bootstrapQuantileIntervals(v, {kQuantileLevels.begin(), kQuantileLevels.end()}, opt);
  for (std::size_t l = 0; l < kQuantileLevels.size(); ++l) {
    s.ci_low[l] = ci[l][0];
    s.ci_high[l] = ci[l][1];
  }
  return s;
}

std::uint64_t nameHash(const std::string& name) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : name) h = (h ^ c) * 0x100000001b3ULL;
  return h;
}

double runsForStandardError(double std, double target) {
  if (!std::isfinite(std) || !(target > 0.0)) return kNaN;
  return std::ceil((std / target) * (std / target));
}

namespace {

// Puts the values at the ranks rank[a … b) (ascending, distinct, in [lo, hi)) of v where a sort of v puts them,
// given that v[lo, hi) holds the values a sort puts there (in any order). The middle rank by nth_element, then
// each side for its own ranks, so each level costs a pass over its part of the range instead of over all of it
// above the last rank; a rank at either end of its range is the range's minimum or maximum, found by a scan.
void selectRanks(double* v, std::size_t lo, std::size_t hi, const std::size_t* rank, std::size_t a, std::size_t b) {
  while (a < b) {
    if (rank[a] == lo) {
      std::iter_swap(v + lo, std::min_element(v + lo, v + hi));
      ++lo;
      ++a;
      continue;
    }
    if (rank[b - 1] + 1 == hi) {
      std::iter_swap(v + hi - 1, std::max_element(v + lo, v + hi));
      --hi;
      --b;
      continue;
    }
    const std::size_t mid = a + (b - a) / 2, r = rank[mid];
    std::nth_element(v + lo, v + r, v + hi);
    selectRanks(v, lo, r, rank, a, mid);
    lo = r + 1;  // and the ranks above r
    a = mid + 1;
  }
}

}  // namespace

void selectQuantiles(double* v, std::size_t n, const double* levels, std::size_t L, double* out) {
  if (n == 0) {
    std::fill(out, out + L, kNaN);
    return;
  }
  // The ranks the type-7 rule reads (k and k + 1 of each level), ascending and distinct: at most 2L.
  constexpr std::size_t kMaxRanks = 2 * kQuantileLevels.size();
  std::array<std::size_t, kMaxRanks> rank{};
  std::size_t R = 0;
  const auto add = [&](std::size_t r) {
    if (r >= n) return;
    std::size_t at = 0;
    while (at < R && rank[at] < r) ++at;
    if (at < R && rank[at] == r) return;
    for (std::size_t j = R; j > at; --j) rank[j] = rank[j - 1];
    rank[at] = r;
    ++R;
  };
  std::array<std::size_t, kQuantileLevels.size()> k{};
  std::array<double, kQuantileLevels.size()> frac{};
  for (std::size_t l = 0; l < L; ++l) {
    const double h = (static_cast<double>(n) - 1.0) * levels[l];
    k[l] = static_cast<std::size_t>(std::floor(h));
    frac[l] = h - static_cast<double>(k[l]);
    add(k[l]);
    add(k[l] + 1);
  }
  // Selection, not a sort: after nth_element at rank r everything left of r is <= v[r] <= everything right
  // of it, so the ranks below r are selected in [0, r) only and those above in [r + 1, n) (selectRanks). The
  // values at the ranks are those a sort puts there, whatever the order they are selected in.
  selectRanks(v, 0, n, rank.data(), 0, R);
  for (std::size_t l = 0; l < L; ++l) {  // quantileSorted's rule
    if (k[l] + 1 >= n) {
      out[l] = v[n - 1];  // n = 1 (or a level of 1): the largest value, at the selected rank n − 1
      continue;
    }
    out[l] = v[k[l]] + frac[l] * (v[k[l] + 1] - v[k[l]]);
  }
}

Envelope computeEnvelope(const std::vector<double>& values, std::size_t runs, std::size_t samples) {
  std::vector<double> by_sample(runs * samples);  // run-major to sample-major: one kernel for both layouts
  for (std::size_t r = 0; r < runs; ++r)
    for (std::size_t k = 0; k < samples; ++k) by_sample[k * runs + r] = values[r * samples + k];
  Envelope e;
  computeEnvelopeBySample(by_sample.data(), runs, samples, e);
  return e;
}

void computeEnvelopeBySample(const double* values, std::size_t runs, std::size_t samples, Envelope& e) {
  const std::size_t L = kQuantileLevels.size();
  e.n.assign(samples, 0.0);
  e.mean.assign(samples, kNaN);
  e.std.assign(samples, kNaN);
  e.quantiles.assign(samples * L, kNaN);
  // As computeEnvelope: the finite values of a sample in run order, now read from one contiguous row.
#pragma omp parallel
  {
    std::vector<double> col(runs);
#pragma omp for schedule(static)
    for (std::size_t k = 0; k < samples; ++k) {
      const double* row = values + k * runs;
      std::size_t m = 0;
      for (std::size_t r = 0; r < runs; ++r)
        if (std::isfinite(row[r])) col[m++] = row[r];
      const Moments mo = computeMoments(col.data(), m);
      e.n[k] = static_cast<double>(mo.n);
      e.mean[k] = mo.mean;
      e.std[k] = mo.std;
      selectQuantiles(col.data(), m, kQuantileLevels.data(), L, e.quantiles.data() + k * L);
    }
  }
}

namespace {

// The samples computeEnvelopeOfRuns gathers at a time: a run's values for them are side by side (kBlock·comps
// doubles, a cache line or a few), read once for all of them instead of once a sample.
constexpr std::size_t kBlock = 8;

}  // namespace

void computeEnvelopeOfRuns(const double* const* data, const std::size_t* sizes, std::size_t runs, std::size_t samples,
                           std::size_t comps, double* n, double* mean, double* std, double* quantiles) {
  const std::size_t L = kQuantileLevels.size(), blocks = (samples + kBlock - 1) / kBlock;
#pragma omp parallel
  {
    // Column w = s·comps + c (component c of the block's sample s): its finite values over the runs, in run
    // order, at cols[w·runs …), m[w] of them.
    std::vector<double> cols(kBlock * comps * runs);
    std::vector<std::size_t> m(kBlock * comps);
#pragma omp for schedule(static)
    for (std::size_t blk = 0; blk < blocks; ++blk) {
      const std::size_t i0 = blk * kBlock, i1 = std::min(samples, i0 + kBlock), j0 = i0 * comps, j1 = i1 * comps;
      std::fill(m.begin(), m.end(), 0);
      for (std::size_t k = 0; k < runs; ++k) {
        const double* p = data[k];
        if (!p) continue;
        const std::size_t end = std::min(j1, sizes[k]);  // NaN past the run's end: left out
        for (std::size_t j = j0; j < end; ++j) {
          const double x = p[j];
          if (std::isfinite(x)) cols[(j - j0) * runs + m[j - j0]++] = x;
        }
      }
      for (std::size_t i = i0; i < i1; ++i) {
        n[i] = 0.0;
        for (std::size_t c = 0; c < comps; ++c) {
          const std::size_t j = i * comps + c, w = j - j0;
          const Moments mo = computeMoments(cols.data() + w * runs, m[w]);
          n[i] = static_cast<double>(mo.n);
          mean[j] = mo.mean;
          std[j] = mo.std;
          selectQuantiles(cols.data() + w * runs, m[w], kQuantileLevels.data(), L, quantiles + j * L);
        }
      }
    }
  }
}

}  // namespace ppsim::analysis
