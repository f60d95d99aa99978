// The large arrays of the time loop on transparent huge pages (Linux), where the machine
// offers them.
//
// The force loop reads element poses and writes and re-reads beam load records at scattered
// indices over tens of megabytes (80 000 elements: 5 MB of poses, 33 MB of load records,
// 47 MB of beam blocks). With 4 KiB pages that is far more pages than the TLB holds, so many
// of those accesses pay a page-table walk; with 2 MiB pages the working set fits. Where the
// kernel's transparent huge pages setting is "madvise" (as on this project's development
// machine), a process gets them only for the memory it marks with madvise(MADV_HUGEPAGE),
// and at once only when the mark comes before the pages are first touched (std::vector
// value-initialises its storage right after allocating it, so the mark has to come from the
// allocator).
//
// This allocator takes blocks of 2 MiB and more from malloc (which maps such blocks fresh
// from the kernel) and marks them before returning them; smaller blocks come from
// std::allocator. The blocks are deliberately not 2 MiB-aligned: aligning every array to the
// same boundary made the benchmark slower than without huge pages (16.8 against 15.2 ns per
// bond-step on 2 threads; the arrays then start on the same cache sets), while unaligned it
// is 3-8 % faster (scripts/bench's deck, alternating runs). The advice changes where the
// memory lives, never what is computed: results are bitwise the same with or without huge
// pages, and a kernel with THP "never" ignores it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <new>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace granosim {

template <class T>
struct HugePageAllocator {
  using value_type = T;
  static constexpr std::size_t kHugePage = std::size_t{1} << 21;  // 2 MiB (x86-64, arm64)
  static constexpr std::size_t kAlign = alignof(T) > alignof(std::max_align_t)
                                            ? alignof(T)
                                            : alignof(std::max_align_t);

  HugePageAllocator() noexcept = default;
  template <class U>
  HugePageAllocator(const HugePageAllocator<U>&) noexcept {}

  T* allocate(std::size_t n) {
    if (n > (static_cast<std::size_t>(-1) - kAlign) / sizeof(T)) throw std::bad_array_new_length();
    const std::size_t bytes = n * sizeof(T);
    if (bytes < kHugePage) return std::allocator<T>{}.allocate(n);
    // aligned_alloc wants a size that is a multiple of the alignment.
    void* p = std::aligned_alloc(kAlign, (bytes + kAlign - 1) / kAlign * kAlign);
    if (p == nullptr) throw std::bad_alloc();
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    // The whole pages of the block; advice only (no THP: ordinary pages, same results).
    constexpr std::uintptr_t kPage = 4096;
    const std::uintptr_t begin = reinterpret_cast<std::uintptr_t>(p) & ~(kPage - 1);
    const std::uintptr_t end = reinterpret_cast<std::uintptr_t>(p) + bytes;
    (void)madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#endif
    return static_cast<T*>(p);
  }

  void deallocate(T* p, std::size_t n) noexcept {
    if (n * sizeof(T) < kHugePage) {
      std::allocator<T>{}.deallocate(p, n);
    } else {
      std::free(p);
    }
  }

  template <class U>
  bool operator==(const HugePageAllocator<U>&) const noexcept {
    return true;
  }
};

// std::vector on huge pages, for the arrays the time loop reads at scattered indices.
template <class T>
using HugeVector = std::vector<T, HugePageAllocator<T>>;

}  // namespace granosim
