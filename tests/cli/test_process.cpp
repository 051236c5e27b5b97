// ppsim's heap on transparent huge pages (app/process.hpp): the blocks a study allocates after configureHeap()
// lie in a mapping marked MADV_HUGEPAGE ("hg" in /proc/self/smaps), and PPSIM_HEAP=default leaves glibc as it is.
// ctest runs each test in a process of its own (gtest_discover_tests).
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "app/process.hpp"

namespace {

// The VmFlags of the mapping that holds `p`, "" when none does.
std::string vmFlagsAt(const void* p) {
  const auto a = reinterpret_cast<std::uintptr_t>(p);
  std::ifstream smaps("/proc/self/smaps");
  std::string line;
  bool inside = false;
  while (std::getline(smaps, line)) {
    std::uintptr_t lo = 0, hi = 0;
    char dash = 0;
    std::istringstream head(line);
    if (line.find("VmFlags:") == 0) {
      if (inside) return line;
      continue;
    }
    if (head >> std::hex >> lo >> dash >> hi && dash == '-') inside = a >= lo && a < hi;
  }
  return "";
}

bool hugePagesOff() {
  std::ifstream f("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string s;
  std::getline(f, s);
  return s.empty() || s.find("[never]") != std::string::npos;
}

bool hasFlag(const std::string& flags, const std::string& flag) {
  std::istringstream in(flags.substr(flags.find(':') + 1));
  for (std::string f; in >> f;)
    if (f == flag) return true;
  return false;
}

// Blocks of a kept trajectory chunk's size (237 kB), 7.6 MB in all: the heap's growth. A few may reuse memory
// freed before (glibc's bins); the rest must lie in the huge-page range.
int blocksInHugePages() {
  std::vector<void*> blocks;
  int in_huge = 0;
  for (int i = 0; i < 32; ++i) {
    blocks.push_back(std::malloc(std::size_t{237} << 10));
    if (blocks.back() == nullptr) return -1;
    in_huge += hasFlag(vmFlagsAt(blocks.back()), "hg");
  }
  for (void* p : blocks) std::free(p);
  return in_huge;
}

}  // namespace

// First in the file: run in one process (not through ctest), the tests run in this order, and this one must
// see glibc's heap as the process started with it.
TEST(Heap, PpsimHeapDefaultLeavesGlibcAsItIs) {
#if defined(__GLIBC__) && defined(__linux__) && !defined(__SANITIZE_ADDRESS__)
  ASSERT_EQ(setenv("PPSIM_HEAP", "default", 1), 0);
  EXPECT_FALSE(ppsim::cli::configureHeap());
  EXPECT_EQ(blocksInHugePages(), 0);
  unsetenv("PPSIM_HEAP");
#else
  GTEST_SKIP() << "the heap is configured with glibc on Linux only";
#endif
}

TEST(Heap, AStudysBlocksLieInAHugePageMapping) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "AddressSanitizer's allocator replaces glibc's heap";
#elif !defined(__GLIBC__) || !defined(__linux__)
  GTEST_SKIP() << "the heap is configured with glibc on Linux only";
#else
  if (hugePagesOff()) GTEST_SKIP() << "transparent huge pages are off on this machine";
  ASSERT_TRUE(ppsim::cli::configureHeap());
  EXPECT_GE(blocksInHugePages(), 30);
#endif
}
