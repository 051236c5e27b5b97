// The seed sequence of the study's random streams (montecarlo/sampler.hpp): std::seed_seq's numbers, computed
// faster. std::seed_seq::generate is specified exactly by the C++ standard ([rand.util.seedseq]); libstdc++ takes
// three remainders k mod n per element, which made seeding a run's mt19937_64 (624 words) a visible part of a short
// run. This is the standard's algorithm word for word, with the indices mod n kept by increments instead;
// tests/montecarlo/test_sampling.cpp holds it to std::seed_seq.
#pragma once
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <iterator>
#include <stdexcept>

namespace ppsim {

class SeedSequence {
 public:
  using result_type = std::uint32_t;
  static constexpr std::size_t kMaxWords = 8;  // 64-bit words, each split in two 32-bit entropy words

  // The entropy words of std::seed_seq{lo(w0), hi(w0), lo(w1), hi(w1), …}.
  SeedSequence(std::initializer_list<std::uint64_t> words) {
    if (words.size() > kMaxWords) throw std::invalid_argument("SeedSequence: at most 8 words");
    for (std::uint64_t w : words) {
      v_[s_++] = static_cast<std::uint32_t>(w & 0xffffffffu);
      v_[s_++] = static_cast<std::uint32_t>(w >> 32);
    }
  }
  std::size_t size() const { return s_; }

  // [rand.util.seedseq]/8-9, with T(x) = x ^ (x >> 27) and all arithmetic mod 2^32.
  template <typename RandomIt>
  void generate(RandomIt begin, RandomIt end) const {
    const auto n = static_cast<std::size_t>(std::distance(begin, end));
    if (n == 0) return;
    std::fill(begin, end, 0x8b8b8b8bu);
    const std::size_t t = n >= 623 ? 11 : n >= 68 ? 7 : n >= 39 ? 5 : n >= 7 ? 3 : (n - 1) / 2;
    const std::size_t p = (n - t) / 2, q = p + t, m = std::max(s_ + 1, n);
    const auto at = [&](std::size_t i) -> decltype(begin[0]) { return begin[static_cast<std::ptrdiff_t>(i)]; };
    const auto tx = [](std::uint32_t x) { return x ^ (x >> 27); };
    const auto next = [n](std::size_t& i) { i = i + 1 == n ? 0 : i + 1; };
    // k mod n, (k + p) mod n, (k + q) mod n and (k − 1) mod n for k = 0
    std::size_t k0 = 0, kp = p % n, kq = q % n, km = n - 1;
    for (std::size_t k = 0; k < m; ++k) {
      const std::uint32_t r1 = 1664525u * tx(static_cast<std::uint32_t>(at(k0)) ^ static_cast<std::uint32_t>(at(kp)) ^
                                             static_cast<std::uint32_t>(at(km)));
      const std::uint32_t add = k == 0    ? static_cast<std::uint32_t>(s_)
                                : k <= s_ ? static_cast<std::uint32_t>(k0) + v_[k - 1]
                                          : static_cast<std::uint32_t>(k0);
      const std::uint32_t r2 = r1 + add;
      at(kp) = static_cast<std::uint32_t>(at(kp)) + r1;
      at(kq) = static_cast<std::uint32_t>(at(kq)) + r2;
      at(k0) = r2;
      next(k0), next(kp), next(kq), next(km);
    }
    for (std::size_t k = m; k < m + n; ++k) {
      const std::uint32_t r3 = 1566083941u * tx(static_cast<std::uint32_t>(at(k0)) + static_cast<std::uint32_t>(at(kp)) +
                                                static_cast<std::uint32_t>(at(km)));
      const std::uint32_t r4 = r3 - static_cast<std::uint32_t>(k0);
      at(kp) = static_cast<std::uint32_t>(at(kp)) ^ r3;
      at(kq) = static_cast<std::uint32_t>(at(kq)) ^ r4;
      at(k0) = r4;
      next(k0), next(kp), next(kq), next(km);
    }
  }

 private:
  std::array<std::uint32_t, 2 * kMaxWords> v_{};
  std::size_t s_ = 0;
};

}  // namespace ppsim
