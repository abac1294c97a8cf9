#pragma once
// Storage for the arrays that grow with the particle count (the state, the neighbour list):
// blocks of 4 MiB and more are aligned to 2 MiB and offered to the kernel for transparent huge
// pages (madvise MADV_HUGEPAGE) before they are first touched, so that a pass over 10^6
// particles walks a few dozen pages of 2 MiB instead of thousands of 4 KiB ones and their
// translations stay in the TLB. Linux's default mode ("madvise") gives huge pages only to
// memory that asks; elsewhere, or if the kernel has none to spare, the block is plain memory.
// Smaller blocks come from operator new as usual.
#include <cstddef>
#include <cstdlib>
#include <new>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace spam {

template <class T>
struct LargePageAllocator {
  using value_type = T;
  static constexpr std::size_t page = std::size_t(2) << 20;  // one x86-64 huge page
  static constexpr std::size_t threshold = 2 * page;          // smaller blocks: plain new

  LargePageAllocator() = default;
  template <class U>
  LargePageAllocator(const LargePageAllocator<U>&) {}

  T* allocate(std::size_t n) {
    if (n > std::size_t(-1) / sizeof(T)) throw std::bad_array_new_length();
    const std::size_t bytes = n * sizeof(T);
    if (bytes < threshold) return static_cast<T*>(::operator new(bytes));
    const std::size_t rounded = (bytes + page - 1) / page * page;  // aligned_alloc wants a multiple
    void* p = std::aligned_alloc(page, rounded);
    if (!p) throw std::bad_alloc();
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    madvise(p, rounded, MADV_HUGEPAGE);  // advice only: failure leaves plain pages
#endif
    return static_cast<T*>(p);
  }
  void deallocate(T* p, std::size_t n) {
    if (n * sizeof(T) < threshold) {
      ::operator delete(p);
    } else {
      std::free(p);
    }
  }

  template <class U>
  bool operator==(const LargePageAllocator<U>&) const { return true; }
};

/// A std::vector whose large blocks ask for huge pages.
template <class T>
using LargeVector = std::vector<T, LargePageAllocator<T>>;

}  // namespace spam
