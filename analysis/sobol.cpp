#include "analysis/sobol.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "analysis/study_tables.hpp"
#include "montecarlo/io/h5.hpp"
#include "montecarlo/io/study_layout.hpp"

namespace ppsim::analysis {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The estimators of the header over the blocks `pick` (with repetition), into first/total [P].
void estimate(const std::vector<double>& y, std::size_t P, const std::vector<std::size_t>& pick, double* first, double* total,
              double* variance) {
  const std::size_t W = P + 2, N = pick.size();
  double mean = 0.0;
  for (std::size_t j : pick) mean += y[j * W] + y[j * W + 1];
  mean /= static_cast<double>(2 * N);
  double V = 0.0;
  for (std::size_t j : pick) V += (y[j * W] - mean) * (y[j * W] - mean) + (y[j * W + 1] - mean) * (y[j * W + 1] - mean);
  V /= static_cast<double>(2 * N - 1);
  // A variance of round-off only (a quantity no input moves, 1e-15 s around its value) has no shares to give.
  if (!(V > 1e-24 * mean * mean)) V = 0.0;
  if (variance) *variance = V;
  for (std::size_t i = 0; i < P; ++i) {
    double s = 0.0, t = 0.0;
    for (std::size_t j : pick) {
      // Centred by the mean of f_A and f_B: the first-order estimator's expectation is unchanged, and its variance
      // no longer grows with the mean (a constant c added to f adds c (f_AB − f_A) to each term).
      const double fa = y[j * W] - mean, fb = y[j * W + 1] - mean, fab = y[j * W + 2 + i] - mean;
      s += fb * (fab - fa);          // Saltelli 2010
      t += (fa - fab) * (fa - fab);  // Jansen
    }
    first[i] = V > 0.0 ? s / static_cast<double>(N) / V : kNaN;
    total[i] = V > 0.0 ? t / static_cast<double>(2 * N) / V : kNaN;
  }
}

double percentile(std::vector<double>& v, double p) {
  std::sort(v.begin(), v.end());
  return quantileSorted(v, p);
}

}  // namespace

SobolIndices computeSobolIndices(const std::vector<double>& y, std::size_t P, const BootstrapOptions& opt) {
  SobolIndices out;
  const std::size_t W = P + 2, N = W > 0 ? y.size() / W : 0;
  out.blocks = N;
  out.first.assign(P, kNaN);
  out.total.assign(P, kNaN);
  out.first_ci.assign(P, {kNaN, kNaN});
  out.total_ci.assign(P, {kNaN, kNaN});
  if (N < 2) {
    out.variance = kNaN;
    return out;
  }
  std::vector<std::size_t> all(N);
  for (std::size_t j = 0; j < N; ++j) all[j] = j;
  estimate(y, P, all, out.first.data(), out.total.data(), &out.variance);
  if (!(out.variance > 0.0) || opt.resamples <= 0) return out;
  const auto B = static_cast<std::size_t>(opt.resamples);
  std::vector<double> bf(B * P), bt(B * P);
  std::mt19937_64 g(opt.seed);
  std::vector<std::size_t> pick(N);
  for (std::size_t b = 0; b < B; ++b) {
    for (auto& j : pick) j = static_cast<std::size_t>((static_cast<double>(g() >> 11) * 0x1.0p-53) * static_cast<double>(N));
    estimate(y, P, pick, bf.data() + b * P, bt.data() + b * P, nullptr);
  }
  const double lo = 0.5 * (1.0 - opt.confidence), hi = 0.5 * (1.0 + opt.confidence);
  for (std::size_t i = 0; i < P; ++i) {
    std::vector<double> f, t;
    for (std::size_t b = 0; b < B; ++b) {
      if (std::isfinite(bf[b * P + i])) f.push_back(bf[b * P + i]);
      if (std::isfinite(bt[b * P + i])) t.push_back(bt[b * P + i]);
    }
    out.first_ci[i] = {percentile(f, lo), percentile(f, hi)};
    out.total_ci[i] = {percentile(t, lo), percentile(t, hi)};
  }
  return out;
}

std::size_t writeSobolIndices(hid_t file, const BootstrapOptions& opt) {
  using namespace layout;
  std::string sampling, nominal;
  {
    h5::Handle meta = h5::openGroup(file, kMeta);
    if (h5::hasAttribute(meta.id(), kMetaSampling)) sampling = h5::readStringAttribute(meta.id(), kMetaSampling);
    if (h5::hasAttribute(meta.id(), kMetaNominalRun)) nominal = h5::readStringAttribute(meta.id(), kMetaNominalRun);
  }
  if (sampling != "saltelli") return 0;
  const std::vector<std::string> inputs = h5::readStrings(file, kInputNames);
  const std::size_t P = inputs.size(), W = P + 2;
  const StudyTables t = readStudyTables(file);
  const std::size_t lead = nominal == kTrue ? 1 : 0;
  const std::size_t N = t.runs > lead ? (t.runs - lead) / W : 0;
  std::vector<std::string> labels;
  std::vector<double> blocks, variance, first, total, first_ci, total_ci;
  for (QuantityKind kind : {QuantityKind::KeyTime, QuantityKind::Phase, QuantityKind::Output}) {
    for (const std::string& name : t.names(kind)) {
      const std::vector<double> col = t.column(kind, name);
      std::vector<double> y;
      for (std::size_t b = 0; b < N; ++b) {
        bool usable = true;
        for (std::size_t s = 0; s < W; ++s) {
          const std::size_t r = lead + b * W + s;
          usable = usable && t.status[r] == static_cast<std::uint8_t>(RunCode::Ok) && std::isfinite(col[r]);
        }
        if (usable)
          y.insert(y.end(), col.begin() + static_cast<std::ptrdiff_t>(lead + b * W),
                   col.begin() + static_cast<std::ptrdiff_t>(lead + (b + 1) * W));
      }
      BootstrapOptions o = opt;
      o.seed = opt.seed ^ nameHash("sobol/" + quantityLabel(kind, name));
      const SobolIndices s = computeSobolIndices(y, P, o);
      labels.push_back(quantityLabel(kind, name));
      blocks.push_back(static_cast<double>(s.blocks));
      variance.push_back(s.variance);
      first.insert(first.end(), s.first.begin(), s.first.end());
      total.insert(total.end(), s.total.begin(), s.total.end());
      for (std::size_t i = 0; i < P; ++i) {
        first_ci.insert(first_ci.end(), {s.first_ci[i][0], s.first_ci[i][1]});
        total_ci.insert(total_ci.end(), {s.total_ci[i][0], s.total_ci[i][1]});
      }
    }
  }
  h5::Handle g = h5::makeGroup(file, kStatisticsSobol);
  h5::writeU64Attribute(g.id(), kSobolBaseRows, N);
  h5::writeStringAttribute(g.id(), kSobolEstimators,
                           "first: Saltelli et al. 2010 (1/N) sum f_B (f_AB_i - f_A) / V; total: Jansen (1/2N) sum (f_A - "
                           "f_AB_i)^2 / V; V the variance of f_A and f_B; percentile bootstrap over the blocks");
  h5::writeDoubleAttribute(g.id(), kStatisticsBootstrapConfidence, opt.confidence);
  h5::writeStrings(g.id(), kSobolParameters, inputs);
  h5::writeStrings(g.id(), kSobolQuantities, labels);
  const hsize_t Q = labels.size();
  h5::writeDoubles(g.id(), kSobolBlocks, {Q}, blocks.data(), "1");
  h5::writeDoubles(g.id(), kSobolVariance, {Q}, variance.data(), "the quantity's unit squared");
  h5::writeDoubles(g.id(), kSobolFirst, {Q, P}, first.data(), "1");
  h5::writeDoubles(g.id(), kSobolTotal, {Q, P}, total.data(), "1");
  h5::writeDoubles(g.id(), kSobolFirstCi, {Q, P, 2}, first_ci.data(), "1");
  h5::writeDoubles(g.id(), kSobolTotalCi, {Q, P, 2}, total_ci.data(), "1");
  return labels.size();
}

}  // namespace ppsim::analysis
