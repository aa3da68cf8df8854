# A recorded head velocity: recorded_head.csv (t_s,velocity_deg_s at 100 Hz, 8 s), interpolated
# linearly, the position its integral. A recording does not repeat: trial_s is required and
# trials x trial_s must fit in the recording. A yarpdatadumper session works too:
# `file: SESSION_DIR` (format dumper; signal: joint or gyro).
name: recorded
plane: horizontal
motion:
  type: recorded
  file: recorded_head.csv
  trial_s: 2
trials: 4
seed: 1
backend: kinematic
