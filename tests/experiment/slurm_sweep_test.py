#!/usr/bin/python3
"""`vorbench sweep --executor slurm` on a real single-node Slurm cluster (slurm_cluster.py).

Usage: /usr/bin/python3 tests/experiment/slurm_sweep_test.py VORBENCH_BINARY

A sweep of 2 scenarios x 3 values x 2 seeds (30 trials) goes to Slurm as one job array with a
gather job. One task is cancelled with scancel while its run is being written; the sweep then
reads it as failed (interrupted), the gather job still writes sweep.csv (afterany), and the
sweep started again submits that one run only. At the end every run is done, and sweep.csv is
byte for byte the one the local executor writes for the same SPEC (same seeds). Skips (exit 77)
when it cannot start the daemons (not root); the daemons it started are always stopped.
"""

import os
import shutil
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import slurm_cluster  # noqa: E402

SPEC = """name: slurm-test
scenarios: [h30, h150]
trials: 30
seeds: [1, 2]
grid:
  calibration.teaching_w_nS: [0.1, 0.2, 0.3]
slurm:
  max_parallel: 2
  time: "00:05:00"
"""
RUNS = 12


def fail(message):
    print(f"FAIL: {message}", file=sys.stderr)
    sys.exit(1)


def wait_for(what, check, timeout_s):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = check()
        if value:
            return value
        time.sleep(0.1)
    fail(f"{what} not reached in {timeout_s} s")


def main(argv):
    binary = os.path.abspath(argv[0])
    scratch = tempfile.mkdtemp(prefix="vorbench-slurm-sweep-")
    try:
        with slurm_cluster.Cluster() as cluster:
            return run(cluster, binary, scratch)
    except slurm_cluster.Unavailable as e:
        print(f"skipped: {e}")
        return slurm_cluster.SKIP
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def vorbench(cluster, binary, *args, check=True):
    p = cluster.run([binary, *args], timeout=600)
    if check and p.returncode != 0:
        fail(f"vorbench {' '.join(args)} exited {p.returncode}:\n{p.stdout}\n{p.stderr}")
    return p


def queue_empty(cluster, job_ids):
    out = cluster.run(["squeue", "-h", "-r", "-j", ",".join(job_ids), "-o", "%i"]).stdout
    return out.strip() == ""


def submitted(p):
    """The job ids `sweep --executor slurm` printed (array ID gather ID)."""
    words = p.stdout.split()
    return [words[words.index("array") + 1], words[words.index("gather") + 1]]


def run(cluster, binary, scratch):
    spec = os.path.join(scratch, "spec.yaml")
    with open(spec, "w") as f:
        f.write(SPEC)
    out = os.path.join(scratch, "slurm-sweep")

    # --dry-run writes the scripts and submits nothing.
    dry = vorbench(cluster, binary, "sweep", spec, "--out", out, "--executor", "slurm",
                   "--dry-run")
    array_script = open(os.path.join(out, "slurm", "array.sbatch")).read()
    if "#SBATCH --array=0-11%2" not in array_script or "--time=00:05:00" not in array_script:
        fail(f"array.sbatch lacks the array or the time limit:\n{array_script}")
    if os.path.exists(os.path.join(out, "slurm", "jobs")) or "nothing submitted" not in dry.stdout:
        fail("--dry-run submitted")

    p = vorbench(cluster, binary, "sweep", spec, "--out", out, "--executor", "slurm")
    jobs = submitted(p)
    array_id = jobs[0]
    manifest = [line.split("\t") for line in open(os.path.join(out, "manifest.tsv"))][1:]
    run_dirs = [os.path.join(out, "runs", fields[-1].strip()) for fields in manifest]

    # Cancel the first task seen running with its run directory being written.
    def running_task():
        lines = cluster.run(["squeue", "-h", "-r", "-j", array_id, "-t", "R", "-o", "%i"]).stdout
        for task in lines.split():
            index = int(task.split("_")[1])
            if os.path.exists(os.path.join(run_dirs[index], "RUNNING")):
                return task
        return None
    task = wait_for("a running task with its RUNNING file", running_task, 120)
    victim = int(task.split("_")[1])
    cluster.run(["scancel", task], check=True)
    wait_for("the array and gather jobs to end", lambda: queue_empty(cluster, jobs), 300)

    status = vorbench(cluster, binary, "sweep", "status", out).stdout
    if f"done {RUNS - 1} running 0 failed 1 pending 0" not in status:
        fail(f"after scancel of task {victim}, status says:\n{status}")
    csv_path = os.path.join(out, "sweep.csv")
    if not os.path.exists(csv_path):
        fail("the gather job (afterany) wrote no sweep.csv")
    rows = open(csv_path).read().splitlines()
    if len(rows) != RUNS + 1 or sum(",failed," in r for r in rows) != 1:
        fail("sweep.csv after the cancel does not list 11 done runs and 1 failed:\n" +
             "\n".join(rows))

    # Resume: only the cancelled run is submitted again.
    p = vorbench(cluster, binary, "sweep", spec, "--out", out, "--executor", "slurm")
    if f"1 runs submitted (--array={victim}%2)" not in p.stdout:
        fail(f"the resume did not submit only run {victim}:\n{p.stdout}")
    jobs = submitted(p)
    wait_for("the resumed jobs to end", lambda: queue_empty(cluster, jobs), 300)
    status = vorbench(cluster, binary, "sweep", "status", out).stdout
    if f"done {RUNS} running 0 failed 0 pending 0" not in status:
        fail(f"after the resume, status says:\n{status}")
    slurm_csv = open(csv_path).read()

    # The local executor, same SPEC: the same sweep.csv, byte for byte.
    local = os.path.join(scratch, "local-sweep")
    vorbench(cluster, binary, "sweep", spec, "--out", local, "--jobs", "2")
    local_csv = open(os.path.join(local, "sweep.csv")).read()
    if local_csv != slurm_csv:
        fail(f"sweep.csv differs between the executors:\nslurm:\n{slurm_csv}\nlocal:\n{local_csv}")
    print(f"ok: 12 runs through Slurm, task {victim} cancelled and resumed, sweep.csv equal to "
          "the local executor's")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    sys.exit(main(sys.argv[1:]))
