#include "montecarlo/sampler.hpp"

#include "montecarlo/seed_sequence.hpp"

#include <boost/random/sobol.hpp>
#include <stdexcept>

namespace ppsim {

namespace {

double toUnit(std::uint64_t b) { return (static_cast<double>(b >> 11) + 0.5) * 0x1.0p-53; }

// Tags that keep the auxiliary streams apart from the run streams (whose second word is the run index).
constexpr std::uint64_t kLhsTag = 0x4c48535045524d55ULL;         // "LHSPERMU"
constexpr std::uint64_t kSobolTag = 0x534f424f4c534846ULL;       // "SOBOLSHF"
constexpr std::uint64_t kTurbulenceTag = 0x54555242554c454eULL;  // "TURBULEN"

}  // namespace

const char* samplingMethodName(SamplingMethod m) {
  switch (m) {
    case SamplingMethod::Random:
      return "random";
    case SamplingMethod::LatinHypercube:
      return "lhs";
    case SamplingMethod::Sobol:
      return "sobol";
    case SamplingMethod::Saltelli:
      return "saltelli";
  }
  return "?";
}

RunStream::RunStream(std::uint64_t seed, std::uint64_t run) {
  SeedSequence s({seed, run});
  eng_.seed(s);
  std::mt19937_64 probe = eng_;
  id_ = probe();
}

std::uint64_t turbulenceSeed(std::uint64_t seed, std::uint64_t run) {
  SeedSequence s({seed, run, kTurbulenceTag});
  std::mt19937_64 g(s);
  return g() % 9000000000000000ULL;
}

std::uint64_t RunStream::bits() { return eng_(); }
double RunStream::uniform() { return toUnit(eng_()); }

Sampler::Sampler(SamplingMethod method, std::uint64_t seed, std::size_t rows, std::size_t dims)
    : method_(method), seed_(seed), rows_(rows), dims_(dims) {
  if (method_ == SamplingMethod::LatinHypercube) {
    if (rows_ > 0xffffffffu) throw std::invalid_argument("lhs: too many rows");
    perm_.resize(dims_);
    for (std::size_t j = 0; j < dims_; ++j) {
      SeedSequence s({seed_, kLhsTag, rows_, j});
      std::mt19937_64 g(s);
      auto& p = perm_[j];
      p.resize(rows_);
      for (std::size_t m = 0; m < rows_; ++m) p[m] = static_cast<std::uint32_t>(m);
      for (std::size_t m = rows_; m > 1; --m) {  // Fisher–Yates, with our own bounded draw (portable)
        const auto r = static_cast<std::size_t>(toUnit(g()) * static_cast<double>(m));
        std::swap(p[m - 1], p[std::min(r, m - 1)]);
      }
    }
  } else if (method_ == SamplingMethod::Sobol || method_ == SamplingMethod::Saltelli) {
    const std::size_t sobol_dims = method_ == SamplingMethod::Saltelli ? 2 * dims_ : dims_;
    if (sobol_dims > boost::random::default_sobol_table::max_dimension)
      throw std::invalid_argument(std::string(samplingMethodName(method_)) + ": at most " +
                                  std::to_string(boost::random::default_sobol_table::max_dimension) +
                                  " dimensions of the Sobol " + "sequence (saltelli uses two per parameter)");
    SeedSequence s({seed_, kSobolTag});
    std::mt19937_64 g(s);
    shift_.resize(sobol_dims);
    for (auto& w : shift_) w = g();
  }
}

std::vector<double> Sampler::row(std::size_t k, std::uint64_t run) const {
  std::vector<double> u(dims_);
  if (dims_ == 0) return u;
  switch (method_) {
    case SamplingMethod::Random: {
      RunStream s(seed_, run);
      for (auto& x : u) x = s.uniform();
      break;
    }
    case SamplingMethod::LatinHypercube: {
      RunStream s(seed_, run);
      for (std::size_t j = 0; j < dims_; ++j)
        u[j] = (static_cast<double>(perm_[j][k]) + s.uniform()) / static_cast<double>(rows_);
      break;
    }
    case SamplingMethod::Sobol:
      u = sobolPoint(k);
      break;
    case SamplingMethod::Saltelli: {
      const std::size_t b = k / (dims_ + 2), slot = k % (dims_ + 2);
      const std::vector<double> ab = sobolPoint(b);  // A_b, then B_b
      for (std::size_t j = 0; j < dims_; ++j) u[j] = ab[slot == 1 ? dims_ + j : j];
      if (slot >= 2) u[slot - 2] = ab[dims_ + slot - 2];
      break;
    }
  }
  return u;
}

std::vector<double> Sampler::sobolPoint(std::size_t k) const {
  // Point k of the sequence, the all-zero point being point 0 (Boost's engine starts at point 1), so that
  // points 0 … 2^m − 1 are a whole (t, m, d)-net.
  const std::size_t d = shift_.size();
  std::vector<std::uint64_t> x(d, 0);
  if (k > 0) {
    boost::random::sobol sob(d);
    sob.seed(k - 1);
    for (auto& w : x) w = static_cast<std::uint64_t>(sob());
  }
  std::vector<double> u(d);
  for (std::size_t j = 0; j < d; ++j) u[j] = toUnit(x[j] ^ shift_[j]);
  return u;
}

}  // namespace ppsim
