"""Frequency-sweep folders: FrequencySweep(path) on a tiny `vorbench sweep-frequency` the command
line makes (a trained state and the untrained network, two frequencies), its points and table
against bode.csv read with csv, each point's run against its trials.csv read with csv, and bad
bode.csv files refused with the file and the line.

Run by ctest (python_package) with test_vorbench.py's environment.
"""
import csv
import math
import os
import shutil
import subprocess
import unittest

import vorbench
from test_vorbench import PROGRAM, SCRATCH, scratch

FREQUENCIES = "0.5,2"
MEASURED = 2
_SWEEP = None


def cli_frequency_sweep():
    """A 2-trial h90 saved state, then the sweep of it and of the untrained network at 0.5 and
    2 Hz (1 s of settling, 2 measured trials each), made by the command line once."""
    global _SWEEP
    if not PROGRAM:
        raise unittest.SkipTest("VORBENCH_PROGRAM is not set")
    if _SWEEP is None:
        trained, out = scratch("bode_trained"), scratch("bode")
        subprocess.run([PROGRAM, "run", "h90", "--trials", "2", "--no-plots", "--save-state",
                        "--out", trained], check=True, stdout=subprocess.DEVNULL,
                       stderr=subprocess.PIPE)
        subprocess.run([PROGRAM, "sweep-frequency", "--state", trained, "--compare-untrained",
                        "--frequencies", FREQUENCIES, "--trials-per-frequency", str(MEASURED),
                        "--settle-s", "1", "--no-plots", "--out", out], check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        _SWEEP = out
    return _SWEEP


def bode_rows(path):
    with open(os.path.join(path, "bode.csv"), newline="") as f:
        return list(csv.DictReader(f))


def copy_with_bode(name, text):
    out = scratch(name)
    shutil.copytree(cli_frequency_sweep(), out)
    with open(os.path.join(out, "bode.csv"), "w") as f:
        f.write(text)
    return out


TEXT_COLUMNS = ("condition", "state", "run_dir")
INT_COLUMNS = ("settle_trials", "measured_trials")


class FrequencySweepReader(unittest.TestCase):
    def test_points_are_bode_csv_read_with_csv(self):
        path = cli_frequency_sweep()
        rows = bode_rows(path)
        sweep = vorbench.FrequencySweep(path)
        self.assertEqual(len(sweep), 4)  # 2 conditions x 2 frequencies
        self.assertEqual(len(rows), 4)
        self.assertEqual(list(sweep.COLUMNS), list(rows[0]))
        self.assertEqual(sweep.conditions, ["untrained", "bode_trained"])
        self.assertEqual(sweep.frequencies_hz, [0.5, 2.0])
        for point, row in zip(sweep.points, rows):
            for name, text in row.items():
                if name in TEXT_COLUMNS:
                    self.assertEqual(point[name], text, name)
                elif name == "peak_lowered":
                    self.assertIs(point[name], text == "1")
                elif name in INT_COLUMNS:
                    self.assertEqual(point[name], int(text), name)
                else:
                    self.assertEqual(point[name], float(text), name)
        # 1 s of settling is ceil(1 s x f) unmeasured trials of one period each.
        self.assertEqual([p["settle_trials"] for p in sweep.points], [1, 2, 1, 2])
        self.assertEqual({p["measured_trials"] for p in sweep.points}, {MEASURED})

    def test_table_columns_are_the_files(self):
        path = cli_frequency_sweep()
        rows = bode_rows(path)
        table = vorbench.FrequencySweep(path).table()
        for name in vorbench.FrequencySweep.COLUMNS:
            column = list(table[name])
            if name in TEXT_COLUMNS:
                self.assertEqual(column, [r[name] for r in rows], name)
            elif name == "peak_lowered":
                self.assertEqual([bool(v) for v in column], [r[name] == "1" for r in rows])
            else:
                self.assertEqual([float(v) for v in column], [float(r[name]) for r in rows], name)
        trained = vorbench.FrequencySweep(path).table("bode_trained")
        self.assertEqual(len(trained), 2)
        self.assertEqual(set(trained["condition"]), {"bode_trained"})
        with self.assertRaises(KeyError):
            vorbench.FrequencySweep(path).table("no_such_condition")

    def test_each_point_is_its_run(self):
        path = cli_frequency_sweep()
        sweep = vorbench.FrequencySweep(path)
        self.assertEqual(len(sweep.runs), 4)
        for i, point in enumerate(sweep.points):
            run = sweep.run(i)
            self.assertEqual(run.path, os.path.join(path, point["run_dir"]))
            self.assertEqual(run.status, "complete")
            with open(os.path.join(run.path, "trials.csv"), newline="") as f:
                trials = list(csv.DictReader(f))
            self.assertEqual(len(trials), point["settle_trials"] + point["measured_trials"])
            measured = [float(t["gain"]) for t in trials[-point["measured_trials"]:]]
            # bode.csv has 6 significant digits, trials.csv its own precision.
            self.assertTrue(math.isclose(point["gain"], sum(measured) / len(measured),
                                         rel_tol=1e-5, abs_tol=1e-9), point)
            self.assertTrue(math.isclose(point["gain_last"], measured[-1], rel_tol=1e-5,
                                         abs_tol=1e-9), point)
            self.assertIn(f"{point['peak_velocity_deg_s']:g} deg/s at "
                          f"{point['frequency_hz']:g} Hz", run.config["motion"])
            self.assertEqual(run.config["plasticity.pfpc"], False)
            self.assertEqual(run.config["loop.dark"], True)

    def test_bad_files_name_the_file_and_line(self):
        good = open(os.path.join(cli_frequency_sweep(), "bode.csv")).read()
        lines = good.split("\n")
        fields = lines[2].split(",")
        fields[8] = "0.3x"  # gain
        cases = {
            "bode_bad_number": ("\n".join(lines[:2] + [",".join(fields)] + lines[3:]), 3,
                                "column 'gain' has '0.3x', not a number"),
            "bode_truncated": (good[:-1], 5, "truncated: the last line has no line end"),
            "bode_bad_header": (good.replace("gain_sd", "gain_sdx", 1), 1, "header is"),
            "bode_short_row": ("\n".join(lines[:3] + [lines[3].rsplit(",", 2)[0]] + lines[4:]),
                               4, "fields, expected 15"),
            "bode_bad_frequency": (good.replace("\nuntrained,,0.5,", "\nuntrained,,7,", 1), 2,
                                   "frequency_hz is 7, outside (0, 5] Hz"),
        }
        for name, (text, line, message) in cases.items():
            path = copy_with_bode(name, text)
            with self.assertRaises(vorbench.RunFileError) as caught:
                vorbench.FrequencySweep(path)
            file = os.path.join(path, "bode.csv")
            self.assertEqual(caught.exception.file, file, name)
            self.assertEqual(caught.exception.line, line, name)
            self.assertIn(f"{file}:{line}: ", str(caught.exception), name)
            self.assertIn(message, str(caught.exception), name)
            self.assertIn("write it again with `vorbench sweep-frequency", str(caught.exception),
                          name)
        missing = scratch("bode_missing")
        os.makedirs(missing)
        with self.assertRaises(vorbench.RunFileError) as caught:
            vorbench.FrequencySweep(missing)
        self.assertIn(os.path.join(missing, "bode.csv") + ": missing", str(caught.exception))


if __name__ == "__main__":
    unittest.main()
