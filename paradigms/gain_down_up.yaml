# Gain-down, re-adaptation and a second exposure (savings), from the trained h90 state.
#   vorbench run h90 --save-state --out results/h90_trained
#   vorbench paradigm paradigms/gain_down_up.yaml --out results/gain_down_up
name: gain_down_up
scenario: h90
state: ../results/h90_trained  # relative to this file; or --load-state
criterion: 0.1                 # |gain - G| <= 0.1 ...
criterion_trials: 5            # ... for 5 consecutive trials
blocks:
  - trials: 300
    name: gain_down
    visual_gain: 0.5           # x0.5 minifying spectacles
  - trials: 300
    name: readapt
    visual_gain: 1.0
  - trials: 300
    name: gain_down_again      # second exposure: savings
    visual_gain: 0.5
