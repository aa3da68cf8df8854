#include "engine/huge_pages.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace vorbench {
namespace {

// The kernel's transparent huge page mode, the bracketed word of its sysfs file ("" if absent).
std::string thp_mode() {
  std::ifstream in("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string line;
  std::getline(in, line);
  const auto a = line.find('['), b = line.find(']');
  return a == std::string::npos || b == std::string::npos ? "" : line.substr(a + 1, b - a - 1);
}

// The kB of huge pages of the mapping that holds address p (/proc/self/smaps), -1 if not found.
long huge_kb_at(const void* p) {
  std::ifstream in("/proc/self/smaps");
  const auto addr = reinterpret_cast<std::uintptr_t>(p);
  bool inside = false;
  for (std::string line; std::getline(in, line);) {
    std::uintptr_t lo = 0, hi = 0;
    char dash = 0;
    std::istringstream head(line);
    if (head >> std::hex >> lo >> dash >> hi && dash == '-') {
      inside = addr >= lo && addr < hi;
      continue;
    }
    if (inside && line.rfind("AnonHugePages:", 0) == 0) return std::stol(line.substr(14));
  }
  return -1;
}

TEST(HugePages, ALargeMatrixGetsHugePagesAndItsValues) {
  const std::size_t n = (std::size_t{64} << 20) / sizeof(double);  // 64 MB
  std::vector<double> w{1.0, 2.0};
  assign_on_huge_pages(&w, n, 0.25);
  ASSERT_EQ(w.size(), n);
  for (std::size_t k = 0; k < n; k += 4097) ASSERT_EQ(w[k], 0.25) << k;
  EXPECT_EQ(w.back(), 0.25);
  const std::string mode = thp_mode();
  if (mode != "always" && mode != "madvise")
    GTEST_SKIP() << "this kernel's transparent huge pages are '" << mode << "'";
  // The advised part (all but the unaligned ends) is on 2 MB pages, unless memory is too
  // fragmented for the kernel to find them: then at least some.
  EXPECT_GT(huge_kb_at(w.data() + n / 2), 0) << "no huge pages in the advised matrix";
}

TEST(HugePages, ASmallMatrixIsLeftAsItWas) {
  std::vector<double> w;
  assign_on_huge_pages(&w, 1000, -1.5);
  ASSERT_EQ(w.size(), 1000u);
  for (double x : w) ASSERT_EQ(x, -1.5);
}

// What the program does at start-up (apps/main.cpp): the heap's growth advised, and small
// allocations after it on huge pages. In the kernel's "madvise" mode (Debian's) the heap has no
// huge pages without the advice.
TEST(HugePages, SmallArraysAllocatedAfterTheHeapAdviceAreOnHugePages) {
  const std::string mode = thp_mode();
  if (mode != "always" && mode != "madvise")
    GTEST_SKIP() << "this kernel's transparent huge pages are '" << mode << "'";
  if (!advise_heap_huge_pages(std::size_t{64} << 20))
    GTEST_SKIP() << "no glibc heap to advise here (a sanitizer's allocator, or not glibc)";
  std::vector<std::vector<double>> arrays(1000);  // 16 MB in 16 KB arrays, as a layer's state
  for (auto& a : arrays) a.assign(2048, 1.0);
  EXPECT_GT(huge_kb_at(arrays.back().data()), 0) << "the small arrays are on 4 KB pages";
  EXPECT_EQ(arrays[500][100], 1.0);
}

}  // namespace
}  // namespace vorbench
