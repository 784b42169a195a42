#pragma once
// Heap-allocation counting for one test executable: include from exactly one .cc file.
// Replaces the global operator new (counted) and interposes glibc's malloc/calloc/realloc
// (counted too: Eigen allocates with malloc, not operator new). Counting is off unless
// AllocationCount's callable runs.
//
// Under AddressSanitizer (or another sanitizer that owns malloc) nothing is replaced: the
// sanitizer's allocator must see every allocation. kAllocationCounting is false then, and
// every test that counts starts with MOTIF_REQUIRE_ALLOCATION_COUNTING(), which skips it.
#include "tests/support/sanitizers.h"

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t n, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
}

namespace motif::test {
inline std::atomic<bool> g_counting{false};
inline std::atomic<long> g_new_calls{0};
inline std::atomic<long> g_malloc_calls{0};

struct Allocations {
  long operator_new = 0;
  long malloc = 0;  ///< every malloc/calloc/realloc, including those behind operator new
};

inline constexpr bool kAllocationCounting = !MOTIF_TEST_SANITIZED_ALLOCATOR;

template <class Fn>
Allocations CountAllocations(Fn&& fn) {
  g_new_calls = 0;
  g_malloc_calls = 0;
  g_counting = true;
  fn();
  g_counting = false;
  return {g_new_calls.load(), g_malloc_calls.load()};
}
}  // namespace motif::test

/// First statement of a test that counts allocations: skips it when counting is off.
#define MOTIF_REQUIRE_ALLOCATION_COUNTING() \
  if (!::motif::test::kAllocationCounting) GTEST_SKIP() << "allocation counting is off under sanitizers"

#if !MOTIF_TEST_SANITIZED_ALLOCATOR
extern "C" {
void* malloc(std::size_t size) noexcept {
  if (motif::test::g_counting.load(std::memory_order_relaxed)) ++motif::test::g_malloc_calls;
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) noexcept {
  if (motif::test::g_counting.load(std::memory_order_relaxed)) ++motif::test::g_malloc_calls;
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) noexcept {
  if (motif::test::g_counting.load(std::memory_order_relaxed)) ++motif::test::g_malloc_calls;
  return __libc_realloc(p, size);
}
}

namespace motif::test::internal {
inline void* CountedNew(std::size_t size, std::size_t align) {
  if (g_counting.load(std::memory_order_relaxed)) ++g_new_calls;
  if (size == 0) size = 1;
  void* p = align > alignof(std::max_align_t) ? std::aligned_alloc(align, (size + align - 1) / align * align)
                                              : std::malloc(size);
  if (!p) throw std::bad_alloc();
  return p;
}
}  // namespace motif::test::internal

void* operator new(std::size_t size) { return motif::test::internal::CountedNew(size, 0); }
void* operator new[](std::size_t size) { return motif::test::internal::CountedNew(size, 0); }
void* operator new(std::size_t size, std::align_val_t a) {
  return motif::test::internal::CountedNew(size, static_cast<std::size_t>(a));
}
void* operator new[](std::size_t size, std::align_val_t a) {
  return motif::test::internal::CountedNew(size, static_cast<std::size_t>(a));
}
// The nothrow forms too, so that every new is paired with the delete below.
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  try {
    return motif::test::internal::CountedNew(size, 0);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  try {
    return motif::test::internal::CountedNew(size, 0);
  } catch (...) {
    return nullptr;
  }
}
void* operator new(std::size_t size, std::align_val_t a, const std::nothrow_t&) noexcept {
  try {
    return motif::test::internal::CountedNew(size, static_cast<std::size_t>(a));
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t size, std::align_val_t a, const std::nothrow_t&) noexcept {
  try {
    return motif::test::internal::CountedNew(size, static_cast<std::size_t>(a));
  } catch (...) {
    return nullptr;
  }
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
#endif  // !MOTIF_TEST_SANITIZED_ALLOCATOR
