#!/usr/bin/env python3
"""The official iCub head end to end: `vorbench model build --urdf` on icub-models'
iCubGazeboV2_10, `vorbench snapshot --model` of both eyes, and a 40-trial h150 run with
`--backend sim --model` whose MAE falls.

usage: icub_models_run_test.py VORBENCH SCRATCH_DIR

The data is not part of the project: VORBENCH_ICUB_MODELS names the folder holding
iCub_creo2urdf/ (a checkout of robotology's icub-models). Without it the test says so and exits 77
(ctest: skipped).
"""
import csv
import os
import shutil
import struct
import subprocess
import sys
import zlib

SKIP = 77


def run(argv, timeout=900):
    p = subprocess.run(argv, capture_output=True, text=True, timeout=timeout)
    if p.returncode != 0:
        sys.exit(f"FAIL: {' '.join(argv)} exited {p.returncode}\n{p.stdout}\n{p.stderr}")
    return p.stdout


def png_grey_std(path):
    """Standard deviation of the grey levels of an 8-bit RGB PNG (filters decoded here)."""
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", path
    pos, idat, width, height = 8, b"", 0, 0
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            width, height, depth, colour = struct.unpack(">IIBB", body[:10])
            assert depth == 8 and colour == 2, "expects 8-bit RGB"
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    raw = zlib.decompress(idat)
    stride, prev, grey = width * 3, bytearray(width * 3), []
    for y in range(height):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - 3] if i >= 3 else 0
            b, c = prev[i], prev[i - 3] if i >= 3 else 0
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                pa, pb, pc = abs(b - c), abs(a - c), abs(a + b - 2 * c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        grey += [0.299 * line[i] + 0.587 * line[i + 1] + 0.114 * line[i + 2] for i in range(0, stride, 3)]
        prev = line
    mean = sum(grey) / len(grey)
    return (width, height), (sum((g - mean) ** 2 for g in grey) / len(grey)) ** 0.5


def main():
    vorbench, scratch = sys.argv[1], sys.argv[2]
    root = os.environ.get("VORBENCH_ICUB_MODELS", "")
    urdf = os.path.join(root, "iCub_creo2urdf", "robots", "iCubGazeboV2_10", "model.urdf")
    if not root or not os.path.isfile(urdf):
        print("SKIP: VORBENCH_ICUB_MODELS is not set to a folder holding "
              "iCub_creo2urdf/robots/iCubGazeboV2_10/model.urdf (icub-models)")
        return SKIP
    shutil.rmtree(scratch, ignore_errors=True)
    os.makedirs(scratch)
    model_dir = os.path.join(scratch, "icub_v2_10")
    out = run([vorbench, "model", "build", "--urdf", urdf,
               "--package-root", os.path.join(root, "iCub_creo2urdf"), "--out", model_dir])
    for expected in ["conventions: icub-models", "l_eye_pan <- l_eye_pan_joint",
                     "left_eye: sensor 'left_camera_rgb' on link l_eye",
                     "right_eye: sensor 'right_camera_rgb' on link r_eye",
                     "imu: sensor 'head_imu_0' on link head", "welded (not moved): torso_",
                     "dropped: "]:
        if expected not in out:
            sys.exit(f"FAIL: model build printed no '{expected}':\n{out}")
    mjcf = os.path.join(model_dir, "iCub.xml")
    assert os.path.isfile(mjcf), out

    shots = os.path.join(scratch, "snapshot")
    run([vorbench, "snapshot", "--model", mjcf, "--out", shots])
    for eye in ["left.png", "right.png"]:
        size, std = png_grey_std(os.path.join(shots, eye))
        if size != (320, 240) or std < 10:
            sys.exit(f"FAIL: {eye} is {size} with grey std {std:.1f} (expected 320x240, textured)")
        print(f"{eye}: {size[0]}x{size[1]}, grey std {std:.1f}")

    run_dir = os.path.join(scratch, "h150")
    out = run([vorbench, "run", "h150", "--backend", "sim", "--model", mjcf, "--trials", "40",
               "--no-plots", "--out", run_dir])
    print(out.strip())
    config = open(os.path.join(run_dir, "config.yaml")).read()
    if f'model: "{os.path.abspath(mjcf)}"' not in config:
        sys.exit(f"FAIL: config.yaml does not record the model:\n{config}")
    with open(os.path.join(run_dir, "trials.csv")) as f:
        mae = [float(r["mae_deg_s"]) for r in csv.DictReader(f)]
    first, last = mae[0], sum(mae[-5:]) / 5
    print(f"MAE trial 1 {first:.2f} deg/s, trials 36-40 {last:.2f} deg/s")
    # Untrained, the eyes hold still: the slip is the head's own speed (h150: ~95 deg/s).
    if not (80 < first < 110) or not last < 0.7 * first:
        sys.exit(f"FAIL: the MAE does not fall on the official head: {first:.2f} -> {last:.2f}")
    shutil.rmtree(scratch, ignore_errors=True)
    print("OK")
    return 0


if __name__ == "__main__":
    sys.exit(main())
