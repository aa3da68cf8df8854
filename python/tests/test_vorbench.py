"""The Python package against the program: the same bytes from a Python run as from `vorbench run`,
the readers against the files read independently (csv, json, numpy), bad files refused with the
file and line, the interpreter lock released while the engine runs, the examples.

Run by ctest (python_package): PYTHONPATH=build/python, VORBENCH_PROGRAM=build/apps/vorbench,
VORBENCH_TEST_DIR a scratch folder.
"""
import csv
import json
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
import unittest

import numpy as np

import vorbench

PROGRAM = os.environ.get("VORBENCH_PROGRAM", "")
SCRATCH = os.environ.get("VORBENCH_TEST_DIR") or tempfile.mkdtemp(prefix="vorbench-python-")
EXAMPLES = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "examples")
# What a run of the loop writes and both writers must agree on, byte for byte.
SAME_BYTES = ["trials.csv", "trace_first.csv", "trace_last.csv", "spikes_first.csv",
              "spikes_last.csv", "weights_pfpc_start.npy", "weights_pfpc_end.npy",
              "weights_mfvn_start.npy", "weights_mfvn_end.npy", "config.yaml"]


def scratch(name):
    path = os.path.join(SCRATCH, name)
    shutil.rmtree(path, ignore_errors=True)
    return path


def cli_run(out, *args, trials=10):
    if not PROGRAM:
        raise unittest.SkipTest("VORBENCH_PROGRAM is not set")
    subprocess.run([PROGRAM, "run", "h30", "--trials", str(trials), "--no-plots", "--out", out,
                    *args],
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    return out


_CLI_RUN = None


def cli_h30():
    """One 10-trial h30 run of the command line, shared by the tests."""
    global _CLI_RUN
    if _CLI_RUN is None:
        _CLI_RUN = cli_run(scratch("cli_h30"))
    return _CLI_RUN


class SameAsCommandLine(unittest.TestCase):
    def test_python_run_of_h30_equals_the_cli_run_byte_for_byte(self):
        cli = cli_h30()
        exp = vorbench.Experiment("h30", trials=10)
        seen = []
        exp.run_trials(10, callback=lambda m: seen.append(m["trial"]))
        self.assertEqual(seen, list(range(1, 11)))
        with open(os.path.join(cli, "trials.csv")) as f:
            self.assertEqual(exp.trials_csv(), f.read())
        out = scratch("python_h30")
        exp.save(out)
        for name in SAME_BYTES:
            with open(os.path.join(cli, name), "rb") as a, open(os.path.join(out, name), "rb") as b:
                self.assertEqual(a.read(), b.read(), name)
        # The weights in memory are the end weights the CLI wrote.
        np.testing.assert_array_equal(
            exp.weights("pfpc").astype(np.float32), np.load(os.path.join(cli, "weights_pfpc_end.npy")))

    def test_overrides_are_the_clis_set(self):
        key = "calibration.teaching_w_nS"
        cli = cli_run(scratch("cli_h30_set"), "--set", f"{key}=0.3", trials=3)
        exp = vorbench.Experiment("h30", trials=3, overrides={key: 0.3})
        exp.run_trials(3)
        with open(os.path.join(cli, "trials.csv")) as f:
            self.assertEqual(exp.trials_csv(), f.read())
        self.assertEqual(exp.parameters[key], 0.3)

    def test_a_loaded_state_continues_as_the_clis_load_state(self):
        saved = cli_run(scratch("cli_h30_saved"), "--save-state", trials=4)
        cont = cli_run(scratch("cli_h30_cont"), "--load-state", saved, trials=3)
        exp = vorbench.Experiment("h30", trials=3)
        exp.load_state(saved)
        exp.run_trials(3)
        with open(os.path.join(cont, "trials.csv")) as f:
            self.assertEqual(exp.trials_csv(), f.read())
        # A state saved by the package continues as the CLI's does.
        first = vorbench.Experiment("h30", trials=4)
        first.run_trials(4)
        state = os.path.join(scratch("py_state"), "state.bin")
        os.makedirs(os.path.dirname(state))
        first.save_state(state)
        again = vorbench.Experiment("h30", trials=3, load_state=state)
        again.run_trials(3)
        self.assertEqual(again.trials_csv(), exp.trials_csv())
        with self.assertRaisesRegex(RuntimeError, "before the first trial"):
            again.load_state(state)


    def test_the_mujoco_head_gives_the_clis_bytes(self):
        if "sim" not in vorbench._core.backend_names():
            self.skipTest("this build has no sim backend")
        cli = cli_run(scratch("cli_h30_sim"), "--backend", "sim", trials=2)
        exp = vorbench.Experiment("h30", backend="sim", trials=2)
        exp.run_trials(2)
        out = scratch("python_h30_sim")
        exp.save(out)
        for name in SAME_BYTES:
            with open(os.path.join(cli, name), "rb") as a, open(os.path.join(out, name), "rb") as b:
                self.assertEqual(a.read(), b.read(), name)


class Readers(unittest.TestCase):
    def setUp(self):
        self.dir = cli_h30()
        self.run = vorbench.Run(self.dir)

    def path(self, name):
        return os.path.join(self.dir, name)

    def test_summary(self):
        with open(self.path("summary.json")) as f:
            on_disk = json.load(f)
        self.assertEqual(self.run.status, "complete")
        for key in ("scenario", "plane", "trials", "seed", "backend", "first", "last"):
            self.assertEqual(self.run.summary[key], on_disk[key], key)
        self.assertIsInstance(self.run.summary["last"]["gain"], float)

    def test_trials(self):
        with open(self.path("trials.csv")) as f:
            rows = list(csv.DictReader(f))
        columns = self.run.trial_columns()
        self.assertEqual(list(columns), list(rows[0]))
        for name, column in columns.items():
            np.testing.assert_array_equal(column, [float(r[name]) for r in rows], name)
        table = self.run.trials
        self.assertEqual(len(table), 10)
        self.assertEqual(list(table["trial"]), list(range(1, 11)))

    def test_traces_spikes_weights_config(self):
        for part in ("first", "last"):
            trace = self.run.trace(part)
            on_disk = np.loadtxt(self.path(f"trace_{part}.csv"), delimiter=",", skiprows=1)
            self.assertEqual(len(trace), on_disk.shape[1])
            for i, column in enumerate(trace.values()):
                np.testing.assert_array_equal(column, on_disk[:, i])
            with open(self.path(f"spikes_{part}.csv")) as f:
                rows = list(csv.DictReader(f))
            spikes = self.run.spikes(part)
            self.assertEqual(len(spikes["t_s"]), len(rows))
            np.testing.assert_array_equal(spikes["t_s"], [float(r["t_s"]) for r in rows])
            self.assertEqual(list(spikes["population"]), [r["population"] for r in rows])
            pc = self.run.spikes(part, population="PC")
            self.assertEqual(len(pc["t_s"]), sum(r["population"] == "PC" for r in rows))
        for synapse, shape in (("pfpc", (2000, 200)), ("mfvn", (100, 200))):
            for when in ("start", "end"):
                w = self.run.weights(synapse, when)
                self.assertEqual((w.dtype, w.shape), (np.float32, shape))
                np.testing.assert_array_equal(w, np.load(self.path(f"weights_{synapse}_{when}.npy")))
        config = self.run.config
        self.assertEqual((config["scenario"], config["trials"]), ("h30", 10))
        self.assertEqual(config["calibration.teaching_w_nS"], 0.2)
        self.assertIs(config["plasticity.pfpc"], True)

    def test_realtime_and_state_files(self):
        out = cli_run(scratch("cli_h30_realtime"), "--realtime", "--save-state", trials=2)
        run = vorbench.Run(out)
        with open(os.path.join(out, "realtime.csv")) as f:
            rows = list(csv.DictReader(f))
        realtime = run.realtime()
        self.assertEqual(list(realtime), list(rows[0]))
        for name, column in realtime.items():
            np.testing.assert_array_equal(column, [float(r[name]) for r in rows], name)
        state = run.state()
        self.assertEqual(dict(state["notes"])["trials_done"], "2")
        self.assertEqual(dict(state["notes"])["run_dir"], os.path.abspath(out))
        self.assertIn("network", state["sections"])
        import matplotlib

        matplotlib.use("Agg")
        self.assertEqual(len(vorbench.figures.realtime(run).axes), 3)
        with open(os.path.join(out, "realtime.csv"), "a") as f:
            f.write("99,1,9,1\n")
        with self.assertRaisesRegex(vorbench.RunFileError,
                                    f"realtime.csv:{len(rows) + 2}: column 'level' is '9'"):
            run.realtime()
        with open(os.path.join(out, "state_end.bin"), "r+b") as f:
            f.truncate(200)
        with self.assertRaisesRegex(vorbench.StateFileError, "state_end.bin"):
            run.state()

    def test_batch_table(self):
        batch_dir = scratch("batch")
        os.makedirs(batch_dir)
        shutil.copytree(self.dir, os.path.join(batch_dir, "h30"))
        batch = vorbench.Batch(batch_dir)
        table = batch.table()
        self.assertEqual(list(table["scenario"]), ["h30"])
        self.assertAlmostEqual(float(table["gain_last"][0]), self.run.summary["last"]["gain"])
        with self.assertRaisesRegex(vorbench.RunFileError, "no run directory"):
            vorbench.Batch(os.path.join(batch_dir, "h30"))

    def test_figures(self):
        import matplotlib

        matplotlib.use("Agg")
        for name, panels in (("mae", 3), ("last_trial", 1), ("weights", 8), ("activity", 18)):
            fig = getattr(vorbench.figures, name)(self.run)
            self.assertEqual(len(fig.axes), panels, name)


class BadFiles(unittest.TestCase):
    def broken(self, name, edit):
        """A copy of the CLI's run with one file edited; returns (run dir, path of the file)."""
        out = scratch("bad_" + name.replace(".", "_"))
        shutil.copytree(cli_h30(), out)
        path = os.path.join(out, name)
        with open(path, "rb") as f:
            data = f.read()
        with open(path, "wb") as f:
            f.write(edit(data))
        return out, path

    def test_a_truncated_trials_csv_names_the_file_and_line(self):
        out, path = self.broken("trials.csv", lambda d: d[:-7])
        with self.assertRaises(vorbench.RunFileError) as e:
            vorbench.Run(out).trials
        self.assertIn(f"{path}:11", str(e.exception))
        self.assertEqual((e.exception.file, e.exception.line), (path, 11))

    def test_a_bad_field_names_the_line_and_column(self):
        def edit(d):
            lines = d.split(b"\n")
            lines[3] = b"3,abc" + lines[3][lines[3].index(b",", 2):]
            return b"\n".join(lines)
        out, path = self.broken("trials.csv", edit)
        with self.assertRaisesRegex(vorbench.RunFileError, f"{path}:4: column 'mae_deg_s' has 'abc'"):
            vorbench.Run(out).trials

    def test_bad_spikes_trace_weights_and_summary(self):
        out, path = self.broken("spikes_last.csv", lambda d: d.replace(b",PC,", b",XX,", 1))
        with self.assertRaisesRegex(vorbench.RunFileError, f"{path}:\\d+: unknown population 'XX'"):
            vorbench.Run(out).spikes("last")
        out, path = self.broken("trace_last.csv", lambda d: d[:len(d) // 2])
        with self.assertRaisesRegex(vorbench.RunFileError, f"{path}:\\d+: truncated"):
            vorbench.Run(out).trace("last")
        out, path = self.broken("weights_pfpc_end.npy", lambda d: d[:1000])
        with self.assertRaisesRegex(vorbench.RunFileError, path):
            vorbench.Run(out).weights("pfpc", "end")
        out, path = self.broken("summary.json", lambda d: d[:40])
        with self.assertRaisesRegex(vorbench.RunFileError, path):
            vorbench.Run(out)
        out, path = self.broken("summary.json",
                                lambda d: d.replace(b'"schema_version": 1', b'"schema_version": 7'))
        self.assertIn("schema_version 7", " ".join(vorbench.Run(out).notes))

    def test_a_bad_key_names_the_key(self):
        with self.assertRaises(vorbench.ScenarioError) as e:
            vorbench.Experiment("h30", overrides={"network.vn.v_threshold_mVx": 1})
        self.assertIn("network.vn.v_threshold_mVx", str(e.exception))
        self.assertEqual(e.exception.key, "network.vn.v_threshold_mVx")
        with self.assertRaisesRegex(ValueError, "calibration.teaching_w_nS"):
            vorbench.Experiment("h30", overrides={"calibration.teaching_w_nS": -1})
        with self.assertRaisesRegex(vorbench.ScenarioError, "no_such_scenario"):
            vorbench.Experiment("no_such_scenario")

    def test_save_needs_the_scenarios_trials(self):
        exp = vorbench.Experiment("h30", trials=3)
        exp.run_trials(2)
        with self.assertRaisesRegex(ValueError, "2 trials, its scenario 3"):
            exp.save(scratch("short"))
        self.assertFalse(os.path.exists(os.path.join(SCRATCH, "short", "trials.csv")))


class Engine(unittest.TestCase):
    def test_the_interpreter_lock_is_released_while_a_trial_runs(self):
        exp = vorbench.Experiment("h30", trials=3)
        ticks = []
        stop = threading.Event()

        def count():
            while not stop.is_set():
                ticks.append(time.perf_counter())
                time.sleep(0.001)

        thread = threading.Thread(target=count)
        thread.start()
        time.sleep(0.02)
        begin = time.perf_counter()
        exp._run.run_trial()  # one call into C++: with the lock held no tick could fall inside it
        end = time.perf_counter()
        stop.set()
        thread.join()
        inside = [t for t in ticks if begin < t < end]
        self.assertGreater(end - begin, 0.01)  # a 1 s trial, at most ~40x real time here
        self.assertGreaterEqual(len(inside), 5, f"{len(inside)} ticks in {end - begin:.3f} s")

    def test_network_by_hand(self):
        net = vorbench.Network("h30", overrides={"network.pfpc_w_initial_nS": 3.0})
        w = net.pfpc_weights
        self.assertEqual(w.shape, (2000, 200))
        self.assertFalse(w.flags.writeable)
        np.testing.assert_array_equal(w, 3.0)
        self.assertEqual(net.parameters["network.pfpc_w_initial_nS"], 3.0)
        net.record(True)
        for k in range(50):  # 50 granular states of 2 ms, the agonist IO group taught hard
            net.set_gc_state(k)
            net.set_inputs(30.0, 1.0, 0.0)
            counts = net.advance_to(2.0 * (k + 1))
        self.assertAlmostEqual(net.time_ms, 100.0)
        spikes = net.spikes()
        self.assertGreater(len(spikes["t_s"]), 0)
        self.assertTrue(np.all(spikes["t_s"] <= 0.1 + 1e-9))
        self.assertIn("rates_hz", counts)
        # The view is the network's storage: it shows the learning without being fetched again.
        self.assertFalse(np.all(w == 3.0))
        net.set_pfpc_weight(0, 0, 1.5)
        self.assertEqual(w[0, 0], 1.5)
        with self.assertRaisesRegex(ValueError, "does not go back"):
            net.advance_to(1.0)


class Examples(unittest.TestCase):
    def example(self, name, *args):
        done = subprocess.run([sys.executable, os.path.join(EXAMPLES, name), *args],
                              capture_output=True, text=True, timeout=600)
        self.assertEqual(done.returncode, 0, done.stderr)
        return done.stdout

    def test_batch_mae_curves(self):
        batch_dir = scratch("example_batch")
        os.makedirs(batch_dir)
        shutil.copytree(cli_h30(), os.path.join(batch_dir, "h30"))
        out = self.example("batch_mae_curves.py", batch_dir)
        self.assertIn("h30", out)
        self.assertTrue(os.path.getsize(os.path.join(batch_dir, "mae_curves.png")) > 1000)

    def test_change_calibration(self):
        out = self.example("change_calibration.py", "--trials", "3")
        self.assertIn("calibration.teaching_w_nS 0.2 vs 0.4", out)
        self.assertEqual(len([line for line in out.splitlines() if line.startswith("    ")]), 3)


if __name__ == "__main__":
    unittest.main()
