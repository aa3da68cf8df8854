# Gain-up, re-adaptation and a second exposure (savings), from the trained h90 state.
#   vorbench run h90 --save-state --out results/h90_trained
#   vorbench paradigm paradigms/gain_up_down.yaml --out results/gain_up_down
name: gain_up_down
scenario: h90
state: ../results/h90_trained
blocks:
  - trials: 300
    name: gain_up
    visual_gain: 1.5           # magnifying spectacles
  - trials: 300
    name: readapt
    visual_gain: 1.0
  - trials: 300
    name: gain_up_again
    visual_gain: 1.5
