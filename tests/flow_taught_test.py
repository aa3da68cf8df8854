#!/usr/bin/env python3
"""A flow-taught run on the MuJoCo head: the olive is taught the slip the optical flow measures on
the eye camera (`--error-source flow`), not the joints' slip.

usage: flow_taught_test.py VORBENCH OUT_DIR

`vorbench run h90 --backend sim --error-source flow --trials 40 --video-trials 1,40` must:
- learn: the mean MAE of trials 36-40 below half of trial 1's (an unlearned h90 keeps its MAE near
  57 deg/s; trials.csv's MAE is the true slip, from the joints, not what the flow saw);
- record that the flow taught (summary.json's error_source);
- write video.mp4 three panels wide (eye camera | measured beside true slip | learning curves):
  960 x 480, read from the MP4's own track header, and snapshot.png.
"""
import csv
import json
import os
import struct
import subprocess
import sys


def mp4_track_size(path):
    """Width and height of the first video track: the tkhd box's last two 16.16 fields."""
    data = open(path, "rb").read()

    def boxes(start, end):
        i = start
        while i + 8 <= end:
            size, kind = struct.unpack(">I4s", data[i:i + 8])
            header = 8
            if size == 1:
                size = struct.unpack(">Q", data[i + 8:i + 16])[0]
                header = 16
            if size < header:
                return
            yield kind, i + header, i + size
            i += size

    def find(start, end, path_kinds):
        for kind, body, stop in boxes(start, end):
            if kind == path_kinds[0]:
                if len(path_kinds) == 1:
                    yield body, stop
                else:
                    yield from find(body, stop, path_kinds[1:])

    for body, stop in find(0, len(data), [b"moov", b"trak", b"tkhd"]):
        w, h = struct.unpack(">II", data[stop - 8:stop])
        if w and h:
            return w >> 16, h >> 16
    return None


def main():
    vorbench, out = sys.argv[1], sys.argv[2]
    run_dir = os.path.join(out, "h90_flow")
    argv = [vorbench, "run", "h90", "--backend", "sim", "--error-source", "flow", "--trials",
            "40", "--video-trials", "1,40", "--no-plots", "--force", "--out", run_dir]
    p = subprocess.run(argv, capture_output=True, text=True, timeout=900)
    print(p.stdout[-2000:])
    if p.returncode != 0:
        sys.exit(f"FAIL: {' '.join(argv)} exited {p.returncode}\n{p.stderr[-3000:]}")
    failures = []
    with open(os.path.join(run_dir, "trials.csv")) as f:
        mae = [float(r["mae_deg_s"]) for r in csv.DictReader(f)]
    if len(mae) != 40:
        sys.exit(f"FAIL: trials.csv has {len(mae)} trials, expected 40")
    late = sum(mae[35:]) / 5
    print(f"MAE trial 1 {mae[0]:.2f} deg/s, mean of trials 36-40 {late:.2f} deg/s")
    if not late < 0.5 * mae[0]:
        failures.append(f"MAE did not fall: trial 1 {mae[0]:.2f}, trials 36-40 {late:.2f} deg/s "
                        "(expected below half)")
    summary = json.load(open(os.path.join(run_dir, "summary.json")))
    if summary.get("error_source") != "flow":
        failures.append(f"summary.json error_source is {summary.get('error_source')!r}, not 'flow'")
    video = os.path.join(run_dir, "video.mp4")
    size = mp4_track_size(video) if os.path.isfile(video) else None
    if size != (960, 480):
        failures.append(f"video.mp4's track is {size}, expected (960, 480)")
    if not os.path.isfile(os.path.join(run_dir, "snapshot.png")):
        failures.append("no snapshot.png")
    if failures:
        sys.exit("FAIL:\n" + "\n".join(failures))
    print("PASS")


if __name__ == "__main__":
    main()
