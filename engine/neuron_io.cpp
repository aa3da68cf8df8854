#include "engine/neuron_io.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <span>
#include <stdexcept>

#include "common/param_registry.h"
#include "engine/compact.h"
#include "engine/fast_math.h"

namespace vorbench {

void IoParams::validate(const std::string& p) const {
  check_registered_ranges(*this, p);
  triangle_spike(*this).validate(p);
}

void IoParams::register_params(ParamRegistry& r, const std::string& p) {
  const char* kRef = "authors' simulator (EDLUT), docs/model.md";
  r.add(p + "c_pF", &c_pF,
        {1e-3, 1e4, "pF", kRef, "IO membrane capacitance (1 uF/cm2 x 1e-5 cm2)"});
  r.add(p + "g_leak_nS", &g_leak_nS,
        {1e-4, 1e3, "nS", kRef, "IO leak conductance (0.015 mS/cm2 x 1e-5 cm2)"});
  r.add(p + "e_leak_mV", &e_leak_mV,
        {-120, 0, "mV", "paper eq. (10)", "IO resting potential E_L, where the spike ends"});
  r.add(p + "v_threshold_mV", &v_threshold_mV, {-100, 0, "mV", kRef, "IO spike threshold"});
  register_triangle_spike(r, p, "IO", &v_spike_peak_mV, &spike_duration_ms, &spike_rise_fraction);
  r.add(p + "e_ampa_mV", &e_ampa_mV,
        {-50, 50, "mV", "paper eq. (10)", "IO AMPA reversal potential"});
  r.add(p + "e_gaba_mV", &e_gaba_mV,
        {-120, -40, "mV", "paper eq. (10)", "IO GABA reversal potential"});
  r.add(p + "tau_ampa_ms", &tau_ampa_ms, {0.01, 1e12, "ms", kRef, "IO AMPA decay"});
  r.add(p + "tau_gaba_ms", &tau_gaba_ms, {0.01, 1e12, "ms", kRef, "IO GABA decay"});
}

double gap_junction_current_pA(double w_nS, double v_mV, double v_other_mV) {
  const double d = v_other_mV - v_mV;
  return w_nS * d * (0.6 * std::exp(-d * d / 2500.0) + 0.4);
}

IoLayer::IoLayer(const IoParams& p, int n, double dt, std::vector<GapJunction> gj)
    : params(p),
      dt_ms(dt),
      junctions(std::move(gj)),
      v_mV(n, p.e_leak_mV),
      g_ampa_nS(n, 0.0),
      g_gaba_nS(n, 0.0),
      spike_start_ms(n, -1e300),
      ampa_(dt, p.tau_ampa_ms),
      gaba_(dt, p.tau_gaba_ms),
      triangle_(triangle_spike(p)),
      g_gap_nS_(n, 0.0),
      gap_drive_(n, 0.0),
      v_avg_(n),
      dv_last_(n, 0.0),
      prev_spike_start_ms_(n) {
  params.validate();
  require_positive("dt_ms", dt);
  set_substeps(substeps_for(dt, kMaxSubstepMs));
  ampa_fine_ = SynapseStep(dt / kFineSubsteps, p.tau_ampa_ms);
  gaba_fine_ = SynapseStep(dt / kFineSubsteps, p.tau_gaba_ms);
  for (const auto& j : junctions) {
    if (j.a < 0 || j.b < 0 || j.a >= n || j.b >= n || j.a == j.b)
      throw std::invalid_argument("gap junction between cells " + std::to_string(j.a) + " and " +
                                  std::to_string(j.b) + " is outside the IO population of " +
                                  std::to_string(n));
    require_param(std::isfinite(j.w_nS) && j.w_nS >= 0, "io.gap_junction_w_nS", j.w_nS,
                  "must be a finite number >= 0");
  }
  // Neighbour lists (both directions of every junction) for the near-threshold path.
  neighbour_begin_.assign(n + 1, 0);
  for (const auto& j : junctions) {
    ++neighbour_begin_[j.a + 1];
    ++neighbour_begin_[j.b + 1];
  }
  for (int i = 0; i < n; ++i) neighbour_begin_[i + 1] += neighbour_begin_[i];
  neighbours_.resize(neighbour_begin_[n]);
  neighbour_w_nS_.resize(neighbour_begin_[n]);
  std::vector<int> fill(neighbour_begin_.begin(), neighbour_begin_.end() - 1);
  for (const auto& j : junctions) {
    neighbours_[fill[j.a]] = j.b;
    neighbour_w_nS_[fill[j.a]++] = j.w_nS;
    neighbours_[fill[j.b]] = j.a;
    neighbour_w_nS_[fill[j.b]++] = j.w_nS;
  }
  const int count = static_cast<int>(junctions.size());
  for (const auto& j : junctions) {
    junction_a_.push_back(j.a);
    junction_b_.push_back(j.b);
    junction_w_nS_.push_back(j.w_nS);
  }
  junction_a_.push_back(0);  // the padding junction: weight 0
  junction_b_.push_back(0);
  junction_w_nS_.push_back(0.0);
  junction_g_nS_.assign(count + 1, 0.0);
  std::vector<std::vector<std::pair<int, int>>> of_cell(n);  // (junction, neighbour) per cell
  for (int q = 0; q < count; ++q) {
    of_cell[junctions[q].a].push_back({q, junctions[q].b});
    of_cell[junctions[q].b].push_back({q, junctions[q].a});
  }
  for (const auto& list : of_cell)
    max_degree_ = std::max(max_degree_, static_cast<int>(list.size()));
  padded_junction_.assign(static_cast<std::size_t>(max_degree_) * n, count);
  padded_neighbour_.resize(padded_junction_.size());
  for (int i = 0; i < n; ++i) {
    for (int q = 0; q < max_degree_; ++q) {
      const bool real = q < static_cast<int>(of_cell[i].size());
      if (real) padded_junction_[q * n + i] = of_cell[i][q].first;
      padded_neighbour_[q * n + i] = real ? of_cell[i][q].second : i;
    }
  }
  // Stencil form when the junctions join cells a fixed index distance apart (Table I's 5x5
  // squares: distances 1 and 5): per distance o, the weight of the junction (i, i + o) or 0.
  std::vector<int> distances;
  for (const auto& j : junctions) distances.push_back(std::abs(j.b - j.a));
  std::sort(distances.begin(), distances.end());
  distances.erase(std::unique(distances.begin(), distances.end()), distances.end());
  static_assert(kMaxStencilDistances == 4, "stencil_coupling handles 1 to 4 distances");
  if (!junctions.empty() && static_cast<int>(distances.size()) <= kMaxStencilDistances) {
    stencil_distance_ = distances;
    stencil_w_nS_.assign(distances.size() * n, 0.0);
    for (const auto& j : junctions) {
      const int o = std::abs(j.b - j.a), low = std::min(j.a, j.b);
      const auto d = std::lower_bound(distances.begin(), distances.end(), o) - distances.begin();
      stencil_w_nS_[d * n + low] += j.w_nS;  // eq. (11) is linear in w: repeats add up
    }
    stencil_g_nS_.resize(distances.size() * n);
  }
  in_spike_.resize(n + kCompactSlack);
  slow_.resize(n + kCompactSlack);
  slow_flag_.resize(n);
}

namespace {
struct IoUpdate {
  double v, v_inf, rate_per_ms;
};
// Exponential-Euler sub-step with the chemical conductances at their sub-step averages and the
// junctions as a conductance g_gap towards the weighted neighbour voltage gap_drive / g_gap.
inline IoUpdate io_update(const IoParams& p, double v, double ga, double gg, double g_gap,
                          double gap_drive, double h_ms) {
  const double g_total = p.g_leak_nS + ga + gg + g_gap;
  const double drive = p.g_leak_nS * p.e_leak_mV + ga * p.e_ampa_mV + gg * p.e_gaba_mV + gap_drive;
  const double v_inf = drive / g_total;
  const double rate = g_total * (1.0 / p.c_pF);  // the inverse is loop-invariant: no division
  return {v_inf + (v - v_inf) * exp_fast(-h_ms * rate), v_inf, rate};
}

// Whether cell i takes the slow path in this step: inside or leaving a triangular spike (it
// ends after t_ms), or its voltage may cross threshold in this step (it ends above threshold,
// or ends within the margin of it on the way down).
[[gnu::always_inline]] inline int io_slow_flag(double spike_start, double t_ms,
                                               double spike_duration_ms, double v_th, double margin,
                                               double v_start, double v_last, double v_end) {
  const bool in_spike = spike_start + spike_duration_ms > t_ms;
  const double v_hi = v_start > v_end ? v_start : v_end;
  const bool may_cross = v_end >= v_th || (v_hi >= v_th - margin && v_end < v_last);
  return in_spike | may_cross;
}

// What the single sub-step of a step (the default) does besides the sub-step: the result into
// the layer's voltage too, and each cell's slow-path flag (io_slow_flag), in the same pass.
struct IoSingleSubstep {
  double* v_mV;
  int* slow_flag;
  const double* spike_start_ms;
  double t_ms, spike_duration_ms, v_th, margin;
};

// One fast-path sub-step of every cell (vectorised: raw restrict pointers, parameters by
// value). The change is computed in single precision (16 cells per AVX-512 vector) and added to
// the double voltage, so that rounding stays relative to the change (~1e-7 of it); cells near
// threshold are integrated again in double (IoLayer::fine_step).
template <bool kSingle>
void io_free_substep(const IoParams p, int n, double hs, double fa, double fg,
                     const double* __restrict v_from, double* __restrict v_to,
                     const double* __restrict ga, const double* __restrict gg,
                     const double* __restrict g_gap, const double* __restrict gap_drive,
                     IoSingleSubstep single = {}) {
  const float g_leak = static_cast<float>(p.g_leak_nS),
              leak_drive = static_cast<float>(p.g_leak_nS * p.e_leak_mV),
              e_ampa = static_cast<float>(p.e_ampa_mV), e_gaba = static_cast<float>(p.e_gaba_mV),
              h_per_c = static_cast<float>(hs / p.c_pF), fa_f = static_cast<float>(fa),
              fg_f = static_cast<float>(fg);
  double* __restrict v_copy = single.v_mV;
  int* __restrict flag = single.slow_flag;
  const double* __restrict spike_start = single.spike_start_ms;
  for (int i = 0; i < n; ++i) {
    const double v = v_from[i];
    const float a = static_cast<float>(ga[i]) * fa_f, g = static_cast<float>(gg[i]) * fg_f;
    const float gj = static_cast<float>(g_gap[i]);
    const float g_total = g_leak + a + g + gj;
    const float v_inf =
        (leak_drive + a * e_ampa + g * e_gaba + static_cast<float>(gap_drive[i])) / g_total;
    const double v_end =
        v + (v_inf - static_cast<float>(v)) * one_minus_exp_neg_f(h_per_c * g_total);
    v_to[i] = v_end;
    if constexpr (kSingle) {
      v_copy[i] = v_end;
      flag[i] = io_slow_flag(spike_start[i], single.t_ms, single.spike_duration_ms, single.v_th,
                             single.margin, v, v, v_end);
    }
  }
}

// Eq. (11) as a conductance: the current into a cell at v from a neighbour at v_other is
// g (v_other - v) with g = w (0.6 exp(-(v_other - v)^2 / 50^2) + 0.4).
inline double junction_conductance_nS(double w_nS, double v, double v_other) {
  const double d = v_other - v;
  return w_nS * (0.6 * exp_fast(-d * d * (1.0 / 2500.0)) + 0.4);  // 50^2 mV^2; no division
}
void junction_conductances(int count, const int* __restrict a, const int* __restrict b,
                           const double* __restrict w_nS, const double* __restrict v,
                           double* __restrict g_nS) {
  for (int q = 0; q < count; ++q) g_nS[q] = junction_conductance_nS(w_nS[q], v[a[q]], v[b[q]]);
}
// One padded slot of every cell: g_gap += g, gap_drive += g V_neighbour.
void add_junction_slot(int n, const int* __restrict junction, const int* __restrict neighbour,
                       const double* __restrict g_nS, const double* __restrict v,
                       double* __restrict g_gap, double* __restrict gap_drive) {
  for (int i = 0; i < n; ++i) {
    const double g = g_nS[junction[i]];
    g_gap[i] += g;
    gap_drive[i] += g * v[neighbour[i]];
  }
}
// Mean of each cell's voltage over sub-step s from the parabola through its predicted sub-step
// boundary values pts[q * n + i] (trapezoid when there is a single sub-step).
void parabola_averages(int n, int k, int s, const double* __restrict pts, double* __restrict avg) {
  if (k == 1) {
    for (int i = 0; i < n; ++i) avg[i] = 0.5 * (pts[i] + pts[n + i]);
  } else if (s == 0) {
    for (int i = 0; i < n; ++i) avg[i] = (5 * pts[i] + 8 * pts[n + i] - pts[2 * n + i]) / 12.0;
  } else {
    const double* a = pts + (s - 1) * n;
    const double* b = pts + s * n;
    const double* c = pts + (s + 1) * n;
    for (int i = 0; i < n; ++i) avg[i] = (-a[i] + 8 * b[i] + 5 * c[i]) / 12.0;
  }
}
// The conductances of all junctions (i, i + o) of one index distance o, with weight w_nS[i] (0
// where there is none).
void junction_distance_conductances(int n, int o, const double* __restrict w_nS,
                                    const double* __restrict v, double* __restrict g_nS) {
  for (int i = 0; i < n - o; ++i) g_nS[i] = junction_conductance_nS(w_nS[i], v[i], v[i + o]);
}
// The stencil's distances and their junction conductances: those of junction (i, i + o[d]) at
// g_nS[d * n + i].
struct Stencil {
  int n, count;
  const int* o;
  const double* g_nS;
};
// g_gap and gap_drive of cell i from every distance's junctions (i, i + o) and (i - o, i), the
// distances in order: each term in the order of the pass per distance that this one replaces
// (bitwise the same sums). The vectorised interior (every distance with both junctions) is
// stencil_interior.
[[gnu::always_inline]] inline void stencil_cell(const Stencil& st, int i, const double* v,
                                                double* g_gap, double* gap_drive) {
  double sg = 0.0, sd = 0.0;
  for (int d = 0; d < st.count; ++d) {
    const int o = st.o[d];
    const double* g = st.g_nS + static_cast<std::size_t>(d) * st.n;
    const bool up = i < st.n - o, down = i >= o;
    if (up && down) {
      sg += g[i] + g[i - o];
      sd += g[i] * v[i + o] + g[i - o] * v[i - o];
    } else if (up) {
      sg += g[i];
      sd += g[i] * v[i + o];
    } else if (down) {
      sg += g[i - o];
      sd += g[i - o] * v[i - o];
    }
  }
  g_gap[i] = sg;
  gap_drive[i] = sd;
}
template <int D>
void stencil_interior(int from, int to, int n, std::array<int, D> o, const double* __restrict g,
                      const double* __restrict v, double* __restrict g_gap,
                      double* __restrict gap_drive) {
  for (int i = from; i < to; ++i) {
    double sg = 0.0, sd = 0.0;
    for (int d = 0; d < D; ++d) {
      const double* gd = g + static_cast<std::size_t>(d) * n;
      sg += gd[i] + gd[i - o[d]];
      sd += gd[i] * v[i + o[d]] + gd[i - o[d]] * v[i - o[d]];
    }
    g_gap[i] = sg;
    gap_drive[i] = sd;
  }
}
template <int D>
void stencil_interior(const Stencil& st, int from, int to, const double* v, double* g_gap,
                      double* gap_drive) {
  std::array<int, D> o;
  std::copy(st.o, st.o + D, o.begin());
  stencil_interior<D>(from, to, st.n, o, st.g_nS, v, g_gap, gap_drive);
}
// Every cell's g_gap and gap_drive (written, not added to) in one pass: the cells within the
// largest distance of either end one by one, the rest vectorised.
void stencil_coupling(const Stencil& st, const double* v, double* g_gap, double* gap_drive) {
  const int reach = st.o[st.count - 1];  // distances ascending
  const int from = std::min(reach, st.n), to = std::max(from, st.n - reach);
  for (int i = 0; i < from; ++i) stencil_cell(st, i, v, g_gap, gap_drive);
  switch (st.count) {
    case 1:
      stencil_interior<1>(st, from, to, v, g_gap, gap_drive);
      break;
    case 2:
      stencil_interior<2>(st, from, to, v, g_gap, gap_drive);
      break;
    case 3:
      stencil_interior<3>(st, from, to, v, g_gap, gap_drive);
      break;
    default:
      stencil_interior<4>(st, from, to, v, g_gap, gap_drive);
      break;
  }
  for (int i = to; i < st.n; ++i) stencil_cell(st, i, v, g_gap, gap_drive);
}

// The step's first pass: each cell's start voltage, its predicted mean voltage over the step
// (V + dV_last / 2, the junctions' voltage with one sub-step) and whether it is inside or
// leaving a triangular spike in this step.
void io_step_start(int n, double t_ms, double spike_duration_ms, const double* __restrict v,
                   const double* __restrict dv_last, const double* __restrict spike_start,
                   double* __restrict v_start, double* __restrict v_avg, int* __restrict flag) {
  for (int i = 0; i < n; ++i) {
    v_start[i] = v[i];
    v_avg[i] = v[i] + 0.5 * dv_last[i];
    flag[i] = spike_start[i] + spike_duration_ms > t_ms;
  }
}
// The step's last pass: the next step's predictor dV_last and the chemical conductances' decay.
void io_step_end(int n, const double* __restrict v, const double* __restrict v_start,
                 double* __restrict dv_last, double* __restrict ga, double* __restrict gg,
                 double decay_ampa, double decay_gaba) {
  for (int i = 0; i < n; ++i) {
    dv_last[i] = v[i] - v_start[i];
    ga[i] *= decay_ampa;
    gg[i] *= decay_gaba;
  }
}

// Cells for the slow path (io_slow_flag) when there are several sub-steps: branch-free
// compaction.
int io_slow_cells(int n, double t_ms, double spike_duration_ms, double v_th, double margin,
                  const double* __restrict spike_start, const double* __restrict v_start,
                  const double* __restrict v_last, const double* __restrict v_end,
                  int* __restrict flag, int* __restrict slow) {
  for (int i = 0; i < n; ++i)  // vectorised
    flag[i] = io_slow_flag(spike_start[i], t_ms, spike_duration_ms, v_th, margin, v_start[i],
                           v_last[i], v_end[i]);
  return compact_flagged(n, flag, 1, slow);
}
}  // namespace

void IoLayer::set_substeps(int count) {
  substeps_ = std::max(1, count);
  set_substep_synapse(dt_ms, substeps_, params.tau_ampa_ms, &ampa_sub_, &sub_decay_ampa_);
  set_substep_synapse(dt_ms, substeps_, params.tau_gaba_ms, &gaba_sub_, &sub_decay_gaba_);
  v_points_.resize(static_cast<std::size_t>(size()) * (substeps_ + 1));
  v_corr_.resize(v_points_.size());
}

void IoLayer::accumulate_coupling(const double* v) {
  const int n = size(), count = static_cast<int>(junctions.size());
  if (gap_junctions_enabled && !stencil_distance_.empty()) {
    // Per distance o: the conductance of junction (i, i + o) once; then one pass in which every
    // cell takes its junctions of all distances, all with contiguous loads (no gather).
    const int distances = static_cast<int>(stencil_distance_.size());
    for (int d = 0; d < distances; ++d)
      junction_distance_conductances(n, stencil_distance_[d], stencil_w_nS_.data() + d * n, v,
                                     stencil_g_nS_.data() + d * n);
    stencil_coupling({n, distances, stencil_distance_.data(), stencil_g_nS_.data()}, v,
                     g_gap_nS_.data(), gap_drive_.data());
    return;
  }
  std::fill(g_gap_nS_.begin(), g_gap_nS_.end(), 0.0);
  std::fill(gap_drive_.begin(), gap_drive_.end(), 0.0);
  if (!gap_junctions_enabled) return;
  // Conductances once per junction (eq. 11 is symmetric in the two cells), then each cell
  // gathers from its junctions: no scatter.
  junction_conductances(count, junction_a_.data(), junction_b_.data(), junction_w_nS_.data(), v,
                        junction_g_nS_.data());
  for (int q = 0; q < max_degree_; ++q)
    add_junction_slot(n, padded_junction_.data() + q * n, padded_neighbour_.data() + q * n,
                      junction_g_nS_.data(), v, g_gap_nS_.data(), gap_drive_.data());
}

void IoLayer::free_substep_all(int s, double t_ms, const double* v_from, double* v_to) {
  const int n = size();
  const IoParams& p = params;
  const double hs = dt_ms / substeps_;
  const double fa = ampa_sub_.average * sub_decay_ampa_[s],
               fg = gaba_sub_.average * sub_decay_gaba_[s];
  if (substeps_ == 1) {
    io_free_substep<true>(p, n, hs, fa, fg, v_from, v_to, g_ampa_nS.data(), g_gaba_nS.data(),
                          g_gap_nS_.data(), gap_drive_.data(),
                          {v_mV.data(), slow_flag_.data(), spike_start_ms.data(), t_ms,
                           p.spike_duration_ms, p.v_threshold_mV, kCrossingMarginMv});
    return;
  }
  io_free_substep<false>(p, n, hs, fa, fg, v_from, v_to, g_ampa_nS.data(), g_gaba_nS.data(),
                         g_gap_nS_.data(), gap_drive_.data());
}

void IoLayer::step(double t_ms, std::vector<int>* spiking, std::vector<double>* spike_times_ms) {
  const int n = size(), k = substeps_;
  const IoParams& p = params;
  const double h = dt_ms, hs = h / k;
  const double t_end = t_ms + h;
  double* pts = v_points_.data();  // V of every cell at the k + 1 sub-step boundaries
  // Eq. (11) couples the cells both ways, so each cell needs its neighbours' voltages during the
  // step. With one sub-step (the default at dt 0.25 ms) the junctions take each cell's mean
  // voltage over the step predicted from the last step's change, V + dV_last / 2 (exact inside a
  // triangular spike): one pass. Against the predictor-corrector below it halves the IO's
  // fast-path cost, keeps the RK4 checks (kMaxSubstepMs) and moves the network's IO rate towards
  // its fine-step value (bench, 10 s: 4.25 Hz at 0.25 ms, 4.31 / 4.34 Hz at 0.125 / 0.0625 ms,
  // 4.10 Hz with the predictor-corrector).
  // With several sub-steps: a predictor with the junctions at the start-of-step voltages, then
  // a corrector sub-step by sub-step at the mean voltages of the parabola through the
  // predicted points.
  io_step_start(n, t_ms, p.spike_duration_ms, v_mV.data(), dv_last_.data(), spike_start_ms.data(),
                v_corr_.data(), v_avg_.data(), slow_flag_.data());
  const std::span<const int> in_spike(in_spike_.data(),
                                      compact_flagged(n, slow_flag_.data(), 1, in_spike_.data()));
  step_spikes_.clear();
  prev_spike_start_saved_ = false;
  // Slow path: cells inside or leaving a triangular spike, and cells that come near threshold
  // (re-integrated with kFineSubsteps sub-steps, neighbours' voltages followed through the
  // step, a crossing solved for exactly inside its sub-step). With one sub-step the fast path
  // flags them and leaves its result in v_mV as it goes (slow cells overwrite it).
  int slow_count = 0;
  if (k == 1) {
    for (int i : in_spike) v_avg_[i] = substep_average_mV(i, 0, t_ms);
    accumulate_coupling(v_avg_.data());
    free_substep_all(0, t_ms, v_corr_.data(), v_corr_.data() + n);
    slow_count = compact_flagged(n, slow_flag_.data(), 1, slow_.data());
  } else {
    std::copy(v_mV.begin(), v_mV.end(), pts);
    accumulate_coupling(pts);
    for (int s = 0; s < k; ++s) free_substep_all(s, t_ms, pts + s * n, pts + (s + 1) * n);
    for (int i : in_spike) {
      for (int s = 1; s <= k; ++s) {
        const double since = t_ms + s * hs - spike_start_ms[i];
        pts[s * n + i] = since <= p.spike_duration_ms ? triangle_.voltage_mV(since) : p.e_leak_mV;
      }
    }
    for (int s = 0; s < k; ++s) {
      parabola_averages(n, k, s, pts, v_avg_.data());
      for (int i : in_spike) v_avg_[i] = substep_average_mV(i, s, t_ms);
      accumulate_coupling(v_avg_.data());
      free_substep_all(s, t_ms, v_corr_.data() + s * n, v_corr_.data() + (s + 1) * n);
    }
    const double* v_end = v_corr_.data() + k * n;
    std::copy(v_end, v_end + n, v_mV.begin());
    slow_count = io_slow_cells(n, t_ms, p.spike_duration_ms, p.v_threshold_mV, kCrossingMarginMv,
                               spike_start_ms.data(), v_corr_.data(), v_corr_.data() + (k - 1) * n,
                               v_end, slow_flag_.data(), slow_.data());
  }
  for (int q = 0; q < slow_count; ++q) {
    const int i = slow_[q];
    if (spike_start_ms[i] + p.spike_duration_ms >= t_end) {  // inside the triangle all step
      v_mV[i] = triangle_.voltage_mV(t_end - spike_start_ms[i]);
      continue;
    }
    fine_step(i, t_ms);
  }
  // A spike that starts inside the step pulls its neighbours through the junctions at once
  // (the triangle rises ~120 mV/ms): neighbours that did not see it (they were stepped before
  // it, or spiked later than it) are stepped again with the triangle in place. Two rounds
  // cover a spike that triggers a neighbour that triggers the next.
  if (gap_junctions_enabled) {
    for (int round = 0; round < 2 && !step_spikes_.empty(); ++round) {
      redo_.clear();
      for (const auto& [cell, t_spike] : step_spikes_) {
        for (int q = neighbour_begin_[cell]; q < neighbour_begin_[cell + 1]; ++q) {
          const int j = neighbours_[q];
          if (spike_start_ms[j] >= t_ms && spike_start_ms[j] <= t_spike) continue;
          if (prev_spike_start_ms_[j] + p.spike_duration_ms >= t_end) continue;
          redo_.push_back(j);
        }
      }
      if (redo_.empty()) break;
      std::sort(redo_.begin(), redo_.end());
      redo_.erase(std::unique(redo_.begin(), redo_.end()), redo_.end());
      for (int j : redo_) {
        std::erase_if(step_spikes_, [j](const auto& sp) { return sp.first == j; });
        spike_start_ms[j] = prev_spike_start_ms_[j];
        fine_step(j, t_ms);
      }
    }
  }
  for (const auto& [cell, t_spike] : step_spikes_) {
    spiking->push_back(cell);
    spike_times_ms->push_back(t_spike);
  }
  // The next step's predictor: this step's change, none across a spike (the triangle's
  // voltage is known exactly there).
  io_step_end(n, v_mV.data(), v_corr_.data(), dv_last_.data(), g_ampa_nS.data(), g_gaba_nS.data(),
              ampa_.decay, gaba_.decay);
  for (int i : in_spike) dv_last_[i] = 0.0;
  for (const auto& sp : step_spikes_) dv_last_[sp.first] = 0.0;
}

double IoLayer::substep_average_mV(int i, int s, double t_ms) const {
  const int n = size(), k = substeps_;
  const double hs = dt_ms / k;
  const double a = t_ms + s * hs, b = a + hs;
  const double spike_end = spike_start_ms[i] + params.spike_duration_ms;
  if (spike_end > a) {  // triangle (then E_L) over this sub-step
    const double in_spike = std::fmin(spike_end, b) - a;
    const double tri =
        triangle_.average_mV(a - spike_start_ms[i], a + in_spike - spike_start_ms[i]);
    return (tri * in_spike + params.e_leak_mV * (hs - in_spike)) / hs;
  }
  const double* pts = v_points_.data();
  if (k == 1) return 0.5 * (pts[i] + pts[n + i]);
  // Mean over one interval of the parabola through three equally spaced points.
  if (s == 0) return (5 * pts[i] + 8 * pts[n + i] - pts[2 * n + i]) / 12.0;
  return (-pts[(s - 1) * n + i] + 8 * pts[s * n + i] + 5 * pts[(s + 1) * n + i]) / 12.0;
}

double IoLayer::neighbour_voltage_mV(int j, double t_ms, double tau_ms) const {
  // Voltage of cell j at time tau within the step [t_ms, t_ms + dt]: the triangle while it
  // spikes, E_L just after a spike that ended in this step, otherwise piecewise linear through
  // its corrected sub-step values.
  const double since = tau_ms - spike_start_ms[j];
  if (since >= 0 && since <= params.spike_duration_ms) return triangle_.voltage_mV(since);
  if (since > params.spike_duration_ms && since - params.spike_duration_ms < tau_ms - t_ms)
    return params.e_leak_mV;
  const int n = size(), k = substeps_;
  const double x = std::clamp((tau_ms - t_ms) / dt_ms * k, 0.0, static_cast<double>(k));
  const int s = std::min(k - 1, static_cast<int>(x));
  const double u = x - s;
  return v_corr_[s * n + j] + (v_corr_[(s + 1) * n + j] - v_corr_[s * n + j]) * u;
}

void IoLayer::fine_step(int i, double t_ms) {
  const double spike_end = spike_start_ms[i] + params.spike_duration_ms;
  const double segment_start = spike_end > t_ms ? spike_end : t_ms;
  const IoParams& p = params;
  const double t_end = t_ms + dt_ms;
  const double skip = segment_start - t_ms;
  double v = segment_start > t_ms ? p.e_leak_mV : v_corr_[i];
  const bool whole_step = skip <= 0.0;
  double ga = g_ampa_nS[i], gg = g_gaba_nS[i];
  if (!whole_step) {
    ga *= exp_fast(-skip / p.tau_ampa_ms);
    gg *= exp_fast(-skip / p.tau_gaba_ms);
  }
  const double hf = (t_end - segment_start) / kFineSubsteps;
  const SynapseStep sa = whole_step ? ampa_fine_ : synapse_step_fast(hf, p.tau_ampa_ms);
  const SynapseStep sg = whole_step ? gaba_fine_ : synapse_step_fast(hf, p.tau_gaba_ms);
  const double fa = sa.average, fg = sg.average, da = sa.decay, dg = sg.decay;
  for (int s = 0; s < kFineSubsteps; ++s) {
    const double t0 = segment_start + s * hf;
    double g_gap = 0.0, gap_drive = 0.0;
    if (gap_junctions_enabled) {
      for (int k = neighbour_begin_[i]; k < neighbour_begin_[i + 1]; ++k) {
        const double vj = neighbour_voltage_mV(neighbours_[k], t_ms, t0 + 0.5 * hf);
        const double g = junction_conductance_nS(neighbour_w_nS_[k], v, vj);
        g_gap += g;
        gap_drive += g * vj;
      }
    }
    const IoUpdate u = io_update(p, v, ga * fa, gg * fg, g_gap, gap_drive, hf);
    if (u.v >= p.v_threshold_mV) {
      const double t_spike =
          t0 + threshold_crossing_time_ms(v, u.v, u.v_inf, u.rate_per_ms, hf, p.v_threshold_mV);
      if (!prev_spike_start_saved_) {  // the spike starts before this step's first spike
        std::copy(spike_start_ms.begin(), spike_start_ms.end(), prev_spike_start_ms_.begin());
        prev_spike_start_saved_ = true;
      }
      step_spikes_.emplace_back(i, t_spike);
      spike_start_ms[i] = t_spike;
      v_mV[i] = triangle_.voltage_mV(t_end - t_spike);
      return;
    }
    v = u.v;
    ga *= da;
    gg *= dg;
  }
  v_mV[i] = v;
}

void IoLayer::state_fields(StateFields* out) {
  out->fixed("v_mV", &v_mV);
  out->fixed("g_ampa_nS", &g_ampa_nS);
  out->fixed("g_gaba_nS", &g_gaba_nS);
  out->fixed("spike_start_ms", &spike_start_ms);
  out->fixed("dv_last_mV", &dv_last_);  // the coupling predictor
}

}  // namespace vorbench
