# r-VOR adaptation, horizontal plane, 90 deg/s peak head velocity at 1.5 Hz (a frequency of the
# paper's protocol other than 1 Hz). Amplitude 90 / (2 pi 1.5) deg; one period per trial.
name: h90_1p5hz
plane: horizontal
peak_velocity_deg_s: 90
frequency_hz: 1.5
trials: 300
seed: 1
backend: kinematic
