// Branch-free exp that the compiler can vectorise (std::exp is not vectorised without
// -ffast-math). Relative error below 1e-14 for |x| <= 700 (far below what the schemes resolve;
// two Taylor terms more would reach 2e-16 at 15% more cost); results are identical on every call
// (no dependence on the math library), which keeps runs bitwise reproducible.
// Domain: |x| <= 700 (no clamping, which would stop vectorisation). The neuron models only pass
// bounded arguments: exponential-Euler keeps V between the reversal potentials.
#pragma once

#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>

namespace vorbench {

// a * b + c as the compiler builds it from that expression: GCC contracts a product and a sum
// into one fused multiply-add (-ffp-contract=fast, its default) where the target has FMA. A loop
// that computes a * b once outside its body (a loop invariant) is no longer contracted; this
// keeps such a rewritten loop bitwise equal to the one that computed it inside.
[[gnu::always_inline]] inline double mul_add(double a, double b, double c) {
#if defined(__FMA__)
  return __builtin_fma(a, b, c);
#else
  return a * b + c;
#endif
}

// Rows ahead that the spike deliveries (deliver_pf_rows, deliver_mf_rows) prefetch: a row's
// work is ~10-30 ns and a line from memory ~100 ns.
constexpr int kPrefetchRows = 6;
// Weight matrices of at least this many doubles (4 MB, beyond L2 and a share of L3) prefetch:
// x1's rows come from the caches, where the hints only cost instructions (bench x1: 2-5%).
constexpr std::size_t kPrefetchFromWeights = std::size_t{1} << 19;
// Asks the caches for row[js[q]], q < n, for writing (a hint: no effect on any result).
[[gnu::always_inline]] inline void prefetch_spiking(const double* row, const int* js, int n) {
  for (int q = 0; q < n; ++q) __builtin_prefetch(row + js[q], 1, 3);
}

[[gnu::always_inline]] inline double exp_fast(double x) {
  // x = k ln2 + r with k an integer and |r| <= ln2 / 2. Adding 1.5 * 2^52 rounds x*log2(e) to an
  // integer that then sits in the low mantissa bits (valid for |k| < 2^51).
  constexpr double kShift = 6755399441055744.0;  // 1.5 * 2^52
  const double kd = x * 1.4426950408889634 + kShift;
  const std::uint64_t kbits = std::bit_cast<std::uint64_t>(kd);
  const double k = kd - kShift;
  const double r = (x - k * 6.93147180369123816490e-01) - k * 1.90821492927058770002e-10;
  // e^r by its Taylor series to r^11 (|r| <= 0.347: truncation < 7e-15 relative), evaluated by
  // Estrin's scheme: four dependent multiply-adds instead of Horner's twelve. The slow paths of
  // the neuron models call this one cell at a time, where the chain's latency, not the number
  // of operations, sets the cost (bench: ~1.08x on the whole network).
  const double r2 = r * r, r4 = r2 * r2, r8 = r4 * r4;
  const double p01 = 1.0 + r, p23 = 0.5 + r * (1.0 / 6.0), p45 = 1.0 / 24.0 + r * (1.0 / 120.0),
               p67 = 1.0 / 720.0 + r * (1.0 / 5040.0), p89 = 1.0 / 40320.0 + r * (1.0 / 362880.0),
               pab = 1.0 / 3628800.0 + r * (1.0 / 39916800.0);
  const double q0 = p01 + r2 * p23, q1 = p45 + r2 * p67, q2 = p89 + r2 * pab;
  const double p = (q0 + r4 * q1) + r8 * q2;
  // 2^k: the low 12 bits of kbits hold k (two's complement); shifted into the exponent field.
  const std::uint64_t scale = (kbits + 1023u) << 52;
  return p * std::bit_cast<double>(scale);
}

// Single-precision counterpart for the fast paths that vectorise 16 floats at a time: relative
// error below 2e-7 for |x| <= 87 (Taylor series to r^7, |r| <= ln2 / 2: truncation < 6e-9, the
// rest is float rounding). Same construction, same reproducibility, same caller's domain rule.
[[gnu::always_inline]] inline float exp_fast_f(float x) {
  constexpr float kShift = 12582912.0f;  // 1.5 * 2^23: rounds to an integer in the low bits
  const float kd = x * 1.44269504f + kShift;
  const std::uint32_t kbits = std::bit_cast<std::uint32_t>(kd);
  const float k = kd - kShift;
  const float r = (x - k * 0.693145751953125f) - k * 1.428606765330187e-06f;
  const float r2 = r * r, r4 = r2 * r2;
  const float p01 = 1.0f + r, p23 = 0.5f + r * (1.0f / 6.0f),
              p45 = 1.0f / 24.0f + r * (1.0f / 120.0f), p67 = 1.0f / 720.0f + r * (1.0f / 5040.0f);
  const float p = (p01 + r2 * p23) + r4 * (p45 + r2 * p67);
  // 2^k: the low bits of kbits hold k (two's complement); shifted into the exponent field.
  const std::uint32_t scale = (kbits + 127u) << 23;
  return p * std::bit_cast<float>(scale);
}

// 1 - e^-x in single precision without the cancellation of 1 - exp_fast_f(-x) at small x
// (relative error ~2e-7 throughout; an exponential-Euler step's relaxed fraction, so that tiny
// steps keep their accuracy): exp_fast_f's reduction e^-x = 2^k e^r with the series of e^r - 1,
// so 1 - e^-x = -(2^k (e^r - 1) + (2^k - 1)), exact in its leading term for k = 0. Domain as
// exp_fast_f.
[[gnu::always_inline]] inline float one_minus_exp_neg_f(float x) {
  constexpr float kShift = 12582912.0f;  // 1.5 * 2^23
  const float kd = -x * 1.44269504f + kShift;
  const std::uint32_t kbits = std::bit_cast<std::uint32_t>(kd);
  const float k = kd - kShift;
  const float r = (-x - k * 0.693145751953125f) - k * 1.428606765330187e-06f;
  const float r2 = r * r, r4 = r2 * r2;
  const float em1 = (r + r2 * (0.5f + r * (1.0f / 6.0f))) +
                    r4 * ((1.0f / 24.0f + r * (1.0f / 120.0f)) +
                          r2 * (1.0f / 720.0f + r * (1.0f / 5040.0f)));  // e^r - 1
  const float scale = std::bit_cast<float>((kbits + 127u) << 23);        // 2^k
  return -(scale * em1 + (scale - 1.0f));
}

}  // namespace vorbench
