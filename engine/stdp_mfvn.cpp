#include "engine/stdp_mfvn.h"

#include <algorithm>
#include <cmath>

#include "common/param_registry.h"
#include "engine/fast_math.h"
#include "engine/huge_pages.h"
#include "engine/membrane.h"

namespace vorbench {

void MfVnRuleParams::validate(const std::string& p) const {
  check_registered_ranges(*this, p);
  require_above(p + "mfvn_w_max_nS", w_max_nS, p + "mfvn_w_min_nS", w_min_nS);
}

void MfVnRuleParams::register_params(ParamRegistry& r, const std::string& p) {
  r.add(p + "mfvn_alpha_nS", &alpha_nS,
        {-10, 0, "nS", "paper eq. (22)", "MF-VN LTD amplitude per PC spike (<= 0)"});
  r.add(p + "mfvn_beta_nS", &beta_nS,
        {0, 10, "nS", "paper eq. (23)", "MF-VN LTP amplitude per MF spike"});
  r.add(p + "mfvn_sigma_ms", &sigma_ms,
        {0.1, 1000, "ms", "paper eq. (24)", "MF-VN kernel width sigma"});
  r.add(p + "mfvn_w_min_nS", &w_min_nS, {0, 1000, "nS", "paper Table I", "MF-VN weight floor"});
  r.add(p + "mfvn_w_max_nS", &w_max_nS, {1e-3, 1e6, "nS", "paper Table I", "MF-VN weight ceiling"});
}

double mfvn_kernel(const MfVnRuleParams& p, double delta_ms) {
  const double x = delta_ms / p.sigma_ms;
  const double c = std::cos(x);
  return std::exp(-std::fabs(x)) * c * c;
}

MfVnTraces::MfVnTraces(int n, double sigma_ms)
    : sigma_ms_(sigma_ms), real_(n, 0.0), re_(n, 0.0), im_(n, 0.0) {}

void MfVnTraces::advance(double dt_ms) {
  if (dt_ms != cached_dt_) {
    cached_dt_ = dt_ms;
    f_real_ = std::exp(-dt_ms / sigma_ms_);
    f_cx_ = std::exp(std::complex<double>(-1.0, 2.0) * (dt_ms / sigma_ms_));
  }
  const double fr = f_cx_.real(), fi = f_cx_.imag();
  const size_t n = real_.size();
  for (size_t k = 0; k < n; ++k) {
    real_[k] *= f_real_;
    const double r = re_[k], i = im_[k];
    re_[k] = r * fr - i * fi;
    im_[k] = r * fi + i * fr;
  }
}

MfVnPlasticity::MfVnPlasticity(const MfVnRuleParams& params, int n_mf, int n_vn, double w0)
    : params_(params),
      n_mf_(n_mf),
      n_vn_(n_vn),
      mf_trace_(n_mf, params.sigma_ms),
      pc_trace_(n_vn, params.sigma_ms) {
  params_.validate();
  require_param(w0 >= params_.w_min_nS && w0 <= params_.w_max_nS, "network.mfvn_w_initial_nS", w0,
                "must lie within the MF-VN weight range");
  assign_on_huge_pages(&w_, static_cast<size_t>(n_mf) * n_vn, w0);
  prefetch_rows_ = w_.size() >= kPrefetchFromWeights;
}

void MfVnPlasticity::set_weight(int mf, int vn, double w) {
  w_[static_cast<size_t>(vn) * n_mf_ + mf] = std::clamp(w, params_.w_min_nS, params_.w_max_nS);
}

std::vector<double> MfVnPlasticity::weights() const {
  std::vector<double> rows(w_.size());
  for (int j = 0; j < n_mf_; ++j)
    for (int i = 0; i < n_vn_; ++i) rows[static_cast<size_t>(j) * n_vn_ + i] = weight(j, i);
  return rows;
}

void MfVnPlasticity::deliver_mf_spikes(const std::vector<int>& mfs, double gain, double* g_ampa,
                                       bool learn) {
  deliver_mf_rows(mfs, gain, g_ampa, learn, 0, n_vn_);
}

void MfVnPlasticity::deliver_mf_rows(const std::vector<int>& mfs, double gain, double* g_ampa,
                                     bool learn, int vn_begin, int vn_end) {
  if (mfs.empty()) return;
  const double a = params_.alpha_nS, b = params_.beta_nS;
  const double lo = params_.w_min_nS, hi = params_.w_max_nS;
  const int* js = mfs.data();
  const int n_js = static_cast<int>(mfs.size());
  for (int i = vn_begin; i < vn_end; ++i) {
    double* w = &w_[static_cast<size_t>(i) * n_mf_];
    // A later row's spiking entries asked for now (as in PfPcPlasticity::deliver_pf_rows).
    if (prefetch_rows_ && i + kPrefetchRows < vn_end)
      prefetch_spiking(w + kPrefetchRows * n_mf_, js, n_js);
    double g = g_ampa[i];
    if (learn) {
      const double trace = pc_trace_.value(i);
      for (int q = 0; q < n_js; ++q) {
        const double wq = w[js[q]];
        g += gain * wq;
        w[js[q]] = std::clamp(mul_add(a, trace, wq + b), lo, hi);
      }
    } else {
      for (int q = 0; q < n_js; ++q) g += gain * w[js[q]];
    }
    g_ampa[i] = g;
  }
}

void MfVnPlasticity::on_mf_spikes(const std::vector<int>& mfs, bool learn) {
  if (learn && !mfs.empty()) {
    // VN by VN over its weight row (the spiking fibres, tuned to nearby velocities, are close
    // in it), the fibres in spike order: each weight gets the same update as fibre by fibre.
    const double a = params_.alpha_nS, b = params_.beta_nS;
    const double lo = params_.w_min_nS, hi = params_.w_max_nS;
    const int* js = mfs.data();
    const int n_js = static_cast<int>(mfs.size());
    for (int i = 0; i < n_vn_; ++i) {
      double* w = &w_[static_cast<size_t>(i) * n_mf_];
      const double trace = pc_trace_.value(i);
      for (int q = 0; q < n_js; ++q) w[js[q]] = std::clamp(mul_add(a, trace, w[js[q]] + b), lo, hi);
    }
  }
  for (int j : mfs) mf_trace_.add_spike(j);
}

void MfVnPlasticity::on_pc_spikes(const std::vector<int>& pcs, bool learn) {
  if (begin_pc_spikes(pcs, learn)) pc_ltd_rows(pcs, 0, n_vn_);
}

bool MfVnPlasticity::begin_pc_spikes(const std::vector<int>& pcs, bool learn) {
  const bool ltd = learn && !pcs.empty();
  if (ltd) {
    // The MF traces once per step (they do not change within it), then one row per PC spike.
    scratch_.resize(n_mf_);
    double* __restrict tr = scratch_.data();
    for (int j = 0; j < n_mf_; ++j) tr[j] = mf_trace_.value(j);
  }
  // The PC traces are read by the LTP only (the rows below use the MF traces taken above).
  for (int i : pcs) pc_trace_.add_spike(i);
  return ltd;
}

void MfVnPlasticity::pc_ltd_rows(const std::vector<int>& pcs, int vn_begin, int vn_end) {
  const double a = params_.alpha_nS, lo = params_.w_min_nS;
  const double* __restrict tr = scratch_.data();
  for (int i : pcs) {
    if (i < vn_begin || i >= vn_end) continue;  // another part's row
    double* __restrict w = &w_[static_cast<size_t>(i) * n_mf_];
    for (int j = 0; j < n_mf_; ++j) w[j] = std::max(lo, w[j] + a * tr[j]);
  }
}

void MfVnPlasticity::advance(double dt_ms) {
  mf_trace_.advance(dt_ms);
  pc_trace_.advance(dt_ms);
}

double MfVnPlasticity::mean_weight() const {
  double sum = 0.0;  // in [mf][vn] order, as before the storage was transposed: same bytes
  for (int j = 0; j < n_mf_; ++j)
    for (int i = 0; i < n_vn_; ++i) sum += weight(j, i);
  return sum / static_cast<double>(w_.size());
}

void MfVnTraces::state_fields(const std::string& prefix, StateFields* out) {
  out->fixed(prefix + "real", &real_);
  out->fixed(prefix + "re", &re_);
  out->fixed(prefix + "im", &im_);
}

void MfVnPlasticity::state_fields(StateFields* out) {
  out->fixed("w_nS", &w_);
  mf_trace_.state_fields("mf_trace_", out);
  pc_trace_.state_fields("pc_trace_", out);
}

}  // namespace vorbench
