# A sum of three sines, 30 deg/s each at 0.5, 1.1 and 2.3 Hz: a head motion the cerebellum cannot
# learn as one cycle. Their common period is 10 s (base 0.1 Hz), one trial. trials.csv gets the
# slip ratio and the gain and phase of each component (gain_c1, phase_c1_deg, ...).
name: sum3
plane: horizontal
motion:
  type: sum_of_sines
  components:
    - {peak_velocity_deg_s: 30, frequency_hz: 0.5}
    - {peak_velocity_deg_s: 30, frequency_hz: 1.1}
    - {peak_velocity_deg_s: 30, frequency_hz: 2.3}
  trial_s: 10
trials: 30
seed: 1
backend: kinematic
