// The floating-point environment of the network's arithmetic.
//
// Quantities that decay exponentially between spikes (synaptic conductances, the MF-VN traces,
// gate deviations) pass through the subnormal range, below 2.2e-308, when their source stays
// silent for seconds: an MF fibre tuned away from the stimulus, a VN without input. On x86 an
// operation on a subnormal takes ~100 cycles instead of ~4, and such a fibre's trace costs the
// MF-VN rule several times its useful work. Flushing subnormals to zero (MXCSR's FTZ and DAZ
// bits) removes that cost. It changes no result that is read: a subnormal added to a weight,
// voltage or conductance of normal size rounds to that value either way (a run of h30 gives
// the same bytes in every file with and without it; docs/benchmarks.md).
#pragma once

#if defined(__SSE__) || defined(__x86_64__)
#include <xmmintrin.h>
#endif

namespace vorbench {

// Flushes subnormal inputs and results to zero on this thread for its lifetime, then restores
// the thread's previous setting (the caller's environment, e.g. a Python interpreter's, is left
// as it was). A no-op where the CPU has no such mode.
class FlushSubnormals {
 public:
#if defined(__SSE__) || defined(__x86_64__)
  static constexpr unsigned kFtzDaz = 0x8040;  // MXCSR bit 15 (FTZ) and bit 6 (DAZ)
  static constexpr unsigned kFlags = 0x3f;     // the sticky exception flags, bits 0-5
  FlushSubnormals() : saved_(_mm_getcsr() & ~kFlags) { _mm_setcsr(_mm_getcsr() | kFtzDaz); }
  // The control bits as they were; the flags raised meanwhile stay raised.
  ~FlushSubnormals() { _mm_setcsr((_mm_getcsr() & kFlags) | saved_); }
#else
  FlushSubnormals() = default;
#endif
  FlushSubnormals(const FlushSubnormals&) = delete;
  FlushSubnormals& operator=(const FlushSubnormals&) = delete;

 private:
#if defined(__SSE__) || defined(__x86_64__)
  unsigned saved_;
#endif
};

}  // namespace vorbench
