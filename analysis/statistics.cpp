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

namespace {

// The type-7 rule's ranks and weights for n values (Hyndman & Fan 1996, definition 7): h = (n − 1)p, k = ⌊h⌋.
void type7Ranks(std::size_t n, const double* levels, std::size_t L, std::size_t* k, double* frac) {
  for (std::size_t l = 0; l < L; ++l) {
    const double h = (static_cast<double>(n) - 1.0) * levels[l];
    k[l] = static_cast<std::size_t>(std::floor(h));
    frac[l] = h - static_cast<double>(k[l]);
  }
}

// quantileSorted's rule, q = x_k + (h − k)(x_{k+1} − x_k), read from the n > 0 values at(i) that hold the sorted
// values at the ranks k and k + 1 (all ranks when sorted, only those when selected).
template <class At>
void readType7(const At& at, std::size_t n, const std::size_t* k, const double* frac, std::size_t L, double* out) {
  for (std::size_t l = 0; l < L; ++l) {
    if (k[l] + 1 >= n) {
      out[l] = at(n - 1);  // n = 1 (or a level of 1): the largest value, at rank n − 1
      continue;
    }
    out[l] = at(k[l]) + frac[l] * (at(k[l] + 1) - at(k[l]));
  }
}

}  // namespace

void selectQuantiles(double* v, std::size_t n, const double* levels, std::size_t L, double* out) {
  if (n == 0) {
    std::fill(out, out + L, kNaN);
    return;
  }
  std::array<std::size_t, kQuantileLevels.size()> k{};
  std::array<double, kQuantileLevels.size()> frac{};
  type7Ranks(n, levels, L, k.data(), frac.data());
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
  for (std::size_t l = 0; l < L; ++l) {
    add(k[l]);
    add(k[l] + 1);
  }
  // Selection, not a sort: after nth_element at rank r everything left of r is <= v[r] <= everything right
  // of it, so the ranks below r are selected in [0, r) only and those above in [r + 1, n) (selectRanks). The
  // values at the ranks are those a sort puts there, whatever the order they are selected in.
  selectRanks(v, 0, n, rank.data(), 0, R);
  readType7([v](std::size_t i) { return v[i]; }, n, k.data(), frac.data(), L, out);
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

struct Ranked {
  double x;
  std::uint32_t run;
};

// Sorts a[0, n) by x, ascending, in O(n + inversions) when a is almost sorted (insertion sort, ties left where
// they are); past `budget` element moves (the order changed much: a discontinuity, or no previous order) the
// rest by std::sort. Either way the x's end up where any sort puts them.
void sortAdaptive(Ranked* a, std::size_t n, std::size_t budget) {
  std::size_t moves = 0;
  for (std::size_t i = 1; i < n; ++i) {
    const Ranked e = a[i];
    std::size_t j = i;
    for (; j > 0 && e.x < a[j - 1].x; --j) a[j] = a[j - 1];
    a[j] = e;
    moves += i - j;
    if (moves > budget) {
      std::sort(a, a + n, [](const Ranked& p, const Ranked& q) { return p.x < q.x; });
      return;
    }
  }
}

}  // namespace

void computeEnvelopeOfRuns(const double* const* data, const std::size_t* sizes, std::size_t runs, std::size_t samples,
                           std::size_t comps, double* n, double* mean, double* std, double* quantiles) {
  const std::size_t L = kQuantileLevels.size(), blocks = (samples + kBlock - 1) / kBlock;
  // Insertion moves allowed per value before a column is sorted afresh: the order at the previous sample is
  // kept while it helps (a smooth signal's runs swap places a few at a time).
  constexpr std::size_t kMovesPerValue = 4;
#pragma omp parallel
  {
    // Column w = s·comps + c (component c of the block's sample s): each run's value at cols[w·runs + k], NaN
    // where the run has none (computeMoments and the sort leave the non-finite values out, as the selection did).
    std::vector<double> cols(kBlock * comps * runs);
    // Per component, the runs in the order of their values at this thread's previous sample (finite ones
    // first); the current sample's finite values are gathered in that order and sorted from there.
    std::vector<std::uint32_t> order(comps * runs), missing(runs);
    std::vector<Ranked> sorted(runs);
    for (std::size_t c = 0; c < comps; ++c)
      for (std::size_t k = 0; k < runs; ++k) order[c * runs + k] = static_cast<std::uint32_t>(k);
    std::size_t previous = samples;  // the sample `order` is of (none yet)
#pragma omp for schedule(static)
    for (std::size_t blk = 0; blk < blocks; ++blk) {
      const std::size_t i0 = blk * kBlock, i1 = std::min(samples, i0 + kBlock), j0 = i0 * comps, j1 = i1 * comps;
      for (std::size_t k = 0; k < runs; ++k) {
        const double* p = data[k];
        const std::size_t end = p ? std::min(j1, std::max(j0, sizes[k])) : j0;  // NaN past the run's end
        for (std::size_t j = j0; j < end; ++j) cols[(j - j0) * runs + k] = p[j];
        for (std::size_t j = end; j < j1; ++j) cols[(j - j0) * runs + k] = kNaN;
      }
      for (std::size_t i = i0; i < i1; ++i) {
        const bool fresh = previous + 1 != i;  // no order of the sample before: a full sort
        previous = i;
        n[i] = 0.0;
        for (std::size_t c = 0; c < comps; ++c) {
          const std::size_t j = i * comps + c, w = j - j0;
          const double* col = cols.data() + w * runs;
          const Moments mo = computeMoments(col, runs);  // the finite values in run order: the same sums
          n[i] = static_cast<double>(mo.n);
          mean[j] = mo.mean;
          std[j] = mo.std;
          std::uint32_t* ord = order.data() + c * runs;
          std::size_t m = 0, gone = 0;
          for (std::size_t t = 0; t < runs; ++t) {
            const std::uint32_t k = ord[t];
            const double x = col[k];
            if (!std::isfinite(x)) {
              missing[gone++] = k;
              continue;
            }
            sorted[m++] = {x, k};
          }
          sortAdaptive(sorted.data(), m, fresh ? 0 : kMovesPerValue * m);
          for (std::size_t t = 0; t < m; ++t) ord[t] = sorted[t].run;
          std::copy(missing.begin(), missing.begin() + static_cast<std::ptrdiff_t>(gone), ord + m);
          double* out = quantiles + j * L;
          if (m == 0) {
            std::fill(out, out + L, kNaN);
            continue;
          }
          // The sorted values at the ranks are those the selection finds there, the same doubles but for the sign of a
          // zero (−0 == +0: a sort and a selection may put either at a rank). That sign never reaches a quantile:
          // with n > 1 (for levels below 1, k + 1 < n) the rule gives a + f(b − a), a <= b, f >= 0; with a and b both
          // zeros b − a is −0 only for a = +0, so a + f(b − a) is +0 whatever their signs; with one zero, b − a
          // is exact and the same for ±0 (b − ±0 = b, ±0 − a = −a), and a + f·b is f·b, or +0 when f·b = +0. With
          // n = 1 there is one value. (Tested: Statistics.EnvelopeOfRunsReturnsTheSelectionsZero.)
          std::array<std::size_t, kQuantileLevels.size()> rk{};
          std::array<double, kQuantileLevels.size()> frac{};
          type7Ranks(m, kQuantileLevels.data(), L, rk.data(), frac.data());
          readType7([&](std::size_t r) { return sorted[r].x; }, m, rk.data(), frac.data(), L, out);
        }
      }
    }
  }
}

}  // namespace ppsim::analysis
