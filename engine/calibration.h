// Calibration: the one place where vorbench departs from a literal transcription of the paper's
// numbers, and why. See docs/calibration.md, the calibration's single source: with Table I's
// weights and the published constants, each PC receives ~8 nS of mean PF excitation against a
// 0.15 nS leak and fires at ~340 Hz; the PC->VN inhibition then silences the VN and MF-VN LTD
// beats LTP, so nothing can be learned. Table I's structure, the MF-VN amplitudes and the
// PF-PC LTD amplitude are kept; the values below (and the PF-PC LTP amplitude and kernel peak,
// whose balance the paper's reported CF rates cannot hold) close the loop. Each is a parameter
// (`calibration.*`) that a scenario or `--set` can change; docs/calibration.md lists them with the
// measurements behind them.
//
// More departures live with the parameters they change, marked "calibrated":
// - network.pc.g_m_mS_cm2 = 0.05 (EDLUT 0.75): with 0.75 the M current saturates at ~10 Hz and the
//   PC's rate jumps from silence to ~250 Hz within 0.5 nS of PF weight (3.5 -> 4.0 nS); with 0.05
//   and the PF efficacy below it rises gradually (~50 Hz at 3.2 nS, ~100 Hz at the initial 4 nS,
//   ~250 Hz at 8 nS), so that STDP steps move it.
// - network.mf.band_sigma_deg_s = 15, network.mf.peak_rate_hz = 300 (the paper gives neither):
//   overlapping bands give each fibre enough spikes per trial for MF-VN learning to consolidate
//   within the 300 trials, and the VN a graded drive.
// - loop.afferent_lead_ms = 60 (the default, sensed inputs): the MF signal is v + 60 ms x dv/dt of
//   the gyro, which arrives 15 ms late; the 45 ms below plus those 15 ms, checked on h150.
// - loop.mf_lead_ms = 45 (loop.paper_inputs only): the MF pattern (generated from the known head motion, as in the
//   paper) leads the head velocity by about the oculomotor plant's lag at 1 Hz (T2 = 50 ms:
//   17 deg = 48 ms), which the MF-VN pathway, unlike the timed PF-PC pathway, cannot learn.
//   (40 ms with the paper's PF-PC values; 45 with the calibrated rule below, measured over four
//   seeds: mean last-trial MAE ratio of the 30 deg/s scenario 0.18 against 0.22.)
// - plasticity.pfpc_beta_nS = 0.010 (paper 0.0184) and plasticity.pfpc_kernel_peak_ms = 125
//   (paper 100), engine/stdp_pfpc.h. Two measured failures of the paper's values, one each:
//   * The balance (the paper's reported end state is not a fixed point of its own rule).
//     A PF-PC weight stands still only where the CF fires at beta / (|alpha| K) in the kernel's
//     window (K: the kernel's integral, 54.7 ms at a 100 ms peak). With the paper's amplitudes
//     that is 11.07 Hz: the weights that must stay low to disinhibit the VN need ~11 Hz of CF,
//     i.e. a residual error, and the network settles at gain ~0.87 with CF 4-6 Hz (the paper
//     reports 1-2 Hz). beta = 0.010 with the peak below
//     puts the balance at 0.010 / (0.0304 x 68.3 ms) = 4.8 Hz; the CF then fires that in the
//     half cycle whose weights are held low, ~1-2 Hz averaged. alpha, the LTD the CF teaches
//     with, is the paper's.
//   * The timing. The kernel must anticipate the whole loop from a PF volley to the error the
//     olive sees: 100 ms of sensorimotor delay plus the plant's and the synapses' lag (at 7 Hz
//     the plant alone adds 26 ms). With the peak at 100 ms and interior (unsaturated) weights,
//     the learning is an iterative controller whose phase error reaches 90 deg near 7 Hz, and
//     the PF-PC maps grow a 7 cycles-per-trial ripple (measured: 1.4 nS, MAE 0.76 of the first
//     trial's on h30). 120-130 ms removes it; 125 ms is the middle.
// - calibration.error_full_scale_min_deg_s = 3 and calibration.decoder_min_spikes_at_peak = 15
//   (below), together: the low-amplitude scenarios (30 deg/s).
//   The README's Calibration and Results sections give the sweeps behind these numbers.
#pragma once

#include <string>

namespace vorbench {

class ParamRegistry;

struct Calibration {
  // PF->PC synaptic efficacy: a PF-PC weight w (Table I units, nS) opens w * scale nS of AMPA
  // conductance. Chosen so that the PCs fire tonically in the physiological simple-spike range at
  // the initial weight of 4 nS, and weight changes of the STDP's size move their rate.
  double pfpc_conductance_scale = 0.125;
  // Heterogeneity of the PCs: PC i's PF efficacy is scaled by a factor drawn uniformly from
  // [1 - spread, 1 + spread] (seeded). Identical PCs, driven by a synchronised olive, switch
  // between silence and high rates all together; real PCs differ, and a spread of efficacies turns
  // the population's response to PF-PC learning from all-or-none into graded.
  double pc_pf_gain_spread = 0.4;
  // Weight of each teaching-input spike onto its IO cell (not in Table I), nS.
  double teaching_w_nS = 0.2;
  // Retinal slip that maps to a normalised error of 1 (the IO teaching input), as a fraction of
  // the peak head velocity (errors beyond it saturate at 1): the gyro's running estimate
  // (engine/sensed_motion.h), or with loop.paper_inputs the scenario's peak.
  double error_full_scale_fraction = 0.1;
  // ... but never below this slip, deg/s: the output's own spike-count noise must not drive the
  // olive. At 3 deg/s (10% of a 30 deg/s scenario) that holds with the decoder below (~1 deg/s
  // of noise and ripple at 2 deg/s per spike); at 4 deg/s per spike (2-3 deg/s of noise) it did
  // not, and the 30 deg/s scenarios needed 5 deg/s, which left them a residual slip of ~15%.
  double error_full_scale_min_deg_s = 3.0;
  // Eq. (2)'s kernel amplitude alpha: deg/s of cerebellar output per VN spike per 2 ms step,
  //   alpha = min(decoder_deg_s_per_spike, peak head velocity / decoder_min_spikes_at_peak).
  // The paper calls alpha the amplitude that "normalizes the contribution of each VN cell spike";
  // like the error's full scale above, it follows the scenario's amplitude: the scenario's peak
  // is decoded from at least 15 net VN spikes per step (agonist minus antagonist), so that
  // the output's spike-count noise and the trial-locked ripple of the learned PF-PC maps
  // (amplitude-independent in spikes, ~2.6 deg/s rms at 4 deg/s per spike) stay below a tenth
  // of a 30 deg/s slip; and at most 4 deg/s per spike, so that 150 deg/s needs ~190 Hz of VN
  // group rate difference, not more. 0 turns the amplitude rule off (alpha = 4 everywhere).
  // Measured on h30 over seeds 1-8: 8 of 8 pass (mean last-trial MAE ratio 0.061) against 0 of
  // 8 (0.205) with alpha 4 and a 5 deg/s floor; 60-150 deg/s scenarios keep alpha 4.
  double decoder_deg_s_per_spike = 4.0;
  double decoder_min_spikes_at_peak = 15.0;
  // Alpha for a head velocity peaking at peak_deg_s (the sensed estimate, or with paper inputs the
  // scenario's peak).
  double decoder_alpha_deg_s_per_spike(double peak_deg_s) const;
  // The error's full scale for that peak: max(fraction x peak, min).
  double error_full_scale_deg_s(double peak_deg_s) const;

  // Throws std::invalid_argument naming the parameter by its key under `prefix`.
  void validate(const std::string& prefix = "calibration.") const;
  void register_params(ParamRegistry& registry, const std::string& prefix);
};

}  // namespace vorbench
