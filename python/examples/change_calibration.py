#!/usr/bin/python3
"""Example 2: run 20 trials, change a calibration constant, run 20 more, compare.

The first 20 trials of h30 are run once and their learned state saved; then two continuations of
20 trials start from that state: one unchanged, one with calibration.teaching_w_nS (the weight of
a teaching spike onto its IO cell) doubled. Same seed, same state: any difference is the constant's.

Usage: /usr/bin/python3 python/examples/change_calibration.py [--trials 20] [--value 0.4]
"""
import argparse
import os
import tempfile

import vorbench

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--scenario", default="h30")
parser.add_argument("--trials", type=int, default=20, help="trials before and after the change")
parser.add_argument("--key", default="calibration.teaching_w_nS")
parser.add_argument("--value", type=float, default=0.4)
args = parser.parse_args()
n = args.trials

first = vorbench.Experiment(args.scenario, trials=2 * n)
first.run_trials(n, callback=lambda m: print(
    f"trial {m['trial']:3d}  MAE {m['mae_deg_s']:6.2f} deg/s  gain {m['gain']:.3f}"))
state = os.path.join(tempfile.mkdtemp(), "state.bin")
first.save_state(state)

unchanged = vorbench.Experiment(args.scenario, trials=2 * n, load_state=state)
changed = vorbench.Experiment(args.scenario, trials=2 * n, load_state=state,
                              overrides={args.key: args.value})
was = unchanged.parameters[args.key]
a = unchanged.run_trials(n)
b = changed.run_trials(n)

print(f"\ntrials {n + 1}-{2 * n} from the state after trial {n}: {args.key} {was:g} vs {args.value:g}")
print("trial  MAE unchanged  MAE changed  gain unchanged  gain changed")
for x, y in zip(a, b):
    print(f"{x['trial']:5d}  {x['mae_deg_s']:13.2f}  {y['mae_deg_s']:11.2f}  "
          f"{x['gain']:14.3f}  {y['gain']:12.3f}")
mean = lambda rows, k: sum(r[k] for r in rows) / len(rows)  # noqa: E731
print(f"mean   {mean(a, 'mae_deg_s'):13.2f}  {mean(b, 'mae_deg_s'):11.2f}  "
      f"{mean(a, 'gain'):14.3f}  {mean(b, 'gain'):12.3f}")
