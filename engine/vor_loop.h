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
#include "engine/quick_phase.h"
#include "engine/rt_supervisor.h"
#include "engine/sensed_motion.h"
#include "engine/state_io.h"
#include "engine/vor_metrics.h"
#include "engine/vor_plant.h"

namespace vorbench {

class ParamRegistry;

struct LoopParams {
  double step_ms = 2.0;                  // control period (the GC state step)
  double sensorimotor_delay_ms = 100.0;  // age of the error the IO receives (paper: 100 ms)
  double technological_delay_ms = 15.0;  // transport between robot and network (paper: 15 ms)
  // The paper's inputs (stimulus knowledge, off by default): the MF pattern generated from the
  // scenario's analytic head motion mf_lead_ms ahead of the network's time, the granular clock
  // running with the motion's period, and the decoder and the error normalisation scaled from
  // the scenario's peak velocity. Off: everything the network receives is sensed
  // (engine/sensed_motion.h): the gyro, delayed by the technological delay.
  bool paper_inputs = false;
  double mf_lead_ms = 45.0;  // paper inputs only; calibrated, see engine/calibration.h
  // Sensed inputs: the MF signal is v + afferent_lead * dv/dt of the sensed head velocity.
  double afferent_lead_ms = 60.0;  // calibrated, see engine/calibration.h
  // The visual world (the environment, not the controller): a surround moving at
  // (1 - visual_gain) x head velocity, so that the slip is zero at eye = -visual_gain x head
  // (1: a stationary world; 2 and 0.5: x2 magnifying and minifying spectacles; 0: a surround
  // that moves with the head). In the dark nothing is seen: the olive receives no slip.
  double visual_gain = 1.0;
  bool dark = false;
  // The slip sensor's own latency (the optical flow's: one camera frame) is taken off the
  // teaching delay, so the IO receives the slip sensorimotor_delay_ms old whatever measures it.
  bool match_slip_latency = true;
  SensedMotionParams sensed;
  QuickPhaseParams quick_phase;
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
  // The network as run: under loop.paper_inputs the PF-PC rule is the paper's (no balanced LTP).
  NetworkParams effective_network() const;
};

struct TrialSummary {
  int trial = 0;  // 1-based
  double mae_deg_s = 0, gain = 0, phase_deg = 0;
  double cf_rate_hz = 0, pc_rate_hz = 0, vn_rate_hz = 0, mf_rate_hz = 0;
  double mean_pfpc_nS = 0, mean_mfvn_nS = 0;
  double wall_s = 0;
  // gain, phase and MAE above are of the slow phase (quick phases removed, engine/quick_phase.h).
  int quick_phases = 0;           // started in this trial
  double eye_limit_fraction = 0;  // of the trial's samples with an eye at its joint limit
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
  // The normalisations (engine/calibration.h) of the last network step: the slip that gives a
  // normalised error of 1, and eq. (2)'s alpha (from the sensed motion, or with paper inputs
  // from the scenario's peak).
  double error_full_scale_deg_s() const { return error_full_scale_deg_s_; }
  // True when the backend moves a real surround at (1 - loop.visual_gain) x head velocity
  // (HeadBackend::set_surround_velocity_ratio), so its cameras see the paradigm's world.
  bool surround_moves() const { return surround_moves_; }
  // The RT supervisor's parameters as this loop applies them: rtgap is the lead the inputs
  // allow (the paper's 85 ms; with sensed inputs the technological delay).
  SupervisorParams effective_supervisor() const;
  double decoder_alpha_deg_s_per_spike() const { return decoder_alpha_; }

  // Stops the eyes (also on errors).
  void stop() { backend_.stop(); }

  // Called after every robot step (step index from the run's start, trial index, the state);
  // returns the retinal slip the error module uses, given the encoders' slip. Lets the caller
  // measure slip from the backend's cameras, and teach from it.
  // A NaN return means the sensor saw nothing usable at this step: the olive is taught no slip.
  std::function<double(long long step, int trial, const HeadState& state, double encoder_slip)>
      slip_hook;
  // How old the slip_hook's value already is when it returns it (the optical flow's: one camera
  // frame period, measured by `vorbench flowcheck --sensor`; 0, the default, for the encoders).
  // With loop.match_slip_latency the teaching delay is sensorimotor_delay_ms minus this. Call
  // before the first trial (after load_state too). Throws std::invalid_argument when it is
  // negative or leaves less than one loop step of delay.
  void set_slip_latency_ms(double latency_ms);
  // Whether the robot step being made is a quick phase or its settling (its slip teaches
  // nothing); for a slip_hook whose sensor integrates over several steps.
  bool quick_phase_marked() const { return step_marked_; }
  double slip_latency_ms() const { return slip_latency_ms_; }
  // The delay the loop itself adds to the slip before the IO reads it.
  double teaching_delay_ms() const { return static_cast<double>(delay_steps_) * step_s_ * 1e3; }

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
  double slip_latency_ms_ = 0.0;
  bool step_marked_ = false;
  bool ran_trial_ = false;  // run_trial was called (a loaded state's steps do not count)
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
  // What the network receives from the sensed motion, one entry per robot step (the state at
  // the end of that step): the MF signal, the granular state and the peak estimate.
  // Saved as raw bytes in state files (history_tail_field): no implicit padding, so that the
  // same run saves the same bytes (the explicit fillers keep the layout of older files).
  struct SensedSample {
    double mf_deg_s = 0;
    std::int32_t gc_state = 0;
    std::int32_t unused0 = 0;
    double peak_deg_s = 0;
    bool repeat = false;  // the same granular state as the sample before
    char unused1[7] = {};
  };
  static_assert(sizeof(SensedSample) == 32, "the layout of the state files saved so far");
  SensedMotion sensed_;
  double last_gyro_sample_t_s_ = -1.0;  // HeadState::gyro_sample_t_s of the last new sample
  std::vector<SensedSample> sensed_history_;
  long long mf_delay_steps_ = 0;  // the technological delay, in loop steps
  double period_s_ = 0;           // paper inputs: the clock's period (the motion's)
  bool surround_moves_ = false;
  bool native_clock_ = false;  // paper inputs with the paper's own period (states x state_ms)
  void set_network_inputs(long long k, double slip, double* eps_ag, double* eps_ant);
  QuickPhaseState quick_phase_;
  double eye_deg_ = 0;                // the eye's position at the last robot step
  long long quick_phase_settle_ = 0;  // steps of the current mark still to run
  int quick_phases_in_trial_ = 0;
  // Where the trials of this loop's motion start: trial t covers robot steps
  // first_step_ + (t - first_trial_) x steps_per_trial_ onwards. Zero for a fresh run; a loaded
  // state continues with this loop's motion, whose period may differ from the saved run's.
  long long first_step_ = 0;
  int first_trial_ = 0;
  int trial_of_step(long long k) const {
    return first_trial_ + static_cast<int>((k - first_step_) / steps_per_trial_);
  }

 public:
  // Saving and continuing a run (engine/state_io.h). save_state writes the complete dynamic state
  // after the trials done so far: the network, the plant, the command buffer, the slip still
  // needed, the counters and, when it lists one, the backend's state; `notes` go into the header
  // beside the loop's own (trials_done, backend, the head motion).
  void save_state(const std::string& path, const StateNotes& notes = {});
  // Continues a saved run; call before the first trial. Trial numbers, the network's time and
  // every random stream go on from the saved run (the seed given to the constructor is unused).
  // This loop's parameters, head motion and backend apply from here on; a structural parameter
  // that differs is refused (StateFileError naming it). The backend's state is restored when the
  // state holds one of a backend of the same name, else the head starts afresh.
  void load_state(const std::string& path);
  void load_state(const std::string& path, const StateFile& file);  // read_state_file(path)

 private:
  std::vector<StateSection> state_sections(bool with_backend);
};

}  // namespace vorbench
