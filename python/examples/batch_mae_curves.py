#!/usr/bin/python3
"""Example 1: load a batch and plot its six MAE curves.

Usage: /usr/bin/python3 python/examples/batch_mae_curves.py [BATCH_DIR] [--out PNG]
BATCH_DIR defaults to results/ (where `./vorbench batch` writes); the figure goes to
BATCH_DIR/mae_curves.png unless --out says where.
"""
import argparse
import os

import matplotlib

matplotlib.use("Agg")  # a script: files only (a notebook keeps its own backend)
import matplotlib.pyplot as plt  # noqa: E402

import vorbench  # noqa: E402

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("batch", nargs="?", default=os.path.join(vorbench.figures.SOURCE_DIR, "results"))
parser.add_argument("--out", help="where the figure goes (default BATCH/mae_curves.png)")
args = parser.parse_args()

batch = vorbench.Batch(args.batch)
table = batch.table()  # one row per scenario (a pandas DataFrame when pandas is there)
print("scenario  trials  MAE first -> last (deg/s)  ratio  gain last  phase last (deg)")
for i in range(len(table["scenario"])):
    print(f"{table['scenario'][i]:8s}  {table['trials'][i]:6d}  "
          f"{table['mae_first_deg_s'][i]:9.2f} -> {table['mae_last_deg_s'][i]:6.2f}      "
          f"{table['mae_ratio'][i]:5.3f}  {table['gain_last'][i]:9.3f}  "
          f"{table['phase_last_deg'][i]:16.1f}")

fig, ax = plt.subplots(figsize=(8, 4.5))
for run in batch:
    trials = run.trials  # trials.csv (a pandas DataFrame when pandas is there)
    ax.plot(trials["trial"], trials["mae_deg_s"], label=run.summary["scenario"])
ax.set_xlabel("trial")
ax.set_ylabel("MAE of retinal slip (deg/s)")
ax.set_yscale("log")
ax.legend()
ax.grid(alpha=0.3)
out = args.out or os.path.join(args.batch, "mae_curves.png")
fig.savefig(out, dpi=100)
print(f"wrote {out}")

# The batch's own figure (mae_all.png of `vorbench batch`), as a matplotlib figure:
fig = vorbench.figures.batch_mae(batch)
print(f"figures.batch_mae: {len(fig.axes)} panels (MAE, gain, phase)")
