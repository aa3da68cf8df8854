# Velocity trapezoids: ramp to +40 deg/s in 0.2 s, hold 0.3 s, back to rest, the same to -40
# deg/s. A 2-s cycle whose displacement is zero (the head goes 20 deg out and back), one trial.
name: trapezoid
plane: horizontal
motion:
  type: trapezoid
  segments:
    - {velocity_deg_s: 40, ramp_s: 0.2, hold_s: 0.3}
    - {velocity_deg_s: 0, ramp_s: 0.2, hold_s: 0.3}
    - {velocity_deg_s: -40, ramp_s: 0.2, hold_s: 0.3}
    - {velocity_deg_s: 0, ramp_s: 0.2, hold_s: 0.3}
trials: 100
seed: 1
backend: kinematic
