#!/usr/bin/python3
"""Tests of results/plot_run.py and results/plot_batch.py on synthetic run directories.

Run: /usr/bin/python3 tests/experiment/plot_scripts_test.py [TestClass]
The PNGs are decoded with matplotlib's reader (independent of how they were written) and
checked for size and content; summary.md's verdicts are checked against the criteria applied to
the values the generator chose.
"""

import csv
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

import matplotlib

matplotlib.use("Agg")
import matplotlib.image  # noqa: E402
import numpy as np  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
RESULTS = os.path.join(HERE, "..", "..", "results")
sys.path.insert(0, RESULTS)
import plot_batch  # noqa: E402
import plot_run  # noqa: E402
import vorbench_results as vr  # noqa: E402
PYTHON = "/usr/bin/python3"
RUN_FIGURES = ["mae.png", "last_trial.png", "weights.png", "activity.png"]

# scenario -> generator options; v90 misses the gain criterion, v60 the final CF rate.
BATCH = {
    "h30": ["--plane", "horizontal", "--peak", "30", "--seed", "1"],
    "h90": ["--plane", "horizontal", "--peak", "90", "--seed", "2"],
    "h150": ["--plane", "horizontal", "--peak", "150", "--seed", "3", "--realtime",
             "--slip-flow"],
    "v30": ["--plane", "vertical", "--peak", "30", "--seed", "4"],
    "v60": ["--plane", "vertical", "--peak", "60", "--seed", "5", "--cf-last", "4.0"],
    "v90": ["--plane", "vertical", "--peak", "90", "--seed", "6", "--final-gain", "0.6"],
}


def run(*args, cwd=None):
    env = dict(os.environ, MPLCONFIGDIR=tempfile.gettempdir())
    return subprocess.run([PYTHON, *args], capture_output=True, text=True, cwd=cwd, env=env,
                          timeout=240)


def make_run(directory, scenario, options, trials=300):
    result = run(os.path.join(HERE, "make_synthetic_run.py"), directory, "--scenario", scenario,
                 "--trials", str(trials), *options)
    assert result.returncode == 0, result.stderr


class PngChecks:
    def assert_valid_png(self, path, min_width=500, min_height=350):
        self.assertTrue(os.path.isfile(path), f"{path} not written")
        with open(path, "rb") as f:
            head = f.read(24)
        self.assertEqual(head[:8], b"\x89PNG\r\n\x1a\n", f"{path}: not a PNG")
        self.assertEqual(head[12:16], b"IHDR")
        width, height = int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")
        self.assertGreaterEqual(width, min_width, path)
        self.assertGreaterEqual(height, min_height, path)
        pixels = matplotlib.image.imread(path)[..., :3]  # decodes the whole file
        self.assertEqual(pixels.shape[:2], (height, width))
        background = np.median(pixels.reshape(-1, 3), axis=0)
        drawn = np.mean(np.any(np.abs(pixels - background) > 0.1, axis=-1))
        self.assertGreater(drawn, 0.03, f"{path}: almost blank ({drawn:.1%} drawn)")
        self.assertGreater(len(np.unique(pixels.reshape(-1, 3), axis=0)), 16,
                           f"{path}: too few colours for a plot")


class PlotRun(unittest.TestCase, PngChecks):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="plot_run_test_")
        cls.realtime_run = os.path.join(cls.tmp, "h150")
        make_run(cls.realtime_run, "h150", BATCH["h150"], trials=100)
        cls.plain_run = os.path.join(cls.tmp, "v30")
        make_run(cls.plain_run, "v30", BATCH["v30"], trials=40)
        cls.results = {d: run(os.path.join(RESULTS, "plot_run.py"), d)
                       for d in (cls.realtime_run, cls.plain_run)}

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp)

    def test_realtime_run_gets_all_five_figures(self):
        result = self.results[self.realtime_run]
        self.assertEqual(result.returncode, 0, result.stderr)
        for name in RUN_FIGURES + ["realtime.png"]:
            self.assert_valid_png(os.path.join(self.realtime_run, name))
        leftovers = [f for f in os.listdir(self.realtime_run) if f.endswith(".tmp")]
        self.assertEqual(leftovers, [])

    def test_batch_run_has_no_realtime_figure(self):
        result = self.results[self.plain_run]
        self.assertEqual(result.returncode, 0, result.stderr)
        for name in RUN_FIGURES:
            self.assert_valid_png(os.path.join(self.plain_run, name))
        self.assertFalse(os.path.exists(os.path.join(self.plain_run, "realtime.png")))
        # mae.png: three panels stacked (MAE, gain, phase), taller than wide.
        pixels = matplotlib.image.imread(os.path.join(self.plain_run, "mae.png"))
        self.assertGreater(pixels.shape[0], pixels.shape[1])


def figure_run(directory):
    plot_run.plt = vr.pyplot()
    return plot_run.load_run(directory)


def legend_texts(ax):
    legend = ax.get_legend()
    return [t.get_text() for t in legend.get_texts()] if legend else []


class SlipRunFigures:
    """A synthetic 60-trial h150 run with the flow's slip and realtime.csv, loaded as the
    figures draw it (cls.data), in a temporary folder (cls.tmp)."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="plot_figures_test_")
        cls.slip_run = os.path.join(cls.tmp, "h150")
        make_run(cls.slip_run, "h150", BATCH["h150"], trials=60)
        cls.data = figure_run(cls.slip_run)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp)


class RunFigurePanels(SlipRunFigures, unittest.TestCase):
    """The figures built in-process: their panels, legends, masks and shading."""

    def test_mae_figure_has_mae_gain_and_phase_panels_with_bands(self):
        fig = plot_run.mae_figure(self.data)
        try:
            axes = fig.axes
            self.assertEqual(len(axes), 3)
            self.assertIn("MAE", axes[0].get_ylabel())
            self.assertEqual(axes[1].get_ylabel(), "gain")
            self.assertEqual(axes[2].get_ylabel(), "phase (deg)")
            self.assertTrue(any("optical flow" in t for t in legend_texts(axes[0])))
            self.assertTrue(any("0.9-1.1" in t for t in legend_texts(axes[1])))
            self.assertTrue(any("180 +- 10" in t for t in legend_texts(axes[2])))
            # The generator's trial 1 has gain 0: its phase is left out (NaN) and said so.
            phase = axes[2].get_lines()[0].get_ydata()
            self.assertTrue(np.isnan(phase[0]))
            self.assertTrue(np.all(np.isfinite(phase[1:])))
            self.assertTrue(any("1 trial left out" in t for t in legend_texts(axes[2])))
            ticks = axes[2].get_xticks()
            self.assertTrue(np.all(ticks == np.round(ticks)), ticks)
        finally:
            plot_run.plt.close(fig)

    def test_mae_figure_shows_the_share_at_the_eye_limit_when_a_trial_reached_it(self):
        trials = dict(self.data["trials"])
        n = len(trials["trial"])
        share = np.zeros(n)
        share[n // 2:] = 0.25  # the second half of the run at the limit a quarter of the time
        for values, panels in ((None, 3), (np.zeros(n), 3), (np.full(n, np.nan), 3),
                               (share, 4)):
            trials.pop("eye_limit_fraction", None)
            if values is not None:
                trials["eye_limit_fraction"] = values
            fig = plot_run.mae_figure(dict(self.data, trials=trials))
            try:
                self.assertEqual(len(fig.axes), panels, values)
                if panels == 4:
                    self.assertEqual(fig.axes[3].get_ylabel(), "at the limit (%)")
                    np.testing.assert_array_equal(fig.axes[3].get_lines()[0].get_ydata(),
                                                  100.0 * share)
            finally:
                plot_run.plt.close(fig)

    def test_last_trial_shades_the_stretch_where_the_eye_is_stuck(self):
        trace = dict(self.data["trace_last"])
        eye = trace["eye_vel_deg_s"].copy()
        t = trace["t_s"]
        stuck = (t >= t[0] + 0.2) & (t < t[0] + 0.3)  # 50 samples of 2 ms
        eye[stuck] = 0.0
        trace["cerebellar_output_deg_s"] = np.where(stuck, 40.0, trace["cerebellar_output_deg_s"])
        trace["eye_vel_deg_s"] = eye
        fig = plot_run.last_trial_figure(dict(self.data, trace_last=trace))
        try:
            ax = fig.axes[0]
            self.assertIn("eye at its joint limit (still while commanded), 100 ms",
                          legend_texts(ax))
            self.assertIn("eye command (cerebellar output)", legend_texts(ax))
            self.assertEqual(len(ax.patches), 1)
        finally:
            plot_run.plt.close(fig)
        fig = plot_run.last_trial_figure(self.data)  # a sinusoidal eye: no stretch
        try:
            self.assertEqual(len(fig.axes[0].patches), 0)
        finally:
            plot_run.plt.close(fig)

    def test_activity_error_panel_legend_covers_both_axes(self):
        fig = plot_run.activity_figure(self.data)
        try:
            legends = [legend_texts(ax) for ax in fig.axes if legend_texts(ax)]
            self.assertEqual(len(legends), 2)  # first and last trial
            for texts in legends:
                self.assertEqual(texts, ["error (left axis, deg/s)",
                                         "IO input, agonist (right axis)",
                                         "IO input, antagonist (right axis)"])
            self.assertIn("phase n/a", fig.axes[0].get_title())  # trial 1 has gain 0
        finally:
            plot_run.plt.close(fig)


def drawn_texts(fig):
    """(text, bounding box in pixels, the axes it belongs to or None) of every text the figure
    draws: titles, axis labels, the tick labels of the ticks in view, offset texts, legends."""
    renderer = fig.canvas.get_renderer()
    texts = []

    def add(text, ax):
        if text.get_visible() and text.get_text():
            texts.append((text, text.get_window_extent(renderer), ax))

    fig.canvas.draw()
    for text in fig.texts:  # the suptitle
        add(text, None)
    for ax in fig.axes:
        add(ax.title, ax)
        for axis in (ax.xaxis, ax.yaxis):
            if not axis.get_visible():
                continue
            add(axis.label, ax)
            add(axis.offsetText, ax)
            low, high = sorted(axis.get_view_interval())
            slack = 1e-9 * (high - low)
            for tick, loc in zip(axis.get_major_ticks(), axis.get_majorticklocs()):
                if low - slack <= loc <= high + slack:
                    add(tick.label1, ax)
                    add(tick.label2, ax)
        legend = ax.get_legend()
        if legend is not None:
            for text in legend.get_texts():
                add(text, ax)
    return texts


def overlap(a, b, tolerance=0.5):
    """Whether two pixel boxes overlap by more than `tolerance` pixels both ways."""
    return (min(a.x1, b.x1) - max(a.x0, b.x0) > tolerance
            and min(a.y1, b.y1) - max(a.y0, b.y0) > tolerance)


class FigureLayout(SlipRunFigures, unittest.TestCase):
    """The run figures' fixed margins (vr.fixed_layout) hold their widest labels: on ordinary,
    tiny and huge values no text leaves the figure, runs into another text, or into an axes it
    does not belong to (a twin axes shares its parent's box)."""

    def scaled(self, trial_scale, trace_scale, weight_scale):
        data = dict(self.data)
        data["trials"] = dict(data["trials"])
        for column in ("mae_deg_s", "slip_flow_deg_s"):
            data["trials"][column] = data["trials"][column] * trial_scale
        for part in ("first", "last"):
            trace = dict(data[f"trace_{part}"])
            for column in ("head_vel_deg_s", "eye_vel_deg_s", "error_deg_s",
                           "cerebellar_output_deg_s"):
                trace[column] = trace[column] * trace_scale
            data[f"trace_{part}"] = trace
        for name in ("pfpc_start", "pfpc_end", "mfvn_start", "mfvn_end"):
            data[name] = data[name] * weight_scale
        return data

    def layout_faults(self, fig, what):
        """What is wrong with the figure's layout, one line per fault."""
        texts = drawn_texts(fig)
        self.assertGreater(len(texts), 10, what)
        width, height = fig.canvas.get_width_height()
        boxes = {ax: ax.get_window_extent() for ax in fig.axes}  # twins share one box
        faults = []
        for text, box, ax in texts:
            label = f"{what}: '{text.get_text()}'"
            if not (box.x0 >= -0.5 and box.y0 >= -0.5 and box.x1 <= width + 0.5
                    and box.y1 <= height + 0.5):
                faults.append(f"{label} leaves the figure ({width}x{height}): {box.extents}")
            own = boxes[ax].bounds if ax is not None else None
            for other, other_box in boxes.items():
                if other is not ax and not (own is not None
                                            and np.allclose(own, other_box.bounds)) \
                        and overlap(box, other_box):
                    faults.append(f"{label} runs into the axes at {other_box.bounds}")
        for i, (text, box, _) in enumerate(texts):
            for other, other_box, _ in texts[i + 1:]:
                if overlap(box, other_box):
                    faults.append(f"{what}: '{text.get_text()}' and '{other.get_text()}' "
                                  "overlap")
        return faults

    def check_layout(self, fig, what):
        faults = self.layout_faults(fig, what)
        self.assertEqual(faults, [], "\n".join(faults))

    def test_no_text_is_clipped_or_overlaps(self):
        cases = {"as generated": (1.0, 1.0, 1.0), "tiny values": (1e-3, 1e-3, 1e-3),
                 "huge values": (30.0, 20.0, 300.0)}
        figures = ("mae", "last_trial", "weights", "activity", "realtime")
        faults = []
        for case, scales in cases.items():
            data = self.scaled(*scales)
            for name in figures:
                fig = getattr(plot_run, name + "_figure")(data)
                try:
                    faults += self.layout_faults(fig, f"{name}.png, {case}")
                finally:
                    plot_run.plt.close(fig)
        summary = dict(self.data["summary"], contingency_percent=None)  # a one-line title
        fig = plot_run.realtime_figure(dict(self.data, summary=summary))
        try:
            faults += self.layout_faults(fig, "realtime.png, no contingency levels")
        finally:
            plot_run.plt.close(fig)
        self.assertEqual(faults, [], "\n".join(faults))

    def test_the_widest_legend_fits_beside_the_last_trial(self):
        trace = dict(self.data["trace_last"])
        stuck = np.arange(trace["t_s"].size) % 100 < 40  # five stretches of 80 ms
        trace["eye_vel_deg_s"] = np.where(stuck, 0.0, trace["eye_vel_deg_s"])
        trace["cerebellar_output_deg_s"] = np.where(stuck, 40.0,
                                                    trace["cerebellar_output_deg_s"])
        fig = plot_run.last_trial_figure(dict(self.data, trace_last=trace))
        try:
            self.assertIn("eye at its joint limit (still while commanded), 400 ms",
                          legend_texts(fig.axes[0]))
            self.check_layout(fig, "last_trial.png, stuck eye")
        finally:
            plot_run.plt.close(fig)

    def test_the_png_holds_the_drawn_pixels(self):
        fig = plot_run.mae_figure(self.data)
        path = os.path.join(self.tmp, "mae.png")
        try:
            vr.save_figure(fig, path)
            drawn = np.array(fig.canvas.buffer_rgba())
        finally:
            plot_run.plt.close(fig)
        decoded = matplotlib.image.imread(path)  # PNG decoded by matplotlib's reader
        self.assertEqual(decoded.shape, drawn.shape[:2] + (3,))  # RGB: the figure is opaque
        self.assertTrue(np.all(drawn[..., 3] == 255))
        np.testing.assert_array_equal(np.round(decoded * 255).astype(np.uint8), drawn[..., :3])


class Helpers(unittest.TestCase):
    """vorbench_results' helpers on data with a known answer."""

    def test_masked_phase_leaves_out_gains_below_the_threshold(self):
        gain = np.array([0.0, 0.019, 0.02, 0.5, np.nan])
        phase = np.array([89.28, 120.0, 150.0, 179.0, 170.0])
        masked = vr.masked_phase(gain, phase)
        self.assertTrue(np.isnan(masked[0]) and np.isnan(masked[1]) and np.isnan(masked[4]))
        np.testing.assert_array_equal(masked[2:4], [150.0, 179.0])
        self.assertEqual(phase[0], 89.28)  # the input is not changed
        self.assertEqual(vr.MIN_GAIN_FOR_PHASE, 0.02)  # experiment/compare.h kMinGainForPhase

    def test_phase_text(self):
        self.assertEqual(vr.phase_text(0.0, 89.28), "n/a")
        self.assertEqual(vr.phase_text(0.985, 178.66), "178.7 deg")
        self.assertEqual(plot_batch.phase_cell({"gain": 0.0, "phase_deg": 89.28}), "n/a")
        self.assertEqual(plot_batch.phase_cell({"gain": 1.0, "phase_deg": 179.04}), "179.0")

    def test_significant(self):
        self.assertEqual(vr.significant(0.9667933401), "0.967")
        self.assertEqual(vr.significant(37.5), "37.5")
        self.assertEqual(vr.significant(None), "n/a")

    def test_read_csv_agrees_with_the_csv_module(self):
        rng = np.random.default_rng(3)
        rows = [(f"{rng.uniform(0, 1):.9g}", rng.choice(["MF", "GC", "PC"]),
                 f"{int(rng.integers(0, 100))}") for _ in range(2000)]
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "spikes.csv")
            with open(path, "w") as f:
                f.write("t_s,population,neuron\n" + "".join(",".join(r) + "\n" for r in rows))
            with open(path, newline="") as f:
                reference = list(csv.reader(f))[1:]
            data = vr.read_csv(path, ["t_s", "population", "neuron"],
                               text_columns=("population",))
            np.testing.assert_array_equal(data["t_s"], [float(r[0]) for r in reference])
            self.assertEqual(list(data["population"]), [r[1] for r in reference])
            np.testing.assert_array_equal(data["neuron"], [float(r[2]) for r in reference])
            # An empty optional field (a trial without a flow measurement) is NaN.
            with open(path, "w") as f:
                f.write("a,b\n1,2\n3,\n")
            data = vr.read_csv(path, ["a"], optional=["b"])
            np.testing.assert_array_equal(data["a"], [1.0, 3.0])
            self.assertEqual(data["b"][0], 2.0)
            self.assertTrue(np.isnan(data["b"][1]))
            with open(path, "w") as f:  # a short line is named, however many lines pass
                f.write("a,b\n" + "1,2\n" * 500 + "3\n" + "4,5\n")
            with self.assertRaisesRegex(vr.RunDataError, r"spikes.csv:502: 1 fields, expected 2"):
                vr.read_csv(path, ["a", "b"])

    def test_limit_stretches(self):
        t = np.arange(0, 1, 0.002)
        command = 50 * np.sin(2 * np.pi * t)
        eye = command.copy()
        eye[100:110] = 0.0  # 20 ms stuck while commanded ~50 deg/s: found
        eye[300:304] = 0.1  # 8 ms: too short
        got = vr.limit_stretches(t, eye, command)
        self.assertEqual(len(got), 1)
        self.assertAlmostEqual(got[0][0], 0.2)
        self.assertAlmostEqual(got[0][1], 0.22)
        # still eye and no command (the zero crossings): not a limit
        self.assertEqual(vr.limit_stretches(t, np.zeros_like(t), np.zeros_like(t)), [])
        # a stuck eye over the whole trial except near the command's zero crossings
        stretches = vr.limit_stretches(t, np.zeros_like(t), command)
        self.assertEqual(len(stretches), 2)
        self.assertEqual(vr.limit_stretches([], [], []), [])


class PlotErrors(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="plot_errors_test_")
        cls.pristine = os.path.join(cls.tmp, "pristine")
        make_run(cls.pristine, "h30", BATCH["h30"], trials=20)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp)

    def setUp(self):  # each test breaks its own copy of a good run
        self.run_dir = os.path.join(self.tmp, "h30")
        shutil.rmtree(self.run_dir, ignore_errors=True)
        shutil.copytree(self.pristine, self.run_dir)

    def expect_error(self, *fragments):
        result = run(os.path.join(RESULTS, "plot_run.py"), self.run_dir)
        self.assertEqual(result.returncode, 2, result.stdout + result.stderr)
        for fragment in fragments:
            self.assertIn(fragment, result.stderr)
        self.assertFalse(os.path.exists(os.path.join(self.run_dir, "mae.png")),
                         "figures written from broken input")
        return result.stderr

    def truncate(self, name, keep_bytes):
        path = os.path.join(self.run_dir, name)
        with open(path, "rb") as f:
            data = f.read()
        with open(path, "wb") as f:
            f.write(data[:keep_bytes(data)])
        return path

    def test_csv_cut_mid_line_is_reported_as_truncated(self):
        path = self.truncate("trials.csv", lambda d: len(d) - 7)
        self.expect_error(path, "truncated")

    def test_csv_cut_at_a_line_end_misses_trials(self):
        path = self.truncate("trials.csv", lambda d: d.rfind(b"\n", 0, len(d) - 1) + 1)
        self.expect_error(path, "19 trials, but summary.json says 20")

    def test_trace_with_a_short_row_names_file_and_line(self):
        path = os.path.join(self.run_dir, "trace_last.csv")
        with open(path, "a", encoding="utf-8") as f:
            f.write("1.5,2\n")
        self.expect_error(path + ":502:", "2 fields, expected 7")

    def test_missing_and_truncated_weights_are_named(self):
        os.remove(os.path.join(self.run_dir, "weights_mfvn_end.npy"))
        self.expect_error("weights_mfvn_end.npy: missing")
        self.setUp()
        self.truncate("weights_pfpc_start.npy", lambda d: len(d) // 2)
        self.expect_error("weights_pfpc_start.npy", "truncated")

    def test_broken_summary_is_named(self):
        self.truncate("summary.json", lambda d: len(d) // 2)
        self.expect_error("summary.json", "not valid JSON")

    def test_unknown_population_is_named(self):
        with open(os.path.join(self.run_dir, "spikes_first.csv"), "a", encoding="utf-8") as f:
            f.write("0.5,XX,3\n")
        self.expect_error("spikes_first.csv", "unknown population 'XX'")


def table_rows(markdown):
    rows = [line for line in markdown.splitlines() if line.startswith("| ")]
    header = [c.strip() for c in rows[0].strip("|").split("|")]
    return header, [dict(zip(header, (c.strip() for c in r.strip("|").split("|"))))
                    for r in rows[1:]]


class PlotBatch(unittest.TestCase, PngChecks):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="plot_batch_test_")
        for scenario, options in BATCH.items():
            make_run(os.path.join(cls.tmp, scenario), scenario, options,
                     trials=300 if scenario == "h150" else 120)
        os.makedirs(os.path.join(cls.tmp, "not_a_run"))  # ignored: no run files

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp)

    def test_summary_rows_and_verdicts(self):
        result = run(os.path.join(RESULTS, "plot_batch.py"), self.tmp)
        self.assertEqual(result.returncode, 0, result.stderr)
        self.assert_valid_png(os.path.join(self.tmp, "mae_all.png"), min_height=900)
        with open(os.path.join(self.tmp, "summary.md"), encoding="utf-8") as f:
            markdown = f.read()
        header, rows = table_rows(markdown)
        for column in ("scenario", "plane", "peak (deg/s)", "trials", "MAE first (deg/s)",
                       "MAE last (deg/s)", "MAE ratio", "gain last", "phase last (deg)",
                       "CF first (Hz)", "CF last (Hz)", "realtime factor", "verdict"):
            self.assertIn(column, header)
        self.assertEqual([r["scenario"] for r in rows], ["h30", "h90", "h150", "v30", "v60", "v90"])
        verdicts = {r["scenario"]: r["verdict"] for r in rows}
        for passing in ("h30", "h90", "h150", "v30"):
            self.assertEqual(verdicts[passing], "pass", passing)
        self.assertTrue(verdicts["v60"].startswith("FAIL"))
        self.assertIn("CF last", verdicts["v60"])
        self.assertNotIn("gain", verdicts["v60"])
        self.assertTrue(verdicts["v90"].startswith("FAIL"))
        self.assertIn("gain", verdicts["v90"])
        h150 = next(r for r in rows if r["scenario"] == "h150")
        self.assertEqual(h150["trials"], "300")
        self.assertEqual(h150["plane"], "horizontal")
        self.assertEqual(h150["realtime factor"], "1.00")
        # The generator's first-trial MAE is mean |head| = 150 * 2/pi.
        self.assertAlmostEqual(float(h150["MAE first (deg/s)"]), 150 * 2 / np.pi, places=2)
        ratio = float(h150["MAE last (deg/s)"]) / float(h150["MAE first (deg/s)"])
        self.assertAlmostEqual(float(h150["MAE ratio"]), ratio, places=2)
        self.assertIn("4 of 6 scenarios pass.", markdown)

    def test_a_broken_run_is_reported_and_the_others_summarised(self):
        broken = tempfile.mkdtemp(prefix="plot_batch_broken_", dir=self.tmp)
        try:
            shutil.copytree(os.path.join(self.tmp, "h30"), os.path.join(broken, "h30"))
            shutil.copytree(os.path.join(self.tmp, "v30"), os.path.join(broken, "v30"))
            trials = os.path.join(broken, "v30", "trials.csv")
            with open(trials, "rb") as f:
                data = f.read()
            with open(trials, "wb") as f:
                f.write(data[:len(data) - 5])
            result = run(os.path.join(RESULTS, "plot_batch.py"), broken)
            self.assertEqual(result.returncode, 2)
            self.assertIn(trials, result.stderr)
            self.assertIn("truncated", result.stderr)
            with open(os.path.join(broken, "summary.md"), encoding="utf-8") as f:
                _, rows = table_rows(f.read())
            self.assertEqual(rows[0]["scenario"], "h30")
            self.assertEqual(rows[0]["verdict"], "pass")
            self.assertEqual(rows[1]["scenario"], "v30")
            self.assertIn("ERROR", rows[1]["verdict"])
            self.assert_valid_png(os.path.join(broken, "mae_all.png"))
        finally:
            shutil.rmtree(broken)

    def test_mae_all_has_mae_gain_and_phase_rows_a_line_per_run(self):
        plot_batch.plt = vr.pyplot()
        runs = []
        for path in plot_batch.find_runs(self.tmp):
            summary = vr.read_summary(path)
            runs.append({"dir": path, "summary": summary,
                         "trials": vr.read_trials(path, summary["trials"])})
        runs.sort(key=plot_batch.order_key)
        fig = plot_batch.mae_all_figure(runs)
        try:
            axes = fig.axes
            self.assertEqual([ax.get_ylabel() for ax in axes],
                             ["MAE of retinal slip (deg/s)", "gain", "phase (deg)"])
            for ax in axes:
                self.assertEqual(len(ax.get_lines()), 6)
                self.assertTrue(any("h150" in t for t in legend_texts(ax)))
            undefined = 0
            for run_data, line in zip(runs, axes[2].get_lines()):
                gain, shown = run_data["trials"]["gain"], line.get_ydata()
                np.testing.assert_array_equal(np.isnan(shown), gain < vr.MIN_GAIN_FOR_PHASE)
                self.assertTrue(np.isnan(shown[0]))  # every generator run starts at gain 0
                undefined += int(np.sum(gain < vr.MIN_GAIN_FOR_PHASE))
            self.assertGreater(undefined, 6)  # h150's second trial too (gain 0.0198)
            self.assertIn(f"{undefined} trial phases left out", axes[2].get_title())
        finally:
            plot_batch.plt.close(fig)

    def test_an_empty_folder_is_an_error(self):
        empty = tempfile.mkdtemp(prefix="plot_batch_empty_")
        try:
            result = run(os.path.join(RESULTS, "plot_batch.py"), empty)
            self.assertEqual(result.returncode, 2)
            self.assertIn("no run directories", result.stderr)
        finally:
            shutil.rmtree(empty)


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1] + sys.argv[1:], verbosity=2)
