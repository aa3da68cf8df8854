// A gate of eq. (17), dx/dt = alpha(V) (1 - x) - beta(V) x, tabulated against the membrane
// voltage so that the per-cell loops need no transcendental call for it:
//   x0(V) = alpha / (alpha + beta)       steady state
//   rate(V) = alpha + beta = 1 / tau_x   relaxation rate, 1/ms
//   decay(V) = exp(-h rate(V))           relaxation factor over one fixed step h
// each linearly interpolated on a uniform voltage grid. With the default 0.02 mV spacing the
// interpolation error is below 4e-6 relative for the Table II rates (their voltage scales are
// 5 mV and more: error ~ spacing^2 / 8 / scale^2; tests/engine/fast_math_test), far below the
// integration error of the schemes. Voltages outside [v_min, v_max] are clamped to the ends.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

#include "engine/fast_math.h"
#include "engine/pc_gates.h"

namespace vorbench {

// The interpolated gate values at one voltage.
struct GateAt {
  double x0, rate_per_ms, decay;
};

// A voltage's place on a table grid: interval k, fraction u in [0, 1].
struct GridPoint {
  int k;
  double u;
};

// Raw view of a GateTable for the vectorised cell loops (no bounds checks, no aliasing).
struct GateTableView {
  const double* __restrict x0;
  const double* __restrict rate;
  const double* __restrict decay;
  double v_min_mV, per_mV, last;

  [[gnu::always_inline]] GateAt at(double v_mV) const {
    const double pos = std::min(std::max((v_mV - v_min_mV) * per_mV, 0.0), last);
    const int k = static_cast<int>(pos);
    const double u = pos - k;
    return {x0[k] + u * (x0[k + 1] - x0[k]), rate[k] + u * (rate[k + 1] - rate[k]),
            decay[k] + u * (decay[k + 1] - decay[k])};
  }
  [[gnu::always_inline]] GridPoint locate(double v_mV) const {
    const double pos = std::min(std::max((v_mV - v_min_mV) * per_mV, 0.0), last);
    const int k = static_cast<int>(pos);
    return {k, pos - k};
  }
  // x relaxed over the table's own step h at the fixed voltage v: x0 + (x - x0) decay. The
  // GridPoint form serves several tables on the same grid (GateTable::same_grid).
  [[gnu::always_inline]] double relax_fixed_step(double x, GridPoint g) const {
    const double x_inf = x0[g.k] + g.u * (x0[g.k + 1] - x0[g.k]);
    const double d = decay[g.k] + g.u * (decay[g.k + 1] - decay[g.k]);
    return x_inf + (x - x_inf) * d;
  }
  [[gnu::always_inline]] double relax_fixed_step(double x, double v_mV) const {
    return relax_fixed_step(x, locate(v_mV));
  }
  // x relaxed over any h_ms at the fixed voltage v: x0 + (x - x0) exp(-h rate).
  [[gnu::always_inline]] double relax(double x, double v_mV, double h_ms) const {
    const GateAt g = at(v_mV);
    return g.x0 + (x - g.x0) * exp_fast(-h_ms * g.rate_per_ms);
  }
};

class GateTable {
 public:
  GateTable() = default;
  // Tabulates `rates` on [v_min_mV, v_max_mV] every spacing_mV; decay is for steps of h_ms.
  GateTable(GateRates (*rates)(double v_mV), double h_ms, double v_min_mV = -130.0,
            double v_max_mV = 60.0, double spacing_mV = 0.02)
      : v_min_mV_(v_min_mV), per_mV_(1.0 / spacing_mV) {
    const int intervals = static_cast<int>((v_max_mV - v_min_mV) / spacing_mV + 0.5);
    last_ = intervals;
    x0_.resize(intervals + 2);
    rate_.resize(intervals + 2);
    decay_.resize(intervals + 2);
    for (int k = 0; k <= intervals + 1; ++k) {
      // Point intervals + 1 repeats the last so that interpolation at v_max reads in bounds.
      const GateRates r = rates(v_min_mV + std::min(k, intervals) * spacing_mV);
      rate_[k] = r.alpha + r.beta;
      x0_[k] = r.alpha / rate_[k];
      decay_[k] = exp_fast(-h_ms * rate_[k]);
    }
  }
  GateTableView view() const {
    return {x0_.data(), rate_.data(), decay_.data(), v_min_mV_, per_mV_, last_};
  }
  bool same_grid(const GateTable& other) const {
    return v_min_mV_ == other.v_min_mV_ && per_mV_ == other.per_mV_ && last_ == other.last_;
  }

 private:
  double v_min_mV_ = 0, per_mV_ = 1, last_ = 0;
  std::vector<double> x0_, rate_, decay_;
};

// Two gates tabulated on one grid (GateTable::same_grid), one 64-byte record per interval k:
// each gate's x0 and decay at k and their steps to k + 1. A vector of cells then loads one
// cache line per cell (transposed in registers) where two GateTables take eight scattered
// doubles, which the compiler gathers one lane at a time (the PC's gate relaxation was ~10% of
// the network's time that way). Same arithmetic as GateTableView::relax_fixed_step (the steps
// are the differences it forms), so the same results.
struct alignas(64) GatePairRecord {
  double x0_a, dx0_a, decay_a, ddecay_a, x0_b, dx0_b, decay_b, ddecay_b;
};

struct GatePairView {
  const GatePairRecord* __restrict rec;
  double v_min_mV, per_mV, last;
};

class GatePairTable {
 public:
  GatePairTable() = default;
  GatePairTable(const GateTable& a, const GateTable& b) {
    const GateTableView va = a.view(), vb = b.view();
    v_min_mV_ = va.v_min_mV;
    per_mV_ = va.per_mV;
    last_ = va.last;
    rec_.resize(static_cast<std::size_t>(last_) + 1);  // intervals k = 0 .. last
    for (std::size_t k = 0; k < rec_.size(); ++k) {
      rec_[k] = {va.x0[k], va.x0[k + 1] - va.x0[k], va.decay[k], va.decay[k + 1] - va.decay[k],
                 vb.x0[k], vb.x0[k + 1] - vb.x0[k], vb.decay[k], vb.decay[k + 1] - vb.decay[k]};
    }
  }
  GatePairView view() const { return {rec_.data(), v_min_mV_, per_mV_, last_}; }

 private:
  double v_min_mV_ = 0, per_mV_ = 1, last_ = 0;
  std::vector<GatePairRecord> rec_;
};

#if defined(__AVX512F__)
// Eight 64-byte records (8 doubles each, aligned; record k at base + 8 k) loaded for the lanes'
// indices k and transposed in registers: f[j] holds field j of the eight records.
[[gnu::always_inline]] inline void load_records_transposed(const double* base, __m256i k,
                                                           __m512d f[8]) {
  alignas(32) int kk[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(kk), k);
  __m512d r[8];
  for (int j = 0; j < 8; ++j) r[j] = _mm512_load_pd(base + 8 * static_cast<std::ptrdiff_t>(kk[j]));
  const __m512i lo = _mm512_setr_epi64(0, 1, 8, 9, 4, 5, 12, 13),
                hi = _mm512_setr_epi64(2, 3, 10, 11, 6, 7, 14, 15);
  const __m512d t0 = _mm512_unpacklo_pd(r[0], r[1]), t1 = _mm512_unpackhi_pd(r[0], r[1]),
                t2 = _mm512_unpacklo_pd(r[2], r[3]), t3 = _mm512_unpackhi_pd(r[2], r[3]),
                t4 = _mm512_unpacklo_pd(r[4], r[5]), t5 = _mm512_unpackhi_pd(r[4], r[5]),
                t6 = _mm512_unpacklo_pd(r[6], r[7]), t7 = _mm512_unpackhi_pd(r[6], r[7]);
  // Records 0-3 and 4-7 of fields (0, 4), (2, 6), (1, 5), (3, 7).
  const __m512d u0 = _mm512_permutex2var_pd(t0, lo, t2), u1 = _mm512_permutex2var_pd(t0, hi, t2),
                u2 = _mm512_permutex2var_pd(t1, lo, t3), u3 = _mm512_permutex2var_pd(t1, hi, t3),
                w0 = _mm512_permutex2var_pd(t4, lo, t6), w1 = _mm512_permutex2var_pd(t4, hi, t6),
                w2 = _mm512_permutex2var_pd(t5, lo, t7), w3 = _mm512_permutex2var_pd(t5, hi, t7);
  f[0] = _mm512_shuffle_f64x2(u0, w0, 0x44);
  f[4] = _mm512_shuffle_f64x2(u0, w0, 0xee);
  f[2] = _mm512_shuffle_f64x2(u1, w1, 0x44);
  f[6] = _mm512_shuffle_f64x2(u1, w1, 0xee);
  f[1] = _mm512_shuffle_f64x2(u2, w2, 0x44);
  f[5] = _mm512_shuffle_f64x2(u2, w2, 0xee);
  f[3] = _mm512_shuffle_f64x2(u3, w3, 0x44);
  f[7] = _mm512_shuffle_f64x2(u3, w3, 0xee);
}
#endif

// Both gates of cells [0, n) relaxed over the tables' step at the voltages scale * x[i]:
// a_out[i] = x0_a + (a_in[i] - x0_a) decay_a, the same for b. In place is allowed.
inline void relax_gate_pair(const GatePairView g, int n, double scale, const double* x,
                            const double* a_in, const double* b_in, double* a_out, double* b_out) {
  int i = 0;
#if defined(__AVX512F__)
  const __m512d vscale = _mm512_set1_pd(scale), vmin = _mm512_set1_pd(g.v_min_mV),
                per = _mm512_set1_pd(g.per_mV), last = _mm512_set1_pd(g.last),
                zero = _mm512_setzero_pd();
  for (; i + 8 <= n; i += 8) {
    const __m512d pos = _mm512_min_pd(
        _mm512_max_pd(_mm512_mul_pd(_mm512_fmsub_pd(_mm512_loadu_pd(x + i), vscale, vmin), per),
                      zero),
        last);
    const __m256i k = _mm512_cvttpd_epi32(pos);
    const __m512d u =
        _mm512_sub_pd(pos, _mm512_roundscale_pd(pos, _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC));
    __m512d f[8];
    load_records_transposed(reinterpret_cast<const double*>(g.rec), k, f);
    const __m512d x0_a = f[0], dx0_a = f[1], d_a = f[2], dd_a = f[3], x0_b = f[4], dx0_b = f[5],
                  d_b = f[6], dd_b = f[7];
    const __m512d inf_a = _mm512_fmadd_pd(u, dx0_a, x0_a), dec_a = _mm512_fmadd_pd(u, dd_a, d_a),
                  inf_b = _mm512_fmadd_pd(u, dx0_b, x0_b), dec_b = _mm512_fmadd_pd(u, dd_b, d_b);
    const __m512d a = _mm512_loadu_pd(a_in + i), b = _mm512_loadu_pd(b_in + i);
    _mm512_storeu_pd(a_out + i, _mm512_fmadd_pd(_mm512_sub_pd(a, inf_a), dec_a, inf_a));
    _mm512_storeu_pd(b_out + i, _mm512_fmadd_pd(_mm512_sub_pd(b, inf_b), dec_b, inf_b));
  }
#endif
  for (; i < n; ++i) {
    const double pos =
        std::min(std::max(std::fma(x[i], scale, -g.v_min_mV) * g.per_mV, 0.0), g.last);
    const int k = static_cast<int>(pos);
    const double u = pos - k;
    const GatePairRecord& r = g.rec[k];
    const double inf_a = std::fma(u, r.dx0_a, r.x0_a), dec_a = std::fma(u, r.ddecay_a, r.decay_a);
    const double inf_b = std::fma(u, r.dx0_b, r.x0_b), dec_b = std::fma(u, r.ddecay_b, r.decay_b);
    a_out[i] = std::fma(a_in[i] - inf_a, dec_a, inf_a);
    b_out[i] = std::fma(b_in[i] - inf_b, dec_b, inf_b);
  }
}

// Any smooth function of the membrane voltage tabulated the same way (linear interpolation on
// a uniform grid, clamped to the table's ends), for example the NMDA block of eq. (9).
struct alignas(16) ValueStep {
  double value, step;  // at grid point k, and to k + 1
};

struct VoltageTableView {
  const double* __restrict value;
  double v_min_mV, per_mV, last;
  const ValueStep* __restrict pairs;  // the same values paired with their steps
  [[gnu::always_inline]] double at(double v_mV) const {
    const double pos = std::min(std::max((v_mV - v_min_mV) * per_mV, 0.0), last);
    const int k = static_cast<int>(pos);
    return value[k] + (pos - k) * (value[k + 1] - value[k]);
  }
};

class VoltageTable {
 public:
  VoltageTable() = default;
  template <class F>
  VoltageTable(F&& f, double v_min_mV = -130.0, double v_max_mV = 60.0, double spacing_mV = 0.02)
      : v_min_mV_(v_min_mV), per_mV_(1.0 / spacing_mV) {
    const int intervals = static_cast<int>((v_max_mV - v_min_mV) / spacing_mV + 0.5);
    last_ = intervals;
    value_.resize(intervals + 2);
    for (int k = 0; k <= intervals + 1; ++k)
      value_[k] = f(v_min_mV + std::min(k, intervals) * spacing_mV);
    pairs_.resize(intervals + 1);
    for (int k = 0; k <= intervals; ++k) pairs_[k] = {value_[k], value_[k + 1] - value_[k]};
  }
  VoltageTableView view() const {
    return {value_.data(), v_min_mV_, per_mV_, last_, pairs_.data()};
  }

 private:
  double v_min_mV_ = 0, per_mV_ = 1, last_ = 0;
  std::vector<double> value_;
  std::vector<ValueStep> pairs_;
};

// out[i] = t.at(v[i] + 0.5 dv[i]) for cells [0, n): with AVX-512 eight cells per vector, one
// 16-byte load (value and step) per cell instead of two scattered doubles gathered one lane at
// a time; the same arithmetic, so the same results.
inline void voltage_table_at_midpoint(const VoltageTableView t, int n, const double* __restrict v,
                                      const double* __restrict dv, double* __restrict out) {
  int i = 0;
#if defined(__AVX512F__)
  const __m512d half = _mm512_set1_pd(0.5), vmin = _mm512_set1_pd(t.v_min_mV),
                per = _mm512_set1_pd(t.per_mV), last = _mm512_set1_pd(t.last),
                zero = _mm512_setzero_pd();
  const __m512i even = _mm512_setr_epi64(0, 2, 4, 6, 8, 10, 12, 14),
                odd = _mm512_setr_epi64(1, 3, 5, 7, 9, 11, 13, 15);
  for (; i + 8 <= n; i += 8) {
    const __m512d x = _mm512_fmadd_pd(_mm512_loadu_pd(dv + i), half, _mm512_loadu_pd(v + i));
    const __m512d pos =
        _mm512_min_pd(_mm512_max_pd(_mm512_mul_pd(_mm512_sub_pd(x, vmin), per), zero), last);
    const __m256i k = _mm512_cvttpd_epi32(pos);
    const __m512d u =
        _mm512_sub_pd(pos, _mm512_roundscale_pd(pos, _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC));
    alignas(32) int kk[8];
    _mm256_store_si256(reinterpret_cast<__m256i*>(kk), k);
    const double* base = reinterpret_cast<const double*>(t.pairs);
    auto pair = [&](int j) { return _mm_load_pd(base + 2 * static_cast<std::ptrdiff_t>(kk[j])); };
    __m512d lo = _mm512_castpd128_pd512(pair(0)), hi = _mm512_castpd128_pd512(pair(4));
    lo = _mm512_insertf64x2(lo, pair(1), 1);
    hi = _mm512_insertf64x2(hi, pair(5), 1);
    lo = _mm512_insertf64x2(lo, pair(2), 2);
    hi = _mm512_insertf64x2(hi, pair(6), 2);
    lo = _mm512_insertf64x2(lo, pair(3), 3);
    hi = _mm512_insertf64x2(hi, pair(7), 3);
    const __m512d value = _mm512_permutex2var_pd(lo, even, hi),
                  step = _mm512_permutex2var_pd(lo, odd, hi);
    _mm512_storeu_pd(out + i, _mm512_fmadd_pd(u, step, value));
  }
#endif
  for (; i < n; ++i) out[i] = t.at(v[i] + 0.5 * dv[i]);
}

}  // namespace vorbench
