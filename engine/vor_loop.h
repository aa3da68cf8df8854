// The inner/outer control loop of paper Fig. 3 and §II.G.
//
// Inner loop (network time ST_net): each loop step the MF encoder receives the head velocity of
// the scenario's motion (the vestibular signal), the IO teaching input receives the normalised
// retinal slip measured `sensorimotor_delay_ms` earlier (eq. 29-31: the error the network sees
// refers to 100 ms ago, which is also where the PF-PC kernel peaks), the network advances one
// step, the VN output is decoded (eq. 1-2) and passed through the VOR plant (eq. 27-29, with its
// own ~5 ms delay) into an eye-velocity command. The agonist group compensates positive head
// velocity: eye velocity command = -plant(alpha (VN_agonist - VN_antagonist)).
//
// Outer loop (robot time RT): commands wait in a buffer until the robot's clock reaches their
// time; the backend applies them, and the error module computes the retinal slip from its
// encoders (head velocity + eye velocity, per plane) into the delayed error buffer.
//
// Batch mode: a virtual clock, robot and network in lock step, as fast as the machine allows.
// Realtime mode: RT is the wall clock (or the robot's), the network runs ahead of it by up to
// rtgap (85 ms = 100 ms sensorimotor - 15 ms technological delay) and the RT supervisor pulls
// the network's switches to keep 0 <= ST_net - RT <= rtgap. Realtime runs keep time by a
// LoopClock (engine/loop_clock.h): the machine's steady clock unless the caller passes another
// (a test's simulated clock).
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <string>
#include <vector>

#include "engine/head_backend.h"
#include "engine/loop_clock.h"
#include "engine/network.h"
#include "engine/rt_supervisor.h"
#include "engine/vor_metrics.h"
#include "engine/vor_plant.h"

namespace vorbench {

class ParamRegistry;

struct LoopParams {
  double step_ms = 2.0;                  // control period (the GC state step)
  double sensorimotor_delay_ms = 100.0;  // age of the error the IO receives (paper: 100 ms)
  double technological_delay_ms = 15.0;  // transport between robot and network (paper: 15 ms)
  // The MF pattern encodes the head velocity this far ahead of the network's time (the pattern is
  // generated from the known head motion, as in the paper; 0 = in phase).
  double mf_lead_ms = 45.0;  // calibrated, see engine/calibration.h
  VorPlantParams plant;

  void validate() const;
  void register_params(ParamRegistry& registry);  // "loop.*", "plant.*"
};

// Everything that configures a run's model: one registry exposes all of it.
struct ExperimentConfig {
  NetworkParams network;
  LoopParams loop;
  SupervisorParams supervisor;

  void validate() const;
  void register_params(ParamRegistry& registry);
};

struct TrialSummary {
  int trial = 0;  // 1-based
  double mae_deg_s = 0, gain = 0, phase_deg = 0;
  double cf_rate_hz = 0, pc_rate_hz = 0, vn_rate_hz = 0, mf_rate_hz = 0;
  double mean_pfpc_nS = 0, mean_mfvn_nS = 0;
  double wall_s = 0;
  // rms(head + eye) / rms(head), and gain and phase per sine of the motion (engine/vor_metrics.h;
  // the first component's are gain and phase_deg).
  double slip_ratio = 0;
  std::vector<ComponentMetrics> components;
};

class VorLoop {
 public:
  // `total_trials` lets the loop record the spikes of the first and the last trial. `clock`
  // (realtime only; not owned, must outlive the loop): RT and the waits; null = SteadyClock.
  VorLoop(const ExperimentConfig& config, const HeadMotion& motion, HeadBackend& backend,
          std::uint64_t seed, bool realtime, int total_trials, LoopClock* clock = nullptr);

  // Runs the next trial (trial_s() of the head motion); `trace` receives every step of it
  // (times relative to the trial's start).
  TrialSummary run_trial(TrialTrace* trace);

  // Spikes of the first and the last trial (times relative to the trial's start).
  const std::vector<SpikeEvent>& raster_first() const { return raster_first_; }
  const std::vector<SpikeEvent>& raster_last() const { return raster_last_; }

  Network& network() { return network_; }
  const SupervisorLog& supervisor_log() const { return supervisor_log_; }
  bool realtime() const { return realtime_; }
  int trials_done() const { return trials_done_; }
  double steps_per_trial() const { return steps_per_trial_; }
  // This scenario's normalisations (engine/calibration.h): the slip that gives a normalised
  // error of 1, and eq. (2)'s alpha.
  double error_full_scale_deg_s() const { return error_full_scale_deg_s_; }
  double decoder_alpha_deg_s_per_spike() const { return decoder_alpha_; }

  // Stops the eyes (also on errors).
  void stop() { backend_.stop(); }

  // Called after every robot step (step index from the run's start, trial index, the state);
  // returns the retinal slip the error module uses, given the encoders' slip. Lets the caller
  // measure slip from the backend's cameras, and teach from it.
  std::function<double(long long step, int trial, const HeadState& state, double encoder_slip)>
      slip_hook;

 private:
  struct Command {
    long long step;
    double eye_deg_s, output_deg_s, eps_ag, eps_ant;
  };
  void network_step(long long k);  // computes the command for loop step k
  void robot_step(long long k, TrialTrace* trace);
  void run_realtime(long long end, TrialTrace* trace);  // until robot step `end`
  double delayed_slip(long long k) const;
  SpikeCounts& counts_for_trial(int trial);

  ExperimentConfig config_;
  HeadMotion motion_;
  HeadBackend& backend_;
  Network network_;
  VorPlant plant_;
  bool realtime_;
  double step_s_;
  long long steps_per_trial_;
  long long delay_steps_;
  long long net_step_ = 0, robot_step_ = 0;
  int trials_done_ = 0;
  std::deque<Command> commands_;      // computed, not yet applied
  std::vector<double> slip_history_;  // slip measured at the end of each robot step
  double last_eye_deg_s_ = 0;
  int total_trials_;
  std::vector<SpikeCounts> counts_by_trial_;  // spikes of the network steps of each trial
  std::vector<SpikeEvent> raster_first_, raster_last_;
  SupervisorLog supervisor_log_;
  SteadyClock steady_clock_;
  LoopClock* clock_;          // steady_clock_ unless given
  double wall_start_s_ = -1;  // realtime: clock_ at RT = 0
  double error_full_scale_deg_s_;
  double decoder_alpha_;  // eq. (2) alpha for this scenario's amplitude (engine/calibration.h)
};

}  // namespace vorbench
