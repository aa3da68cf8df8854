// What the controller knows of the head's motion: only what a head senses. Each loop step the
// gyro's head velocity about the plane's axis (the ideal gyro on the kinematic head, MuJoCo's
// gyro sensor, the robot's IMU) enters `SensedMotion`, which derives from it, causally:
//
// - the head acceleration, the gyro's finite difference smoothed by a first-order low-pass
//   (accel_filter_ms), as the vestibular afferents signal it;
// - the mossy-fibre signal v + lead * a: semicircular-canal afferents encode head velocity plus a
//   fraction of head acceleration, so that they lead head velocity by a phase growing with
//   frequency (Fernandez & Goldberg 1971, J Neurophysiol 34:661; the irregular afferents lead by
//   tens of degrees at 1 Hz). Here the lead stands in for the oculomotor plant's lag, which the
//   MF-VN pathway cannot anticipate (docs/calibration.md);
// - running mean squares of velocity and acceleration (exponential windows of gain_control_tau_s,
//   bias-corrected so that the first samples already estimate them), the gain control of the
//   input layer (Golgi-cell divisive inhibition: Mitchell & Silver 2003, Neuron 38:433);
// - the motion's phase: the angle of the normalised vector (v / rms(v), a / rms(a)). For any
//   sinusoid v = A sin(w t) it is w t, so that a granular layer indexed by it replays the same
//   states at the same point of every cycle whatever the frequency (the paper's state generator
//   assumed one period of 1 s); for other motions it is a smooth function of the current
//   velocity and acceleration, the kind of basis an adaptive-filter cerebellum learns on
//   (Fujita 1982, Biol Cybern 45:195; Dean et al. 2010, Nat Rev Neurosci 11:30);
// - the head velocity's peak estimate sqrt(2) * rms(v), which the decoder and the error
//   normalisation scale with (engine/calibration.h) instead of the scenario's peak.
#pragma once

#include <string>

#include "engine/state_fields.h"

namespace vorbench {

class ParamRegistry;

struct SensedMotionParams {
  double accel_filter_ms = 5.0;      // low-pass of the gyro's derivative
  double gain_control_tau_s = 20.0;  // window of the running mean squares (>> the slowest period)
  // Below this normalised radius the phase is not updated (the head is still, or a signal too
  // small to have a phase: the granular state is held).
  double min_radius = 0.05;
  // The granular states split into this many bands of the signal's normalised radius
  // sqrt((u^2 + w^2) / 2) (1 for any sinusoid), each band band_width wide and holding
  // states / magnitude_bands phase bins: a basis that also represents how large the motion is
  // now relative to its running rms (band-limited noise). 1: the phase only.
  int magnitude_bands = 1;
  double band_width = 0.5;
  // A state lasts several loop steps at frequencies below the granular layer's own (states x
  // step = 1 s), and fires on each; with this on, only the first of them is plastic (PF-PC LTP
  // and the PF trace the CF's LTD reads), so that each state is taught once per visit, as at
  // 1 Hz, whatever the frequency (docs/results.md#any-head-motion-from-what-the-head-senses).
  bool teach_once_per_visit = true;

  void validate(const std::string& prefix = "sensed.") const;
  void register_params(ParamRegistry& registry, const std::string& prefix);
};

struct SensedMotion {
  explicit SensedMotion(const SensedMotionParams& params, double step_s);

  // One loop step that brings a new gyro sample (deg/s), taken interval_s after the previous one
  // (0: one loop step).
  void update(double gyro_deg_s, double interval_s = 0.0);
  // One loop step without a new sample (the gyro is slower than the loop): the velocity is
  // extrapolated along the slope of the last two samples, the acceleration low-passed toward
  // that slope. Differentiating the held staircase instead would give an acceleration of spikes
  // (a 100 Hz gyro: zero on four steps of five, five times the true value on the fifth), and
  // holding both would move the phase in jumps of a sample interval; either way the MF lead term
  // and the granular states (most of them never visited, different ones each cycle) would carry
  // the sampling into the network.
  void hold();

  double velocity_deg_s() const { return velocity_; }
  double acceleration_deg_s2() const { return acceleration_; }
  double rms_velocity_deg_s() const;
  double rms_acceleration_deg_s2() const;
  double peak_velocity_estimate_deg_s() const;  // sqrt(2) rms(v)
  double phase_rad() const { return phase_; }   // in [0, 2 pi)
  double radius() const { return radius_; }     // sqrt((u^2 + w^2) / 2)
  // The granular state (0 .. states - 1) for the current phase and radius.
  int granular_state(int states) const;
  void state_fields(StateFields* out);  // for a state file (engine/state_io.h)

  SensedMotionParams params;
  double step_s;

 private:
  void filter_acceleration();
  void advance();  // the running windows and the phase, once per loop step

  long long samples_ = 0;
  double velocity_ = 0, acceleration_ = 0;
  double ms_velocity_ = 0, ms_acceleration_ = 0;
  double phase_ = 0;
  double radius_ = 0;
  // The last sample, the slope to it from the one before, and its age: transient (a loaded
  // state starts from its velocity and acceleration, see hold()).
  bool have_sample_ = false;
  double sample_deg_s_ = 0, slope_deg_s2_ = 0, sample_age_s_ = 0;
};

}  // namespace vorbench
