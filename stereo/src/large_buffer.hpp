// Internal: uninitialised buffers of tens of MB (cost volumes) on 2 MB pages where Linux offers them. A fresh
// 4 KB-page buffer costs one page fault per 4 KB on first touch, which on virtual machines can take longer than
// the matching itself; transparent huge pages cut the faults 512-fold.
#pragma once

#include <cstddef>
#include <cstdlib>
#include <memory>
#include <new>

#include <sys/mman.h>

namespace voxfuse::stereo::detail {

struct FreeDeleter {
  void operator()(void* p) const { std::free(p); }
};

template <typename T>
using LargeBuffer = std::unique_ptr<T[], FreeDeleter>;

template <typename T>
LargeBuffer<T> AllocateLarge(std::size_t count) {
  constexpr std::size_t kHugePage = std::size_t{2} << 20;
  const std::size_t bytes = count * sizeof(T);
  const bool huge = bytes >= 2 * kHugePage;
  const std::size_t alignment = huge ? kHugePage : 64;
  const std::size_t rounded = (bytes + alignment - 1) / alignment * alignment;
  void* p = std::aligned_alloc(alignment, rounded == 0 ? alignment : rounded);
  if (!p) throw std::bad_alloc();
#ifdef MADV_HUGEPAGE
  if (huge) madvise(p, rounded, MADV_HUGEPAGE);  // a hint: ignored where THP is off
#endif
  return LargeBuffer<T>(static_cast<T*>(p));
}

}  // namespace voxfuse::stereo::detail
