#include "tests/util/alloc_guard.h"

#include <cstdlib>
#include <new>

namespace lyapac::test {
std::atomic<long> g_allocs{0};
std::atomic<bool> g_counting{false};
}  // namespace lyapac::test

namespace {
void Count() {
  using lyapac::test::g_allocs;
  using lyapac::test::g_counting;
  if (g_counting.load(std::memory_order_relaxed)) g_allocs.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

void* operator new(std::size_t n) {
  Count();
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

extern "C" {
void* __real_malloc(std::size_t);
void* __real_calloc(std::size_t, std::size_t);
void* __real_realloc(void*, std::size_t);
void* __wrap_malloc(std::size_t n) {
  Count();
  return __real_malloc(n);
}
void* __wrap_calloc(std::size_t a, std::size_t b) {
  Count();
  return __real_calloc(a, b);
}
void* __wrap_realloc(void* p, std::size_t n) {
  Count();
  return __real_realloc(p, n);
}
}
