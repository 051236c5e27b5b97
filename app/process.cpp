#include "app/process.hpp"

#include <cstdint>
#include <cstdlib>
#include <cstring>

#if defined(__GLIBC__) && defined(__linux__)
#include <malloc.h>
#include <sys/mman.h>
#include <unistd.h>
#endif

namespace ppsim::cli {

bool configureHeap() {
#if defined(__GLIBC__) && defined(__linux__)
  if (const char* v = std::getenv("PPSIM_HEAP"); v != nullptr && std::strcmp(v, "default") == 0) return false;
  constexpr std::size_t kPad = std::size_t{256} << 20, kHuge = std::size_t{2} << 20;
  // One arena: a worker thread's allocations would otherwise come from an mmap'd arena of its own, which
  // the huge-page range below does not cover. The runs allocate per run, not per step: no contention.
  mallopt(M_ARENA_MAX, 1);
  // Blocks up to 32 MiB from the heap (a 237 kB trajectory chunk was mmap'd and faulted afresh until
  // glibc's dynamic threshold rose); the heap kept, not trimmed, so that freed pages are reused.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  // The next extension of the heap reserves kPad more (address space only: pages are touched on use).
  mallopt(M_TOP_PAD, static_cast<int>(kPad));
  const auto brk0 = reinterpret_cast<std::uintptr_t>(sbrk(0));
  void* volatile block = std::malloc(std::size_t{1} << 20);  // volatile: the pair is not elided
  // Later extensions pad by glibc's default again: the reserved range stays (never trimmed), and a process
  // under a tight `ulimit -v` is not asked for 256 MiB more address space at every extension.
  mallopt(M_TOP_PAD, 128 << 10);
  if (block == nullptr) return false;
  const auto start = reinterpret_cast<std::uintptr_t>(block);
  std::free(block);
  const auto top = reinterpret_cast<std::uintptr_t>(sbrk(0));
  // The block must be the start of the heap's new extension (the heap grew by it and the pad); a heap that
  // could not grow by sbrk (glibc then maps memory elsewhere) is left alone.
  if (!(top > brk0 && start < brk0 && top >= start + kPad && top - start <= kPad + (std::size_t{4} << 20))) return false;
  const std::uintptr_t lo = (start + kHuge - 1) & ~(kHuge - 1), hi = top & ~(kHuge - 1);
  if (hi <= lo) return false;
  // The extension's head, below its first 2 MiB boundary, can have no huge page: a block that is never
  // freed holds it (its header is all of it that is ever touched), so that every later block lies above.
  static void* volatile head = nullptr;  // volatile: kept, though never read
  if (lo > start) head = std::malloc(lo - start);
  // A hint: where the kernel has no huge page, or THP is off, the heap works as before.
  return madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE) == 0;
#else
  return false;
#endif
}

}  // namespace ppsim::cli
