#!/usr/bin/python3
"""Figure of a vorbench paradigm: gain per trial across its blocks.

Usage: /usr/bin/python3 results/plot_paradigm.py PARADIGM_DIR

Reads PARADIGM_DIR/paradigm.csv (`vorbench paradigm --out PARADIGM_DIR`) and each block's
trials.csv (its run_dir column), and writes, atomically, PARADIGM_DIR/paradigm.png: the gain per
trial of the whole learning history with the gain each block's visual world demands (G, a step
line), the criterion band |gain - G| <= criterion around it (paradigm.csv's criterion column,
unless --criterion) and the block boundaries; below it the climbing-fibre rate
per trial. A missing or malformed file is reported naming it, and the exit status is 2.
"""

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import vorbench_results as vr  # noqa: E402

import numpy as np  # noqa: E402

PARADIGM_COLUMNS = [
    "block", "name", "run_dir", "first_trial", "trials", "visual_gain", "dark", "learning",
    "frequency_hz", "peak_velocity_deg_s", "gain_first", "gain_last", "trials_to_criterion",
    "min_abs_gain_error", "mean_abs_gain_error", "cf_first_hz", "cf_last_hz",
    "mean_pfpc_last_nS", "mean_mfvn_last_nS", "exposure_of", "savings_ttc_ratio",
    "savings_error_ratio", "criterion"]
EMPTY_ALLOWED = ["frequency_hz", "peak_velocity_deg_s", "trials_to_criterion", "exposure_of",
                 "savings_ttc_ratio", "savings_error_ratio"]


def read_paradigm(directory):
    path = os.path.join(directory, "paradigm.csv")
    lines = vr._read_lines(path)
    if lines[0].split(",") != PARADIGM_COLUMNS:
        raise vr.RunDataError(f"{path}:1: header is '{lines[0]}', expected "
                              f"'{','.join(PARADIGM_COLUMNS)}'")
    blocks = []
    for number, line in enumerate(lines[1:], start=2):
        fields = line.split(",")
        if len(fields) != len(PARADIGM_COLUMNS):
            raise vr.RunDataError(f"{path}:{number}: {len(fields)} fields, expected "
                                  f"{len(PARADIGM_COLUMNS)}")
        row = dict(zip(PARADIGM_COLUMNS, fields))
        for key in PARADIGM_COLUMNS:
            if key in ("name", "run_dir"):
                continue
            if row[key] == "" and key in EMPTY_ALLOWED:
                row[key] = None
                continue
            try:
                row[key] = float(row[key])
            except ValueError:
                raise vr.RunDataError(f"{path}:{number}: column '{key}' has '{row[key]}', not a "
                                      "number") from None
        row["data"] = vr.read_trials(os.path.join(directory, row["run_dir"]))
        blocks.append(row)
    if not blocks:
        raise vr.RunDataError(f"{path}: no blocks after the header")
    return blocks


def plot(blocks, path, title, criterion):
    plt = vr.pyplot()
    fig, (ax_gain, ax_cf) = plt.subplots(2, 1, figsize=(11, 6.5), sharex=True,
                                         gridspec_kw={"height_ratios": [3, 1.3]})
    for i, b in enumerate(blocks):
        d = b["data"]
        trial, gain = d["trial"], d["gain"]
        g = b["visual_gain"]
        lo, hi = trial[0] - 0.5, trial[-1] + 0.5
        ax_gain.fill_between([lo, hi], g - criterion, g + criterion, color="tab:green",
                             alpha=0.15, lw=0, label="criterion" if i == 0 else None)
        ax_gain.plot([lo, hi], [g, g], color="tab:green", lw=2, label="G (demanded)" if i == 0
                     else None)
        ax_gain.plot(trial, gain, color="tab:blue", lw=1, label="gain" if i == 0 else None)
        ax_cf.plot(trial, d["cf_rate_hz"], color="tab:red", lw=1)
        for ax in (ax_gain, ax_cf):
            ax.axvline(lo, color="0.6", lw=0.8, ls=":")
        label = b["name"] + (" (dark)" if b["dark"] else "") + \
            ("" if b["learning"] else " (no learning)")
        ttc = b["trials_to_criterion"]
        label += f"\nG {g:g}: " + (f"criterion at {int(ttc)}" if ttc else "not reached")
        ax_gain.text((lo + hi) / 2, 1.01, label, transform=ax_gain.get_xaxis_transform(),
                     ha="center", va="bottom", fontsize=8)
    ax_gain.set_ylabel("VOR gain (eye / head)")
    ax_gain.legend(loc="lower right", fontsize=8)
    ax_cf.set_ylabel("CF rate (Hz)")
    ax_cf.set_xlabel("trial")
    vr.integer_ticks(ax_cf)
    vr.finish_figure(fig, path, title + "\n")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[1])
    parser.add_argument("paradigm_dir", help="a folder written by `vorbench paradigm --out`")
    parser.add_argument("--criterion", type=float, default=None)
    args = parser.parse_args(argv)
    if not os.path.isdir(args.paradigm_dir):
        print(f"plot_paradigm.py: error: {args.paradigm_dir}: not a directory", file=sys.stderr)
        return 2
    try:
        blocks = read_paradigm(args.paradigm_dir)
    except vr.RunDataError as e:
        print(f"plot_paradigm.py: error: {e}", file=sys.stderr)
        return 2
    criterion = args.criterion if args.criterion is not None else blocks[0]["criterion"]
    name = os.path.basename(os.path.abspath(args.paradigm_dir))
    plot(blocks, os.path.join(args.paradigm_dir, "paradigm.png"), f"paradigm {name}", criterion)
    return 0


if __name__ == "__main__":
    sys.exit(main())
