#!/usr/bin/python3
"""Aggregates of a vorbench sweep over its seeds, and its figures.

Usage: /usr/bin/python3 results/plot_sweep.py SWEEP_DIR

Reads SWEEP_DIR/sweep.csv (written by `vorbench sweep report`: one row per run, its status, the
swept keys, the seed and the run's metrics) and writes, atomically, into SWEEP_DIR:
  sweep.md           per scenario and parameter point: the seeds done, mean, std, min and max of
                     each metric and the pass fraction of the science acceptance (the criteria of
                     plot_batch.py); then the runs that are not complete (not in the aggregates)
  sweep_METRIC.png   for one swept key (or a zip): METRIC against it, the mean over seeds with a
                     min-max band and each seed's point; for two swept keys: a heatmap of the
                     mean; one panel per scenario. More keys: the table only.
Paradigm lines (a SPEC's paradigms:) are in sweep.csv with the paradigm's name and no metrics;
their blocks are in SWEEP_DIR/sweep_paradigms.csv (a row per block), which adds to sweep.md a
section per paradigm (per point and block, over the seeds done: mean, std, min and max of the
last gain, the last MAE and the trials to criterion, and how many seeds reached it) and writes
  sweep_paradigm_gain.png  per paradigm: each block's last gain, the mean over seeds with a
                     min-max band, one line per parameter point, the blocks' visual gain dashed.
"""

import csv
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import vorbench_results as vr  # noqa: E402
import plot_batch  # noqa: E402

FIXED = ["index", "scenario", "status", "seed"]
METRICS = ["mae_first_deg_s", "mae_last_deg_s", "mae_ratio", "gain_last", "phase_last_deg",
           "cf_first_hz", "cf_last_hz"]
TAIL = ["config_hash", "run_dir"]
PARADIGM_COLUMNS = ["block", "block_name", "trials", "visual_gain", "gain_last", "mae_last_deg_s",
                    "trials_to_criterion", "criterion", "run_dir"]
FIGURE_METRICS = [("mae_ratio", "MAE ratio (last / first trial)"), ("gain_last", "gain, last trial"),
                  ("cf_last_hz", "CF rate, last trial (Hz)")]


def read_sweep(directory):
    path = os.path.join(directory, "sweep.csv")
    if not os.path.isfile(path):
        raise vr.RunDataError(f"{path}: missing (run `vorbench sweep report {directory}`)")
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    fixed = FIXED[:2] + ["paradigm"] + FIXED[2:] if rows and rows[0][2:3] == ["paradigm"] else FIXED
    if not rows or rows[0][:len(fixed)] != fixed or rows[0][-9:] != METRICS + TAIL:
        raise vr.RunDataError(f"{path}:1: not a sweep.csv header (write it again with "
                              "`vorbench sweep report`)")
    header = rows[0]
    keys = header[len(fixed):-9]
    runs = []
    for n, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise vr.RunDataError(f"{path}:{n}: {len(row)} fields, the header has {len(header)}")
        run = dict(zip(header, row))
        run.setdefault("paradigm", "")
        if run["status"] == "done" and not run["paradigm"]:
            try:
                for m in METRICS:
                    run[m] = float(run[m]) if run[m] != "" else math.nan
            except ValueError:
                raise vr.RunDataError(f"{path}:{n}: a metric is not a number") from None
        runs.append(run)
    return keys, runs


def passes(run):
    summary = {"first": {"mae_deg_s": run["mae_first_deg_s"], "cf_rate_hz": run["cf_first_hz"],
                         "gain": math.nan, "phase_deg": math.nan},
               "last": {"mae_deg_s": run["mae_last_deg_s"], "gain": run["gain_last"],
                        "phase_deg": run["phase_last_deg"], "cf_rate_hz": run["cf_last_hz"]}}
    return not plot_batch.failed_criteria(summary)


def numeric(values):
    try:
        return [float(v) for v in values]
    except ValueError:
        return None


def ordered(values):
    """The distinct values in order: numerically when they are all numbers, else as first seen."""
    distinct = list(dict.fromkeys(values))
    as_numbers = numeric(distinct)
    if as_numbers is not None:
        distinct = [v for _, v in sorted(zip(as_numbers, distinct))]
    return distinct


def stats(values):
    values = [v for v in values if not math.isnan(v)]
    if not values:
        return None
    mean = sum(values) / len(values)
    std = math.sqrt(sum((v - mean) ** 2 for v in values) / (len(values) - 1)) if len(values) > 1 else 0.0
    return mean, std, min(values), max(values)


def groups(keys, runs):
    """(scenario, point) -> the complete runs, in the order of the sweep."""
    out = {}
    for run in runs:
        if run["status"] == "done" and not run["paradigm"]:
            out.setdefault((run["scenario"], tuple(run[k] for k in keys)), []).append(run)
    return out


def cell(s, digits=3):
    return "n/a" if s is None else f"{s[0]:.{digits}g} +- {s[1]:.2g} [{s[2]:.{digits}g}, {s[3]:.{digits}g}]"


def read_paradigm_blocks(directory, keys):
    """sweep_paradigms.csv's rows (dicts; numbers as floats, NaN where empty), or [] without it."""
    path = os.path.join(directory, "sweep_paradigms.csv")
    if not os.path.isfile(path):
        return []
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    expected = ["index", "paradigm", "seed"] + keys + PARADIGM_COLUMNS
    if not rows or rows[0] != expected:
        raise vr.RunDataError(f"{path}:1: not a sweep_paradigms.csv header for this sweep's keys "
                              "(write it again with `vorbench sweep report`)")
    blocks = []
    for n, row in enumerate(rows[1:], start=2):
        if len(row) != len(expected):
            raise vr.RunDataError(f"{path}:{n}: {len(row)} fields, the header has {len(expected)}")
        b = dict(zip(expected, row))
        try:
            for c in ("block", "trials", "visual_gain", "gain_last", "mae_last_deg_s",
                      "trials_to_criterion", "criterion"):
                b[c] = float(b[c]) if b[c] != "" else math.nan
        except ValueError:
            raise vr.RunDataError(f"{path}:{n}: a number is not a number") from None
        blocks.append(b)
    return blocks


def paradigm_groups(keys, blocks):
    """paradigm -> point -> block number -> the rows of the seeds done, in sweep order."""
    out = {}
    for b in blocks:
        out.setdefault(b["paradigm"], {}).setdefault(tuple(b[k] for k in keys), {}).setdefault(
            int(b["block"]), []).append(b)
    return out


def paradigm_markdown(keys, blocks):
    lines = []
    for paradigm, points in paradigm_groups(keys, blocks).items():
        lines += ["", f"## Paradigm {paradigm}", "",
                  "Per point and block, over the seeds done: mean +- std [min, max] of the block's "
                  "last gain and last MAE, and of the trials to criterion over the seeds that "
                  "reached it (reached: how many did).", ""]
        cols = keys + ["block", "G", "trials", "seeds", "gain last", "MAE last (deg/s)",
                       "trials to criterion", "reached"]
        lines.append("| " + " | ".join(cols) + " |")
        lines.append("|" + "---|" * len(cols))
        for point, by_block in points.items():
            for number, members in by_block.items():
                first = members[0]
                ttc = [m["trials_to_criterion"] for m in members]
                cells = list(point) + [f"{number} {first['block_name']}", f"{first['visual_gain']:g}",
                                       f"{first['trials']:g}", str(len(members)),
                                       cell(stats([m["gain_last"] for m in members])),
                                       cell(stats([m["mae_last_deg_s"] for m in members])),
                                       cell(stats(ttc)),
                                       f"{sum(not math.isnan(t) for t in ttc)}/{len(members)}"]
                lines.append("| " + " | ".join(cells) + " |")
    return lines


def paradigm_figure(directory, keys, blocks, name):
    """sweep_paradigm_gain.png: each paradigm's last gain per block over seeds; its file name."""
    groups_ = paradigm_groups(keys, blocks)
    if not groups_:
        return []
    plt = vr.pyplot()
    fig, axes = plt.subplots(1, len(groups_), figsize=(5.0 * len(groups_), 3.8), squeeze=False)
    for ax, (paradigm, points) in zip(axes[0], groups_.items()):
        for i, (point, by_block) in enumerate(points.items()):
            numbers = sorted(by_block)
            s = [stats([m["gain_last"] for m in by_block[n]]) for n in numbers]
            label = ", ".join(f"{k.rsplit('.', 1)[-1]}={v}" for k, v in zip(keys, point)) or "all"
            color = f"C{i % 10}"
            ax.fill_between(numbers, [x[2] for x in s], [x[3] for x in s], alpha=0.2, color=color,
                            lw=0)
            ax.plot(numbers, [x[0] for x in s], "o-", color=color, label=label)
            for n in numbers:
                for m in by_block[n]:
                    ax.plot(n, m["gain_last"], ".", color="0.4", ms=4)
        first_point = next(iter(points.values()))
        numbers = sorted(first_point)
        ax.plot(numbers, [first_point[n][0]["visual_gain"] for n in numbers], "k--", lw=1,
                label="visual gain G")
        ax.set_xticks(numbers, [f"{n} {first_point[n][0]['block_name']}" for n in numbers],
                      fontsize=7)
        ax.set_xlabel("block")
        ax.set_ylabel("gain, last trial of the block")
        ax.set_title(f"{paradigm}: mean, min-max over seeds", fontsize=9)
        ax.legend(fontsize=7)
    path = os.path.join(directory, "sweep_paradigm_gain.png")
    vr.finish_figure(fig, path, f"sweep {name}: paradigm gain per block")
    return [os.path.basename(path)]


def markdown(keys, runs, name, blocks=()):
    g = groups(keys, runs)
    lines = [f"# Sweep {name}", "", f"{sum(r['status'] == 'done' for r in runs)} of {len(runs)} "
             "runs complete."]
    if any(not r["paradigm"] for r in runs):  # the scenarios' runs (not a paradigms-only SPEC)
        lines[-1] += (" Per scenario and point, over the seeds done: mean +- std [min, max]; "
                      "pass: the fraction of seeds meeting the science acceptance (last gain "
                      "0.9-1.1, last phase 180 +- 10 deg, MAE ratio <= 0.10, CF >= 5 Hz first and "
                      "<= 3 Hz last).")
        lines.append("")
        cols = ["scenario"] + keys + ["seeds", "MAE ratio", "gain last", "phase last (deg)",
                                      "CF last (Hz)", "pass"]
        lines.append("| " + " | ".join(cols) + " |")
        lines.append("|" + "---|" * len(cols))
        for (scenario, point), members in g.items():
            cells = [scenario] + list(point) + [str(len(members))]
            for m in ("mae_ratio", "gain_last", "phase_last_deg", "cf_last_hz"):
                cells.append(cell(stats([r[m] for r in members])))
            cells.append(f"{sum(passes(r) for r in members) / len(members):.2f}")
            lines.append("| " + " | ".join(cells) + " |")
    lines += paradigm_markdown(keys, blocks)
    rest = [r for r in runs if r["status"] != "done"]
    lines += ["", f"## Not complete ({len(rest)})", ""]
    lines += [f"- {r['run_dir']}: {r['status']}" for r in rest] or ["none"]
    return "\n".join(lines) + "\n"


def figures(directory, keys, runs, name):
    """sweep_METRIC.png per figure metric; the file names written."""
    done = [r for r in runs if r["status"] == "done" and not r["paradigm"]]
    if not done or len(keys) == 0 or len(keys) > 2:
        return []
    plt = vr.pyplot()
    scenarios = list(dict.fromkeys(r["scenario"] for r in done))
    written = []
    zipped_1d = len(keys) == 2 and all(
        len({r[keys[0]] for r in done if r[keys[1]] == v}) == 1 for v in {r[keys[1]] for r in done})
    for metric, label in FIGURE_METRICS:
        fig, axes = plt.subplots(1, len(scenarios), figsize=(4.2 * len(scenarios), 3.6),
                                 squeeze=False)
        for ax, scenario in zip(axes[0], scenarios):
            mine = [r for r in done if r["scenario"] == scenario]
            if len(keys) == 1 or zipped_1d:
                xs = ordered([r[keys[0]] for r in mine])
                positions = numeric(xs) or list(range(len(xs)))
                mean, lo, hi = [], [], []
                for x in xs:
                    s = stats([r[metric] for r in mine if r[keys[0]] == x])
                    mean.append(s[0] if s else math.nan)
                    lo.append(s[2] if s else math.nan)
                    hi.append(s[3] if s else math.nan)
                ax.fill_between(positions, lo, hi, alpha=0.2, color="tab:blue", lw=0,
                                label="min-max over seeds")
                ax.plot(positions, mean, "o-", color="tab:blue", label="mean")
                for r in mine:
                    ax.plot(positions[xs.index(r[keys[0]])], r[metric], ".", color="0.4", ms=4)
                if numeric(xs) is None:
                    ax.set_xticks(positions, xs)
                ax.set_xlabel(keys[0] if not zipped_1d else f"{keys[0]} (with {keys[1]})")
                ax.set_ylabel(label)
                ax.legend(fontsize=7)
            else:
                xs = ordered([r[keys[0]] for r in mine])
                ys = ordered([r[keys[1]] for r in mine])
                grid = [[math.nan] * len(xs) for _ in ys]
                for i, y in enumerate(ys):
                    for j, x in enumerate(xs):
                        s = stats([r[metric] for r in mine if r[keys[0]] == x and r[keys[1]] == y])
                        grid[i][j] = s[0] if s else math.nan
                image = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis")
                for i in range(len(ys)):
                    for j in range(len(xs)):
                        if not math.isnan(grid[i][j]):
                            ax.text(j, i, f"{grid[i][j]:.3g}", ha="center", va="center",
                                    fontsize=7, color="w")
                ax.set_xticks(range(len(xs)), xs, fontsize=7)
                ax.set_yticks(range(len(ys)), ys, fontsize=7)
                ax.set_xlabel(keys[0], fontsize=8)
                ax.set_ylabel(keys[1], fontsize=8)
                fig.colorbar(image, ax=ax, label=f"{label}, mean over seeds")
            ax.set_title(scenario, fontsize=9)
        path = os.path.join(directory, f"sweep_{metric}.png")
        vr.finish_figure(fig, path, f"sweep {name}: {label}")
        written.append(os.path.basename(path))
    return written


def main(argv=None):
    directory = vr.directory_argument(__doc__, "sweep_dir", "a folder written by `vorbench sweep`",
                                      argv)
    if directory is None:
        return 2
    try:
        keys, runs = read_sweep(directory)
        blocks = read_paradigm_blocks(directory, keys)
    except vr.RunDataError as e:
        print(f"plot_sweep.py: error: {e}", file=sys.stderr)
        return 2
    name = os.path.basename(os.path.abspath(directory))
    vr.write_text(os.path.join(directory, "sweep.md"), markdown(keys, runs, name, blocks))
    written = figures(directory, keys, runs, name) + paradigm_figure(directory, keys, blocks, name)
    print(f"sweep.md{''.join(', ' + w for w in written)} -> {directory}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
