# A small sweep (docs/sweeps.md): the decoder's upper bound x the error's full-scale floor, over
# two scenarios and two seeds, 100 trials each: 2 x 3 x 3 x 2 = 36 runs.
#   vorbench sweep sweeps/example.yaml --out results/sweep-example
#   vorbench sweep sweeps/example.yaml --out results/sweep-example --executor slurm
name: decoder-x-floor
scenarios: [h30, h150]
trials: 100
seeds: [1, 2]
grid:
  calibration.decoder_deg_s_per_spike: [2, 4, 8]
  calibration.error_full_scale_min_deg_s: [1.5, 3, 6]
slurm:
  time: "00:20:00"
  mem: 1G
