# A paradigm sweep (docs/sweeps.md): the teaching signal's weight over a short training and
# gain-down history from a fresh network, two values x two seeds: 4 paradigm runs of 250 trials.
#   vorbench sweep sweeps/paradigm_example.yaml --out results/sweep-paradigm
name: teaching-x-paradigm
paradigms: [train_down_short]
seeds: [1, 2]
grid:
  calibration.teaching_w_nS: [0.16, 0.24]
