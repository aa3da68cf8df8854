# The whole history from a fresh network: G = 1 training, gain-down, re-adaptation, and the
# second gain-down exposure (savings).
name: train_down_up
scenario: h90
blocks:
  - trials: 300
    name: train
    visual_gain: 1.0
  - trials: 300
    name: gain_down
    visual_gain: 0.5
  - trials: 300
    name: readapt
    visual_gain: 1.0
  - trials: 300
    name: gain_down_again
    visual_gain: 0.5
