# A short history from a fresh network, small enough to sweep over seeds (docs/sweeps.md,
# sweeps/paradigm_example.yaml): G = 1 training, then a gain-down block.
#   vorbench paradigm paradigms/train_down_short.yaml --seed 1 --out results/train_down_short
name: train_down_short
scenario: h90
criterion: 0.1
criterion_trials: 5
blocks:
  - trials: 150
    name: train
    visual_gain: 1.0
  - trials: 100
    name: gain_down
    visual_gain: 0.5
