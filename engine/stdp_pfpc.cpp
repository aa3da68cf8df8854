#include "engine/stdp_pfpc.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "common/param_registry.h"
#include "engine/fast_math.h"
#include "engine/huge_pages.h"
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
  r.add(p + "pfpc_ltp_cf_window_s", &ltp_cf_window_s,
        {0, 1e5, "s", "docs/results.md#long-runs; engine/stdp_pfpc.h",
         "balanced LTP: per PF spike min(beta, |alpha| K r), r the PC's CF rate over this running "
         "window, so that a PF uncorrelated with the CF does not drift; 0: eq. (20) as published; "
         "off under loop.paper_inputs"});
}

double PfPcRuleParams::tau_ms() const { return kernel_peak_ms / std::atan(10.0); }

namespace {
double kernel_unnormalised(double x) { return std::exp(-x) * std::pow(std::sin(x), 10); }
double kernel_normalisation() { return 1.0 / kernel_unnormalised(std::atan(10.0)); }
}  // namespace

double PfPcRuleParams::kernel_integral_ms() const {
  // Mode m of the kernel, F a_m / 1024 Re exp((-1 + 2mi) x), integrates to F a_m / 1024 / (1 + 4m^2).
  double sum = 0.0;
  for (int m = 0; m < 6; ++m) sum += kSin10Coefficients[m] / (1.0 + 4.0 * m * m);
  return tau_ms() * kernel_normalisation() * sum / 1024.0;
}

double PfPcRuleParams::balance_rate_hz() const {
  return 1e3 * beta_nS / (-alpha_nS * kernel_integral_ms());
}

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
  assign_on_huge_pages(&w_, static_cast<size_t>(n_pf) * n_pc, w0);
  prefetch_rows_ = w_.size() >= kPrefetchFromWeights;
  trace_re_.assign(static_cast<size_t>(kModes) * n_pf, 0.0);
  trace_im_.assign(static_cast<size_t>(kModes) * n_pf, 0.0);
  scratch_.resize(n_pf);
  if (balanced()) {
    ltd_per_rate_ = -params_.alpha_nS * params_.kernel_integral_ms();
    // Start at the balance rate: the LTP starts as eq. (20)'s beta (none without LTD).
    const double start = ltd_per_rate_ > 0 ? params_.beta_nS / ltd_per_rate_ : 0.0;
    cf_rate_per_ms_.assign(n_pc, start);
  }
  ltp_scratch_.assign(n_pc, params_.beta_nS);  // per PC; eq. (20): beta for all
}

void PfPcPlasticity::decay_cf_rates(double t_ms) {
  if (t_ms <= cf_rate_t_ms_) return;
  const double f = std::exp(-(t_ms - cf_rate_t_ms_) / (1e3 * params_.ltp_cf_window_s));
  for (double& r : cf_rate_per_ms_) r *= f;
  cf_rate_t_ms_ = t_ms;
}

double PfPcPlasticity::ltp_nS(int pc) const {
  if (!balanced()) return params_.beta_nS;
  return std::min(params_.beta_nS, ltd_per_rate_ * cf_rate_per_ms_[pc]);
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

void PfPcPlasticity::prepare_ltp(double t_ms) {
  if (!balanced()) return;  // ltp_scratch_ holds beta for every PC
  decay_cf_rates(t_ms);
  for (int i = 0; i < n_pc_; ++i) ltp_scratch_[i] = ltp_nS(i);
}

void PfPcPlasticity::deliver_pf_spikes(double t_ms, const std::vector<int>& pfs, const double* gain,
                                       double* g_ampa, bool learn) {
  begin_pf_delivery(t_ms, pfs, learn);
  deliver_pf_rows(pfs, gain, g_ampa, learn, 0, n_pc_);
}

void PfPcPlasticity::begin_pf_delivery(double t_ms, const std::vector<int>& pfs, bool learn) {
  if (learn && !pfs.empty()) prepare_ltp(t_ms);
}

void PfPcPlasticity::deliver_pf_rows(const std::vector<int>& pfs, const double* gain,
                                     double* g_ampa, bool learn, int pc_begin, int pc_end) {
  if (pfs.empty()) return;
  const double hi = params_.w_max_nS;
  const int* js = pfs.data();
  const int n_js = static_cast<int>(pfs.size());
  for (int i = pc_begin; i < pc_end; ++i) {
    double* w = &w_[static_cast<size_t>(i) * n_pf_];
    // The rows are a row's length apart (128 KB at x8): the hardware does not prefetch across
    // them, and from x4 each row's few lines come from memory. Asking for a later row's lines
    // now overlaps those waits (no effect on the results).
    if (prefetch_rows_ && i + kPrefetchRows < pc_end)
      prefetch_spiking(w + kPrefetchRows * n_pf_, js, n_js);
    const double gi = gain[i];
    double g = g_ampa[i];
    if (learn) {
      const double b = ltp_scratch_[i];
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
    prepare_ltp(t_ms);
    const double hi = params_.w_max_nS;
    const int* js = pfs.data();
    const int n_js = static_cast<int>(pfs.size());
    for (int i = 0; i < n_pc_; ++i) {
      double* w = &w_[static_cast<size_t>(i) * n_pf_];
      const double b = ltp_scratch_[i];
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

void PfPcPlasticity::trace_vector(double t_ms, int pf_begin, int pf_end, double* out) const {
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
  double* __restrict o = out;
  for (int j = pf_begin; j < pf_end; ++j) {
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

void PfPcPlasticity::on_cf_spikes(double t_ms, const std::vector<int>& pcs, bool learn) {
  if (begin_cf_spikes(t_ms, pcs, learn)) cf_ltd_columns(pcs, 0, n_pf_);
}

bool PfPcPlasticity::begin_cf_spikes(double t_ms, const std::vector<int>& pcs, bool learn) {
  if (pcs.empty()) return false;
  if (t_ms < trace_t_ms_) throw std::logic_error("CF spike before the last PF update");
  if (balanced()) {
    decay_cf_rates(t_ms);
    const double add = 1.0 / (1e3 * params_.ltp_cf_window_s);
    for (int i : pcs) cf_rate_per_ms_[i] += add;
  }
  if (!learn) return false;
  ltd_t_ms_ = t_ms;  // the PF traces do not change before the LTD parts run
  return true;
}

void PfPcPlasticity::cf_ltd_columns(const std::vector<int>& pcs, int pf_begin, int pf_end) {
  trace_vector(ltd_t_ms_, pf_begin, pf_end, scratch_.data());
  const double a = params_.alpha_nS, lo = params_.w_min_nS;
  const double* tr = scratch_.data();
  for (int i : pcs) {
    double* w = &w_[static_cast<size_t>(i) * n_pf_];
    for (int j = pf_begin; j < pf_end; ++j) w[j] = std::max(lo, w[j] + a * tr[j]);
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
  // A state without the balanced rule's fields (below) starts its CF rates' clock here.
  out->value("trace_t_ms", &trace_t_ms_, [this] { cf_rate_t_ms_ = trace_t_ms_; });
  if (balanced()) {
    // Optional: a state saved by the published rule (or before this rule existed) starts the
    // running rates at the balance rate, as a fresh run does.
    out->fixed("cf_rate_per_ms", &cf_rate_per_ms_);
    out->optional_last();
    out->value("cf_rate_t_ms", &cf_rate_t_ms_);
    out->optional_last();
  }
}

}  // namespace vorbench
