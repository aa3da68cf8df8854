#include "engine/huge_pages.h"

#include <cstdint>

#if defined(__linux__)
#include <sys/mman.h>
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

}  // namespace vorbench
