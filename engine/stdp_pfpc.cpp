#include "engine/stdp_pfpc.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "common/param_registry.h"
#include "engine/membrane.h"

namespace vorbench {

namespace {
constexpr double kSin10Coefficients[6] = {252.0, -420.0, 240.0, -90.0, 20.0, -2.0};
}

void PfPcRuleParams::validate(const std::string& p) const {
  check_registered_ranges(*this, p);
  require_above(p + "pfpc_w_max_nS", w_max_nS, p + "pfpc_w_min_nS", w_min_nS);
}

void PfPcRuleParams::register_params(ParamRegistry& r, const std::string& p) {
  r.add(p + "pfpc_alpha_nS", &alpha_nS,
        {-10, 0, "nS", "paper eq. (19)", "PF-PC LTD amplitude per CF spike (<= 0)"});
  r.add(p + "pfpc_beta_nS", &beta_nS,
        {0, 10, "nS", "calibration, engine/calibration.h",
         "PF-PC LTP amplitude per PF spike, eq. (20) (paper: 0.0184)"});
  r.add(p + "pfpc_kernel_peak_ms", &kernel_peak_ms,
        {1, 1000, "ms", "calibration, engine/calibration.h",
         "delay of the eq. (21) kernel's peak before the CF spike (paper: 100)"});
  r.add(p + "pfpc_w_min_nS", &w_min_nS, {0, 1000, "nS", "paper Table I", "PF-PC weight floor"});
  r.add(p + "pfpc_w_max_nS", &w_max_nS, {1e-3, 1e6, "nS", "paper Table I", "PF-PC weight ceiling"});
}

double PfPcRuleParams::tau_ms() const { return kernel_peak_ms / std::atan(10.0); }

namespace {
double kernel_unnormalised(double x) { return std::exp(-x) * std::pow(std::sin(x), 10); }
double kernel_normalisation() { return 1.0 / kernel_unnormalised(std::atan(10.0)); }
}  // namespace

double pfpc_kernel(const PfPcRuleParams& p, double delay_ms) {
  if (delay_ms < 0) return 0.0;
  return kernel_normalisation() * kernel_unnormalised(delay_ms / p.tau_ms());
}

PfPcPlasticity::PfPcPlasticity(const PfPcRuleParams& params, int n_pf, int n_pc, double w0)
    : params_(params), n_pf_(n_pf), n_pc_(n_pc), tau_ms_(params.tau_ms()) {
  params_.validate();
  require_param(w0 >= params_.w_min_nS && w0 <= params_.w_max_nS, "network.pfpc_w_initial_nS", w0,
                "must lie within the PF-PC weight range");
  const double f = kernel_normalisation();
  for (int m = 0; m < kModes; ++m) {
    coeff_[m] = f * kSin10Coefficients[m] / 1024.0;
    rate_[m] = std::complex<double>(-1.0, 2.0 * m) / tau_ms_;
  }
  w_.assign(static_cast<size_t>(n_pf) * n_pc, w0);
  trace_re_.assign(static_cast<size_t>(kModes) * n_pf, 0.0);
  trace_im_.assign(static_cast<size_t>(kModes) * n_pf, 0.0);
  scratch_.resize(n_pf);
}

void PfPcPlasticity::set_weight(int pf, int pc, double w) {
  w_[static_cast<size_t>(pc) * n_pf_ + pf] = std::clamp(w, params_.w_min_nS, params_.w_max_nS);
}

void PfPcPlasticity::move_frame(double t_ms) {
  for (int m = 0; m < kModes; ++m) {
    const std::complex<double> f = std::exp(rate_[m] * (t_ms - frame_t_ms_));
    double* re = &trace_re_[static_cast<size_t>(m) * n_pf_];
    double* im = &trace_im_[static_cast<size_t>(m) * n_pf_];
    const double fr = f.real(), fi = f.imag();
    for (int j = 0; j < n_pf_; ++j) {
      const double r = re[j], i = im[j];
      re[j] = r * fr - i * fi;
      im[j] = r * fi + i * fr;
    }
  }
  frame_t_ms_ = t_ms;
}

void PfPcPlasticity::deliver_pf_spikes(const std::vector<int>& pfs, const double* gain,
                                       double* g_ampa, bool learn) {
  if (pfs.empty()) return;
  const double hi = params_.w_max_nS, b = params_.beta_nS;
  const int* js = pfs.data();
  const int n_js = static_cast<int>(pfs.size());
  for (int i = 0; i < n_pc_; ++i) {
    double* w = &w_[static_cast<size_t>(i) * n_pf_];
    const double gi = gain[i];
    double g = g_ampa[i];
    if (learn) {
      for (int q = 0; q < n_js; ++q) {
        const double wq = w[js[q]];
        g += gi * wq;
        w[js[q]] = std::min(hi, wq + b);
      }
    } else {
      for (int q = 0; q < n_js; ++q) g += gi * w[js[q]];
    }
    g_ampa[i] = g;
  }
}

void PfPcPlasticity::on_pf_spikes(double t_ms, const std::vector<int>& pfs, bool learn) {
  if (t_ms < trace_t_ms_) throw std::logic_error("PF-PC traces cannot go back in time");
  trace_t_ms_ = t_ms;
  if (pfs.empty()) return;
  if (t_ms - frame_t_ms_ > kFrameMs) move_frame(t_ms);
  // A spike adds 1 to every mode at t_ms, i.e. exp(-r_m (t_ms - t_frame)) to u_m.
  double add_re[kModes], add_im[kModes];
  for (int m = 0; m < kModes; ++m) {
    const std::complex<double> g = std::exp(-rate_[m] * (t_ms - frame_t_ms_));
    add_re[m] = g.real();
    add_im[m] = g.imag();
  }
  if (learn) {
    // PC by PC over its weight row (the spiking PFs of a GC state are adjacent in it); each
    // weight gets the same update as PF by PF.
    const double hi = params_.w_max_nS, b = params_.beta_nS;
    const int* js = pfs.data();
    const int n_js = static_cast<int>(pfs.size());
    for (int i = 0; i < n_pc_; ++i) {
      double* w = &w_[static_cast<size_t>(i) * n_pf_];
      for (int q = 0; q < n_js; ++q) w[js[q]] = std::min(hi, w[js[q]] + b);
    }
  }
  for (int j : pfs) {
    for (int m = 0; m < kModes; ++m) {
      trace_re_[static_cast<size_t>(m) * n_pf_ + j] += add_re[m];
      trace_im_[static_cast<size_t>(m) * n_pf_ + j] += add_im[m];
    }
  }
}

void PfPcPlasticity::trace_vector(double t_ms, std::vector<double>* out) const {
  const double dt = t_ms - frame_t_ms_;
  double qr[kModes], qi[kModes];
  const double* re[kModes];
  const double* im[kModes];
  for (int m = 0; m < kModes; ++m) {
    const std::complex<double> q = coeff_[m] * std::exp(rate_[m] * dt);
    qr[m] = q.real();
    qi[m] = q.imag();
    re[m] = &trace_re_[static_cast<size_t>(m) * n_pf_];
    im[m] = &trace_im_[static_cast<size_t>(m) * n_pf_];
  }
  // All modes in one pass over the PFs (the sum per PF in mode order from 0, as mode by mode).
  double* __restrict o = out->data();
  for (int j = 0; j < n_pf_; ++j) {
    double sum = 0.0;
    for (int m = 0; m < kModes; ++m) sum += qr[m] * re[m][j] - qi[m] * im[m][j];
    o[j] = sum;
  }
}

double PfPcPlasticity::trace(int pf, double t_ms) const {
  const double dt = t_ms - frame_t_ms_;
  double sum = 0.0;
  for (int m = 0; m < kModes; ++m) {
    const std::complex<double> q = coeff_[m] * std::exp(rate_[m] * dt);
    const size_t k = static_cast<size_t>(m) * n_pf_ + pf;
    sum += q.real() * trace_re_[k] - q.imag() * trace_im_[k];
  }
  return sum;
}

void PfPcPlasticity::on_cf_spikes(double t_ms, const std::vector<int>& pcs) {
  if (pcs.empty()) return;
  if (t_ms < trace_t_ms_) throw std::logic_error("CF spike before the last PF update");
  trace_vector(t_ms, &scratch_);
  const double a = params_.alpha_nS, lo = params_.w_min_nS;
  const double* tr = scratch_.data();
  for (int i : pcs) {
    double* w = &w_[static_cast<size_t>(i) * n_pf_];
    for (int j = 0; j < n_pf_; ++j) w[j] = std::max(lo, w[j] + a * tr[j]);
  }
}

double PfPcPlasticity::mean_weight() const {
  return std::accumulate(w_.begin(), w_.end(), 0.0) / static_cast<double>(w_.size());
}

void PfPcPlasticity::state_fields(StateFields* out) {
  out->fixed("w_nS", &w_);
  out->fixed("trace_re", &trace_re_);
  out->fixed("trace_im", &trace_im_);
  out->value("frame_t_ms", &frame_t_ms_);
  out->value("trace_t_ms", &trace_t_ms_);
}

}  // namespace vorbench
