// Counting heap allocations in a test binary (STYLE.md §4: the hot path allocates nothing). Linking
// alloc_counter.cpp replaces the global operator new (every form) and, outside sanitizer builds, glibc's
// malloc family, so an allocation made anywhere (std containers, Eigen's aligned_malloc, libc) between
// arm() and disarm() is counted. Under AddressSanitizer the malloc family is left to ASan (only operator
// new is counted); Eigen's own guard (EIGEN_RUNTIME_NO_MALLOC, the core is built with it) asserts there.
// To see where a counted allocation comes from: PPSIM_ALLOC_TRAP=1 gdb -ex run -ex bt build/bin/test_no_malloc
#pragma once
#include <cstddef>

namespace ppsim::test {

// Counts allocations while it lives (one at a time; not thread-safe by design: the tests are serial).
class AllocationCounter {
 public:
  AllocationCounter();
  ~AllocationCounter();
  AllocationCounter(const AllocationCounter&) = delete;
  AllocationCounter& operator=(const AllocationCounter&) = delete;
  std::size_t count() const;   // allocations since construction
  static bool countsMalloc();  // whether malloc itself is counted (false under ASan)
};

}  // namespace ppsim::test
