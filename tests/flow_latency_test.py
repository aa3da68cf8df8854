#!/usr/bin/env python3
"""The optical flow's latency as the loop's sensor, on the MuJoCo head: `vorbench flowcheck
--sensor` at 30 and 60 fps (160x120, LK) against the latency the pipeline implies, derived here
from the frame period alone: the flow between frames n-1 and n is the mean slip over that frame
interval (centred T/2 before frame n), and the loop holds it until frame n+1 (T/2 more on
average over the step's phase against the frames): T = 1 / fps in all.

usage: flow_latency_test.py VORBENCH

Checks per frame rate: the mean latency of 16 steps of head velocity (phases spread over a frame)
within one loop step (2 ms) plus the phase sampling's bound T / (2 x 16) of T; each step's latency
between T/2 and 3T/2 (+- one loop step); the 2 Hz sinusoid's lag within 1 ms of T - 1 ms (the
loop samples the held value at its 2 ms steps, so the hold's mean is (T - 2 ms) / 2); the slip
after the steps (per-frame gain against MuJoCo's true slip) within 3 % of 1.
"""
import re
import subprocess
import sys

LOOP_STEP_MS = 2.0
STEPS = 16


def main():
    vorbench = sys.argv[1]
    argv = [vorbench, "flowcheck", "--sensor", "--sensor-fps", "30,60", "--sensor-sizes",
            "160x120", "--methods", "lk", "--frequencies", "2", "--steps", str(STEPS)]
    p = subprocess.run(argv, capture_output=True, text=True, timeout=600)
    print(p.stdout)
    if p.returncode != 0:
        sys.exit(f"FAIL: {' '.join(argv)} exited {p.returncode}\n{p.stderr}")
    rows = {}
    for line in p.stdout.splitlines():
        f = line.split()
        if len(f) == 17 and f[0] == "lk":
            lo, hi = (float(x) for x in f[5].split("-"))
            rows[float(f[2])] = dict(step=float(f[4]), lo=lo, hi=hi, sine=float(f[6]),
                                     gain=float(f[8]))
    failures = []
    for fps in (30.0, 60.0):
        if fps not in rows:
            sys.exit(f"FAIL: no lk row at {fps:g} fps in the output")
        r = rows[fps]
        period_ms = 1000.0 / fps
        expected_ms = 0.5 * period_ms + 0.5 * period_ms  # centred difference + mean hold
        tol = LOOP_STEP_MS + period_ms / (2 * STEPS)
        if abs(r["step"] - expected_ms) > tol:
            failures.append(f"{fps:g} fps: step latency {r['step']:.1f} ms, expected "
                            f"{expected_ms:.1f} +- {tol:.1f} ms")
        if r["lo"] < 0.5 * period_ms - LOOP_STEP_MS or r["hi"] > 1.5 * period_ms + LOOP_STEP_MS:
            failures.append(f"{fps:g} fps: step latencies {r['lo']:.1f}-{r['hi']:.1f} ms outside "
                            f"T/2..3T/2 = {0.5 * period_ms:.1f}..{1.5 * period_ms:.1f} ms")
        expected_sine_ms = 0.5 * period_ms + 0.5 * (period_ms - LOOP_STEP_MS)
        if abs(r["sine"] - expected_sine_ms) > 1.0:
            failures.append(f"{fps:g} fps: 2 Hz sinusoid lag {r['sine']:.1f} ms, expected "
                            f"{expected_sine_ms:.1f} +- 1.0 ms")
        if abs(r["gain"] - 1.0) > 0.03:
            failures.append(f"{fps:g} fps: per-frame gain {r['gain']:.3f}, expected 1 +- 0.03")
    m = re.search(r"^flow_latency_ms: (\S+)$", p.stdout, re.M)
    if not m or abs(float(m.group(1)) - rows[30.0]["step"]) > 0.05:
        failures.append("the last line flow_latency_ms does not repeat the first row's latency")
    if failures:
        sys.exit("FAIL:\n" + "\n".join(failures))
    print("PASS")


if __name__ == "__main__":
    main()
