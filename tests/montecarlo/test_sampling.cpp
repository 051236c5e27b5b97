// Distributions, samplers and the Gaussian copula of the dispersion driver (montecarlo/distributions,
// sampler, dispersion). Moments and distribution functions are checked against closed forms written
// here, with bounds from the sampling error of the fixed-seed sample (never unexplained tolerances).
#include <gtest/gtest.h>

#include <algorithm>
#include <boost/math/distributions/binomial.hpp>
#include <cmath>
#include <functional>
#include <iterator>
#include <numeric>
#include <random>
#include <set>

#include "montecarlo/dispersion.hpp"
#include "montecarlo/distributions.hpp"
#include "montecarlo/sampler.hpp"
#include "montecarlo/seed_sequence.hpp"

using namespace ppsim;

namespace {

constexpr std::uint64_t kSeed = 20240611;
constexpr std::size_t kN = 20000;
// A sample statistic is within this many of its standard errors of the true value: a failure by chance
// has probability below 1e-5 for a correct implementation.
constexpr double kSigmas = 4.5;
// Kolmogorov–Smirnov: P(√n D_n > 1.95) ≈ 0.001 (asymptotic Kolmogorov distribution).
constexpr double kKsCritical = 1.95;

std::vector<double> uniforms(std::size_t n, std::uint64_t seed) {
  std::vector<double> u(n);
  for (std::size_t i = 0; i < n; ++i) u[i] = RunStream(seed, i).uniform();
  return u;
}

std::vector<double> draw(const Distribution& d, std::size_t n = kN, std::uint64_t seed = kSeed) {
  std::vector<double> x;
  for (double u : uniforms(n, seed)) x.push_back(sample(d, u));
  return x;
}

struct SampleMoments {
  double mean, var, m4;
};
SampleMoments momentsOf(const std::vector<double>& x) {
  const double n = static_cast<double>(x.size());
  const double m = std::accumulate(x.begin(), x.end(), 0.0) / n;
  double s2 = 0, s4 = 0;
  for (double e : x) s2 += (e - m) * (e - m), s4 += std::pow(e - m, 4);
  return {m, s2 / (n - 1), s4 / n};
}

// Sample mean and variance agree with d.mean(), d.variance() within kSigmas standard errors.
void expectMoments(const Distribution& d, const std::vector<double>& x) {
  const SampleMoments s = momentsOf(x);
  const double n = static_cast<double>(x.size());
  const double se_mean = std::sqrt(variance(d) / n);
  const double se_var = std::sqrt(std::max(s.m4 - s.var * s.var, 0.0) / n);
  EXPECT_NEAR(s.mean, mean(d), kSigmas * se_mean + 1e-12) << describe(d);
  EXPECT_NEAR(s.var, variance(d), kSigmas * se_var + 1e-12) << describe(d);
}

// √n · sup |F_n − F| below the 0.1 % critical value.
void expectKs(const std::vector<double>& x, const std::function<double(double)>& cdf, const std::string& what) {
  std::vector<double> v = x;
  std::sort(v.begin(), v.end());
  const double n = static_cast<double>(v.size());
  double d = 0.0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const double F = cdf(v[i]);
    d = std::max({d, std::abs(F - static_cast<double>(i) / n), std::abs(static_cast<double>(i + 1) / n - F)});
  }
  EXPECT_LT(std::sqrt(n) * d, kKsCritical) << what;
}

double phi(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

}  // namespace

TEST(Distributions, NormalQuantileInvertsTheCdf) {
  for (double p : {1e-12, 1e-6, 0.00135, 0.025, 0.3, 0.5, 0.8, 0.975, 1 - 1e-9})
    EXPECT_NEAR(phi(normalQuantile(p)), p, 1e-14 + 1e-12 * p) << p;
  EXPECT_NEAR(normalQuantile(0.975), 1.959963984540054, 1e-13);  // the 95 % two-sided point
}

TEST(Distributions, MomentsAndShapeFromAFixedSeed) {
  const Normal nrm{10.0, 0.5};
  expectMoments(nrm, draw(nrm));
  expectKs(
      draw(nrm), [](double x) { return phi((x - 10.0) / 0.5); }, "normal");

  const Uniform uni{-2.0, 3.0};
  expectMoments(uni, draw(uni));
  expectKs(
      draw(uni), [](double x) { return std::clamp((x + 2.0) / 5.0, 0.0, 1.0); }, "uniform");

  const LogNormal ln = LogNormal::fromMeanStd(2.0, 0.6);
  EXPECT_NEAR(ln.mean(), 2.0, 1e-14);
  EXPECT_NEAR(std::sqrt(ln.variance()), 0.6, 1e-14);
  expectMoments(ln, draw(ln));
  expectKs(
      draw(ln), [&](double x) { return phi((std::log(x) - ln.mu_ln) / ln.sigma_ln); }, "lognormal");

  const Triangular tri{1.0, 1.5, 4.0};
  expectMoments(tri, draw(tri));
  expectKs(
      draw(tri),
      [](double x) {
        if (x <= 1.0) return 0.0;
        if (x >= 4.0) return 1.0;
        return x < 1.5 ? (x - 1.0) * (x - 1.0) / (3.0 * 0.5) : 1.0 - (4.0 - x) * (4.0 - x) / (3.0 * 2.5);
      },
      "triangular");

  const Constant c{7.25};
  for (double x : draw(c, 100)) EXPECT_EQ(x, 7.25);
  EXPECT_EQ(mean(c), 7.25);
}

TEST(Distributions, DiscreteChoiceFrequenciesFollowTheWeights) {
  const Discrete d{{1.0, 2.0, 5.0}, {0.2, 0.5, 0.3}};
  const auto x = draw(d);
  // Each count is binomial(n, p): within kSigmas·√(n p (1 − p)) of n p.
  for (std::size_t k = 0; k < 3; ++k) {
    const double count = static_cast<double>(std::count(x.begin(), x.end(), d.values[k]));
    const double p = d.weights[k], n = static_cast<double>(kN);
    EXPECT_NEAR(count, n * p, kSigmas * std::sqrt(n * p * (1 - p))) << d.values[k];
  }
  expectMoments(d, x);
  EXPECT_EQ(nominal(d), 2.0);  // the most likely value, not the mean 2.7
  EXPECT_DOUBLE_EQ(mean(d), 0.2 + 1.0 + 1.5);
}

// The central 1 − 2·1e-6 range of the count of a binomial(n, p), from Boost.Math's exact quantiles.
std::pair<double, double> binomialBounds(double n, double p) {
  const boost::math::binomial_distribution<double> b(n, p);
  return {boost::math::quantile(b, 1e-6), boost::math::quantile(boost::math::complement(b, 1e-6))};
}

TEST(Distributions, BernoulliFrequenciesAreWithinBinomialBoundsOver10000Draws) {
  constexpr std::size_t n = 10000;
  for (double p : {0.02, 0.05, 0.5, 0.97}) {
    const Bernoulli b{p};
    const auto x = draw(b, n);
    for (double v : x) EXPECT_TRUE(v == 0.0 || v == 1.0);
    const double ones = static_cast<double>(std::count(x.begin(), x.end(), 1.0));
    const auto [lo, hi] = binomialBounds(static_cast<double>(n), p);
    EXPECT_GE(ones, lo) << "p = " << p;
    EXPECT_LE(ones, hi) << "p = " << p;
    RecordProperty("bernoulli_ones_p" + std::to_string(p), std::to_string(ones));
    EXPECT_DOUBLE_EQ(mean(b), p);
    EXPECT_DOUBLE_EQ(variance(b), p * (1 - p));
    EXPECT_EQ(nominal(b), p > 0.5 ? 1.0 : 0.0);  // the likelier value
  }
  EXPECT_EQ(sample(Bernoulli{0.0}, 1.0 - 1e-16), 0.0);
  EXPECT_EQ(sample(Bernoulli{1.0}, 1e-16), 1.0);
}

TEST(Distributions, CategoricalFrequenciesFollowTheWeightsInTheirOrder) {
  const Categorical c{{"none", "no_inflation", "skip_reef"}, {0.93, 0.02, 0.05}};
  constexpr std::size_t n = 10000;
  const auto x = draw(c, n);
  for (std::size_t k = 0; k < 3; ++k) {
    const double count = static_cast<double>(std::count(x.begin(), x.end(), static_cast<double>(k)));
    const auto [lo, hi] = binomialBounds(static_cast<double>(n), c.weights[k]);
    EXPECT_GE(count, lo) << c.labels[k];
    EXPECT_LE(count, hi) << c.labels[k];
  }
  // The inverse CDF on the cumulative weights 0.93, 0.95, 1.
  EXPECT_EQ(sample(c, 0.9299), 0.0);
  EXPECT_EQ(sample(c, 0.9301), 1.0);
  EXPECT_EQ(sample(c, 0.9501), 2.0);
  EXPECT_EQ(nominal(c), 0.0);
  EXPECT_EQ(describe(c), "categorical(\"none\" = 0.93, \"no_inflation\" = 0.02, \"skip_reef\" = 0.05)");
}

TEST(Distributions, StratifiedSamplingGivesAChoiceItsShareToWithinOneStratum) {
  // The choices are inverse CDFs of the column's u: an lhs column of M rows has one u in each stratum of
  // 1/M, a Sobol column of 2^m rows one in each interval of 2^-m, so the count of ones of a bernoulli(p) is
  // p M to within one (the strata that straddle 1 − p), where pseudo-random numbers scatter by √(M p (1−p)).
  const Bernoulli b{0.05};
  for (const auto& [method, rows] :
       {std::pair{SamplingMethod::LatinHypercube, std::size_t{1000}}, std::pair{SamplingMethod::Sobol, std::size_t{1024}}}) {
    const Sampler s(method, kSeed, rows, 3);
    double ones = 0.0;
    for (std::size_t k = 0; k < rows; ++k) ones += sample(b, s.row(k, k + 1)[2]);
    EXPECT_NEAR(ones, 0.05 * static_cast<double>(rows), 1.0) << samplingMethodName(method);
  }
}

TEST(Distributions, TruncationIsRespectedAndRenormalisesTheDensity) {
  // One-sided, asymmetric: the mean moves off mu by sigma φ(a)/(1 − Φ(a)).
  const TruncatedNormal t{0.0, 1.0, -0.5, std::numeric_limits<double>::infinity()};
  const double a = -0.5, pdf_a = std::exp(-0.5 * a * a) / std::sqrt(2 * M_PI);
  EXPECT_NEAR(t.mean(), pdf_a / (1 - phi(a)), 1e-14);
  const auto x = draw(t);
  EXPECT_GE(*std::min_element(x.begin(), x.end()), -0.5);
  expectMoments(t, x);
  expectKs(
      x, [&](double v) { return v < a ? 0.0 : (phi(v) - phi(a)) / (1 - phi(a)); }, "one-sided truncated normal");

  // Two-sided, in the far upper tail (the mirrored branch): [5σ, 6σ] above the mean.
  const TruncatedNormal far{100.0, 2.0, 110.0, 112.0};
  const auto y = draw(far);
  EXPECT_GE(*std::min_element(y.begin(), y.end()), 110.0);
  EXPECT_LE(*std::max_element(y.begin(), y.end()), 112.0);
  expectMoments(far, y);
  const double Qa = 0.5 * std::erfc(5 / std::sqrt(2.0)), Qb = 0.5 * std::erfc(6 / std::sqrt(2.0));
  expectKs(
      y, [&](double v) { return (Qa - 0.5 * std::erfc((v - 100.0) / 2.0 / std::sqrt(2.0))) / (Qa - Qb); },
      "tail truncated normal");

  // Symmetric bounds: the mean is mu, the spread shrinks.
  const TruncatedNormal sym{5.0, 1.0, 3.0, 7.0};
  EXPECT_NEAR(sym.mean(), 5.0, 1e-14);
  EXPECT_LT(sym.variance(), 1.0);
  expectMoments(sym, draw(sym));
}

TEST(Sampler, RunStreamsDependOnSeedAndRunAlone) {
  RunStream a(7, 3), b(7, 3), c(7, 4), d(8, 3);
  EXPECT_EQ(a.id(), b.id());
  EXPECT_NE(a.id(), c.id());
  EXPECT_NE(a.id(), d.id());
  for (int k = 0; k < 100; ++k) {
    const double u = a.uniform();
    EXPECT_EQ(u, b.uniform());
    EXPECT_GT(u, 0.0);
    EXPECT_LT(u, 1.0);
  }
}

// The streams' seed sequence is std::seed_seq's, number for number: every output length up to 700 (each branch of
// the standard's t: n ≥ 623, ≥ 68, ≥ 39, ≥ 7 and below) for 1 to 4 words of varied bits, and the mt19937_64 a run
// stream seeds (its first 1000 words, past the first twist).
TEST(Sampler, SeedSequenceIsStdSeedSeq) {
  const std::uint64_t words[] = {0, 1, 0xffffffffffffffffULL, 0x9e3779b97f4a7c15ULL, 20240611, 0x54555242554c454eULL};
  for (std::size_t nw = 1; nw <= 4; ++nw) {
    for (std::size_t first = 0; first + nw <= std::size(words); ++first) {
      std::vector<std::uint32_t> entropy;
      for (std::size_t w = first; w < first + nw; ++w) {
        entropy.push_back(static_cast<std::uint32_t>(words[w] & 0xffffffffu));
        entropy.push_back(static_cast<std::uint32_t>(words[w] >> 32));
      }
      std::seed_seq want(entropy.begin(), entropy.end());
      const SeedSequence got = nw == 1   ? SeedSequence{words[first]}
                               : nw == 2 ? SeedSequence{words[first], words[first + 1]}
                               : nw == 3 ? SeedSequence{words[first], words[first + 1], words[first + 2]}
                                         : SeedSequence{words[first], words[first + 1], words[first + 2], words[first + 3]};
      ASSERT_EQ(got.size(), want.size());
      for (std::size_t n = 0; n <= 700; ++n) {
        std::vector<std::uint32_t> a(n), b(n);
        want.generate(a.begin(), a.end());
        got.generate(b.begin(), b.end());
        ASSERT_EQ(a, b) << nw << " words from " << first << ", n = " << n;
      }
    }
  }
  for (std::uint64_t run : {0ULL, 1ULL, 4095ULL, 0xffffffffffffULL}) {
    std::seed_seq s{static_cast<std::uint32_t>(kSeed), 0u, static_cast<std::uint32_t>(run & 0xffffffffu),
                    static_cast<std::uint32_t>(run >> 32)};
    std::mt19937_64 want(s);
    RunStream got(kSeed, run);
    EXPECT_EQ(got.id(), std::mt19937_64(want)());
    for (int k = 0; k < 1000; ++k) ASSERT_EQ(got.bits(), want()) << "run " << run << ", word " << k;
  }
}

TEST(Sampler, LatinHypercubePutsOneRowInEveryStratum) {
  constexpr std::size_t M = 97, d = 6;
  const Sampler s(SamplingMethod::LatinHypercube, kSeed, M, d);
  std::vector<std::vector<double>> rows;
  for (std::size_t k = 0; k < M; ++k) rows.push_back(s.row(k, k + 1));
  for (std::size_t j = 0; j < d; ++j) {
    std::set<std::size_t> strata;
    for (const auto& r : rows) strata.insert(static_cast<std::size_t>(r[j] * M));
    EXPECT_EQ(strata.size(), M) << "column " << j;
  }
  // A row is a function of (seed, M, row, run): a second sampler gives it again; another seed does not.
  const Sampler again(SamplingMethod::LatinHypercube, kSeed, M, d);
  EXPECT_EQ(again.row(41, 42), rows[41]);
  const Sampler other(SamplingMethod::LatinHypercube, kSeed + 1, M, d);
  EXPECT_NE(other.row(41, 42), rows[41]);
}

namespace {
// The L2-star discrepancy (Warnock's formula) of points in [0, 1)^d.
double l2StarDiscrepancy(const std::vector<std::vector<double>>& x) {
  const std::size_t n = x.size(), d = x[0].size();
  double a = 0.0, b = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    double p = 1.0;
    for (std::size_t k = 0; k < d; ++k) p *= (1.0 - x[i][k] * x[i][k]);
    a += p;
    for (std::size_t j = 0; j < n; ++j) {
      double q = 1.0;
      for (std::size_t k = 0; k < d; ++k) q *= 1.0 - std::max(x[i][k], x[j][k]);
      b += q;
    }
  }
  const double nn = static_cast<double>(n), dd = static_cast<double>(d);
  return std::sqrt(std::pow(3.0, -dd) - std::pow(2.0, 1.0 - dd) / nn * a + b / (nn * nn));
}
std::vector<std::vector<double>> rowsOf(SamplingMethod m, std::uint64_t seed, std::size_t n, std::size_t d) {
  const Sampler s(m, seed, n, d);
  std::vector<std::vector<double>> out;
  for (std::size_t k = 0; k < n; ++k) out.push_back(s.row(k, k + 1));
  return out;
}
}  // namespace

TEST(Sampler, SobolHasLowerDiscrepancyThanPseudoRandom) {
  constexpr std::size_t n = 1024, d = 4;
  // Pseudo-random points have E[T²] = (2^-d − 3^-d)/n: T ≈ 0.0070 here. A shifted Sobol net does far better
  // (≈ 0.0013, measured; its error decays like (log n)^d / n instead of n^-1/2).
  const double expected_random = std::sqrt((std::pow(2.0, -4.0) - std::pow(3.0, -4.0)) / n);
  for (std::uint64_t seed : {1ULL, 2ULL, 3ULL}) {
    const double sob = l2StarDiscrepancy(rowsOf(SamplingMethod::Sobol, seed, n, d));
    const double rnd = l2StarDiscrepancy(rowsOf(SamplingMethod::Random, seed, n, d));
    EXPECT_LT(sob, 0.4 * rnd) << "seed " << seed << ": sobol " << sob << ", random " << rnd;
    EXPECT_LT(sob, 0.4 * expected_random);
    RecordProperty("sobol_l2star_seed" + std::to_string(seed), std::to_string(sob));
    RecordProperty("random_l2star_seed" + std::to_string(seed), std::to_string(rnd));
  }
}

TEST(Sampler, SobolRowsFormANetAndTheShiftDependsOnTheSeed) {
  // 2^m rows: every column holds exactly one point in each of the 2^m intervals [j 2^-m, (j+1) 2^-m) (the
  // digital shift permutes those intervals), and every pair of the first two columns one point in each
  // of the 2^m boxes of size 2^-a × 2^-(m-a) (dimensions 1 and 2 of Sobol form a (0, m, 2)-net).
  constexpr std::size_t m = 8, n = 1u << m, d = 5;
  const auto rows = rowsOf(SamplingMethod::Sobol, kSeed, n, d);
  for (std::size_t j = 0; j < d; ++j) {
    std::set<std::size_t> cells;
    for (const auto& r : rows) cells.insert(static_cast<std::size_t>(r[j] * n));
    EXPECT_EQ(cells.size(), n) << "column " << j;
  }
  for (std::size_t a = 0; a <= m; ++a) {
    std::set<std::pair<std::size_t, std::size_t>> boxes;
    for (const auto& r : rows)
      boxes.insert({static_cast<std::size_t>(r[0] * (1u << a)), static_cast<std::size_t>(r[1] * (1u << (m - a)))});
    EXPECT_EQ(boxes.size(), n) << "boxes 2^-" << a << " x 2^-" << m - a;
  }
  EXPECT_NE(rowsOf(SamplingMethod::Sobol, kSeed + 1, 4, d)[0], rows[0]);
}

namespace {
double pearson(const std::vector<double>& a, const std::vector<double>& b) {
  const double n = static_cast<double>(a.size());
  const double ma = std::accumulate(a.begin(), a.end(), 0.0) / n, mb = std::accumulate(b.begin(), b.end(), 0.0) / n;
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    sab += (a[i] - ma) * (b[i] - mb), saa += (a[i] - ma) * (a[i] - ma), sbb += (b[i] - mb) * (b[i] - mb);
  return sab / std::sqrt(saa * sbb);
}
std::vector<double> ranks(const std::vector<double>& x) {
  std::vector<std::size_t> idx(x.size());
  std::iota(idx.begin(), idx.end(), 0);
  std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return x[a] < x[b]; });
  std::vector<double> r(x.size());
  for (std::size_t k = 0; k < idx.size(); ++k) r[idx[k]] = static_cast<double>(k);
  return r;
}

// The bungee model's config, for dispersions to resolve against.
const char* kModel = R"(
[simulation]
end_time = 1.0
[[virtual_body]]
name = "m"
type = "cartesian"
[[body]]
name = "m"
virtual_body = "m"
mass = 10.0
position = [1.0, 2.0, 3.0]
)";
}  // namespace

TEST(Copula, CorrelationIsRecoveredWithNormalAndUniformMarginals) {
  const toml::table model = toml::parse(kModel);
  const double r01 = 0.7, r02 = -0.4, r12 = 0.1;
  const std::string disp = R"(
[[dispersion]]
path = "body[m].position[0]"
distribution = "normal"
sigma = 2.0
[[dispersion]]
path = "body[m].position[1]"
distribution = "normal"
sigma = 0.5
[[dispersion]]
path = "body[m].position[2]"
distribution = "uniform"
min = 0.0
max = 1.0
[[correlation]]
parameters = ["body[m].position[*]"]
matrix = [[1.0, 0.7, -0.4], [0.7, 1.0, 0.1], [-0.4, 0.1, 1.0]]
)";
  const DispersionSpec spec = loadDispersionString(disp, "copula.toml", model);
  ASSERT_EQ(spec.groups.size(), 1u);
  const Sampler s(SamplingMethod::Random, kSeed, kN, 3);
  std::vector<std::vector<double>> col(3);
  for (std::size_t k = 0; k < kN; ++k) {
    const auto v = spec.values(s.row(k, k + 1));
    for (std::size_t j = 0; j < 3; ++j) col[j].push_back(v[j]);
  }
  const double n = static_cast<double>(kN);
  // The two normal marginals: Pearson's r has standard error (1 − ρ²)/√n.
  EXPECT_NEAR(pearson(col[0], col[1]), r01, kSigmas * (1 - r01 * r01) / std::sqrt(n));
  // Marginals untouched by the copula: still N(1, 2²) and N(2, 0.5²).
  const Distribution n0 = Normal{1.0, 2.0}, n1 = Normal{2.0, 0.5};
  expectMoments(n0, col[0]);
  expectMoments(n1, col[1]);
  expectKs(
      col[2], [](double x) { return std::clamp(x, 0.0, 1.0); }, "uniform marginal under the copula");
  // Any marginals: Spearman's rank correlation of a Gaussian copula is (6/π) asin(ρ/2); its standard error is
  // below 1/√(n − 1).
  auto spearman = [&](std::size_t a, std::size_t b) { return pearson(ranks(col[a]), ranks(col[b])); };
  const double se = 1.0 / std::sqrt(n - 1.0);
  EXPECT_NEAR(spearman(0, 2), 6 / M_PI * std::asin(r02 / 2), kSigmas * se);
  EXPECT_NEAR(spearman(1, 2), 6 / M_PI * std::asin(r12 / 2), kSigmas * se);
  EXPECT_NEAR(spearman(0, 1), 6 / M_PI * std::asin(r01 / 2), kSigmas * se);
}

TEST(Copula, ASemiDefiniteMatrixMakesColumnsMoveTogether) {
  const toml::table model = toml::parse(kModel);
  const std::string disp = R"(
[[dispersion]]
path = "body[m].position[*]"
distribution = "normal"
sigma = 1.0
[[correlation]]
parameters = ["body[m].position[0]", "body[m].position[1]"]
matrix = [[1.0, 1.0], [1.0, 1.0]]
)";
  const DispersionSpec spec = loadDispersionString(disp, "copula.toml", model);
  const Sampler s(SamplingMethod::Random, kSeed, 50, 3);
  for (std::size_t k = 0; k < 50; ++k) {
    const auto v = spec.values(s.row(k, k));
    EXPECT_NEAR(v[0] - 1.0, v[1] - 2.0, 1e-9);  // the same standard score: ρ = 1
  }
}
