#!/usr/bin/python3
"""Summary of a vorbench batch: one run directory per scenario.

Usage: /usr/bin/python3 results/plot_batch.py BATCH_DIR

Every sub-directory of BATCH_DIR holding any run file (summary.json, trials.csv) is a run. Writes,
atomically, into BATCH_DIR:
  mae_all.png  MAE, gain and phase per trial of all runs, a row each, a line per run (paper
               Fig. 6), with the gain and phase acceptance bands
  summary.md   one row per scenario with first/last MAE, last gain and phase, CF rate first/last,
               real-time factor and the verdict against the science acceptance criteria:
               last gain in [0.9, 1.1]; last phase 180 +- 10 deg; last MAE <= 10% of the first;
               CF rate >= 5 Hz in the first trial and <= 3 Hz in the last.
A broken run (missing or truncated file) is listed in summary.md and on stderr with the file
named; the others are still summarised, and the exit status is then 2.
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import vorbench_results as vr  # noqa: E402

import numpy as np  # noqa: E402

plt = None  # matplotlib.pyplot, imported by main() once the inputs are known to be good


RUN_FILES = ("summary.json", "trials.csv")
GAIN_RANGE = vr.GAIN_BAND
PHASE_TARGET_DEG, PHASE_TOLERANCE_DEG = vr.PHASE_TARGET_DEG, vr.PHASE_TOLERANCE_DEG
MAE_RATIO_MAX = 0.10
CF_FIRST_MIN_HZ, CF_LAST_MAX_HZ = 5.0, 3.0


def failed_criteria(summary):
    """Names of the acceptance criteria the run misses (empty: it passes)."""
    first, last = summary["first"], summary["last"]
    failed = []
    if not GAIN_RANGE[0] <= last["gain"] <= GAIN_RANGE[1]:
        failed.append(f"gain {last['gain']:.3f} outside [{GAIN_RANGE[0]}, {GAIN_RANGE[1]}]")
    if abs(last["phase_deg"] - PHASE_TARGET_DEG) > PHASE_TOLERANCE_DEG:
        failed.append(f"phase {phase_cell(last)} not 180+-10")
    if not last["mae_deg_s"] <= MAE_RATIO_MAX * first["mae_deg_s"]:
        failed.append(f"MAE ratio {mae_ratio(summary):.3f} > {MAE_RATIO_MAX}")
    if not first["cf_rate_hz"] >= CF_FIRST_MIN_HZ:
        failed.append(f"CF first {first['cf_rate_hz']:.2f} < {CF_FIRST_MIN_HZ} Hz")
    if not last["cf_rate_hz"] <= CF_LAST_MAX_HZ:
        failed.append(f"CF last {last['cf_rate_hz']:.2f} > {CF_LAST_MAX_HZ} Hz")
    return failed


def phase_cell(trial):
    """The phase for summary.md, 'n/a' when undefined (gain below vr.MIN_GAIN_FOR_PHASE)."""
    text = vr.phase_text(trial["gain"], trial["phase_deg"])
    return text[:-len(" deg")] if text.endswith(" deg") else text


def mae_ratio(summary):
    first = summary["first"]["mae_deg_s"]
    return summary["last"]["mae_deg_s"] / first if first > 0 else float("inf")


def find_runs(batch_dir):
    runs = []
    for entry in sorted(os.listdir(batch_dir)):
        path = os.path.join(batch_dir, entry)
        if os.path.isdir(path) and any(os.path.exists(os.path.join(path, f)) for f in RUN_FILES):
            runs.append(path)
    return runs


def order_key(run):
    s = run["summary"]
    return (0 if s["plane"] == "horizontal" else 1, s["peak_velocity_deg_s"], s["scenario"])


def mae_all_figure(runs):
    """MAE, gain and phase per trial, a row each, a line per run; the acceptance bands drawn and
    undefined phases (gain < 0.02) left out. Returns the figure."""
    fig, axes = plt.subplots(3, 1, figsize=(9, 11), sharex=True)
    left_out = 0
    for run in runs:
        s, trials = run["summary"], run["trials"]
        style = dict(lw=1.1, ls="-" if s["plane"] == "horizontal" else "--",
                     label=f"{s['scenario']} ({vr.motion_description(s)})")
        line, = axes[0].plot(trials["trial"], trials["mae_deg_s"], **style)
        style["color"] = line.get_color()
        axes[1].plot(trials["trial"], trials["gain"], **style)
        phase = vr.masked_phase(trials["gain"], trials["phase_deg"])
        left_out += int(np.sum(np.isnan(phase)))
        axes[2].plot(trials["trial"], phase, **style)
    vr.draw_gain_band(axes[1])
    vr.draw_phase_band(axes[2])
    axes[0].set_ylabel("MAE of retinal slip (deg/s)")
    axes[0].set_ylim(bottom=0)
    axes[0].set_title("mean absolute error per trial", fontsize=10)
    axes[1].set_ylabel("gain")
    axes[1].set_ylim(bottom=0)
    axes[1].set_title("VOR gain per trial (pass: 0.9-1.1 in the last trial)", fontsize=10)
    axes[2].set_ylabel("phase (deg)")
    axes[2].set_title("VOR phase per trial (pass: 180 +- 10 deg in the last trial)"
                      + (f"; {left_out} trial phase{'s' if left_out > 1 else ''} left out: gain < {vr.MIN_GAIN_FOR_PHASE},"
                         " undefined" if left_out else ""), fontsize=10)
    axes[2].set_xlabel("trial")
    vr.integer_ticks(axes[2])
    for ax, where in zip(axes, ("upper right", "lower right", "lower right")):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc=where, ncol=2)
    fig.suptitle("r-VOR adaptation per trial", fontsize=11)
    fig.tight_layout()
    return fig


def plot_mae_all(runs, path):
    fig = mae_all_figure(runs)
    vr.save_figure(fig, path)
    plt.close(fig)


def summary_markdown(runs, broken):
    def number(v, fmt):
        return "n/a" if v is None else format(v, fmt)

    lines = [
        "# Batch summary",
        "",
        "Pass: last-trial gain in [0.9, 1.1], last-trial phase 180 +- 10 deg, last-trial MAE "
        "<= 10% of the first trial's, CF rate >= 5 Hz in the first trial and <= 3 Hz in the last.",
        "",
        "| scenario | plane | peak (deg/s) | trials | MAE first (deg/s) | MAE last (deg/s) "
        "| MAE ratio | gain last | phase last (deg) | CF first (Hz) | CF last (Hz) "
        "| realtime factor | verdict |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    passed = 0
    for run in runs:
        s = run["summary"]
        first, last = s["first"], s["last"]
        failed = failed_criteria(s)
        passed += not failed
        verdict = "pass" if not failed else "FAIL: " + "; ".join(failed)
        lines.append(
            f"| {s['scenario']} | {s['plane']} | {s['peak_velocity_deg_s']:g} | {s['trials']} "
            f"| {first['mae_deg_s']:.2f} | {last['mae_deg_s']:.2f} | {mae_ratio(s):.3f} "
            f"| {last['gain']:.3f} | {phase_cell(last)} | {first['cf_rate_hz']:.2f} "
            f"| {last['cf_rate_hz']:.2f} | {number(s['realtime_factor'], '.2f')} | {verdict} |")
    for path, message in broken:
        name = os.path.basename(path.rstrip("/"))
        cells = " | ".join(["-"] * 11)
        lines.append(f"| {name} | {cells} | ERROR: {message.replace('|', '/')} |")
    lines += ["", f"{passed} of {len(runs) + len(broken)} scenarios pass.", ""]
    return "\n".join(lines)


def main(argv=None):
    batch_dir = vr.directory_argument(__doc__, "batch_dir",
                                      "a folder of run directories (`vorbench batch --out`)", argv)
    if batch_dir is None:
        return 2
    runs, broken = [], []
    for path in find_runs(batch_dir):
        try:
            summary = vr.read_summary(path)
            runs.append({"dir": path, "summary": summary,
                         "trials": vr.read_trials(path, summary["trials"])})
        except vr.RunDataError as e:
            broken.append((path, str(e)))
    if not runs and not broken:
        print(f"plot_batch.py: error: {batch_dir}: no run directories (sub-folders with "
              "summary.json and trials.csv) in it", file=sys.stderr)
        return 2
    global plt
    plt = vr.pyplot()
    runs.sort(key=order_key)
    if runs:
        plot_mae_all(runs, os.path.join(batch_dir, "mae_all.png"))
    vr.write_text(os.path.join(batch_dir, "summary.md"), summary_markdown(runs, broken))
    for run in runs:
        failed = failed_criteria(run["summary"])
        print(f"{run['summary']['scenario']}: " + ("pass" if not failed else
                                                   "FAIL: " + "; ".join(failed)))
    for _, message in broken:
        print(f"plot_batch.py: error: {message}", file=sys.stderr)
    return 2 if broken else 0


if __name__ == "__main__":
    vr.exit_after(main)
