// MF-VN plasticity, paper eq. (22)-(24), computed exactly and incrementally.
//
//   k(x) = exp(-|x|) cos(x)^2,  x = (t_MF - t_PC) / sigma,  sigma = 5 ms            (eq. 24)
//   at a spike of PC i (onto VN i): dw_ji = alpha * sum_{MF j spikes t_s <= t} k(...)  (past MF)
//   at a spike of MF j, for every VN i: dw_ji = beta + alpha * sum_{PC i spikes t_s < t} k(...)
//   weights clipped to [w_min, w_max].
//
// cos^2 x = (1 + cos 2x) / 2, so each one-sided trace is 1/2 (e^{-x} + Re e^{(-1+2i)x}): one real
// and one complex state variable (three reals: the cos^2, sin^2 and sin*cos terms) per fibre and
// per PC. A pair of spikes at the same instant counts once (k(0) = 1, in the PC-spike rule).
#pragma once

#include <complex>
#include <string>
#include <vector>

#include "engine/state_fields.h"

namespace vorbench {

class ParamRegistry;

struct MfVnRuleParams {
  double alpha_nS = -0.002048;  // paper
  double beta_nS = 0.000792;    // paper
  double sigma_ms = 5.0;
  double w_min_nS = 0.0;
  double w_max_nS = 1.0;

  // Throws std::invalid_argument naming the parameter by its key under `prefix`.
  void validate(const std::string& prefix = "plasticity.") const;
  void register_params(ParamRegistry& registry, const std::string& prefix);
};

double mfvn_kernel(const MfVnRuleParams& p, double delta_ms);

// The one-sided kernel-weighted trace of a spike train: sum over past spikes of k(t - t_s),
// kept in 3 reals and decayed exactly.
class MfVnTraces {
 public:
  MfVnTraces(int size, double sigma_ms);
  void advance(double dt_ms);  // decay all traces by dt
  void add_spike(int index) {
    real_[index] += 1.0;
    re_[index] += 1.0;
  }
  double value(int index) const { return 0.5 * (real_[index] + re_[index]); }
  // The traces (not the decay factors cached for a dt: they follow from sigma).
  void state_fields(const std::string& prefix, StateFields* out);

 private:
  double sigma_ms_;
  std::vector<double> real_, re_, im_;
  double cached_dt_ = -1.0, f_real_ = 1.0;
  std::complex<double> f_cx_ = 1.0;
};

class MfVnPlasticity {
 public:
  MfVnPlasticity(const MfVnRuleParams& params, int n_mf, int n_vn, double w_initial_nS);

  double weight(int mf, int vn) const { return w_[static_cast<size_t>(vn) * n_mf_ + mf]; }
  // Fibre mf's weights onto every VN, in VN order (stride: n_mf()).
  const double* mf_weights(int mf) const { return &w_[static_cast<size_t>(mf)]; }
  // VN vn's weights from every fibre, in MF order (contiguous).
  const double* vn_weights(int vn) const { return &w_[static_cast<size_t>(vn) * n_mf_]; }
  void set_weight(int mf, int vn, double w_nS);

  // Transmission of MF spikes to every VN, g_ampa[i] += gain * w_ji (per VN the fibres in their
  // order), VN by VN over its weight row; with `learn` also the MF-spike rule in the same pass,
  // each weight read for transmission before its update (then on_mf_spikes without learn).
  void deliver_mf_spikes(const std::vector<int>& mfs, double gain, double* g_ampa, bool learn);
  // Spikes of one instant must be given MF first, then PC; time advances with advance().
  void on_mf_spikes(const std::vector<int>& mfs, bool learn);
  void on_pc_spikes(const std::vector<int>& pcs, bool learn);
  // deliver_mf_spikes and on_pc_spikes in parts, for threads (network.threads): the rows of
  // disjoint ranges of VNs that together cover [0, n_vn), in any order; begin_pc_spikes once
  // before pc_ltd_rows, which are due when it returns true.
  void deliver_mf_rows(const std::vector<int>& mfs, double gain, double* g_ampa, bool learn,
                       int vn_begin, int vn_end);
  bool begin_pc_spikes(const std::vector<int>& pcs, bool learn);
  void pc_ltd_rows(const std::vector<int>& pcs, int vn_begin, int vn_end);
  void advance(double dt_ms);

  int n_mf() const { return n_mf_; }
  int n_vn() const { return n_vn_; }
  std::vector<double> weights() const;  // row per MF: [mf][vn]
  double mean_weight() const;
  // Weights and traces, for a run's state file (engine/state_io.h).
  void state_fields(StateFields* out);

 private:
  MfVnRuleParams params_;
  int n_mf_, n_vn_;
  // [vn][mf]: a PC spike depresses one VN's row (contiguous, vectorised); PC spikes outnumber
  // MF spikes ~5 to 1 (18 kHz against 3.3 kHz in the bench).
  std::vector<double> w_;
  bool prefetch_rows_ = false;  // delivery prefetches later rows (large matrices)
  MfVnTraces mf_trace_, pc_trace_;
  std::vector<double> scratch_;  // the MF traces of one step (on_pc_spikes)
};

}  // namespace vorbench
