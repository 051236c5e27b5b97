#include "montecarlo/distributions.hpp"

#include <algorithm>
#include <boost/math/special_functions/erf.hpp>
#include <cassert>
#include <cmath>
#include <numeric>
#include <sstream>

namespace ppsim {

namespace {
constexpr double kInvSqrt2 = 0.70710678118654752440;
constexpr double kInvSqrt2Pi = 0.39894228040143267794;
double normalPdf(double z) { return std::isfinite(z) ? kInvSqrt2Pi * std::exp(-0.5 * z * z) : 0.0; }
}  // namespace

double normalCdf(double z) { return 0.5 * std::erfc(-z * kInvSqrt2); }

double normalQuantile(double p) {
  assert(p > 0.0 && p < 1.0);
  return -M_SQRT2 * boost::math::erfc_inv(2.0 * p);
}

double Normal::sample(double u) const { return mu + sigma * normalQuantile(u); }

double TruncatedNormal::sample(double u) const {
  if (sigma == 0.0) return std::clamp(mu, lo, hi);
  const double a = (lo - mu) / sigma, b = (hi - mu) / sigma;
  // Work in the tail where the CDF is small, so far-out bounds keep their digits: for a > 0 mirror the problem.
  double z;
  if (a > 0.0) {
    const double Pa = normalCdf(-a), Pb = normalCdf(-b);  // upper tail masses
    z = -normalQuantile(Pa - u * (Pa - Pb));
  } else {
    const double Pa = normalCdf(a), Pb = normalCdf(b);
    z = normalQuantile(Pa + u * (Pb - Pa));
  }
  return std::clamp(mu + sigma * z, lo, hi);  // round-off only
}

double TruncatedNormal::mean() const {
  if (sigma == 0.0) return std::clamp(mu, lo, hi);
  const double a = (lo - mu) / sigma, b = (hi - mu) / sigma;
  const double Z = a > 0.0 ? normalCdf(-a) - normalCdf(-b) : normalCdf(b) - normalCdf(a);
  return mu + sigma * (normalPdf(a) - normalPdf(b)) / Z;
}

double TruncatedNormal::variance() const {
  if (sigma == 0.0) return 0.0;
  const double a = (lo - mu) / sigma, b = (hi - mu) / sigma;
  const double Z = a > 0.0 ? normalCdf(-a) - normalCdf(-b) : normalCdf(b) - normalCdf(a);
  const double pa = normalPdf(a), pb = normalPdf(b);
  const double ta = std::isfinite(a) ? a * pa : 0.0, tb = std::isfinite(b) ? b * pb : 0.0;
  const double r = (pa - pb) / Z;
  return sigma * sigma * (1.0 + (ta - tb) / Z - r * r);
}

LogNormal LogNormal::fromMeanStd(double m, double s) {
  assert(m > 0.0 && s >= 0.0);
  LogNormal d;
  d.sigma_ln = std::sqrt(std::log1p((s / m) * (s / m)));
  d.mu_ln = std::log(m) - 0.5 * d.sigma_ln * d.sigma_ln;
  return d;
}
double LogNormal::sample(double u) const { return std::exp(mu_ln + sigma_ln * normalQuantile(u)); }
double LogNormal::mean() const { return std::exp(mu_ln + 0.5 * sigma_ln * sigma_ln); }
double LogNormal::variance() const {
  const double s2 = sigma_ln * sigma_ln;
  return std::expm1(s2) * std::exp(2.0 * mu_ln + s2);
}

double Triangular::sample(double u) const {
  const double w = hi - lo;
  if (w == 0.0) return lo;
  const double f = (mode - lo) / w;
  return u < f ? lo + std::sqrt(u * w * (mode - lo)) : hi - std::sqrt((1.0 - u) * w * (hi - mode));
}
double Triangular::variance() const { return (lo * lo + mode * mode + hi * hi - lo * mode - lo * hi - mode * hi) / 18.0; }

std::size_t pickByWeight(const std::vector<double>& weights, double u) {
  const double total = std::accumulate(weights.begin(), weights.end(), 0.0);
  double cum = 0.0;
  for (std::size_t k = 0; k < weights.size(); ++k) {
    cum += weights[k];
    if (u * total < cum) return k;
  }
  return weights.size() - 1;
}

std::size_t mostLikelyIndex(const std::vector<double>& weights) {
  return static_cast<std::size_t>(std::max_element(weights.begin(), weights.end()) - weights.begin());
}

double Discrete::sample(double u) const { return values[pickByWeight(weights, u)]; }
double Discrete::mean() const {
  double s = 0.0, w = 0.0;
  for (std::size_t k = 0; k < values.size(); ++k) s += weights[k] * values[k], w += weights[k];
  return s / w;
}
double Discrete::variance() const {
  const double m = mean();
  double s = 0.0, w = 0.0;
  for (std::size_t k = 0; k < values.size(); ++k) s += weights[k] * (values[k] - m) * (values[k] - m), w += weights[k];
  return s / w;
}
double Discrete::mostLikely() const { return values[mostLikelyIndex(weights)]; }

namespace {
// The values 0 … n−1 of a categorical's index, as a Discrete for its moments.
Discrete indexDistribution(const std::vector<double>& weights) {
  Discrete d;
  d.weights = weights;
  for (std::size_t k = 0; k < weights.size(); ++k) d.values.push_back(static_cast<double>(k));
  return d;
}
}  // namespace

double Categorical::mean() const { return indexDistribution(weights).mean(); }
double Categorical::variance() const { return indexDistribution(weights).variance(); }

double sample(const Distribution& d, double u) {
  return std::visit([u](const auto& x) { return x.sample(u); }, d);
}
double mean(const Distribution& d) {
  return std::visit([](const auto& x) { return x.mean(); }, d);
}
double variance(const Distribution& d) {
  return std::visit([](const auto& x) { return x.variance(); }, d);
}
double nominal(const Distribution& d) {
  if (const auto* c = std::get_if<Discrete>(&d)) return c->mostLikely();
  if (const auto* b = std::get_if<Bernoulli>(&d)) return b->p > 0.5 ? 1.0 : 0.0;
  if (const auto* c = std::get_if<Categorical>(&d)) return static_cast<double>(mostLikelyIndex(c->weights));
  return mean(d);
}

bool isChoice(const Distribution& d) { return std::holds_alternative<Bernoulli>(d) || std::holds_alternative<Categorical>(d); }

std::string describe(const Distribution& d) {
  std::ostringstream os;
  os.precision(10);
  struct V {
    std::ostringstream& os;
    void operator()(const Constant& x) { os << "constant(value = " << x.value << ")"; }
    void operator()(const Normal& x) { os << "normal(mean = " << x.mu << ", sigma = " << x.sigma << ")"; }
    void operator()(const TruncatedNormal& x) {
      os << "truncated_normal(mean = " << x.mu << ", sigma = " << x.sigma << ", min = " << x.lo << ", max = " << x.hi << ")";
    }
    void operator()(const Uniform& x) { os << "uniform(min = " << x.lo << ", max = " << x.hi << ")"; }
    void operator()(const LogNormal& x) {
      os << "lognormal(mean = " << x.mean() << ", sigma = " << std::sqrt(x.variance()) << "; ln: mu = " << x.mu_ln
         << ", sigma = " << x.sigma_ln << ")";
    }
    void operator()(const Triangular& x) {
      os << "triangular(min = " << x.lo << ", mode = " << x.mode << ", max = " << x.hi << ")";
    }
    void operator()(const Discrete& x) {
      os << "discrete(values = [";
      for (std::size_t k = 0; k < x.values.size(); ++k) os << (k ? ", " : "") << x.values[k];
      os << "], weights = [";
      for (std::size_t k = 0; k < x.weights.size(); ++k) os << (k ? ", " : "") << x.weights[k];
      os << "])";
    }
    void operator()(const Bernoulli& x) { os << "bernoulli(p = " << x.p << ")"; }
    void operator()(const Categorical& x) {
      os << "categorical(";
      for (std::size_t k = 0; k < x.labels.size(); ++k) os << (k ? ", " : "") << "\"" << x.labels[k] << "\" = " << x.weights[k];
      os << ")";
    }
  };
  std::visit(V{os}, d);
  return os.str();
}

}  // namespace ppsim
