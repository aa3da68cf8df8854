// Branch-free compaction of a per-cell flag array into a list of cell indices, the step that
// gathers each layer's few slow-path cells. With AVX-512 it takes 16 cells per vector
// compress (a scalar loop over 200 cells with a store and an add per cell showed up at ~3% of
// the network's time); otherwise the same list by a scalar loop.
#pragma once

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

namespace vorbench {

// Room an output list needs beyond the cell count: the vector form stores whole vectors.
constexpr int kCompactSlack = 16;

// Writes the indices i in [0, n) with (flag[i] & bit) != 0, in increasing order, to out (room
// for n + kCompactSlack entries) and returns their count.
inline int compact_flagged(int n, const int* __restrict flag, int bit, int* __restrict out) {
  int count = 0;
#if defined(__AVX512F__)
  const __m512i bits = _mm512_set1_epi32(bit);
  const __m512i lane = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  for (int i = 0; i < n; i += 16) {
    const int left = n - i;
    const __mmask16 in_range =
        left >= 16 ? static_cast<__mmask16>(0xffff) : static_cast<__mmask16>((1u << left) - 1u);
    const __m512i f = _mm512_maskz_loadu_epi32(in_range, flag + i);
    const __mmask16 hit = _mm512_mask_test_epi32_mask(in_range, f, bits);
    const __m512i index = _mm512_add_epi32(lane, _mm512_set1_epi32(i));
    // Compress in a register and store the whole vector (the memory form of the compress is
    // slow on AMD Zen 4 and 5); the entries past the hits are overwritten or unread.
    _mm512_storeu_si512(out + count, _mm512_maskz_compress_epi32(hit, index));
    count += __builtin_popcount(static_cast<unsigned>(hit));
  }
#else
  for (int i = 0; i < n; ++i) {
    out[count] = i;
    count += (flag[i] & bit) != 0;
  }
#endif
  return count;
}

}  // namespace vorbench
