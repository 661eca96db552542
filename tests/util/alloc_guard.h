#pragma once
// The allocation guard of the allocation tests: alloc_guard.cc replaces operator new/delete and,
// with the test linked with -Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc, wraps the C
// allocators of every statically linked object; while g_counting is true each call adds one to
// g_allocs. NoAllocScope also turns Eigen's EIGEN_RUNTIME_NO_MALLOC check on (active with
// assertions, i.e. in the Debug build) for the test's own translation units.
#include <Eigen/Core>
#include <atomic>

namespace lyapac::test {

extern std::atomic<long> g_allocs;
extern std::atomic<bool> g_counting;

/// Counts from zero while alive; Eigen may not allocate.
class NoAllocScope {
 public:
  NoAllocScope() {
    g_allocs = 0;
#ifdef EIGEN_RUNTIME_NO_MALLOC
    Eigen::internal::set_is_malloc_allowed(false);
#endif
    g_counting = true;
  }
  ~NoAllocScope() {
    g_counting = false;
#ifdef EIGEN_RUNTIME_NO_MALLOC
    Eigen::internal::set_is_malloc_allowed(true);
#endif
  }
  NoAllocScope(const NoAllocScope&) = delete;
  NoAllocScope& operator=(const NoAllocScope&) = delete;
};

}  // namespace lyapac::test
