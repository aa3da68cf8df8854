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
#include <vector>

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

// Any smooth function of the membrane voltage tabulated the same way (linear interpolation on
// a uniform grid, clamped to the table's ends), for example the NMDA block of eq. (9).
struct VoltageTableView {
  const double* __restrict value;
  double v_min_mV, per_mV, last;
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
  }
  VoltageTableView view() const { return {value_.data(), v_min_mV_, per_mV_, last_}; }

 private:
  double v_min_mV_ = 0, per_mV_ = 1, last_ = 0;
  std::vector<double> value_;
};

}  // namespace vorbench
