"""Sweep folders, pip and pandas: Sweep(path) on a small sweep the command line makes (its
manifest against manifest.tsv read with csv, its counts against `vorbench sweep status`, its table
against sweep.csv read with csv and the runs' summaries), `pip install --target` into a scratch
folder, and the tables as pandas DataFrames when pandas is there.

Run by ctest (python_package) with test_vorbench.py's environment.
"""
import csv
import math
import os
import re
import shutil
import subprocess
import sys
import unittest

import numpy as np

import vorbench
from test_vorbench import PROGRAM, SCRATCH, cli_h30, scratch

# 2 scenarios x 2 values x 1 seed, 3 trials: 4 runs.
SPEC = """scenarios: [h30, h90]
trials: 3
seeds: [7]
grid:
  calibration.teaching_w_nS: [0.2, 0.3]
"""
KEY = "calibration.teaching_w_nS"
_SWEEP = None


def cli_sweep():
    """The sweep of SPEC made by `vorbench sweep` (its report included), shared by the tests."""
    global _SWEEP
    if not PROGRAM:
        raise unittest.SkipTest("VORBENCH_PROGRAM is not set")
    if _SWEEP is None:
        out = scratch("sweep")
        spec = os.path.join(SCRATCH, "sweep_spec.yaml")
        with open(spec, "w") as f:
            f.write(SPEC)
        subprocess.run([PROGRAM, "sweep", spec, "--out", out, "--jobs", "1"], check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        _SWEEP = out
    return _SWEEP


def copy_of_sweep(name):
    out = scratch(name)
    shutil.copytree(cli_sweep(), out)
    return out


def cli_status(path):
    """`vorbench sweep status`'s counts."""
    done = subprocess.run([PROGRAM, "sweep", "status", path], check=True, capture_output=True,
                          text=True)
    found = re.search(r"runs: done (\d+) running (\d+) failed (\d+) pending (\d+)", done.stdout)
    return dict(zip(vorbench.Sweep.STATES, map(int, found.groups())))


def read_csv(path, delimiter=","):
    with open(path, newline="") as f:
        return list(csv.DictReader(f, delimiter=delimiter))


def assert_same_column(test, column, values, name):
    """A table column against the file's text: numbers (empty: NaN) or strings."""
    column = list(column)
    test.assertEqual(len(column), len(values), name)
    for got, text in zip(column, values):
        if isinstance(got, str):
            test.assertEqual(got, text, name)
        elif text == "":
            test.assertTrue(math.isnan(got), name)
        else:
            test.assertEqual(float(got), float(text), name)


class Sweeps(unittest.TestCase):
    def test_manifest_is_manifest_tsv(self):
        path = cli_sweep()
        sweep = vorbench.Sweep(path)
        lines = read_csv(os.path.join(path, "manifest.tsv"), "\t")
        self.assertEqual(len(sweep), 4)
        self.assertEqual(sweep.keys, [KEY])
        for line, row in zip(sweep.manifest, lines):
            self.assertEqual(line["index"], int(row["index"]))
            self.assertEqual((line["scenario"], line["seed"]), (row["scenario"], int(row["seed"])))
            self.assertEqual(line["swept"], {KEY: row[KEY]})
            self.assertEqual(";".join(line["sets"]), row["sets"])
            self.assertEqual((line["config_hash"], line["run_dir"]),
                             (row["config_hash"], row["run_dir"]))
        self.assertEqual([(m["scenario"], m["swept"][KEY]) for m in sweep.manifest],
                         [("h30", "0.2"), ("h30", "0.3"), ("h90", "0.2"), ("h90", "0.3")])

    def test_status_counts_as_the_cli(self):
        path = copy_of_sweep("sweep_status")
        sweep = vorbench.Sweep(path)
        self.assertEqual(sweep.status(), {"done": 4, "running": 0, "failed": 0, "pending": 0})
        self.assertEqual(sweep.status(), cli_status(path))
        runs = os.path.join(path, "runs")
        shutil.rmtree(os.path.join(runs, sweep.manifest[1]["run_dir"]))  # never started
        with open(os.path.join(runs, sweep.manifest[2]["run_dir"], "summary.json"), "w") as f:
            f.write("{")  # unreadable: run again
        self.assertEqual(sweep.states(), ["done", "pending", "failed", "done"])
        self.assertEqual(sweep.status(), {"done": 2, "running": 0, "failed": 1, "pending": 1})
        self.assertEqual(sweep.status(), cli_status(path))
        # sweep.csv says what the report saw; fresh=True what the runs say now.
        self.assertEqual(list(sweep.table()["status"]), ["done"] * 4)
        fresh = sweep.table(fresh=True)
        self.assertEqual(list(fresh["status"]), sweep.states())
        self.assertTrue(math.isnan(fresh["gain_last"][1]))

    def test_table_is_sweep_csv_and_the_runs_summaries(self):
        path = cli_sweep()
        sweep = vorbench.Sweep(path)
        rows = read_csv(os.path.join(path, "sweep.csv"))
        table = sweep.table()
        self.assertEqual(list(table.keys() if hasattr(table, "keys") else table.dtype.names),
                         list(rows[0]))
        for name in rows[0]:
            assert_same_column(self, table[name], [r[name] for r in rows], name)
        for i in range(len(sweep)):
            run = sweep.run(i)
            self.assertEqual(run.status, "complete")
            self.assertEqual(run.config[KEY], float(sweep.manifest[i]["swept"][KEY]))
            self.assertEqual(run.summary["scenario"], table["scenario"][i])
            last, first = run.summary["last"], run.summary["first"]
            self.assertAlmostEqual(float(table["gain_last"][i]), last["gain"], places=8)
            self.assertAlmostEqual(float(table["mae_ratio"][i]),
                                   last["mae_deg_s"] / first["mae_deg_s"], places=8)
            self.assertEqual(float(table[KEY][i]), float(sweep.manifest[i]["swept"][KEY]))

    def test_without_sweep_csv_the_table_is_built_as_the_report_writes_it(self):
        path = copy_of_sweep("sweep_no_csv")
        with open(os.path.join(path, "sweep.csv"), "rb") as f:
            reported = f.read()
        os.remove(os.path.join(path, "sweep.csv"))
        sweep = vorbench.Sweep(path)
        built = sweep.table()
        self.assertFalse(os.path.exists(os.path.join(path, "sweep.csv")))  # read, not written
        rows = read_csv(os.path.join(cli_sweep(), "sweep.csv"))
        for name in rows[0]:
            assert_same_column(self, built[name], [r[name] for r in rows], name)
        self.assertEqual(vorbench._core.sweep_csv(path).encode(), reported)

    def test_bad_files_name_the_file_and_line(self):
        path = copy_of_sweep("sweep_bad")
        csv_path = os.path.join(path, "sweep.csv")
        with open(csv_path) as f:
            text = f.read()
        lines = text.split("\n")
        fields = lines[2].split(",")
        fields[-6] = "x1"  # gain_last
        with open(csv_path, "w") as f:
            f.write("\n".join(lines[:2] + [",".join(fields)] + lines[3:]))
        with self.assertRaises(vorbench.RunFileError) as e:
            vorbench.Sweep(path).table()
        self.assertIn(f"{csv_path}:3: gain_last 'x1' is not a number", str(e.exception))
        self.assertEqual((e.exception.file, e.exception.line), (csv_path, 3))
        with open(csv_path, "w") as f:
            f.write(text[:-3])
        with self.assertRaisesRegex(vorbench.RunFileError, f"{re.escape(csv_path)}:5: truncated"):
            vorbench.Sweep(path).table()
        manifest = os.path.join(path, "manifest.tsv")
        with open(manifest, "a") as f:
            f.write("9\th30\n")
        with self.assertRaisesRegex(vorbench.RunFileError, f"{re.escape(manifest)}:6: "):
            vorbench.Sweep(path)
        with self.assertRaisesRegex(vorbench.RunFileError, "not a sweep folder"):
            vorbench.Sweep(os.path.join(path, "runs"))


class PipInstall(unittest.TestCase):
    def test_pip_installs_the_built_package_offline_into_a_target(self):
        build = os.path.dirname(os.path.dirname(vorbench.__file__))  # build/python
        source = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
        target = scratch("pip_target")
        env = dict(os.environ, VORBENCH_BUILD_DIR=os.path.dirname(build))
        env.pop("PYTHONPATH", None)
        done = subprocess.run([sys.executable, "-m", "pip", "install", "--no-build-isolation",
                               "--no-index", "--no-deps", "--target", target, source],
                              capture_output=True, text=True, env=env, timeout=300)
        if done.returncode != 0 and "No module named pip" in done.stderr:
            raise unittest.SkipTest("no pip for this interpreter (Debian: python3-pip)")
        self.assertEqual(done.returncode, 0, done.stdout + done.stderr)
        installed = os.path.join(target, "vorbench")
        self.assertTrue([n for n in os.listdir(installed) if n.startswith("_core.")])
        # The installed copy, not the build tree, reads the CLI's run.
        probe = ("import vorbench, sys; print(vorbench.__file__); "
                 "print(vorbench.Run(sys.argv[1]).summary['last']['gain'])")
        done = subprocess.run([sys.executable, "-c", probe, cli_h30()], capture_output=True,
                              text=True, env=dict(env, PYTHONPATH=target), cwd=SCRATCH)
        self.assertEqual(done.returncode, 0, done.stderr)
        file, gain = done.stdout.split()
        self.assertEqual(os.path.dirname(file), installed)
        self.assertEqual(float(gain), vorbench.Run(cli_h30()).summary["last"]["gain"])
        self.assertFalse(os.path.exists(os.path.join(source, "build")))  # source tree clean
        self.assertFalse([n for n in os.listdir(source) if n.endswith(".egg-info")])


class Pandas(unittest.TestCase):
    def setUp(self):
        try:
            import pandas  # noqa: F401
        except ImportError:
            self.skipTest("pandas is not installed (Debian: python3-pandas); tables are numpy "
                          "record arrays")

    def test_trials_and_tables_are_dataframes(self):
        import pandas

        run = vorbench.Run(cli_h30())
        trials = run.trials
        self.assertIsInstance(trials, pandas.DataFrame)
        rows = read_csv(os.path.join(cli_h30(), "trials.csv"))
        self.assertEqual(list(trials.columns), list(rows[0]))
        self.assertEqual(len(trials), len(rows))
        for name in trials.columns:
            np.testing.assert_array_equal(trials[name].to_numpy(dtype=float),
                                          [float(r[name]) for r in rows], name)
        best = trials.loc[trials["mae_deg_s"].idxmin(), "trial"]
        self.assertEqual(best, int(min(rows, key=lambda r: float(r["mae_deg_s"]))["trial"]))
        table = vorbench.Sweep(cli_sweep()).table()
        self.assertIsInstance(table, pandas.DataFrame)
        means = table.groupby("scenario")["gain_last"].mean()
        sweep_rows = read_csv(os.path.join(cli_sweep(), "sweep.csv"))
        for scenario in ("h30", "h90"):
            gains = [float(r["gain_last"]) for r in sweep_rows if r["scenario"] == scenario]
            self.assertAlmostEqual(means[scenario], sum(gains) / len(gains), places=12)


if __name__ == "__main__":
    unittest.main()
