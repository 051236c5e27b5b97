#include "tests/support/alloc_counter.hpp"

#include <cstdlib>
#include <new>

#include <Eigen/Core>

#if defined(__SANITIZE_ADDRESS__)
#define PPSIM_COUNT_MALLOC 0
#else
#define PPSIM_COUNT_MALLOC 1
#endif

namespace {

bool g_armed = false;
bool g_trap = false;  // PPSIM_ALLOC_TRAP=1: stop at the first counted allocation (run under gdb, then `bt`)
std::size_t g_count = 0;

inline void note() {
  if (!g_armed) return;
  ++g_count;
  if (g_trap) __builtin_trap();
}

}  // namespace

#if PPSIM_COUNT_MALLOC
// glibc's own allocator under its internal names: the replacements below count, then forward.
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);

void* malloc(std::size_t n) {
  note();
  return __libc_malloc(n);
}
void* calloc(std::size_t k, std::size_t n) {
  note();
  return __libc_calloc(k, n);
}
void* realloc(void* p, std::size_t n) {
  note();
  return __libc_realloc(p, n);
}
void free(void* p) { __libc_free(p); }
void* memalign(std::size_t a, std::size_t n) {
  note();
  return __libc_memalign(a, n);
}
void* aligned_alloc(std::size_t a, std::size_t n) {
  note();
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, std::size_t a, std::size_t n) {
  note();
  void* p = __libc_memalign(a, n);
  if (!p) return 12;  // ENOMEM
  *out = p;
  return 0;
}
}
#endif

// operator new in every form; delete forwards to free. (With malloc counted, new counts once here.)
namespace {
void* allocate(std::size_t n) {
  note();
  const bool was = g_armed;
  g_armed = false;  // the malloc below is the same allocation
  void* p = std::malloc(n ? n : 1);
  g_armed = was;
  if (!p) throw std::bad_alloc();
  return p;
}
void* allocateAligned(std::size_t n, std::align_val_t a) {
  note();
  const bool was = g_armed;
  g_armed = false;
  const std::size_t al = static_cast<std::size_t>(a);
  void* p = std::aligned_alloc(al, (n + al - 1) / al * al);
  g_armed = was;
  if (!p) throw std::bad_alloc();
  return p;
}
}  // namespace

void* operator new(std::size_t n) { return allocate(n); }
void* operator new[](std::size_t n) { return allocate(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return allocate(n);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return allocate(n);
  } catch (...) {
    return nullptr;
  }
}
void* operator new(std::size_t n, std::align_val_t a) { return allocateAligned(n, a); }
void* operator new[](std::size_t n, std::align_val_t a) { return allocateAligned(n, a); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace ppsim::test {

AllocationCounter::AllocationCounter() {
  const char* trap = std::getenv("PPSIM_ALLOC_TRAP");
  g_trap = trap && trap[0] == '1';
  g_count = 0;
  g_armed = true;
  Eigen::internal::set_is_malloc_allowed(false);
}

AllocationCounter::~AllocationCounter() {
  g_armed = false;
  Eigen::internal::set_is_malloc_allowed(true);
}

std::size_t AllocationCounter::count() const { return g_count; }

bool AllocationCounter::countsMalloc() { return PPSIM_COUNT_MALLOC != 0; }

}  // namespace ppsim::test
