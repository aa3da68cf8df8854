# The decoder's upper bound x the error's full-scale floor over the six scenarios and 5 seeds,
# 300 trials each, kinematic head: 2 x 2 x 6 x 5 = 120 runs (docs/sweeps.md, measured there).
#   vorbench sweep sweeps/decoder-floor-six.yaml --out results/sweep-six --jobs 2
#   vorbench sweep sweeps/decoder-floor-six.yaml --out results/sweep-six --executor slurm
name: decoder-x-floor-six
scenarios: [h30, h90, h150, v30, v60, v90]
trials: 300
seeds: [1, 2, 3, 4, 5]
grid:
  calibration.decoder_deg_s_per_spike: [2, 4]
  calibration.error_full_scale_min_deg_s: [3, 6]
slurm:
  time: "00:20:00"
  mem: 1G
