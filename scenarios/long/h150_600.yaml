# h150 run for 600 trials (twice the paper's 300): shows where the network settles after the
# first 300 trials (README, Results). Not part of the default batch (not in scenarios/).
# The head turns about neck_yaw with velocity 150 sin(2 pi t) deg/s, i.e. an amplitude of
# 150 / (2 pi) = 23.9 deg (neck_yaw's range is -45..45 deg); the cerebellum learns to
# counter-rotate the eyes (gain 1, phase 180 deg) over 300 one-second trials.
name: h150_600
plane: horizontal          # horizontal (neck_yaw, eyes_version) | vertical (neck_pitch, eyes_tilt)
peak_velocity_deg_s: 150   # head velocity amplitude
frequency_hz: 1.0          # one period per trial
trials: 600                # twice the paper's: where the learned state settles
seed: 3                    # every random draw of the run derives from it
backend: kinematic         # kinematic | sim | yarp

# Optional overrides of model parameters, by dotted key (the same keys as --set), e.g.:
# plasticity:
#   pfpc: false
#   mfvn: false
