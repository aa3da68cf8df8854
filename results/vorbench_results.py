"""Reading a vorbench run directory strictly, and writing figures and text atomically.

Shared by plot_run.py and plot_batch.py. Every reader raises RunDataError with a message naming
the file and what is wrong with it (missing, truncated, wrong header, bad value), so the scripts
can exit non-zero with that message.
"""

import argparse
import gc
import itertools
import json
import math
import os
import sys
import tempfile

import numpy as np

TRIALS_COLUMNS = ["trial", "mae_deg_s", "gain", "phase_deg", "cf_rate_hz", "pc_rate_hz",
                  "vn_rate_hz", "mean_pfpc_nS", "mean_mfvn_nS"]
TRIALS_OPTIONAL = ["slip_flow_deg_s"]  # may be empty for trials without a measurement
# Quick phases and the time at a joint limit (engine/quick_phase.h): runs of the loop since they
# were recorded; absent in imported sessions and older runs.
TRIALS_EYE_COLUMNS = ["quick_phases", "eye_limit_fraction"]
TRACE_COLUMNS = ["t_s", "head_vel_deg_s", "eye_vel_deg_s", "error_deg_s",
                 "cerebellar_output_deg_s", "io_ag_input", "io_ant_input"]
# Written since quick phases (engine/quick_phase.h); absent in older traces and imported sessions.
TRACE_OPTIONAL_COLUMNS = ["eye_pos_deg", "quick_phase"]
SPIKE_COLUMNS = ["t_s", "population", "neuron"]
POPULATIONS = {"MF": 100, "GC": 2000, "IO": 200, "PC": 200, "VN": 200}  # neurons per population
REALTIME_COLUMNS = ["wall_s", "st_net_minus_rt_ms", "level", "speed"]
PFPC_SHAPE = (2000, 200)  # GC x PC
MFVN_SHAPE = (100, 200)  # MF x VN
def motion_description(summary):
    """The run's head motion in words: summary.json's motion.description, or (runs before the
    motion object) the sinusoid its peak_velocity_deg_s and frequency_hz give."""
    motion = summary.get("motion")
    if isinstance(motion, dict) and isinstance(motion.get("description"), str):
        return motion["description"]
    return (f"{summary['plane']} sinusoid {summary['peak_velocity_deg_s']:g} deg/s at "
            f"{summary['frequency_hz']:g} Hz")


def trial_seconds(summary):
    """One trial's duration: summary.json's motion.trial_s, else one period of the sinusoid."""
    motion = summary.get("motion")
    if isinstance(motion, dict) and _is_number(motion.get("trial_s")):
        return float(motion["trial_s"])
    return 1.0 / summary["frequency_hz"]


SUMMARY_KEYS = ["schema_version", "scenario", "plane", "peak_velocity_deg_s", "frequency_hz",
                "trials", "seed", "backend", "first", "last", "realtime_factor", "wall_s",
                "contingency_percent"]
TRIAL_SUMMARY_KEYS = ["mae_deg_s", "gain", "phase_deg", "cf_rate_hz"]


# A trial's phase is undefined when its gain is below this (the eye hardly moves, so the phase
# of its fundamental is noise); experiment/compare.h's kMinGainForPhase, the same value.
MIN_GAIN_FOR_PHASE = 0.02

# The science acceptance bands (docs/results.md#the-verdict-of-a-run), drawn on the figures.
GAIN_BAND = (0.9, 1.1)
PHASE_TARGET_DEG, PHASE_TOLERANCE_DEG = 180.0, 10.0

# An eye "at its joint limit" in a trace without eye position: the eye stands still
# (|eye velocity| < LIMIT_EYE_VEL) while it is commanded to move (|command| > LIMIT_COMMAND),
# for at least LIMIT_MIN_S. The eye joints' limits: docs/model.md#the-icub-head.
LIMIT_EYE_VEL_DEG_S = 0.5
LIMIT_COMMAND_DEG_S = 5.0
LIMIT_MIN_S = 0.010


def masked_phase(gain, phase_deg):
    """The phases as floats, NaN where the gain is below MIN_GAIN_FOR_PHASE (undefined)."""
    gain = np.asarray(gain, dtype=float)
    phase = np.array(phase_deg, dtype=float, copy=True)
    phase[~(gain >= MIN_GAIN_FOR_PHASE)] = np.nan
    return phase


def phase_text(gain, phase_deg, fmt=".1f"):
    """'178.4 deg', or 'n/a' when the phase is undefined (gain below MIN_GAIN_FOR_PHASE)."""
    if not gain >= MIN_GAIN_FOR_PHASE or not math.isfinite(phase_deg):
        return "n/a"
    return f"{format(phase_deg, fmt)} deg"


def significant(value, digits=3):
    """A number to `digits` significant digits for a title ('0.967', '37.5', '1.2e+03')."""
    if value is None:
        return "n/a"
    return format(float(value), f".{digits}g")


def limit_stretches(t_s, eye_vel, command, eye_vel_max=LIMIT_EYE_VEL_DEG_S,
                    command_min=LIMIT_COMMAND_DEG_S, min_duration_s=LIMIT_MIN_S):
    """Stretches [(t_start, t_end)] where the eye stands still although it is commanded to move:
    |eye_vel| < eye_vel_max and |command| > command_min at every sample, over at least
    min_duration_s (t_end - t_start + one sample step). The sign of a stuck eye at a joint limit."""
    t = np.asarray(t_s, dtype=float)
    stuck = (np.abs(np.asarray(eye_vel, dtype=float)) < eye_vel_max) \
        & (np.abs(np.asarray(command, dtype=float)) > command_min)
    if t.size == 0 or not stuck.any():
        return []
    step = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    edges = np.diff(np.concatenate([[0], stuck.astype(int), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    return [(float(t[a]), float(t[b]) + step) for a, b in zip(starts, ends)
            if t[b] - t[a] + step >= min_duration_s - 1e-9]


def integer_ticks(ax):
    """Integer-only ticks on the x axis (trial numbers)."""
    from matplotlib.ticker import MaxNLocator

    ax.xaxis.set_major_locator(MaxNLocator(integer=True))


def draw_gain_band(ax):
    ax.axhspan(*GAIN_BAND, color="tab:green", alpha=0.12,
               label=f"pass band {GAIN_BAND[0]}-{GAIN_BAND[1]}")


def draw_phase_band(ax):
    ax.axhspan(PHASE_TARGET_DEG - PHASE_TOLERANCE_DEG, PHASE_TARGET_DEG + PHASE_TOLERANCE_DEG,
               color="tab:green", alpha=0.12,
               label=f"pass band {PHASE_TARGET_DEG:g} +- {PHASE_TOLERANCE_DEG:g} deg")


PHASE_MASK_NOTE = f"phase left out where gain < {MIN_GAIN_FOR_PHASE} (undefined)"


class RunDataError(Exception):
    """A run file is missing or malformed; str() names the file and the problem."""


def _read_lines(path):
    if not os.path.isfile(path):
        raise RunDataError(f"{path}: missing (the run did not write it; rerun the scenario)")
    with open(path, "r", encoding="utf-8", newline="") as f:
        text = f.read()
    if not text:
        raise RunDataError(f"{path}: empty file (truncated; rerun the scenario)")
    if not text.endswith("\n"):
        raise RunDataError(f"{path}: truncated: the last line has no line end "
                           f"(line {text.count(chr(10)) + 1}); rerun the scenario")
    return text.splitlines()


def read_csv(path, columns, optional=(), text_columns=(), allow_empty_rows=False):
    """Reads a CSV with exactly `columns` (+ a leading part of `optional`) as its header.

    Returns {column: numpy array}; text columns stay arrays of str, the others are float (an
    empty optional field is NaN). Raises RunDataError naming the file and line.
    """
    lines = _read_lines(path)
    header = lines[0].split(",")
    n = len(columns)
    if header[:n] != list(columns) or header[n:] != list(optional)[:len(header) - n]:
        expected = ",".join(columns) + "".join(f"[,{c}]" for c in optional)
        raise RunDataError(f"{path}:1: header is '{lines[0]}', expected '{expected}'")
    if len(lines) < 2 and not allow_empty_rows:
        raise RunDataError(f"{path}: no data rows after the header (truncated)")
    fast = _read_columns_fast(lines, header, text_columns)
    if fast is not None:
        return fast
    values = {c: [] for c in header}
    for number, line in enumerate(lines[1:], start=2):
        fields = line.split(",")
        if len(fields) != len(header):
            raise RunDataError(f"{path}:{number}: {len(fields)} fields, expected {len(header)} "
                               f"(truncated or malformed line '{line}')")
        for name, field in zip(header, fields):
            if name in text_columns:
                values[name].append(field)
            elif field == "" and name in optional:
                values[name].append(math.nan)
            else:
                try:
                    values[name].append(float(field))
                except ValueError:
                    raise RunDataError(f"{path}:{number}: column '{name}' has '{field}', "
                                       "not a number") from None
    return {name: np.array(v, dtype=object if name in text_columns else float)
            for name, v in values.items()}


def _read_columns_fast(lines, header, text_columns):
    """read_csv's columns, a column at a time (a spike file has 10^4-10^5 rows): None when any
    line has the wrong number of fields or any field is not a number (empty, text), so that
    read_csv's line-by-line reading names the line, and turns empty optional fields into NaN."""
    n = len(header)
    commas = set(map(str.count, lines[1:], itertools.repeat(",", len(lines) - 1)))
    if commas - {n - 1}:
        return None
    fields = ",".join(lines[1:]).split(",") if len(lines) > 1 else []
    columns = {}
    try:
        for i, name in enumerate(header):
            column = fields[i::n]
            columns[name] = (np.array(column, dtype=object) if name in text_columns
                             else np.fromiter(map(float, column), dtype=float,
                                              count=len(column)))
    except ValueError:
        return None
    return columns


def motion_columns(header):
    """The motion columns a trials.csv header ends with (docs/run-directory.md): slip_ratio, then
    gain_c1,phase_c1_deg,gain_c2,... for a sum of sines; [] for a sinusoid's trials.csv."""
    n = len(TRIALS_COLUMNS)
    if header[n:n + 1] == TRIALS_OPTIONAL[:1]:
        n += 1
    if header[n:n + 2] == TRIALS_EYE_COLUMNS:
        n += 2
    tail = header[n:]
    if not tail or tail[0] != "slip_ratio":
        return []
    expected = ["slip_ratio"]
    for k in range(1, (len(tail) - 1) // 2 + 1):
        expected += [f"gain_c{k}", f"phase_c{k}_deg"]
    return expected if tail == expected else []


def read_trials(run_dir, expected_trials=None):
    path = os.path.join(run_dir, "trials.csv")
    lines = _read_lines(path)
    header = lines[0].split(",")
    n = len(TRIALS_COLUMNS)
    optional = list(TRIALS_OPTIONAL) if header[n:n + 1] == TRIALS_OPTIONAL[:1] else []
    if header[n + len(optional):n + len(optional) + 2] == TRIALS_EYE_COLUMNS:
        optional += TRIALS_EYE_COLUMNS
    optional += motion_columns(header)
    data = read_csv(path, TRIALS_COLUMNS, optional if len(optional) > 0 else TRIALS_OPTIONAL)
    trial = data["trial"]
    if np.any(np.diff(trial) != 1):
        bad = int(np.argmax(np.diff(trial) != 1)) + 3
        raise RunDataError(f"{path}:{bad}: trial numbers must count up by one")
    if expected_trials is not None and len(trial) != expected_trials:
        raise RunDataError(f"{path}: {len(trial)} trials, but summary.json says "
                           f"{expected_trials} (truncated; rerun the scenario)")
    return data


def read_trace(path):
    data = read_csv(path, TRACE_COLUMNS, optional=TRACE_OPTIONAL_COLUMNS)
    if np.any(np.diff(data["t_s"]) <= 0):
        raise RunDataError(f"{path}: t_s must increase from row to row")
    return data


def read_spikes(path):
    data = read_csv(path, SPIKE_COLUMNS, text_columns=("population",), allow_empty_rows=True)
    populations, neurons = data["population"], data["neuron"]
    known = np.isin(populations, list(POPULATIONS))
    sizes = np.zeros(len(populations))
    for population, size in POPULATIONS.items():
        sizes[populations == population] = size
    valid = known & (neurons >= 0) & (neurons < sizes) & (neurons == np.floor(neurons))
    if not np.all(valid):
        i = int(np.argmin(valid))
        number, pop = i + 2, populations[i]
        if not known[i]:
            raise RunDataError(f"{path}:{number}: unknown population '{pop}', expected one of "
                               + ", ".join(POPULATIONS))
        raise RunDataError(f"{path}:{number}: {pop} neuron {neurons[i]:g} outside "
                           f"0..{POPULATIONS[pop] - 1}")
    return data


def read_weights(path, shape):
    if not os.path.isfile(path):
        raise RunDataError(f"{path}: missing (the run did not write it; rerun the scenario)")
    try:
        w = np.load(path, allow_pickle=False)
    except (ValueError, OSError, EOFError) as e:
        raise RunDataError(f"{path}: not a readable .npy file ({e}); truncated?") from None
    if w.dtype != np.float32 or w.shape != shape:
        raise RunDataError(f"{path}: {w.dtype} array of shape {w.shape}, expected float32 "
                           f"{shape}")
    return w


def read_summary(run_dir):
    path = os.path.join(run_dir, "summary.json")
    if not os.path.isfile(path):
        raise RunDataError(f"{path}: missing (the run did not write it; rerun the scenario)")
    try:
        with open(path, "r", encoding="utf-8") as f:
            summary = json.load(f)
    except json.JSONDecodeError as e:
        raise RunDataError(f"{path}:{e.lineno}: not valid JSON ({e.msg}); truncated?") from None
    if not isinstance(summary, dict):
        raise RunDataError(f"{path}: expected a JSON object")
    missing = [k for k in SUMMARY_KEYS if k not in summary]
    if missing:
        raise RunDataError(f"{path}: missing keys: {', '.join(missing)}")
    if summary["schema_version"] != 1:
        raise RunDataError(f"{path}: schema_version {summary['schema_version']}, this script "
                           "reads version 1")
    for part in ("first", "last"):
        if not isinstance(summary[part], dict):
            raise RunDataError(f"{path}: '{part}' must be an object")
        missing = [k for k in TRIAL_SUMMARY_KEYS if not _is_number(summary[part].get(k))]
        if missing:
            raise RunDataError(f"{path}: '{part}' lacks numbers for: {', '.join(missing)}")
    contingency = summary["contingency_percent"]
    if contingency is not None and (not isinstance(contingency, list) or len(contingency) != 5
                                    or not all(_is_number(c) for c in contingency)):
        raise RunDataError(f"{path}: contingency_percent must be null or 5 numbers")
    return summary


def _is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def pyplot():
    """matplotlib.pyplot on the file-only Agg backend. Imported on demand, after the inputs are
    checked, so that an error is reported without the plotting library's start-up time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot

    # Titles at a fixed height above their axes. No figure has x tick labels on top, so the
    # automatic placement (axes.titley None) moves no title, but at every layout and draw it
    # lays out the x tick labels of each axes whose tick labels are hidden (shared axes) once
    # per title: a quarter of the activity figure's function calls.
    matplotlib.rcParams["axes.titley"] = 1.0
    return matplotlib.pyplot


def fixed_layout(fig, left, right, bottom, top, hgap=0.0, wgap=0.0):
    """Places the figure's grid of axes with fixed margins and gaps, all in inches.

    Instead of fig.tight_layout(), which measures every tick label, title and legend of every
    axes (a whole layout pass on top of the draw's own): the run figures have fixed sizes and
    labels whose extent their data hardly changes, so margins chosen for the widest labels a
    figure can show do the same job. tests/experiment/plot_scripts_test.py checks that
    no text leaves the figure or runs into another text or axes."""
    width, height = fig.get_size_inches()
    # The grid plt.subplots made (a colorbar nests its axes in a grid of its own).
    rows, cols = fig.axes[0].get_subplotspec().get_topmost_subplotspec().get_gridspec() \
        .get_geometry()
    inner_w, inner_h = width - left - right, height - bottom - top
    # subplots_adjust's spaces are fractions of the mean axes width and height.
    fig.subplots_adjust(left=left / width, right=1.0 - right / width, bottom=bottom / height,
                        top=1.0 - top / height,
                        hspace=hgap * rows / (inner_h - hgap * (rows - 1)),
                        wspace=wgap * cols / (inner_w - wgap * (cols - 1)))


def _atomic_target(path):
    directory = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=".tmp",
                               dir=directory)
    os.close(fd)
    os.chmod(tmp, 0o644)  # mkstemp's 0600 would survive the rename
    return tmp


# zlib level of the PNGs: with RGB, 3 writes the figures in half the time of savefig's RGBA at
# 6, as small.
PNG_COMPRESS_LEVEL = 3


def save_figure(fig, path, dpi=110):
    """Writes the figure as PNG to a temporary file next to `path`, then renames it over.

    Drawn once on the Agg canvas and written as RGB when the figure is opaque (all of them):
    savefig's RGBA has a constant alpha channel that costs a quarter of the encoding."""
    from PIL import Image

    tmp = _atomic_target(path)
    try:
        fig.set_dpi(dpi)
        fig.canvas.draw()
        pixels = np.asarray(fig.canvas.buffer_rgba())
        image = Image.frombuffer("RGBA", (pixels.shape[1], pixels.shape[0]), pixels, "raw",
                                 "RGBA", 0, 1)
        if pixels[..., 3].min() == 255:  # opaque: the alpha channel says nothing
            image = image.convert("RGB")
        image.save(tmp, format="png", compress_level=PNG_COMPRESS_LEVEL)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def finish_figure(fig, path, title, fontsize=10):
    """Titles, lays out, saves (atomically) and closes a figure."""
    fig.suptitle(title, fontsize=fontsize)
    fig.tight_layout()
    save_figure(fig, path)
    fig.clf()
    import matplotlib.pyplot

    matplotlib.pyplot.close(fig)


def write_text(path, text):
    tmp = _atomic_target(path)
    try:
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def exit_after(main):
    """Runs a figure script's main() and exits with its status, the cyclic garbage collector off
    and the interpreter's teardown skipped: a script makes a few figures and ends, and
    collecting and then freeing matplotlib's many small objects cost an eighth of its CPU time
    (memory grows by ~20 MB). An exception still ends the script the ordinary way."""
    gc.disable()
    status = main()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(status)


def directory_argument(doc, name, help_text, argv=None):
    """Parses the one DIRECTORY argument of a script; None (after an error message) if it is
    not a directory."""
    parser = argparse.ArgumentParser(description=doc.split("\n")[1])
    parser.add_argument(name, help=help_text)
    directory = getattr(parser.parse_args(argv), name)
    if not os.path.isdir(directory):
        print(f"{parser.prog}: error: {directory}: not a directory", file=sys.stderr)
        return None
    return directory
