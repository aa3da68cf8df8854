#!/usr/bin/python3
"""Bode figure of a vorbench frequency sweep: the VOR's gain and phase against frequency.

Usage: /usr/bin/python3 results/plot_bode.py SWEEP_DIR

Reads SWEEP_DIR/bode.csv (`vorbench sweep-frequency --out SWEEP_DIR`) and writes, atomically,
SWEEP_DIR/bode.png: gain (eye / head, +- its sd over the measured trials) and the eye's phase lead
over the ideal compensatory eye (phase - 180 deg) against log frequency, a line per condition
(untrained, each state), the ideal gain 1 and lead 0 drawn; points whose peak velocity the neck's
range lowered are hollow. Phase is left out where the gain is below the phase threshold
(undefined). A missing or malformed file is reported naming it, and the exit status is 2.
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import vorbench_results as vr  # noqa: E402

import numpy as np  # noqa: E402

BODE_COLUMNS = ["condition", "state", "frequency_hz", "peak_velocity_deg_s", "peak_lowered",
                "head_amplitude_deg", "settle_trials", "measured_trials", "gain", "gain_sd",
                "phase_deg", "eye_lead_deg", "gain_last", "phase_last_deg", "run_dir"]


def read_bode(directory):
    return vr.read_csv(os.path.join(directory, "bode.csv"), BODE_COLUMNS,
                       text_columns=("condition", "state", "run_dir"))


def plot(data, path, title):
    plt = vr.pyplot()
    fig, (ax_gain, ax_phase) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    conditions = list(dict.fromkeys(data["condition"]))
    for n, condition in enumerate(conditions):
        sel = data["condition"] == condition
        f, gain, sd = data["frequency_hz"][sel], data["gain"][sel], data["gain_sd"][sel]
        lead = np.where(gain >= vr.MIN_GAIN_FOR_PHASE, data["eye_lead_deg"][sel], np.nan)
        lowered = data["peak_lowered"][sel] > 0
        colour = f"C{n}"
        ax_gain.errorbar(f, gain, yerr=sd, color=colour, marker="o", ms=5, capsize=3,
                         label=condition, mfc="white" if np.all(lowered) else colour)
        ax_phase.plot(f, lead, color=colour, marker="o", ms=5, label=condition)
        if np.any(lowered):
            ax_gain.plot(f[lowered], gain[lowered], "o", ms=8, mfc="none", mec="k", lw=0,
                         label="peak lowered (neck)" if n == 0 else None)
    ax_gain.axhline(1.0, color="0.5", ls="--", lw=0.8)
    ax_phase.axhline(0.0, color="0.5", ls="--", lw=0.8)
    ax_gain.set_xscale("log")
    ax_gain.set_ylabel("gain (eye / head)")
    ax_gain.legend(fontsize=8)
    ax_phase.set_ylabel("eye lead over compensatory (deg)")
    ax_phase.set_xlabel("frequency (Hz)")
    ax_phase.text(0.01, 0.02, vr.PHASE_MASK_NOTE, transform=ax_phase.transAxes, fontsize=7,
                  color="0.4")
    vr.finish_figure(fig, path, title)


def main(argv=None):
    directory = vr.directory_argument(__doc__, "sweep_dir",
                                      "a folder written by `vorbench sweep-frequency --out`", argv)
    if directory is None:
        return 2
    try:
        data = read_bode(directory)
    except vr.RunDataError as e:
        print(f"plot_bode.py: error: {e}", file=sys.stderr)
        return 2
    name = os.path.basename(os.path.abspath(directory))
    plot(data, os.path.join(directory, "bode.png"), f"VOR frequency response ({name})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
