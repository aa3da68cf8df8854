#!/usr/bin/env python3
"""The optical flow against the texture it sees and the eye's view over the gaze range, on the
MuJoCo head, checked against what does not come from the renderer:

1. `vorbench flowcheck --coverage`: the gaze at which the front target plane first leaves the
   image's central region (textured fraction < 99 %), with the eyes alone turning, against the
   geometry of the target and the camera's field of view computed here: a camera turning about
   its own centre by theta sees the plane at distance d along rays of tangent u (|u| <= the
   central region's half width over the focal length) at d tan(theta + atan u), so the region's
   edge reaches the plane's edge at E when theta = atan(E / d) - atan(u_max), horizontally and
   vertically alike. The edges: 1.5 m either side of the plane's centre (the left eye 0.034 m
   off it), 1 m above the eyes, and below them the box's floor 0.005 m above the ground. The
   measured angle lies at or after that (the 1 % strip, the 4 px cells, the 1 deg step, the eye
   axes a little off the camera centre): within -1..+2.5 deg. The box (front plane and
   surround textured) keeps texture, vectors and confidence at every gaze of the range.
2. `vorbench flowcheck --sensor --texture noise,uniform`: on the default noise every frame is
   valid with confidence near 1; on the uniform texture LK finds nothing (every frame invalid,
   the run's pipeline falls back to the encoders: "flow blind"), DIS returns a valid but blind
   zero (per-frame gain ~0) whose confidence is ~0.

usage: flow_texture_coverage_test.py VORBENCH
"""
import math
import re
import subprocess
import sys

WIDTH, HEIGHT, FOVY_DEG, CENTRAL = 320, 240, 50.0, 0.8


def run(argv):
    p = subprocess.run(argv, capture_output=True, text=True, timeout=900)
    print(p.stdout)
    if p.returncode != 0:
        sys.exit(f"FAIL: {' '.join(argv)} exited {p.returncode}\n{p.stderr}")
    return p.stdout


def analytic_drops(lateral_m, eye_height_m):
    """{(plane, direction): first gaze (deg) at which the central region leaves the front plane,
    eyes alone turning about the camera centre}."""
    f_px = 0.5 * HEIGHT / math.tan(math.radians(0.5 * FOVY_DEG))
    u_max = 0.5 * round(WIDTH * CENTRAL) / f_px
    v_max = 0.5 * round(HEIGHT * CENTRAL) / f_px
    d = 1.0
    deg = math.degrees
    return {
        ("horizontal", "right"): deg(math.atan((1.5 + lateral_m) / d) - math.atan(u_max)),
        ("horizontal", "left"): deg(math.atan((1.5 - lateral_m) / d) - math.atan(u_max)),
        ("vertical", "up"): deg(math.atan(1.0 / d) - math.atan(v_max)),
        ("vertical", "down"): deg(math.atan((eye_height_m - 0.005) / d) - math.atan(v_max)),
    }


def check_coverage(vorbench, failures):
    out = run([vorbench, "flowcheck", "--coverage", "--coverage-step", "1", "--coverage-print",
               "1"])
    m = re.search(r"left eye (\S+) m left of it, (\S+) m above the floor", out)
    if not m:
        sys.exit("FAIL: no eye geometry line in the --coverage output")
    lateral, height = float(m.group(1)), float(m.group(2))
    if not (0.02 < lateral < 0.05 and 0.5 < height < 1.5):
        failures.append(f"eye geometry {lateral} m, {height} m is not an iCub head's")
    expected = analytic_drops(lateral, height)
    drops = {}
    for line in out.splitlines():
        w = line.split()
        if w and w[0] == "coverage_drop:":
            v = dict(zip(w[1::2], w[2::2]))
            drops[(v["plane"], v["joints"], v["direction"])] = (
                float(v["reach_deg"]), float(v["target_deg"]), float(v["box_deg"]))
    for (plane, direction), angle in expected.items():
        key = (plane, "eye", direction)
        if key not in drops:
            failures.append(f"no coverage_drop line for {key}")
            continue
        reach, measured, _ = drops[key]
        if angle > reach:
            if not math.isnan(measured):
                failures.append(f"{key}: the front plane covers the region up to {angle:.1f} deg "
                                f"(past the reach {reach:g}), but a drop at {measured} was seen")
        elif not (angle - 1.0 <= measured <= angle + 2.5):
            failures.append(f"{key}: coverage drops at {measured} deg, the geometry says "
                            f"{angle:.2f} deg (-1..+2.5)")
        print(f"{key}: analytic {angle:.2f} deg, measured {measured} deg, reach {reach:g}")
    # Neck and eyes together reach past every edge of the front plane.
    for key, (reach, measured, _) in drops.items():
        if key[1] == "neck+eye" and not (measured < reach):
            failures.append(f"{key}: no drop of the front plane's coverage within {reach:g} deg")
    rows = 0
    for line in out.splitlines():
        w = line.split()
        if len(w) == 13 and w[0] in ("horizontal", "vertical"):
            rows += 1
            box_cover, box_vec, box_conf = float(w[5]), int(w[6]), float(w[7])
            target_cover, target_conf = float(w[9]), float(w[11])
            if box_cover < 0.9 or box_vec < 100 or box_conf < 0.9:
                failures.append(f"the textured box loses texture at {' '.join(w[:3])}: "
                                f"cover {box_cover}, vectors {box_vec}, confidence {box_conf}")
            if target_conf > target_cover + 0.1:
                failures.append(f"{' '.join(w[:3])}: confidence {target_conf} above the "
                                f"textured fraction {target_cover} of the front-plane model")
    if rows < 300:
        failures.append(f"only {rows} coverage rows (1 deg over the range gives ~430)")


def check_textures(vorbench, failures):
    out = run([vorbench, "flowcheck", "--sensor", "--sensor-fps", "30", "--sensor-sizes",
               "160x120", "--methods", "lk,dis", "--texture", "noise,uniform", "--steps", "4",
               "--frequencies", "2"])
    rows = {}
    for line in out.splitlines():
        w = line.split()
        if len(w) == 17 and w[0] in ("lk", "dis"):
            valid, frames = (int(x) for x in w[13].split("/"))
            rows[(w[0], w[12])] = dict(gain=float(w[8]), valid=valid, frames=frames,
                                       confidence=float(w[15]), moving=float(w[16]))
    for key in [("lk", "noise"), ("dis", "noise"), ("lk", "uniform"), ("dis", "uniform")]:
        if key not in rows:
            sys.exit(f"FAIL: no row for {key} in the --sensor output")
    for method in ("lk", "dis"):
        r = rows[(method, "noise")]
        if r["valid"] != r["frames"] or r["moving"] < 0.9 or abs(r["gain"] - 1.0) > 0.03:
            failures.append(f"{method} on the default noise: {r}, expected every frame valid, "
                            "confidence >= 0.9 while moving, gain 1 +- 0.03")
    lk = rows[("lk", "uniform")]
    if lk["valid"] != 0 or lk["confidence"] != 0.0 or not math.isnan(lk["gain"]):
        failures.append(f"lk on the uniform texture: {lk}, expected no valid frame, confidence 0 "
                        "and no gain (the loop got the encoders)")
    if not re.search(r"^flow blind: method lk texture uniform", out, re.M):
        failures.append("no 'flow blind' line for lk on the uniform texture")
    dis = rows[("dis", "uniform")]
    if dis["valid"] == 0 or abs(dis["gain"]) > 0.05 or dis["confidence"] > 0.05:
        failures.append(f"dis on the uniform texture: {dis}, expected valid frames reading "
                        "zero (gain ~0) with confidence <= 0.05")


def main():
    vorbench = sys.argv[1]
    failures = []
    check_coverage(vorbench, failures)
    check_textures(vorbench, failures)
    if failures:
        sys.exit("FAIL:\n" + "\n".join(failures))
    print("PASS")


if __name__ == "__main__":
    main()
