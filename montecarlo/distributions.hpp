// The distributions a dispersion can draw from: value types with sample(u) and mean() (STYLE §15).
// sample(u) maps one uniform number u in (0, 1) to a value by the inverse of the cumulative distribution,
// so the same machinery serves pseudo-random, Latin hypercube and Sobol numbers and the Gaussian copula.
// The nominal run uses nominal(): the mean, except for a discrete choice (its most likely value, so the
// nominal is one of the choices). Parameters are in the unit of the dispersed key (docs/dispersions.md).
#pragma once
#include <string>
#include <variant>
#include <vector>

namespace ppsim {

// Φ(z) and Φ⁻¹(p) of the standard normal distribution (p in (0, 1)).
double normalCdf(double z);
double normalQuantile(double p);

struct Constant {
  double value = 0.0;
  double sample(double) const { return value; }
  double mean() const { return value; }
  double variance() const { return 0.0; }
};

struct Normal {
  double mu = 0.0, sigma = 1.0;
  double sample(double u) const;
  double mean() const { return mu; }
  double variance() const { return sigma * sigma; }
};

// A normal N(mu, sigma²) conditioned on lo <= x <= hi (either bound may be infinite): the density is the
// normal one renormalised over [lo, hi], never a clamp, so no probability piles up at a bound. mean() is the
// mean of the truncated distribution (mu only when the bounds are symmetric about it).
struct TruncatedNormal {
  double mu = 0.0, sigma = 1.0, lo = -1.0, hi = 1.0;
  double sample(double u) const;
  double mean() const;
  double variance() const;
};

struct Uniform {
  double lo = 0.0, hi = 1.0;
  double sample(double u) const { return lo + u * (hi - lo); }
  double mean() const { return 0.5 * (lo + hi); }
  double variance() const { return (hi - lo) * (hi - lo) / 12.0; }
};

// exp(N(mu_ln, sigma_ln²)), made from the mean m > 0 and standard deviation s of the variable itself:
// sigma_ln² = ln(1 + (s/m)²), mu_ln = ln m − sigma_ln²/2.
struct LogNormal {
  double mu_ln = 0.0, sigma_ln = 0.0;
  static LogNormal fromMeanStd(double m, double s);
  double sample(double u) const;
  double mean() const;
  double variance() const;
};

struct Triangular {
  double lo = 0.0, mode = 0.5, hi = 1.0;
  double sample(double u) const;
  double mean() const { return (lo + mode + hi) / 3.0; }
  double variance() const;
};

// The index k of the first cumulative weight above u Σw: the inverse CDF of a choice by weights.
std::size_t pickByWeight(const std::vector<double>& weights, double u);
// The index of the first of the largest weights.
std::size_t mostLikelyIndex(const std::vector<double>& weights);

// One of `values` with probability proportional to `weights` (u picks by the cumulative weights).
struct Discrete {
  std::vector<double> values, weights;
  double sample(double u) const;
  double mean() const;
  double variance() const;
  double mostLikely() const;  // the first of the largest weights
};

// bernoulli(p): 1 (true) with probability p, else 0 (false); by the inverse CDF, 1 for u > 1 − p, so a
// stratified or Sobol column gives the share p of ones to within one stratum. Nominal: the likelier value
// (0 for p <= ½).
struct Bernoulli {
  double p = 0.5;
  double sample(double u) const { return u > 1.0 - p ? 1.0 : 0.0; }
  double mean() const { return p; }
  double variance() const { return p * (1.0 - p); }
};

// categorical({label = weight, …}): the index k of labels[k] (a string, boolean or number of the model,
// written as text) with probability weights[k] / Σw, by the cumulative weights in the order the file lists
// them (pickByWeight). The sampled number is the index; the label is what the model gets. Nominal: the
// most likely label's index.
struct Categorical {
  std::vector<std::string> labels;
  std::vector<double> weights;
  double sample(double u) const { return static_cast<double>(pickByWeight(weights, u)); }
  double mean() const;      // of the index
  double variance() const;  // of the index
};

using Distribution =
    std::variant<Constant, Normal, TruncatedNormal, Uniform, LogNormal, Triangular, Discrete, Bernoulli, Categorical>;

double sample(const Distribution& d, double u);
double mean(const Distribution& d);
double variance(const Distribution& d);
double nominal(const Distribution& d);  // mean(), or the most likely value of a Discrete, Bernoulli or Categorical
// Whether d is a choice among labels or flags (Bernoulli, Categorical): its number is not a quantity.
bool isChoice(const Distribution& d);
// "normal(mu = 1, sigma = 0.02)" for /inputs and the log.
std::string describe(const Distribution& d);

}  // namespace ppsim
