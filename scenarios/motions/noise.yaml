# Band-limited noise: a random-phase multisine on the grid k / 100 s within 0.2 .. 2 Hz, 30 deg/s
# rms, from its own seed. It repeats after 100 s, so consecutive 5-s trials see different
# stretches of it (20 trials: the whole period once).
name: noise
plane: horizontal
motion:
  type: noise
  low_hz: 0.2
  high_hz: 2.0
  rms_velocity_deg_s: 30
  seed: 7
  period_s: 100
  trial_s: 5
trials: 60
seed: 1
backend: kinematic
# The granular layer's states split into 3 bands of the signal's size relative to its running
# rms (loop.sensed.magnitude_bands, engine/sensed_motion.h): a motion whose size varies needs them
# (measured over trials 21-60: slip ratio 0.27 with 3 bands; 0.54 with the default 1, which keeps
# the finer phase resolution a sinusoid learns best with; docs/results.md#any-head-motion-from-what-the-head-senses).
loop:
  sensed:
    magnitude_bands: 3
