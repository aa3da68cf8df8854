#include "engine/huge_pages.h"

#include <cstdint>
#include <cstdlib>

#if defined(__linux__)
#include <sys/mman.h>
#include <unistd.h>
#endif
#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace vorbench {

void assign_on_huge_pages(std::vector<double>* v, std::size_t n, double value) {
  std::vector<double>().swap(*v);  // fresh storage, not yet touched
  v->reserve(n);
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  const std::size_t bytes = n * sizeof(double);
  if (bytes >= kHugePagesFromBytes) {
    constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20;
    const auto begin = reinterpret_cast<std::uintptr_t>(v->data());
    const std::uintptr_t first = (begin + kHuge - 1) & ~(kHuge - 1),
                         last = (begin + bytes) & ~(kHuge - 1);
    // Advice only: a kernel without transparent huge pages refuses it, and nothing changes.
    if (last > first) ::madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
  }
#endif
  v->assign(n, value);
}

bool advise_heap_huge_pages(std::size_t reserve_bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE) && defined(__GLIBC__)
  constexpr std::size_t kHuge = std::size_t{2} << 20;
  constexpr int kMmapFromBytes = 4 << 20;
  if (mallopt(M_MMAP_THRESHOLD, kMmapFromBytes) != 1) return false;
  mallopt(M_TRIM_THRESHOLD, static_cast<int>(2 * reserve_bytes));  // freed memory stays advised
  mallopt(M_TOP_PAD, static_cast<int>(reserve_bytes));
  // A block larger than the heap's free top makes malloc grow the heap by the block and the
  // pad; freed, it returns to the top, which is now the untouched growth.
  void* block = std::malloc(kMmapFromBytes - 4096);
  if (block == nullptr) return false;
  const auto begin = reinterpret_cast<std::uintptr_t>(block);
  std::free(block);
  mallopt(M_TOP_PAD, 128 << 10);  // glibc's default again: a later growth is not advised anyway
  const auto end = reinterpret_cast<std::uintptr_t>(sbrk(0));
  // The block came from the heap's top (not from a mapping of its own, as when the heap cannot
  // grow): otherwise there is nothing to advise.
  if (end < begin || end - begin > reserve_bytes + 2 * std::size_t{kMmapFromBytes}) return false;
  const std::uintptr_t first = (begin + kHuge - 1) & ~(kHuge - 1), last = end & ~(kHuge - 1);
  return last > first &&
         ::madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE) == 0;
#else
  (void)reserve_bytes;
  return false;
#endif
}

}  // namespace vorbench
