#!/usr/bin/python3
"""Figures of one vorbench run, after the paper's Fig. 4-7.

Usage: /usr/bin/python3 results/plot_run.py RUN_DIR

Reads RUN_DIR/{summary.json, trials.csv, trace_first.csv, trace_last.csv, spikes_first.csv,
spikes_last.csv, weights_{pfpc,mfvn}_{start,end}.npy[, realtime.csv]} and writes, each atomically:
  mae.png          MAE, gain and phase per trial (Fig. 6 left) with the acceptance bands; the
                   optical-flow slip on the MAE panel when measured; phases of trials with gain
                   below 0.02 (undefined) left out
  last_trial.png   head and eye velocity and the command of the last trial (Fig. 6 right), the
                   stretches with the eye at its joint limit shaded
  weights.png      PF-PC and MF-VN weight maps at the start and the end, in nS (Fig. 5)
  activity.png     spike rasters (MF, GC, IO, PC, VN) and analog head velocity, error and
                   cerebellar output of the first and the last trial (Fig. 4)
  realtime.png     speed, ST_net - RT with the [0, rtgap] ms band, contingency level (Fig. 7);
                   only when realtime.csv exists
Every input is checked before any figure is written; a missing or truncated file is an error
naming it (exit status 2).
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import vorbench_results as vr  # noqa: E402

import numpy as np  # noqa: E402

plt = None  # matplotlib.pyplot, imported by main() once the inputs are known to be good

AGONIST_COLOUR = "tab:blue"
ANTAGONIST_COLOUR = "tab:red"
# The network may run ahead of the robot by at most rtgap: summary.json's rtgap_ms (the paper's
# 85 ms with its stimulus-driven inputs, the technological delay with the sensed ones); runs
# written before it was recorded had 85 ms.
RT_GAP_DEFAULT_MS = 85.0


def describe(summary):
    return (f"{summary['scenario']}: r-VOR, {vr.motion_description(summary)}, "
            f"{summary['backend']} backend")


def load_run(run_dir):
    """Reads and checks every input of the figures; raises vr.RunDataError."""
    j = lambda name: os.path.join(run_dir, name)  # noqa: E731
    run = {"summary": vr.read_summary(run_dir)}
    run["trials"] = vr.read_trials(run_dir, run["summary"]["trials"])
    for part in ("first", "last"):
        run[f"trace_{part}"] = vr.read_trace(j(f"trace_{part}.csv"))
        run[f"spikes_{part}"] = vr.read_spikes(j(f"spikes_{part}.csv"))
    for synapse, shape in (("pfpc", vr.PFPC_SHAPE), ("mfvn", vr.MFVN_SHAPE)):
        for when in ("start", "end"):
            run[f"{synapse}_{when}"] = vr.read_weights(j(f"weights_{synapse}_{when}.npy"), shape)
    run["realtime"] = (vr.read_csv(j("realtime.csv"), vr.REALTIME_COLUMNS)
                       if os.path.exists(j("realtime.csv")) else None)
    return run


def mae_figure(run):
    """MAE, gain and phase per trial, one panel each, trials on a shared axis; the optical-flow
    slip beside the MAE when measured; the share of samples with an eye at its joint limit when
    any trial reached it. Returns the figure."""
    summary, trials = run["summary"], run["trials"]
    k = trials["trial"]
    slip = trials.get("slip_flow_deg_s")
    measured = slip is not None and np.any(np.isfinite(slip))
    limit = trials.get("eye_limit_fraction")
    if limit is not None and not np.any(np.nan_to_num(limit) > 0):
        limit = None  # no trial reached a limit (or the run has no eye columns)
    rows = 4 if limit is not None else 3
    fig, axes = plt.subplots(rows, 1, figsize=(8, 2.6 * rows + 0.6), sharex=True)
    ax = axes[0]
    ax.plot(k, trials["mae_deg_s"], color="black", lw=1.2, label="MAE from the encoders")
    if measured:
        ok = np.isfinite(slip)
        ax.plot(k[ok], slip[ok], "o-", ms=3, lw=0.8, color="tab:green",
                label="retinal slip from optical flow (measured trials)")
    first = trials["mae_deg_s"][0]
    ax.axhline(0.1 * first, color="tab:green", lw=0.8, ls=":",
               label=f"pass: <= 10% of trial 1 ({0.1 * first:.3g} deg/s)")
    ax.set_ylabel("MAE of retinal slip\n|head + eye velocity| (deg/s)")
    ax.set_title("mean absolute error per trial", fontsize=10)
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=8, loc="upper right")
    ax = axes[1]
    vr.draw_gain_band(ax)
    ax.plot(k, trials["gain"], color="tab:blue", lw=1.2, label="gain (eye / head amplitude)")
    ax.axhline(1.0, color="grey", lw=0.5)
    ax.set_ylabel("gain")
    ax.set_title("VOR gain per trial (1 = eye as fast as the head)", fontsize=10)
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=8, loc="lower right")
    ax = axes[2]
    phase = vr.masked_phase(trials["gain"], trials["phase_deg"])
    left_out = int(np.sum(np.isnan(phase)))
    vr.draw_phase_band(ax)
    ax.plot(k, phase, color="tab:purple", lw=1.2,
            label="phase (eye against head)" + (f"; {left_out} trial{'s' if left_out > 1 else ''} left out: gain < "
                                                 f"{vr.MIN_GAIN_FOR_PHASE} (undefined)"
                                                 if left_out else ""))
    ax.set_ylabel("phase (deg)")
    ax.set_title("VOR phase per trial (180 = eye opposite to the head)", fontsize=10)
    ax.legend(fontsize=8, loc="lower right")
    if limit is not None:
        ax = axes[3]
        ax.plot(k, 100.0 * limit, color="tab:orange", lw=1.2,
                label="samples with the eye at its joint limit")
        ax.set_ylabel("at the limit (%)")
        ax.set_title("eye at its joint limit per trial", fontsize=10)
        ax.set_ylim(bottom=0)
        ax.legend(fontsize=8, loc="upper right")
    axes[-1].set_xlabel("trial")
    vr.integer_ticks(axes[-1])
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.suptitle(describe(summary), fontsize=10)
    vr.fixed_layout(fig, left=1.0, right=0.15, bottom=0.58, top=0.63, hgap=0.43)
    return fig


def plot_mae(run, path):
    fig = mae_figure(run)
    vr.save_figure(fig, path)
    plt.close(fig)


def last_trial_figure(run):
    """Head, eye velocity, slip and the command over the last trial, with the stretches where
    the eye stood at its joint limit shaded. Returns the figure."""
    trace, last = run["trace_last"], run["summary"]["last"]
    t = trace["t_s"]
    fig, ax = plt.subplots(figsize=(10.5, 4.5))
    stretches = vr.limit_stretches(t, trace["eye_vel_deg_s"], trace["cerebellar_output_deg_s"])
    at_limit_ms = sum(b - a for a, b in stretches) * 1000.0
    for i, (a, b) in enumerate(stretches):
        ax.axvspan(a, b, color="tab:orange", alpha=0.25, lw=0,
                   label=f"eye at its joint limit (still while commanded), "
                         f"{at_limit_ms:.3g} ms" if i == 0 else None)
    ax.plot(t, trace["head_vel_deg_s"], color="black", lw=1.5, label="head velocity")
    ax.plot(t, trace["cerebellar_output_deg_s"], color="tab:cyan", lw=0.8, ls="--",
            label="eye command (cerebellar output)")
    ax.plot(t, trace["eye_vel_deg_s"], color="tab:blue", lw=1.5, label="eye velocity")
    ax.plot(t, trace["error_deg_s"], color="tab:red", lw=0.8, alpha=0.7,
            label="retinal slip (head + eye)")
    ax.axhline(0.0, color="grey", lw=0.5)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("angular velocity (deg/s)")
    ax.set_title(f"last trial ({run['summary']['trials']}): gain {last['gain']:.3f}, "
                 f"phase {vr.phase_text(last['gain'], last['phase_deg'])}, "
                 f"MAE {last['mae_deg_s']:.3g} deg/s", fontsize=10)
    legend = ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)  # outside
    ax.grid(alpha=0.3)
    fig.suptitle(describe(run["summary"]), fontsize=10)
    # The right margin holds the legend, as wide as its longest label: measured alone (cheap,
    # no ticks), it sits 1% of the axes width right of the axes.
    width = fig.get_size_inches()[0]
    left, pad = 0.85, 0.1
    legend_in = legend.get_window_extent().width / fig.dpi
    right = (0.01 * (width - left) + legend_in + pad) / 1.01
    vr.fixed_layout(fig, left=left, right=right, bottom=0.58, top=0.63)
    return fig


def plot_last_trial(run, path):
    fig = last_trial_figure(run)
    vr.save_figure(fig, path)
    plt.close(fig)


def weights_figure(run):
    """PF-PC and MF-VN weight maps at the start and the end, one scale per synapse. Returns the
    figure."""
    fig, axes = plt.subplots(2, 2, figsize=(11, 8.5))
    rows = (("pfpc", "PF-PC", "GC (parallel fibre)", "PC"), ("mfvn", "MF-VN", "MF", "VN"))
    for r, (synapse, title, pre, post) in enumerate(rows):
        start, end = run[f"{synapse}_start"], run[f"{synapse}_end"]
        vmax = max(float(start.max()), float(end.max()), 1e-12)  # one scale for start and end
        for c, (when, w) in enumerate((("start", start), ("end", end))):
            ax = axes[r][c]
            image = ax.imshow(w, aspect="auto", interpolation="nearest", cmap="viridis",
                              vmin=0.0, vmax=vmax, origin="lower")
            ax.axvline(w.shape[1] / 2 - 0.5, color="white", lw=0.8, ls="--")
            ax.set_title(f"{title} weights, {when} (mean {w.mean():.3g} nS)")
            ax.set_xlabel(f"{post} (0-{w.shape[1] // 2 - 1} agonist, "
                          f"{w.shape[1] // 2}-{w.shape[1] - 1} antagonist)")
            ax.set_ylabel(pre)
            fig.colorbar(image, ax=ax, label="weight (nS)")
    fig.suptitle(describe(run["summary"]))
    vr.fixed_layout(fig, left=0.8, right=0.32, bottom=0.58, top=0.65, hgap=0.79, wgap=1.0)
    return fig


def plot_weights(run, path):
    fig = weights_figure(run)
    vr.save_figure(fig, path)
    plt.close(fig)


def _raster(ax, spikes, population, time_range):
    chosen = spikes["population"] == population
    t, n = spikes["t_s"][chosen], spikes["neuron"][chosen]
    size = vr.POPULATIONS[population]
    if population in ("IO", "PC", "VN"):  # agonist and antagonist halves
        half = size // 2
        for part, colour in ((n < half, AGONIST_COLOUR), (n >= half, ANTAGONIST_COLOUR)):
            ax.plot(t[part], n[part], "|", ms=2, mew=0.6, color=colour, rasterized=True)
    else:
        ax.plot(t, n, "|", ms=1.5 if population == "GC" else 2, mew=0.5, color="black",
                rasterized=True)
    duration = max(time_range[1] - time_range[0], 1e-9)
    ax.set_ylim(-0.5, size - 0.5)
    ax.set_ylabel(f"{population}\n({len(t) / size / duration:.1f} Hz)", fontsize=8)
    ax.tick_params(labelsize=7)


def activity_figure(run):
    """Rasters and analog traces of the first and the last trial. Returns the figure."""
    fig, axes = plt.subplots(8, 2, figsize=(14, 17), sharex="col",
                             gridspec_kw={"height_ratios": [1, 1.4, 1, 1, 1, 1, 1, 1]})
    for c, part in enumerate(("first", "last")):
        trace, spikes = run[f"trace_{part}"], run[f"spikes_{part}"]
        t = trace["t_s"]
        times = np.concatenate([t, spikes["t_s"]])
        time_range = (float(times.min()), float(times.max()))
        for r, population in enumerate(("MF", "GC", "IO", "PC", "VN")):
            _raster(axes[r][c], spikes, population, (float(t.min()), float(t.max())))
        ax = axes[5][c]
        ax.plot(t, trace["head_vel_deg_s"], color="black")
        ax.set_ylabel("head velocity\n(deg/s)", fontsize=8)
        ax = axes[6][c]
        error_line, = ax.plot(t, trace["error_deg_s"], color="tab:purple",
                              label="error (left axis, deg/s)")
        ax.set_ylabel("error (deg/s)", fontsize=8)
        teaching = ax.twinx()
        ag, = teaching.plot(t, trace["io_ag_input"], color=AGONIST_COLOUR, lw=0.8, alpha=0.7,
                            label="IO input, agonist (right axis)")
        ant, = teaching.plot(t, trace["io_ant_input"], color=ANTAGONIST_COLOUR, lw=0.8,
                             alpha=0.7, label="IO input, antagonist (right axis)")
        teaching.set_ylim(-0.05, 1.05)
        teaching.set_ylabel("IO input\n(ag / ant)", fontsize=8)
        teaching.tick_params(labelsize=7)
        teaching.legend(handles=[error_line, ag, ant], loc="upper right", fontsize=6,
                        framealpha=0.8)
        ax = axes[7][c]
        ax.plot(t, trace["cerebellar_output_deg_s"], color="tab:blue")
        ax.set_ylabel("cerebellar output\n(deg/s)", fontsize=8)
        ax.set_xlabel("time (s)")
        ax.set_xlim(*time_range)
        for r in range(5, 8):
            axes[r][c].grid(alpha=0.3)
            axes[r][c].tick_params(labelsize=7)
        number = 1 if part == "first" else run["summary"]["trials"]
        stats = run["summary"][part]
        axes[0][c].set_title(f"{'A) initial' if part == 'first' else 'B) final'} stage: "
                             f"trial {number}, MAE {stats['mae_deg_s']:.3g} deg/s, "
                             f"gain {stats['gain']:.3g}, phase "
                             f"{vr.phase_text(stats['gain'], stats['phase_deg'])}, "
                             f"CF {stats['cf_rate_hz']:.3g} Hz", fontsize=10)
    fig.suptitle(describe(run["summary"]) + "  (blue: agonist, red: antagonist)")
    vr.fixed_layout(fig, left=0.82, right=0.67, bottom=0.54, top=0.9, hgap=0.21, wgap=1.22)
    return fig


def plot_activity(run, path):
    fig = activity_figure(run)
    vr.save_figure(fig, path)
    plt.close(fig)


def realtime_figure(run):
    """Speed, ST_net - RT and the contingency level over the wall clock (realtime runs). Returns
    the figure."""
    rt, summary = run["realtime"], run["summary"]
    gap = summary.get("rtgap_ms") or RT_GAP_DEFAULT_MS
    band = (0.0, gap)
    band_text = f"[0, {vr.significant(gap)}] ms"
    fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
    axes[0].plot(rt["wall_s"], rt["speed"], color="black", lw=1, label="speed")
    axes[0].axhline(1.0, color="grey", lw=0.6, ls="--", label="real time (1)")
    axes[0].legend(loc="upper right", fontsize=8)
    axes[0].set_ylabel("speed (simulated / wall time)")
    axes[1].axhspan(*band, color="tab:green", alpha=0.15, label="allowed " + band_text)
    axes[1].plot(rt["wall_s"], rt["st_net_minus_rt_ms"], color="tab:blue", lw=1,
                 label="ST_net - RT")
    axes[1].set_ylabel("ST_net - RT (ms)")
    inside = np.mean((rt["st_net_minus_rt_ms"] >= band[0])
                     & (rt["st_net_minus_rt_ms"] <= band[1])) * 100.0
    axes[1].set_title(f"{vr.significant(inside)}% of samples within {band_text}", fontsize=9)
    axes[1].legend(loc="upper right", fontsize=8)
    axes[2].step(rt["wall_s"], rt["level"], where="post", color="tab:red", lw=1)
    axes[2].set_ylabel("contingency level")
    axes[2].set_xlabel("wall-clock time (s)")
    levels = np.unique(rt["level"])
    axes[2].set_yticks(np.arange(min(0, levels.min()), max(4, levels.max()) + 1))
    for ax in axes:
        ax.grid(alpha=0.3)
    title = (describe(summary)
             + f", real-time factor {vr.significant(summary['realtime_factor'])}")
    if summary["contingency_percent"] is not None:
        title += "\ntime per contingency level: " + ", ".join(
            f"{i}: {vr.significant(p)}%" for i, p in enumerate(summary["contingency_percent"]))
    fig.suptitle(title, fontsize=10)
    vr.fixed_layout(fig, left=0.75, right=0.15, bottom=0.58, top=0.44 + 0.16 * title.count("\n"),
                    hgap=0.4)
    return fig


def plot_realtime(run, path):
    fig = realtime_figure(run)
    vr.save_figure(fig, path)
    plt.close(fig)


def main(argv=None):
    run_dir = vr.directory_argument(__doc__, "run_dir", "a run directory written by `vorbench run`",
                                    argv)
    if run_dir is None:
        return 2
    try:
        run = load_run(run_dir)
    except vr.RunDataError as e:
        print(f"plot_run.py: error: {e}", file=sys.stderr)
        return 2
    global plt
    plt = vr.pyplot()
    out = lambda name: os.path.join(run_dir, name)  # noqa: E731
    plot_mae(run, out("mae.png"))
    plot_last_trial(run, out("last_trial.png"))
    plot_weights(run, out("weights.png"))
    plot_activity(run, out("activity.png"))
    written = ["mae.png", "last_trial.png", "weights.png", "activity.png"]
    if run["realtime"] is not None:
        plot_realtime(run, out("realtime.png"))
        written.append("realtime.png")
    print(f"plot_run.py: wrote {', '.join(written)} in {run_dir}")
    return 0


if __name__ == "__main__":
    vr.exit_after(main)
