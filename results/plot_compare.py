#!/usr/bin/python3
"""Overlay figures of a comparison written by `vorbench compare` (run A in black, B in colour).

Usage: /usr/bin/python3 results/plot_compare.py COMPARE_DIR

Reads COMPARE_DIR/{compare.json, compare_trials.csv} and the two run directories compare.json
names, and writes, each atomically:
  compare_mae.png         MAE, gain and phase per trial of A and B, and the MAE difference with
                          its mean +- std band
  compare_last_trial.png  last-trial head and eye velocity and retinal slip of A and B (B shifted
                          by the time alignment), and the aligned eye velocity difference
  compare_weights.png     end-of-run PF-PC and MF-VN weight histograms of A and B and the maps of
                          B - A (only when both runs have a network)
  compare_slip.png        optical-flow slip per trial of A and B (only when both measured it)
A missing or malformed input is an error naming the file (exit status 2).
"""

import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import vorbench_results as vr  # noqa: E402

import numpy as np  # noqa: E402

plt = None
A_COLOUR, B_COLOUR = "black", "tab:orange"
DIFF_COLUMNS = ["trial", "mae_a_deg_s", "mae_b_deg_s", "d_mae_deg_s", "gain_a", "gain_b", "d_gain",
                "phase_a_deg", "phase_b_deg", "d_phase_deg", "cf_a_hz", "cf_b_hz", "d_cf_rate_hz",
                "slip_flow_a_deg_s", "slip_flow_b_deg_s", "d_slip_flow_deg_s"]


def load(compare_dir):
    path = os.path.join(compare_dir, "compare.json")
    if not os.path.isfile(path):
        raise vr.RunDataError(f"{path}: missing (run `vorbench compare` first)")
    try:
        with open(path, "r", encoding="utf-8") as f:
            meta = json.load(f)
    except json.JSONDecodeError as e:
        raise vr.RunDataError(f"{path}:{e.lineno}: not valid JSON ({e.msg})") from None
    for key in ("a", "b", "last_trial", "mae_deg_s"):
        if key not in meta:
            raise vr.RunDataError(f"{path}: missing key '{key}'")
    trials = vr.read_csv(os.path.join(compare_dir, "compare_trials.csv"), DIFF_COLUMNS[:1],
                         DIFF_COLUMNS[1:])
    data = {"meta": meta, "trials": trials}
    for side in ("a", "b"):
        run_dir = meta[side]["dir"]
        # A recorded session has no network: its output and IO-input columns may be empty.
        data[f"trace_{side}"] = vr.read_csv(os.path.join(run_dir, "trace_last.csv"),
                                            vr.TRACE_COLUMNS[:4],
                                            vr.TRACE_COLUMNS[4:] + vr.TRACE_OPTIONAL_COLUMNS)
        if meta["a"]["network"] and meta["b"]["network"]:
            for synapse, shape in (("pfpc", vr.PFPC_SHAPE), ("mfvn", vr.MFVN_SHAPE)):
                data[f"{synapse}_{side}"] = vr.read_weights(
                    os.path.join(run_dir, f"weights_{synapse}_end.npy"), shape)
    return data


def number(value, spec):
    """A JSON number (null when not measured) for a title."""
    return "n/a" if value is None else format(value, spec)


def label(meta, side):
    run = meta[side]
    what = run["backend"] or "?"
    if run["source"] != "run":
        what = f"recorded ({run['source']})"
    seed = f", seed {run['seed']}" if run["seed"] else ""
    return f"{side.upper()}: {what}{seed}"


def title(meta):
    a = meta["a"]
    partial = "  [PARTIAL]" if meta["partial"] else ""
    return (f"{a['scenario']}: r-VOR, {vr.motion_description(a)}; {label(meta, 'a')} vs "
            f"{label(meta, 'b')}{partial}")


def plot_mae(data, path):
    meta, t = data["meta"], data["trials"]
    fig, axes = plt.subplots(2, 2, figsize=(12, 8), sharex=True)
    for ax, (column, name) in zip(axes.flat, (("mae", "MAE (deg/s)"), ("gain", "gain"),
                                              ("phase", "phase (deg)"))):
        suffix = "_deg_s" if column == "mae" else "_deg" if column == "phase" else ""
        ya, yb = t[f"{column}_a{suffix}"], t[f"{column}_b{suffix}"]
        if column == "phase":  # undefined where the gain is below vr.MIN_GAIN_FOR_PHASE
            ya, yb = vr.masked_phase(t["gain_a"], ya), vr.masked_phase(t["gain_b"], yb)
            ax.set_title(vr.PHASE_MASK_NOTE, fontsize=9)
        ax.plot(t["trial"], ya, color=A_COLOUR, lw=1.2, label=label(meta, "a"))
        ax.plot(t["trial"], yb, color=B_COLOUR, lw=1.2, ls="--", label=label(meta, "b"))
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    ax = axes[1][1]
    d, stats = t["d_mae_deg_s"], meta["mae_deg_s"]
    ax.plot(t["trial"], d, color="tab:purple", lw=1)
    if stats["n"]:
        ax.axhline(stats["mean"], color="tab:purple", lw=0.8, ls=":")
        ax.axhspan(stats["mean"] - stats["std"], stats["mean"] + stats["std"], color="tab:purple",
                   alpha=0.15)
        ax.set_title(f"MAE difference B - A: {stats['mean']:.4g} ± {stats['std']:.4g} deg/s",
                     fontsize=10)
    ax.axhline(0, color="grey", lw=0.5)
    ax.set_ylabel("MAE B - A (deg/s)")
    ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("trial")
        vr.integer_ticks(ax)
    vr.finish_figure(fig, path, title(meta))


def aligned(trace, t_grid, period_s, shift_s, column):
    """B's column at A's times + shift, treating one trial as one period."""
    t = trace["t_s"]
    tt = np.concatenate([t, [t[0] + period_s]])
    yy = np.concatenate([trace[column], [trace[column][0]]])
    u = np.mod(t_grid + shift_s - t[0], period_s) + t[0]
    return np.interp(u, tt, yy)


def plot_last_trial(data, path):
    meta, lt = data["meta"], data["meta"]["last_trial"]
    ta, tb = data["trace_a"], data["trace_b"]
    period = vr.trial_seconds(meta["a"])
    shift = (lt["head_lag_ms"] or 0.0) * 1e-3 if lt["available"] else 0.0
    t = ta["t_s"]
    fig, axes = plt.subplots(3, 1, figsize=(10, 10), sharex=True)
    for ax, column, name, colours in (
            (axes[0], "head_vel_deg_s", "head velocity", ("black", "tab:grey")),
            (axes[0], "eye_vel_deg_s", "eye velocity", ("tab:blue", "tab:orange")),
            (axes[1], "error_deg_s", "retinal slip", ("tab:red", "tab:green"))):
        b = aligned(tb, t, period, shift, column)
        ax.plot(t, ta[column], color=colours[0], lw=1.3, label=f"{name}, A")
        ax.plot(t, b, color=colours[1], lw=1.3, ls="--", label=f"{name}, B (aligned)")
    axes[0].set_ylabel("angular velocity (deg/s)")
    axes[0].set_title(f"last trial; B shifted by its head lag {number(lt['head_lag_ms'], '.3g')} ms",
                      fontsize=10)
    axes[1].set_ylabel("head + eye (deg/s)")
    d = aligned(tb, t, period, shift, "eye_vel_deg_s") - ta["eye_vel_deg_s"]
    axes[2].plot(t, d, color="tab:purple", lw=1)
    axes[2].axhline(0, color="grey", lw=0.5)
    axes[2].set_ylabel("eye velocity B - A (deg/s)")
    if lt["available"]:
        axes[2].set_title(
            f"eye: B lags A by {number(lt['eye_lag_ms'], '.3g')} ms, amplitude ratio "
            f"{number(lt['eye_amplitude_ratio'], '.4g')}, RMS difference "
            f"{number(lt['rms_eye_deg_s'], '.3g')} deg/s", fontsize=10)
    axes[2].set_xlabel("time in trial (s)")
    for ax in axes:
        ax.grid(alpha=0.3)
    for ax in axes[:2]:
        ax.legend(fontsize=8, loc="upper right")
    vr.finish_figure(fig, path, title(meta))


def plot_weights(data, path):
    meta = data["meta"]
    fig, axes = plt.subplots(2, 2, figsize=(12, 9))
    for r, (synapse, name) in enumerate((("pfpc", "PF-PC"), ("mfvn", "MF-VN"))):
        a, b = data[f"{synapse}_a"], data[f"{synapse}_b"]
        stats = meta[f"weights_{synapse}_nS"]["end"]
        ax = axes[r][0]
        low, top = min(float(a.min()), float(b.min())), max(float(a.max()), float(b.max()))
        bins = np.linspace(low, max(top, low + 1e-9), 80)
        ax.hist(b.ravel(), bins=bins, color=B_COLOUR, alpha=0.6, label=label(meta, "b"))
        ax.hist(a.ravel(), bins=bins, color=A_COLOUR, histtype="step", lw=1.2,
                label=label(meta, "a"))
        ax.set_yscale("log")
        ax.set_xlabel(f"{name} weight at the end (nS)")
        ax.set_ylabel("synapses")
        ax.legend(fontsize=8)
        ax.set_title(f"{name} weight distributions", fontsize=10)
        ax = axes[r][1]
        diff = b.astype(float) - a.astype(float)
        span = max(float(np.abs(diff).max()), 1e-9)
        image = ax.imshow(diff, aspect="auto", interpolation="nearest", cmap="coolwarm",
                          vmin=-span, vmax=span, origin="lower")
        fig.colorbar(image, ax=ax, label="B - A (nS)")
        ax.set_title(f"{name} B - A: {number(stats['mean'], '.4g')} ± "
                     f"{number(stats['std'], '.4g')} nS", fontsize=10)
        ax.set_xlabel("PC" if synapse == "pfpc" else "VN")
        ax.set_ylabel("GC" if synapse == "pfpc" else "MF")
    vr.finish_figure(fig, path, title(meta))


def plot_slip(data, path):
    meta, t = data["meta"], data["trials"]
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for side, colour, style in (("a", A_COLOUR, "o-"), ("b", B_COLOUR, "s--")):
        y = t[f"slip_flow_{side}_deg_s"]
        ok = np.isfinite(y)
        ax.plot(t["trial"][ok], y[ok], style, ms=3, color=colour, label=label(meta, side))
    ax.set_xlabel("trial")
    ax.set_ylabel("retinal slip from optical flow (deg/s)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    vr.finish_figure(fig, path, title(meta))


def main(argv=None):
    compare_dir = vr.directory_argument(__doc__, "compare_dir",
                                        "a folder written by `vorbench compare`", argv)
    try:
        data = load(compare_dir) if compare_dir is not None else None
    except vr.RunDataError as e:
        print(f"plot_compare.py: error: {e}", file=sys.stderr)
        data = None
    if data is None:
        return 2
    global plt
    plt = vr.pyplot()
    t = data["trials"]
    slip = all(np.any(np.isfinite(t[f"slip_flow_{s}_deg_s"])) for s in ("a", "b"))
    figures = [("compare_mae.png", plot_mae, True),
               ("compare_last_trial.png", plot_last_trial, True),
               ("compare_weights.png", plot_weights, "pfpc_a" in data),
               ("compare_slip.png", plot_slip, slip)]
    written = [name for name, draw, wanted in figures
               if wanted and draw(data, os.path.join(compare_dir, name)) is None]
    print(f"plot_compare.py: wrote {', '.join(written)} in {compare_dir}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
