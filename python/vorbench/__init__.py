"""vorbench from Python: read every file a run writes, drive the engine and the loop.

    import vorbench
    run = vorbench.Run("results/h150")
    run.summary["last"]["gain"]          # summary.json, as the C++ reader checks it
    run.trials                           # trials.csv (pandas DataFrame, else numpy record array)
    run.weights("pfpc", "end")           # float32 GC x PC
    exp = vorbench.Experiment("h30", overrides={"calibration.teaching_w_nS": 0.3})
    exp.run_trials(20, callback=print)

The files are read by the program's own C++ readers (experiment/run_dir.h), so the package and
the program accept and refuse the same files with the same messages. Docs: docs/python.md.
"""

import functools
import json
import os
import sys
import time

from . import _core
from ._core import RunFileError, ScenarioError, StateFileError  # noqa: F401 (the errors)
from ._paths import BUILD_PYTHON, SOURCE_DIR

__all__ = ["Run", "Batch", "Sweep", "FrequencySweep", "Experiment", "Network", "RunFileError",
           "ScenarioError", "StateFileError", "SCENARIOS_DIR", "figures"]

SCENARIOS_DIR = os.path.join(SOURCE_DIR, "scenarios")
_FILES = _core.RUN_FILES


# numpy is imported when an array is asked for, not with the package: the readers of a run's
# summary, status and config, of a batch's runs and of a sweep's manifest and status work in an
# interpreter without numpy (a pyenv python3 first on PATH).
def _numpy(what):
    """numpy, or an ImportError naming `what` needs it, this interpreter and the build's."""
    try:
        import numpy
    except ImportError:
        raise ImportError(
            f"vorbench: {what} gives numpy arrays, and this interpreter ({sys.executable}, "
            f"Python {sys.version.split()[0]}) has no numpy. The package was built with "
            f"{BUILD_PYTHON}, which has it. Fix: run this with {BUILD_PYTHON} (after "
            f"`{BUILD_PYTHON} python/install.py`), or install numpy into {sys.executable}; "
            "summary, status and config need no numpy") from None
    return numpy


def _needs_numpy(method):
    """Checks for numpy before the C++ side makes an array (pybind11 imports it then)."""
    @functools.wraps(method)
    def checked(self, *args, **kwargs):
        _numpy(f"{type(self).__name__}.{method.__name__}")
        return method(self, *args, **kwargs)
    return checked


def _table(columns):
    """{column: array} as a pandas DataFrame when pandas is there, else a numpy record array."""
    np = _numpy("a table")
    try:
        import pandas
    except ImportError:
        return np.rec.fromarrays(list(columns.values()), names=list(columns))
    return pandas.DataFrame(columns)


def _sets(overrides):
    """An overrides dict as `--set KEY=VALUE` strings (booleans as true/false)."""
    sets = []
    for key, value in (overrides or {}).items():
        if isinstance(value, bool):
            value = "true" if value else "false"
        sets.append(f"{key}={value}")
    return sets


def _which(part, name):
    if part not in ("first", "last"):
        raise ValueError(f"{name}({part!r}): give 'first' or 'last'")
    return part


class Run:
    """A run directory (docs/run-directory.md), read with the program's readers.

    Opening it reads and checks summary.json (or, while RUNNING is there, the summary the run
    started with); the other files are read, and checked, when asked for. Every problem raises
    RunFileError naming the file and line, with the C++ reader's message."""

    def __init__(self, path):
        self.path = os.fspath(path)
        text, self.status = _core.read_run_summary(self.path)
        self.summary = json.loads(text)
        self._config = None

    def _file(self, key):
        return os.path.join(self.path, _FILES[key])

    def __repr__(self):
        s = self.summary
        return f"Run({self.path!r}: {s['scenario']}, {s['trials']} trials, {self.status})"

    @property
    def notes(self):
        """What the reader of the whole directory found wrong but readable (cut short, ...)."""
        return _core.read_run_notes(self.path)

    @property
    @_needs_numpy
    def trials(self):
        """trials.csv: one row per trial (trial, mae_deg_s, gain, phase_deg, cf_rate_hz, ...)."""
        return _table(_core.read_trials(self._file("trials")))

    @_needs_numpy
    def trial_columns(self):
        """trials.csv as {column: numpy array}."""
        return _core.read_trials(self._file("trials"))

    @_needs_numpy
    def trace(self, part="last"):
        """trace_first.csv or trace_last.csv as {column: numpy array}."""
        return _core.read_trace(self._file("trace_" + _which(part, "trace")))

    @_needs_numpy
    def spikes(self, part="last", population=None):
        """spikes_first.csv or spikes_last.csv as {t_s, population, neuron}; `population` (MF,
        GC, PC, IO or VN) keeps that population's spikes."""
        spikes = _core.read_spikes(self._file("spikes_" + _which(part, "spikes")))
        if population is None:
            return spikes
        chosen = spikes["population"] == population
        return {name: column[chosen] for name, column in spikes.items()}

    @_needs_numpy
    def weights(self, synapse="pfpc", when="end"):
        """weights_{pfpc,mfvn}_{start,end}.npy: float32, GC x PC (pfpc) or MF x VN (mfvn)."""
        if synapse not in ("pfpc", "mfvn") or when not in ("start", "end"):
            raise ValueError(f"weights({synapse!r}, {when!r}): give 'pfpc' or 'mfvn', and "
                             "'start' or 'end'")
        return _core.read_npy(self._file(f"weights_{synapse}_{when}"))

    @_needs_numpy
    def realtime(self):
        """realtime.csv (realtime runs) as {wall_s, st_net_minus_rt_ms, level, speed}."""
        return _core.read_realtime(self._file("realtime"))

    def state(self):
        """state_end.bin (--save-state), checked: its header (version, structure, notes: trials
        done, backend, motion, run_dir, scenario) and its sections' names."""
        return _core.read_state_header(self._file("state_end"))

    @property
    def config(self):
        """config.yaml as the run resolved it: scenario, plane, trials, seed, backend, motion and
        every parameter by its dotted key (`vorbench params`)."""
        if self._config is None:
            self._config = _core.read_config(self._file("config"))
        return self._config


class Batch:
    """A batch folder (`vorbench batch`): a run directory per scenario, named by it; `.runs`
    maps the folder names to their Run."""

    def __init__(self, path):
        self.path = os.fspath(path)
        if not os.path.isdir(self.path):
            raise RunFileError(f"{self.path}: not a directory (give a batch folder written by "
                               "`vorbench batch`)")
        self.runs = {}
        for entry in sorted(os.listdir(self.path)):
            folder = os.path.join(self.path, entry)
            if os.path.isdir(folder) and any(
                    os.path.exists(os.path.join(folder, _FILES[k])) for k in ("summary", "running")):
                self.runs[entry] = Run(folder)  # the folder is the scenario's name
        if not self.runs:
            raise RunFileError(f"{self.path}: no run directory in it (give a batch folder "
                               "written by `vorbench batch`)")

    def __getitem__(self, scenario):
        return self.runs[scenario]

    def __iter__(self):
        return iter(self.runs.values())

    def table(self):
        """One row per run: scenario, status, trials, MAE first and last, the MAE ratio, the last
        trial's gain, phase and CF rate."""
        nan = float("nan")
        rows = {k: [] for k in ("scenario", "status", "trials", "mae_first_deg_s",
                                "mae_last_deg_s", "mae_ratio", "gain_last", "phase_last_deg",
                                "cf_first_hz", "cf_last_hz")}
        for name, run in self.runs.items():
            s = run.summary
            first, last = s.get("first") or {}, s.get("last") or {}

            def number(part, key):
                value = part.get(key)
                return nan if value is None else float(value)

            mae_first, mae_last = number(first, "mae_deg_s"), number(last, "mae_deg_s")
            rows["scenario"].append(name)
            rows["status"].append(run.status)
            rows["trials"].append(int(s["trials"]))
            rows["mae_first_deg_s"].append(mae_first)
            rows["mae_last_deg_s"].append(mae_last)
            rows["mae_ratio"].append(mae_last / mae_first if mae_first > 0 else nan)
            rows["gain_last"].append(number(last, "gain"))
            rows["phase_last_deg"].append(number(last, "phase_deg"))
            rows["cf_first_hz"].append(number(first, "cf_rate_hz"))
            rows["cf_last_hz"].append(number(last, "cf_rate_hz"))
        np = _numpy("Batch.table")
        return _table({k: np.array(v) for k, v in rows.items()})


class Sweep:
    """A sweep folder (`vorbench sweep`, docs/sweeps.md), read with the program's readers
    (experiment/sweep.h): manifest.tsv, the runs' states, sweep.csv and the run directories."""

    STATES = ("done", "running", "failed", "pending")

    def __init__(self, path):
        self.path = os.fspath(path)
        self.manifest = _core.read_sweep_manifest(self.path)  # checks it, file and line

    def __repr__(self):
        return f"Sweep({self.path!r}: {len(self.manifest)} runs)"

    def __len__(self):
        return len(self.manifest)

    @property
    def keys(self):
        """The swept keys, in the manifest's column order."""
        return list(self.manifest[0]["swept"]) if self.manifest else []

    def states(self):
        """Each manifest line's state now: done, running, failed or pending."""
        return _core.sweep_run_states(self.path)

    def status(self):
        """The runs counted by state, as `vorbench sweep status` counts them:
        {"done": n, "running": n, "failed": n, "pending": n}."""
        states = self.states()
        return {state: states.count(state) for state in self.STATES}

    @_needs_numpy
    def table(self, fresh=False):
        """sweep.csv, one row per run (index, scenario, status, seed, the swept keys, the first
        and last MAE, the ratio, the last gain and phase, the first and last CF rate,
        config_hash, run_dir). Without sweep.csv (or with fresh=True) the rows
        `vorbench sweep report` would write now, from the runs' summaries."""
        return _table(_core.read_sweep_table(self.path, bool(fresh)))

    def run(self, index):
        """Manifest line `index`'s run directory as a Run."""
        line = self.manifest[index]
        return Run(os.path.join(self.path, "runs", line["run_dir"]))


class FrequencySweep:
    """A `vorbench sweep-frequency` folder (experiment/frequency_sweep.h): bode.csv, read and
    checked by the program's reader, and a run directory per condition and frequency.

    `.points` is bode.csv's rows as dicts (condition, state, frequency_hz, peak_velocity_deg_s,
    peak_lowered, head_amplitude_deg, settle_trials, measured_trials, gain, gain_sd, phase_deg,
    eye_lead_deg, gain_last, phase_last_deg, run_dir); no numpy needed."""

    COLUMNS = tuple(_core.BODE_COLUMNS)
    _DTYPES = {"condition": str, "state": str, "run_dir": str, "peak_lowered": bool,
               "settle_trials": int, "measured_trials": int}

    def __init__(self, path):
        self.path = os.fspath(path)
        if not os.path.isdir(self.path):
            raise RunFileError(f"{self.path}: not a directory (give the --out folder of "
                               "`vorbench sweep-frequency`)")
        self.points = _core.read_bode_csv(os.path.join(self.path, _core.BODE_CSV))

    def __repr__(self):
        return (f"FrequencySweep({self.path!r}: {len(self.points)} points, conditions "
                f"{', '.join(self.conditions)})")

    def __len__(self):
        return len(self.points)

    @property
    def conditions(self):
        """The curves, in the file's order: "untrained" and each state's label."""
        return list(dict.fromkeys(p["condition"] for p in self.points))

    @property
    def frequencies_hz(self):
        return sorted({p["frequency_hz"] for p in self.points})

    @_needs_numpy
    def table(self, condition=None):
        """bode.csv as a table, its columns in the file's order (a DataFrame when pandas is
        there, else a numpy record array); `condition` keeps one curve."""
        np = _numpy("FrequencySweep.table")
        rows = [p for p in self.points if condition is None or p["condition"] == condition]
        if condition is not None and not rows:
            raise KeyError(f"{condition!r}: not a condition of {self.path} (it has "
                           f"{', '.join(self.conditions)})")
        columns = {}
        for name in self.COLUMNS:
            values = [p[name] for p in rows]
            columns[name] = np.array(values, dtype=self._DTYPES.get(name, float))
        return _table(columns)

    def run(self, index):
        """Point `index`'s run directory (the run at that frequency) as a Run."""
        return Run(os.path.join(self.path, self.points[index]["run_dir"]))

    @property
    def runs(self):
        """Every point's Run, in the file's order."""
        return [self.run(i) for i in range(len(self.points))]


class Network:
    """The engine alone (engine/network.h): the network of a scenario's parameters plus
    `overrides` ({dotted key: value}, checked like `--set`), seeded by the scenario's seed (or
    `seed`). Drive it with set_inputs / set_gc_state and advance_to(t_ms); the weights are
    read-only numpy views of the network's own storage (no copy)."""

    def __init__(self, scenario="h30", overrides=None, seed=None, scenarios_dir=None):
        _numpy("Network")
        self._net = _core.Network(os.fspath(scenario), scenarios_dir or SCENARIOS_DIR,
                                  _sets(overrides), seed)
        self._last_ms = self._net.time_ms

    def set_inputs(self, head_velocity_deg_s, eps_agonist=0.0, eps_antagonist=0.0):
        """The MF input (head velocity, deg/s) and the teaching signal of each IO group (0..1)."""
        self._net.set_inputs(head_velocity_deg_s, eps_agonist, eps_antagonist)

    def set_gc_state(self, state, plastic=True):
        """The granular layer's state (0 .. network.gc.states - 1; -1 none)."""
        self._net.set_gc_state(state, plastic)

    def advance_to(self, t_ms):
        """Runs to t_ms (without the interpreter lock); returns the spikes in that time per
        population (pc, io and vn as (agonist, antagonist)) and `rates_hz` from them."""
        start = self._net.time_ms
        counts = self._net.advance_to(t_ms)
        span_s = max(self._net.time_ms - start, 1e-12) * 1e-3
        group = self._net.cells_per_group
        n_gc, n_mf = self.pfpc_weights.shape[0], self.mfvn_weights.shape[0]
        counts["rates_hz"] = {
            "mf": counts["mf"] / n_mf / span_s,
            "gc": counts["gc"] / n_gc / span_s,
            **{p: tuple(c / group / span_s for c in counts[p]) for p in ("pc", "io", "vn")}}
        return counts

    @property
    def parameters(self):
        """Every parameter of this network by its dotted key."""
        return self._net.parameters()

    @property
    def time_ms(self):
        return self._net.time_ms

    def record(self, on=True):
        """Records every spike from now on (spikes() reads them, clear_spikes() forgets them)."""
        self._net.set_recording(on)

    def spikes(self):
        return self._net.spikes()

    def clear_spikes(self):
        self._net.clear_spikes()

    @property
    def pfpc_weights(self):
        """PF-PC weights, nS, GC x PC: a read-only view (changes as the network learns)."""
        return self._net.pfpc_weights

    @property
    def mfvn_weights(self):
        """MF-VN weights, nS, MF x VN: a read-only view."""
        return self._net.mfvn_weights

    def set_pfpc_weight(self, gc, pc, w_nS):
        self._net.set_pfpc_weight(gc, pc, w_nS)

    def set_mfvn_weight(self, mf, vn, w_nS):
        self._net.set_mfvn_weight(mf, vn, w_nS)


class Experiment:
    """The loop of `vorbench run`, one trial at a time (experiment/stepped_run.h).

    Experiment(scenario, backend="kinematic"|"sim", overrides={key: value}, trials=N, seed=S,
    load_state=PATH) resolves its configuration as `vorbench run SCENARIO --set KEY=VALUE ...
    --trials N --seed S --backend B --load-state PATH` does, so the same arguments give the same
    trials bit for bit; run_trials(n) runs them without the interpreter lock. save(DIR) writes
    the run directory the command line would (no figures)."""

    def __init__(self, scenario, backend=None, overrides=None, trials=None, seed=None,
                 load_state=None, scenarios_dir=None, backend_options=None):
        self._args = dict(scenario=os.fspath(scenario), backend=backend, overrides=overrides,
                          trials=trials, seed=seed, scenarios_dir=scenarios_dir,
                          backend_options=backend_options)
        self._make(load_state)

    def _make(self, load_state):
        a = self._args
        if a["backend"] not in (None, "kinematic", "sim"):
            raise ValueError(f"backend={a['backend']!r}: the package runs the 'kinematic' and "
                             "the 'sim' heads (a robot: `vorbench run --backend yarp`)")
        self._run = _core.SteppedRun(
            a["scenario"], a["scenarios_dir"] or SCENARIOS_DIR, _sets(a["overrides"]),
            a["backend"] or "", a["trials"], a["seed"],
            os.fspath(load_state) if load_state else "",
            {k: str(v) for k, v in (a["backend_options"] or {}).items()})

    @property
    def scenario(self):
        return self._run.scenario_name()

    @property
    def parameters(self):
        """Every parameter of this run by its dotted key."""
        return self._run.parameters()

    @property
    def trials_done(self):
        return self._run.trials_done()

    def run_trials(self, n, callback=None, progress=False):
        """Runs n trials; callback(metrics) after each (a dict: trial, mae_deg_s, gain, ...);
        returns the list of their metrics. progress=True prints after each trial, to stderr,
        the trials done, the time so far and the ETA (the mean trial time so far x the trials
        left), as `vorbench run` does."""
        done = []
        start = time.perf_counter()
        for k in range(int(n)):
            metrics = self._run.run_trial()
            done.append(metrics)
            if progress:
                elapsed = time.perf_counter() - start
                eta = "" if k + 1 == n else f"  ETA {elapsed / (k + 1) * (n - k - 1):.1f} s"
                print(f"[{self.scenario}] trial {k + 1}/{n}  {elapsed:.1f} s elapsed{eta}",
                      file=sys.stderr, flush=True)
            if callback is not None:
                callback(metrics)
        return done

    @property
    @_needs_numpy
    def trials(self):
        """The trials so far as trials.csv has them (DataFrame, else numpy record array)."""
        return _table(self._run.trials())

    def trials_csv(self):
        """trials.csv's text of the trials so far."""
        return self._run.trials_csv()

    @_needs_numpy
    def trace(self, part="last"):
        part = _which(part, "trace")
        return self._run.trace_last() if part == "last" else self._run.trace_first()

    @_needs_numpy
    def spikes(self, part="last"):
        """Spikes of the first trial, or of the scenario's last trial (empty until it ran)."""
        part = _which(part, "spikes")
        return self._run.spikes_last() if part == "last" else self._run.spikes_first()

    @_needs_numpy
    def weights(self, synapse="pfpc"):
        """The weights now, nS: a read-only view, GC x PC (pfpc) or MF x VN (mfvn)."""
        if synapse == "pfpc":
            return self._run.pfpc_weights()
        if synapse == "mfvn":
            return self._run.mfvn_weights()
        raise ValueError(f"weights({synapse!r}): give 'pfpc' or 'mfvn'")

    def save_state(self, path):
        """The learned state after the trials so far (engine/state_io.h), as --save-state saves
        it; load_state (here or `vorbench run --load-state`) continues from it."""
        self._run.save_state(os.fspath(path))

    def load_state(self, path):
        """Continues from a saved state (a state file or a run directory with state_end.bin), as
        `vorbench run --load-state` does: trial numbers, time and random streams go on, this
        experiment's parameters apply. Only before the first trial."""
        if self.trials_done:
            raise RuntimeError(f"load_state({os.fspath(path)!r}) after {self.trials_done} "
                               "trials: a state is loaded before the first trial. Fix: make a "
                               "new Experiment and load the state into it")
        self._make(path)

    def save(self, path, force=False, save_state=False):
        """Writes the run directory `vorbench run` writes (without figures); needs exactly the
        scenario's trials to have run."""
        self._run.write(os.fspath(path), force, save_state)
        return Run(path)


from . import figures  # noqa: E402  (the figures use the readers above)
