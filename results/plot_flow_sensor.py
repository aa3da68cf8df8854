#!/usr/bin/python3
"""Bode figure of the optical flow as the loop's sensor: measured against true slip.

Usage: /usr/bin/python3 results/plot_flow_sensor.py FLOWCHECK_TXT [OUT_PNG]

Reads the output of `vorbench flowcheck --sensor --frequencies ...` (saved to FLOWCHECK_TXT)
and writes, atomically, OUT_PNG (default: FLOWCHECK_TXT with .png): the gain (amplitude of the
slip the loop gets / that of MuJoCo's true slip) and the phase lag against frequency, a line per
method, size and frame rate, with the pipeline's expectation dashed per frame rate (gain
sinc(f T)^2, lag 360 f (T - loop step / 2): the frame's mean, then the hold between frames). A
missing file or one without `bode:` lines is reported naming it, and the exit status is 2.
"""

import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import vorbench_results as vr  # noqa: E402

LOOP_STEP_S = 0.002


def read_bode(path):
    """{(method, size, fps): [(f, gain, lag_deg)]} from the `bode:` lines."""
    cases = {}
    with open(path, encoding="utf-8") as f:
        for line in f:
            if not line.startswith("bode:"):
                continue
            w = line.split()
            v = dict(zip(w[1::2], w[2::2]))
            key = (v["method"], v["size"], float(v["fps"]))
            cases.setdefault(key, []).append(
                (float(v["frequency_hz"]), float(v["gain"]), float(v["phase_lag_deg"])))
    return cases


def sinc(x):
    return 1.0 if x == 0 else math.sin(math.pi * x) / (math.pi * x)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) not in (1, 2):
        print(__doc__.split("\n\n")[1], file=sys.stderr)
        return 2
    path = argv[0]
    out = argv[1] if len(argv) == 2 else os.path.splitext(path)[0] + ".png"
    if not os.path.isfile(path):
        print(f"plot_flow_sensor.py: error: {path}: no such file", file=sys.stderr)
        return 2
    cases = read_bode(path)
    if not cases:
        print(f"plot_flow_sensor.py: error: {path} has no 'bode:' lines; save the output of "
              "`vorbench flowcheck --sensor --frequencies 0.5,1,2,3,5`", file=sys.stderr)
        return 2
    plt = vr.pyplot()
    fig, (ax_gain, ax_phase) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    rates = sorted({k[2] for k in cases})
    styles = {"lk": "o", "dis": "s", "farneback": "^"}
    for (method, size, fps), points in sorted(cases.items()):
        points.sort()
        colour = f"C{rates.index(fps)}"
        f = [p[0] for p in points]
        ax_gain.plot(f, [p[1] for p in points], marker=styles.get(method, "x"), color=colour,
                     ms=4, lw=0.8, mfc="white" if size.startswith("160") else colour,
                     label=f"{method} {size} {fps:g} fps")
        ax_phase.plot(f, [p[2] for p in points], marker=styles.get(method, "x"), color=colour,
                      ms=4, lw=0.8, mfc="white" if size.startswith("160") else colour)
    fmax = max(p[0] for points in cases.values() for p in points)
    fs = [0.05 * fmax * i for i in range(1, 21)]
    for fps in rates:
        colour = f"C{rates.index(fps)}"
        period = 1.0 / fps
        ax_gain.plot(fs, [sinc(x * period) ** 2 for x in fs], "--", color=colour, lw=1.2,
                     label=f"expected {fps:g} fps")
        ax_phase.plot(fs, [360.0 * x * (period - LOOP_STEP_S / 2) for x in fs], "--",
                      color=colour, lw=1.2)
    ax_gain.set_ylabel("gain (loop's slip / true slip)")
    ax_phase.set_ylabel("phase lag (deg)")
    ax_phase.set_xlabel("frequency (Hz)")
    ax_gain.legend(fontsize=6, ncol=3)
    for ax in (ax_gain, ax_phase):
        ax.grid(True, lw=0.3)
    vr.finish_figure(fig, out, "Optical flow as the loop's sensor (MuJoCo head, "
                     "loop step 2 ms): measured vs true slip")
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
