"""The figures of a run and of a batch as matplotlib figures.

The drawing is results/plot_run.py's and results/plot_batch.py's (the scripts the program runs
after a run): these functions hand them the data the package's readers read (the C++ readers),
so a figure here is the figure `vorbench run` saves, returned instead of written.

    fig = vorbench.figures.mae(vorbench.Run("results/h30"))
    fig.savefig("mae.png")
"""

import importlib
import os
import sys

from ._paths import SOURCE_DIR

RESULTS_DIR = os.path.join(SOURCE_DIR, "results")


def _script(name):
    """results/<name>.py as a module, drawing with matplotlib.pyplot (the caller's backend)."""
    if RESULTS_DIR not in sys.path:
        sys.path.insert(0, RESULTS_DIR)
    module = importlib.import_module(name)
    import matplotlib.pyplot

    module.plt = matplotlib.pyplot
    return module


def run_data(run):
    """A Run as the dict the plotting scripts draw from (their load_run's)."""
    data = {"summary": run.summary, "trials": run.trial_columns()}
    for part in ("first", "last"):
        data[f"trace_{part}"] = run.trace(part)
        data[f"spikes_{part}"] = run.spikes(part)
    for synapse in ("pfpc", "mfvn"):
        for when in ("start", "end"):
            data[f"{synapse}_{when}"] = run.weights(synapse, when)
    data["realtime"] = run.realtime() if os.path.exists(os.path.join(run.path, "realtime.csv")) \
        else None
    return data


def _as_run(run):
    from . import Run

    return run if isinstance(run, Run) else Run(run)


def mae(run):
    """MAE, gain and phase per trial with the acceptance bands (mae.png; the paper's Fig. 6)."""
    return _script("plot_run").mae_figure(run_data(_as_run(run)))


def last_trial(run):
    """Head and eye velocity, slip and command of the last trial (last_trial.png)."""
    return _script("plot_run").last_trial_figure(run_data(_as_run(run)))


def weights(run):
    """PF-PC and MF-VN weights at the start and the end (weights.png; Fig. 5)."""
    return _script("plot_run").weights_figure(run_data(_as_run(run)))


def activity(run):
    """Spike rasters and traces of the first and the last trial (activity.png; Fig. 4)."""
    return _script("plot_run").activity_figure(run_data(_as_run(run)))


def realtime(run):
    """Speed, ST_net - RT and contingency level of a realtime run (realtime.png; Fig. 7)."""
    data = run_data(_as_run(run))
    if data["realtime"] is None:
        raise ValueError(f"{run.path}: no realtime.csv (not a realtime run)")
    return _script("plot_run").realtime_figure(data)


def batch_mae(batch):
    """The MAE, gain and phase curves of every run of a batch (mae_all.png)."""
    from . import Batch

    batch = batch if isinstance(batch, Batch) else Batch(batch)
    plot_batch = _script("plot_batch")
    runs = [{"summary": r.summary, "trials": r.trial_columns()} for r in batch]
    return plot_batch.mae_all_figure(sorted(runs, key=plot_batch.order_key))
