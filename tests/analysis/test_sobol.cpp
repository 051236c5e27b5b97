// Sobol indices (analysis/sobol.hpp) through the Saltelli sample of montecarlo/sampler.hpp: the block
// structure of the sample, the Ishigami function and a linear model against their analytic indices, and a
// study file's /statistics/sobol (a synthetic study of a known function, run by run as `ppsim mc` lays it out).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>

#include "analysis/sobol.hpp"
#include "montecarlo/distributions.hpp"
#include "montecarlo/sampler.hpp"
#include "tests/support/cli_run.hpp"
#include "tests/support/files.hpp"
#include "tests/support/synthetic_study.hpp"

using namespace ppsim;
using namespace ppsim::analysis;

namespace {

constexpr std::uint64_t kSeed = 20261218;

// f at the Saltelli sample of N blocks (the unit rows, mapped by f), as computeSobolIndices takes it.
std::vector<double> saltelliValues(std::size_t N, std::size_t P, const std::function<double(const std::vector<double>&)>& f) {
  const Sampler s(SamplingMethod::Saltelli, kSeed, N * (P + 2), P);
  std::vector<double> y;
  for (std::size_t k = 0; k < N * (P + 2); ++k) y.push_back(f(s.row(k, k)));
  return y;
}

void expectInside(double value, const std::array<double, 2>& ci, const std::string& what) {
  EXPECT_LE(ci[0], value) << what << ": analytic " << value << " below [" << ci[0] << ", " << ci[1] << "]";
  EXPECT_GE(ci[1], value) << what << ": analytic " << value << " above [" << ci[0] << ", " << ci[1] << "]";
}

}  // namespace

// Rows (P + 2) b … (P + 2) b + P + 1: A_b, B_b, then A_b with column i from B_b.
TEST(SaltelliSample, BlocksAreAThenBThenEachColumnOfBInA) {
  const std::size_t P = 4, N = 8;
  const Sampler s(SamplingMethod::Saltelli, kSeed, N * (P + 2), P);
  for (std::size_t b = 0; b < N; ++b) {
    const std::vector<double> A = s.row(b * (P + 2), 0), B = s.row(b * (P + 2) + 1, 0);
    for (std::size_t j = 0; j < P; ++j) EXPECT_NE(A[j], B[j]);
    for (std::size_t i = 0; i < P; ++i) {
      const std::vector<double> ab = s.row(b * (P + 2) + 2 + i, 0);
      for (std::size_t j = 0; j < P; ++j) EXPECT_EQ(ab[j], j == i ? B[j] : A[j]) << "block " << b << " A_B^(" << i << ")";
    }
  }
  // A row depends on its block alone: a sample of 2N blocks starts with the sample of N.
  const Sampler longer(SamplingMethod::Saltelli, kSeed, 2 * N * (P + 2), P);
  EXPECT_EQ(longer.row(5, 0), s.row(5, 0));
  // A and B are the two halves of one 2P-dimensional Sobol point: over a whole net (N = 2^m) each column of A
  // and of B has exactly one point in each of the N intervals [k/N, (k+1)/N).
  for (std::size_t slot : {0u, 1u})
    for (std::size_t j = 0; j < P; ++j) {
      std::vector<int> hits(N, 0);
      for (std::size_t b = 0; b < N; ++b) ++hits[static_cast<std::size_t>(s.row(b * (P + 2) + slot, 0)[j] * N)];
      EXPECT_EQ(hits, std::vector<int>(N, 1)) << "slot " << slot << " column " << j;
    }
}

// Ishigami & Homma (1990), a = 7, b = 0.1, x_i uniform on [−π, π]: V = a²/8 + bπ⁴/5 + b²π⁸/18 + 1/2,
// V_1 = bπ⁴/5 + b²π⁸/50 + 1/2, V_2 = a²/8, V_3 = 0, V_13 = 8b²π⁸/225 (Saltelli et al. 2008, §4.8).
TEST(SobolIndices, IshigamiIndicesAreTheAnalyticOnesAtTwoToTheFourteen) {
  const double a = 7.0, b = 0.1, pi = M_PI;
  const auto f = [&](const std::vector<double>& u) {
    const double x1 = pi * (2 * u[0] - 1), x2 = pi * (2 * u[1] - 1), x3 = pi * (2 * u[2] - 1);
    return std::sin(x1) + a * std::sin(x2) * std::sin(x2) + b * std::pow(x3, 4) * std::sin(x1);
  };
  const double V = a * a / 8 + b * std::pow(pi, 4) / 5 + b * b * std::pow(pi, 8) / 18 + 0.5;
  const double V1 = b * std::pow(pi, 4) / 5 + b * b * std::pow(pi, 8) / 50 + 0.5, V2 = a * a / 8;
  const double V13 = 8 * b * b * std::pow(pi, 8) / 225;
  const std::vector<double> first{V1 / V, V2 / V, 0.0}, total{(V1 + V13) / V, V2 / V, V13 / V};
  BootstrapOptions opt;
  opt.confidence = 0.99;  // six intervals at once: each at 99 %
  const SobolIndices s = computeSobolIndices(saltelliValues(1u << 14, 3, f), 3, opt);
  EXPECT_EQ(s.blocks, 1u << 14);
  EXPECT_NEAR(s.variance, V, 0.02 * V);
  for (std::size_t i = 0; i < 3; ++i) {
    expectInside(first[i], s.first_ci[i], "S_" + std::to_string(i + 1));
    expectInside(total[i], s.total_ci[i], "ST_" + std::to_string(i + 1));
    EXPECT_LT(s.first_ci[i][1] - s.first_ci[i][0], 0.1);  // the intervals are tight enough to mean something
    EXPECT_LT(s.total_ci[i][1] - s.total_ci[i][0], 0.1);
  }
}

// y = Σ c_i x_i, x_i ~ N(0, σ_i²) independent: S_i = ST_i = c_i² σ_i² / Σ_j c_j² σ_j².
TEST(SobolIndices, ALinearModelHasItsVarianceShares) {
  const std::vector<double> c{1.0, -2.0, 0.5, 0.0}, sigma{1.0, 0.5, 3.0, 1.0};
  double sum = 0.0;
  for (std::size_t i = 0; i < c.size(); ++i) sum += c[i] * c[i] * sigma[i] * sigma[i];
  const auto f = [&](const std::vector<double>& u) {
    double y = 0.0;
    for (std::size_t i = 0; i < c.size(); ++i) y += c[i] * sigma[i] * normalQuantile(u[i]);
    return y;
  };
  const SobolIndices s = computeSobolIndices(saltelliValues(4096, c.size(), f), c.size());
  double first_sum = 0.0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const double share = c[i] * c[i] * sigma[i] * sigma[i] / sum;
    expectInside(share, s.first_ci[i], "S_" + std::to_string(i + 1));
    expectInside(share, s.total_ci[i], "ST_" + std::to_string(i + 1));
    first_sum += s.first[i];
  }
  EXPECT_NEAR(first_sum, 1.0, 0.05);  // additive: the first-order indices sum to 1
  EXPECT_EQ(s.total[3], 0.0);         // c_4 = 0: f_A = f_{A_B^(4)} exactly
}

TEST(SobolIndices, TooFewBlocksOrNoVarianceGiveNaN) {
  SobolIndices s = computeSobolIndices({1, 2, 3, 4}, 2);  // one block
  EXPECT_TRUE(std::isnan(s.first[0]));
  s = computeSobolIndices(std::vector<double>(4 * 10, 2.5), 2);  // constant
  EXPECT_EQ(s.variance, 0.0);
  EXPECT_TRUE(std::isnan(s.total[1]));
}

// A study file laid out as `ppsim mc` lays out a saltelli study (nominal run 0, then N blocks of P + 2 runs)
// whose key time is a linear function of its inputs, one run of a block failed: /statistics/sobol holds the
// indices over the other blocks, equal to the estimator's on them.
TEST(SobolIndices, AStudysStatisticsHoldTheIndicesOfEveryQuantity) {
  const std::size_t P = 2, N = 64, W = P + 2;
  const Sampler sampler(SamplingMethod::Saltelli, kSeed, N * W, P);
  test::SyntheticStudy s;
  s.sampling = "saltelli";
  s.nominal_run = true;
  s.inputs = {"x1", "x2"};
  s.input_values.assign(P, {0.5});
  std::vector<double> t{0.0};
  std::vector<double> y_ok;
  for (std::size_t k = 0; k < N * W; ++k) {
    const std::vector<double> u = sampler.row(k, k);
    for (std::size_t j = 0; j < P; ++j) s.input_values[j].push_back(u[j]);
    t.push_back(3.0 * u[0] + u[1]);
    if (k / W != 5) y_ok.push_back(t.back());
  }
  s.addEvent("open", t);
  s.status.assign(1 + N * W, static_cast<std::uint8_t>(RunCode::Ok));
  s.status[1 + 5 * W + 2] = static_cast<std::uint8_t>(RunCode::Failed);  // block 5 left out
  const std::string path = test::tempPath("sobol_study.h5");
  test::writeSyntheticStudy(path, s);
  const h5::Handle f = openStudy(path, StudyAccess::ReadOnly);
  const std::string g = std::string(layout::kStatisticsSobol) + "/";
  EXPECT_EQ(h5::readStrings(f.id(), g + layout::kSobolParameters), s.inputs);
  EXPECT_EQ(h5::readStrings(f.id(), g + layout::kSobolQuantities), (std::vector<std::string>{"open"}));
  EXPECT_EQ(h5::readDoubles(f.id(), g + layout::kSobolBlocks), (std::vector<double>{N - 1.0}));
  const SobolIndices direct = computeSobolIndices(y_ok, P);
  const std::vector<double> first = h5::readDoubles(f.id(), g + layout::kSobolFirst);
  const std::vector<double> total = h5::readDoubles(f.id(), g + layout::kSobolTotal);
  for (std::size_t i = 0; i < P; ++i) {
    EXPECT_DOUBLE_EQ(first[i], direct.first[i]);
    EXPECT_DOUBLE_EQ(total[i], direct.total[i]);
  }
  // Uniform inputs: shares 9/10 and 1/10.
  EXPECT_NEAR(first[0], 0.9, 0.05);
  EXPECT_NEAR(total[1], 0.1, 0.02);
}

// `ppsim mc` with saltelli sampling on the bungee model (bungee_saltelli.disp.toml): N = 256 blocks of 5 runs
// (about a second on 2 threads). The cord comes taut after the free fall of its length, t = sqrt(2 L / g): the
// length is its only input (S = ST = 1 within the intervals; 0 for the mass and the stiffness, whose A_B runs
// repeat the A run's time to the integrator's tolerance: below 1e-9). Every quantity's first-order indices sum to at most 1 +
// 0.1; a wrong --runs is refused; and a run of a block, replayed alone, has its row of /inputs.
TEST(SobolStudy, TheBungeeCordComesTautOnItsLengthAlone) {
  const std::string src = PPSIM_SOURCE_DIR, out = test::tempPath("bungee_saltelli.h5");
  const std::string args = src + "/tests/configs/mc/bungee_events.toml --dispersions " + src +
                           "/tests/configs/mc/bungee_saltelli.disp.toml --seed 3 --threads 2 --keep-trajectories none -q";
  test::CliResult r = test::runPpsim("mc " + args + " --runs 1280 --out " + out + " --force");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, ::testing::HasSubstr("--runs: expected 1 + N (P + 2) runs for saltelli sampling (N >= 2 base rows, P = 3 "
                                          "parameters, the nominal run first), e.g. 1281 for N = 256; found 1280"));
  r = test::runPpsim("mc " + args + " --runs 1281 --out " + out + " --force");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  const h5::Handle f = openStudy(out, StudyAccess::ReadOnly);
  const std::string g = std::string(layout::kStatisticsSobol) + "/";
  const std::vector<std::string> q = h5::readStrings(f.id(), g + layout::kSobolQuantities);
  ASSERT_EQ(h5::readStrings(f.id(), g + layout::kSobolParameters),
            (std::vector<std::string>{"body[jumper].mass", "line[cord].stiffness", "line[cord].length"}));
  const std::size_t P = 3;
  const std::vector<double> first = h5::readDoubles(f.id(), g + layout::kSobolFirst),
                            total = h5::readDoubles(f.id(), g + layout::kSobolTotal);
  const std::vector<double> first_ci = h5::readDoubles(f.id(), g + layout::kSobolFirstCi);
  const std::vector<double> total_ci = h5::readDoubles(f.id(), g + layout::kSobolTotalCi);
  const auto at = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(q.begin(), q.end(), name) - q.begin());
  };
  const std::size_t taut = at("cord_taut");
  ASSERT_LT(taut, q.size());
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_LT(std::abs(first[taut * P + i]), 1e-9) << i;
    EXPECT_LT(std::abs(total[taut * P + i]), 1e-9) << i;
  }
  expectInside(1.0, {first_ci[(taut * P + 2) * 2], first_ci[(taut * P + 2) * 2 + 1]}, "S_length of cord_taut");
  expectInside(1.0, {total_ci[(taut * P + 2) * 2], total_ci[(taut * P + 2) * 2 + 1]}, "ST_length of cord_taut");
  std::size_t finite = 0;
  for (std::size_t k = 0; k < q.size(); ++k) {
    if (!std::isfinite(first[k * P])) continue;
    ++finite;
    EXPECT_LE(first[k * P] + first[k * P + 1] + first[k * P + 2], 1.1) << q[k];
  }
  EXPECT_GE(finite, 6u);                                 // key times, phases, the peak tension and its time, the final state
  const std::size_t constant = at("three_metres_down");  // sqrt(6/g): no input moves it, its variance is round-off
  EXPECT_TRUE(std::isnan(first[constant * P])) << first[constant * P];
  // Run 1 + 5·7 + 3: block 7's A_B^(1), A with the stiffness of B; replayed alone it has its row of /inputs.
  const std::size_t run = 1 + 5 * 7 + 3;
  const std::vector<double> inputs = h5::readDoubles(f.id(), layout::kInputValues);
  r = test::runPpsim("run " + src + "/tests/configs/mc/bungee_events.toml --dispersions " + src +
                     "/tests/configs/mc/bungee_saltelli.disp.toml --seed 3 --mc-run " + std::to_string(run));
  ASSERT_EQ(r.code, 0) << r.err;
  char line[128];
  std::snprintf(line, sizeof line, "line[cord].stiffness                     %.17g", inputs[run * P + 1]);
  EXPECT_THAT(r.out, ::testing::HasSubstr(line));
  EXPECT_EQ(inputs[run * P + 0], inputs[(1 + 5 * 7) * P + 0]);  // the mass and length of A_7
  EXPECT_EQ(inputs[run * P + 2], inputs[(1 + 5 * 7) * P + 2]);
  EXPECT_EQ(inputs[run * P + 1], inputs[(1 + 5 * 7 + 1) * P + 1]);  // the stiffness of B_7
}
