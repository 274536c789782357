#pragma once
// Counting replacements of the global operator new/delete, for the tests that prove a per-tick
// path allocates nothing (gait/'s samples, the firmware's tick). Include this header in exactly
// one translation unit of a test binary: it defines the replaceable functions.
//
// Counting is per thread and only while an AllocationCount is alive on it, so a test counts its
// own code and nothing of gtest's; Uncounted exempts a scope inside it (a simulator below the
// code under test). Every new form allocates with malloc and every delete form frees, so the
// pairs always match (ASan checks that; std::stable_sort's buffer uses the nothrow form).
#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

namespace snake3::test {

inline thread_local bool g_counting = false;
inline std::atomic<long> g_allocations{0};

// Counts this thread's allocations from construction on; count() is the number so far.
class AllocationCount {
 public:
  AllocationCount() : before_(g_allocations.load()), was_(g_counting) { g_counting = true; }
  ~AllocationCount() { g_counting = was_; }
  AllocationCount(const AllocationCount&) = delete;
  AllocationCount& operator=(const AllocationCount&) = delete;
  [[nodiscard]] long count() const { return g_allocations.load() - before_; }

 private:
  long before_;
  bool was_;
};

// Inside an AllocationCount: allocations in this scope are not counted.
class Uncounted {
 public:
  Uncounted() : was_(g_counting) { g_counting = false; }
  ~Uncounted() { g_counting = was_; }
  Uncounted(const Uncounted&) = delete;
  Uncounted& operator=(const Uncounted&) = delete;

 private:
  bool was_;
};

inline void* counted_malloc(std::size_t n) noexcept {
  if (g_counting) g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(n == 0 ? 1 : n);
}

}  // namespace snake3::test

// malloc and free are a pair here; GCC 12 cannot see that through the replaced operators once
// it inlines them (-Wmismatched-new-delete, seen on ARM in gtest's test factory).
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

void* operator new(std::size_t n) {
  if (void* p = snake3::test::counted_malloc(n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  if (void* p = snake3::test::counted_malloc(n)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  return snake3::test::counted_malloc(n);
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  return snake3::test::counted_malloc(n);
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete(void* p, const std::nothrow_t&) noexcept {
  std::free(p);
}
void operator delete[](void* p, const std::nothrow_t&) noexcept {
  std::free(p);
}
