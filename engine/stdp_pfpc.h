// PF-PC plasticity, paper eq. (19)-(21), computed exactly and incrementally.
//
//   LTD at a climbing-fibre spike on PC i (eq. 19):
//     dw_ij = alpha * sum_{PF j spikes t_s <= t_CF} k((t_CF - t_s) / tau)
//   LTP at each spike of PF j, for every PC i it contacts (eq. 20):
//     dw_ij = beta
//   k(x) = F exp(-x) sin(x)^10                                                          (eq. 21)
//   tau = peak / atan(10), so that the kernel peaks `peak` before the CF spike (paper: 100 ms),
//   F so that the peak is 1; weights clipped to [w_min, w_max]. The defaults of beta and the
//   peak are calibrated: engine/calibration.h.
//
// sin^10 x = (252 - 420 cos 2x + 240 cos 4x - 90 cos 6x + 20 cos 8x - 2 cos 10x) / 1024, so
// k(x) = F/1024 Re sum_m a_m exp((-1 + 2mi) x): the convolution of a PF's spike train with the
// kernel is kept exactly by 6 complex (11 real) state variables per PF, incremented at each PF
// spike; no spike history is stored. The trace depends only on the PF's own spike train, not on
// the PC: one trace vector serves all 200 PCs. The state is kept in a frame that decays with the
// modes (trace_m(t) = exp(r_m (t - t_frame)) u_m): a spike at t adds exp(-r_m (t - t_frame)) to
// u_m, so that nothing decays between spikes; the frame moves forward (all u rescaled) only
// every kFrameMs, before the growing increments could lose range.
//
// Balanced LTP (plasticity.pfpc_ltp_cf_window_s > 0; off under loop.paper_inputs): eq. (20)'s
// LTP needs no CF, eq. (19)'s LTD does, so a PF whose spikes the CF does not follow gains
// beta - |alpha| K r per spike (K: the kernel's integral, r: the PC's CF rate), > 0 below the
// balance rate beta / (|alpha| K) = 4.8 Hz. A learned state whose olive fires 1-2 Hz is then not
// a fixed point: every weight creeps up until the error, and with it the CF, returns (the
// 600-trial runs, docs/results.md#long-runs). With the window, the LTP of PF j onto PC i is
//   min(beta, |alpha| K r_i),   r_i: PC i's own CF rate, an exponential running mean over the window,
// so that a PF uncorrelated with the CF gains nothing on average at any CF rate up to the balance
// (the covariance form of the rule: a PF-PC weight moves only where the PF predicts more or fewer
// CF spikes than the PC's mean, the decorrelation rule of the adaptive-filter cerebellum; Sejnowski
// 1977, J Math Biol 4:303; Dean et al. 2010, Nat Rev Neurosci 11:30). r_i starts at the balance
// rate (the rule starts as eq. 20) and counts the CF spikes whether or not learning is on.
#pragma once

#include <complex>
#include <string>
#include <vector>

#include "engine/state_fields.h"

namespace vorbench {

class ParamRegistry;

struct PfPcRuleParams {
  double alpha_nS = -0.0304;      // LTD amplitude (paper)
  double beta_nS = 0.010;         // LTP amplitude (calibrated; paper 0.0184), engine/calibration.h
  double kernel_peak_ms = 125.0;  // kernel peak (calibrated; paper 100 ms), engine/calibration.h
  double w_min_nS = 0.0;
  double w_max_nS = 10.0;
  // Window of the PC's running CF rate that scales the LTP (above); 0: eq. (20) as published.
  double ltp_cf_window_s = 30.0;

  // Throws std::invalid_argument naming the parameter by its key under `prefix`.
  void validate(const std::string& prefix = "plasticity.") const;
  void register_params(ParamRegistry& registry, const std::string& prefix);
  double tau_ms() const;
  // The kernel's integral over the delay, ms (tau F 10! / prod_{k=1..5} (1 + 4 k^2)).
  double kernel_integral_ms() const;
  // The CF rate at which LTD balances eq. (20)'s LTP for a PF uncorrelated with the CF, Hz.
  double balance_rate_hz() const;
};

// The kernel k(x) of eq. (21) at a delay (t_CF - t_PF) in ms, with the peak normalised to 1.
double pfpc_kernel(const PfPcRuleParams& p, double delay_ms);

class PfPcPlasticity {
 public:
  PfPcPlasticity(const PfPcRuleParams& params, int n_pf, int n_pc, double w_initial_nS);

  // Weight of PF j onto PC i.
  double weight(int pf, int pc) const { return w_[static_cast<size_t>(pc) * n_pf_ + pf]; }
  const double* pc_weights(int pc) const { return &w_[static_cast<size_t>(pc) * n_pf_]; }
  void set_weight(int pf, int pc, double w_nS);

  // Transmission of PF spikes at t_ms to every PC, g_ampa[i] += gain[i] * w_ij (per PC the spikes
  // in their order), PC by PC over its weight row; with `learn` also the LTP of eq. (20) (or the
  // balanced LTP, ltp_nS) in the same pass, each weight read for transmission before its update
  // (then on_pf_spikes without learn).
  void deliver_pf_spikes(double t_ms, const std::vector<int>& pfs, const double* gain,
                         double* g_ampa, bool learn);
  // deliver_pf_spikes in parts, for threads (network.threads): begin_pf_delivery once, then
  // deliver_pf_rows over disjoint ranges of PCs that together cover [0, n_pc) (any order, any
  // threads: each PC's row and conductance are its own).
  void begin_pf_delivery(double t_ms, const std::vector<int>& pfs, bool learn);
  void deliver_pf_rows(const std::vector<int>& pfs, const double* gain, double* g_ampa, bool learn,
                       int pc_begin, int pc_end);
  // PF spikes at t_ms (non-decreasing over calls): applies LTP to every PC when `learn`, then
  // adds the spikes to the traces.
  void on_pf_spikes(double t_ms, const std::vector<int>& pfs, bool learn);
  // CF spikes at t_ms on the listed PCs: LTD alpha * trace_j(t_ms) on each of their PF weights
  // when `learn`; the running CF rates of the balanced LTP count them either way.
  void on_cf_spikes(double t_ms, const std::vector<int>& pcs, bool learn = true);
  // on_cf_spikes in parts: begin_cf_spikes once (the rates), then, when it returned true,
  // cf_ltd_columns over disjoint ranges of PFs covering [0, n_pf): the traces of those PFs at
  // the CF spikes' time, then their weights in the row of every listed PC. Split by PFs, the
  // traces (16,000 PFs x 6 modes at x8) are computed in parts too, and no part waits for another.
  bool begin_cf_spikes(double t_ms, const std::vector<int>& pcs, bool learn);
  void cf_ltd_columns(const std::vector<int>& pcs, int pf_begin, int pf_end);

  // PC i's running CF rate (Hz) at the last update, and the LTP per PF spike it gives (nS).
  double cf_rate_hz(int pc) const { return 1e3 * cf_rate_per_ms_[pc]; }
  double ltp_nS(int pc) const;

  // The kernel-weighted trace of PF j at t_ms >= the time of the last PF spike.
  double trace(int pf, double t_ms) const;

  int n_pf() const { return n_pf_; }
  int n_pc() const { return n_pc_; }
  const std::vector<double>& weights() const { return w_; }  // row per PC
  double mean_weight() const;

  const PfPcRuleParams& params() const { return params_; }
  // Weights and eligibility traces, for a run's state file (engine/state_io.h).
  void state_fields(StateFields* out);

 private:
  static constexpr int kModes = 6;
  // The frame moves at most every kFrameMs: an increment then grows to at most
  // exp(kFrameMs / tau) (~360 at the calibrated tau of 85 ms), far from the range of a double.
  static constexpr double kFrameMs = 500.0;
  void move_frame(double t_ms);
  // The traces of PFs [pf_begin, pf_end) at t_ms into out[pf_begin, pf_end).
  void trace_vector(double t_ms, int pf_begin, int pf_end, double* out) const;
  void decay_cf_rates(double t_ms);
  // The LTP per PF spike of each PC at t_ms into ltp_scratch_ (beta for all under eq. 20).
  void prepare_ltp(double t_ms);
  bool balanced() const { return params_.ltp_cf_window_s > 0; }

  PfPcRuleParams params_;
  int n_pf_, n_pc_;
  double tau_ms_;
  std::complex<double> coeff_[kModes];  // F a_m / 1024
  std::complex<double> rate_[kModes];   // (-1 + 2mi) / tau, 1/ms
  std::vector<double> w_;               // [pc][pf]
  bool prefetch_rows_ = false;          // delivery prefetches later rows (large matrices)
  // Trace state u per mode in the frame at frame_t_ms_: real and imaginary parts, [mode][pf].
  std::vector<double> trace_re_, trace_im_;
  double frame_t_ms_ = 0.0;
  double trace_t_ms_ = 0.0;      // time of the last PF update (calls must not go back)
  std::vector<double> scratch_;  // the PF traces at the CF spikes of a step (cf_ltd_columns)
  double ltd_t_ms_ = 0.0;        // the time of those CF spikes
  // Balanced LTP: each PC's running CF rate (1/ms) at cf_rate_t_ms_, and |alpha| K (nS ms).
  std::vector<double> cf_rate_per_ms_;
  double cf_rate_t_ms_ = 0.0;
  double ltd_per_rate_ = 0.0;
  std::vector<double> ltp_scratch_;
};

}  // namespace vorbench
