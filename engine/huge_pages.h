// Large weight matrices on transparent huge pages.
//
// At network.scale 8 the PF-PC weights are 205 MB, stored a PC's row after another (128 KB
// apart). A GC spike reads one entry per row: every row is another 4 KB page, and with 4 KB
// pages the 50,000 pages of the matrix overflow the CPU's TLB (~2,000 entries), so each access
// also walks the page tables. On 2 MB pages the matrix is ~100 entries. Linux gives an
// allocation huge pages when it is advised so (madvise MADV_HUGEPAGE; the kernel's
// transparent_hugepage "madvise" mode, Debian's default) before its pages are first touched.
// Where the kernel does not, nothing changes but the speed.
#pragma once

#include <cstddef>
#include <vector>

namespace vorbench {

// Matrices from this size on are advised (at x1 the PF-PC weights are 3.2 MB and in the caches;
// the MF-VN weights are 10 MB at x8).
constexpr std::size_t kHugePagesFromBytes = std::size_t{4} << 20;

// v = n copies of value, its storage advised for huge pages first when it is large.
void assign_on_huge_pages(std::vector<double>* v, std::size_t n, double value);

// The C library's heap on transparent huge pages for what the process allocates from here on:
// the network's many small arrays (each layer's state, the traces, the spike lists; ~20 MB at
// x8) then sit on a few 2 MB pages instead of thousands of 4 KB ones, which at x8 would miss
// the TLB. Allocations below 4 MB are kept in the heap (glibc sends those from 128 KB to a
// mapping of their own), the heap grows now by `reserve_bytes`, and that growth is advised
// before it is touched. glibc with Linux only; elsewhere, or when the kernel declines, nothing
// changes but the speed. Returns whether the advice was given. Call it once, at start-up.
bool advise_heap_huge_pages(std::size_t reserve_bytes);

}  // namespace vorbench
