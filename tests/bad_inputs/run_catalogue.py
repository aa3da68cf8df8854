#!/usr/bin/env python3
"""Runs the catalogue of bad inputs against the vorbench program.

    run_catalogue.py BINARY CATALOGUE [--only ID[,ID...]] [--verbose]

CATALOGUE is a JSON file {"entries": [ENTRY, ...]}; every ENTRY is one bad input:

  id        unique name (letters, digits, '_', '-')
  what      one line: what the input is
  fixtures  optional list of prepared inputs copied into the scratch dir first:
              "run_h30"  a real run directory (vorbench run h30, 2 trials) at {dir}/a
              "run_h30b" the same scenario, another seed, at {dir}/b
              "run_h30_state" the run_h30 run with --save-state (its state_end.bin) at {dir}/s
              "run_v30"  a run of scenario v30 at {dir}/v
              "session"  a valid yarpdatadumper session (head state:o, h30) at {dir}/session
  files     optional {relative path: content}; content is a string (written as UTF-8), or
            {"generator": NAME, ...arguments} (GENERATORS below), or null to delete the path
  argv      the command after `vorbench`; "{dir}" is replaced by the scratch dir
  exit      the expected exit code: an integer, or "nonzero" (default)
  expect    substrings the output (stderr + stdout) must contain, "{dir}" replaced
  forbid    optional substrings it must not contain (CRASH_MARKERS are always forbidden)
  absent    optional paths (with "{dir}") that must not exist afterwards: what a refused
            command must not have written
  timeout   optional seconds (default 60)

Each entry runs in a fresh scratch dir (the working directory of the command), under one
temporary folder removed at the end. The runner also checks that no entry wrote into the
source tree's results/ folder (the default output of run and batch) or elsewhere in the
temporary folder. Prints one line per failing entry and a summary; exits 1 on any failure.
"""

import argparse
import json
import os
import random
import shutil
import struct
import subprocess
import sys
import tempfile
import time

CRASH_MARKERS = [
    "terminate called",
    "Segmentation fault",
    "AddressSanitizer",
    "UndefinedBehaviorSanitizer",
    "runtime error:",
    "core dumped",
    "Aborted",
    "std::bad_alloc",
    "basic_string",
]


# ---------------------------------------------------------------------------------------------
# Generators: content too large or too binary to write into JSON.


def read_from(a, d):
    with open(os.path.join(d, a["from"]), "rb") as f:
        return f.read()


def gen_cut(a, d):
    """{"from": FILE, "bytes": N}: FILE without its last N bytes."""
    return read_from(a, d)[: -int(a["bytes"])]


def gen_cut_to(a, d):
    """{"from": FILE, "bytes": N}: the first N bytes of FILE."""
    return read_from(a, d)[: int(a["bytes"])]


def gen_patch(a, d):
    """{"from": FILE, "offset": N, "hex": "02 00"}: FILE with the bytes at offset N overwritten."""
    data = bytearray(read_from(a, d))
    new = bytes.fromhex(a["hex"])
    data[int(a["offset"]):int(a["offset"]) + len(new)] = new
    return bytes(data)


def gen_replace(a, d):
    """{"from": FILE, "old": A, "new": B}: FILE with its first A replaced by B."""
    text = read_from(a, d).decode()
    if a["old"] not in text:
        raise ValueError("%s has no %r" % (a["from"], a["old"]))
    return text.replace(a["old"], a["new"], 1).encode()


def gen_lines(a, d):
    """{"from": FILE, "keep": N, "suffix": S}: the first N lines of FILE, then S."""
    lines = read_from(a, d).decode().splitlines(keepends=True)
    return ("".join(lines[: int(a["keep"])]) + a.get("suffix", "")).encode()


def gen_csv_cell(a, d):
    """{"from": FILE, "line": L, "column": C, "value": V}: field C (from 0) of line L (from 1) of a
    CSV file set to V."""
    lines = read_from(a, d).decode().split("\n")
    fields = lines[a["line"] - 1].split(",")
    fields[a["column"]] = a["value"]
    lines[a["line"] - 1] = ",".join(fields)
    return "\n".join(lines).encode()


def gen_line_edit(a, d):
    """{"from": FILE, "line": L, ...}: line L (from 1) of a space-separated file edited:
    "field"/"value" sets a field (from 0), "keep_fields" keeps the first N fields, "drop_last"
    drops the last N, "append" adds a field at the end."""
    lines = read_from(a, d).decode().split("\n")
    fields = lines[a["line"] - 1].split(" ")
    if "field" in a:
        fields[a["field"]] = a["value"]
    if "keep_fields" in a:
        fields = fields[: a["keep_fields"]]
    if a.get("drop_last"):
        fields = fields[: -a["drop_last"]]
    if "append" in a:
        fields.append(a["append"])
    lines[a["line"] - 1] = " ".join(fields)
    return "\n".join(lines).encode()


def gen_json_edit(a, d):
    """{"from": FILE, "set": {KEY: VALUE}}: a JSON object with top-level keys set (the value
    "__delete__" removes the key), written back with an indent of 2 (one key a line)."""
    obj = json.loads(read_from(a, d))
    for k, v in a["set"].items():
        if v == "__delete__":
            obj.pop(k, None)
        else:
            obj[k] = v
    return (json.dumps(obj, indent=2) + "\n").encode()


def gen_repeat(a, d):
    """{"text": T, "count": N, "prefix": P, "suffix": S}: P + T*N + S."""
    return (a.get("prefix", "") + a["text"] * int(a["count"]) + a.get("suffix", "")).encode()


def gen_random_bytes(a, d):
    """{"size": N, "seed": S}: N pseudo-random bytes (never valid UTF-8 text)."""
    rng = random.Random(a.get("seed", 1))
    return bytes([0x93, 0xFF, 0x00]) + bytes(rng.getrandbits(8) for _ in range(int(a["size"])))


def gen_hex(a, d):
    """{"hex": "93 4e ..."}: the bytes spelled in hex."""
    return bytes.fromhex(a["hex"])


def gen_npy(a, d):
    """A .npy file: {"rows", "cols", "dtype" ('<f4'), "version" (1), "cut" (bytes cut off the
    end), "header_len" (a declared header length, overriding the real one), "values" (fill),
    "descr_raw" (the header text instead of the standard one)}."""
    rows, cols = int(a.get("rows", 2)), int(a.get("cols", 3))
    dtype = a.get("dtype", "<f4")
    header = a.get("descr_raw") or (
        "{'descr': '%s', 'fortran_order': False, 'shape': (%d, %d), }" % (dtype, rows, cols))
    version = int(a.get("version", 1))
    pre = 10 if version == 1 else 12
    header += " " * ((64 - (pre + len(header) + 1) % 64) % 64) + "\n"
    declared = int(a.get("header_len", len(header)))
    if version == 1:
        head = b"\x93NUMPY\x01\x00" + struct.pack("<H", declared & 0xFFFF)
    else:
        head = b"\x93NUMPY" + bytes([version, 0]) + struct.pack("<I", declared & 0xFFFFFFFF)
    fill = float(a.get("values", 0.5)) if a.get("values") != "nan" else float("nan")
    fmt = "<f" if dtype == "<f4" else "<d"
    data = struct.pack(fmt, fill) * (rows * cols)
    out = head + header.encode() + data
    cut = int(a.get("cut", 0))
    return out[: len(out) - cut] if cut else out


def gen_deep_yaml(a, d):
    """{"depth": N, "flow": bool}: N nested maps (or N nested flow sequences)."""
    n = int(a["depth"])
    if a.get("flow"):
        return ("name: " + "[" * n + "]" * n + "\n").encode()
    lines = ["name: h30", "plane: horizontal"]
    for i in range(n):
        lines.append("  " * i + "k%d:" % i)
    lines[-1] += " 1"
    return ("\n".join(lines) + "\n").encode()


def gen_alias_bomb(a, d):
    """{"levels": N}: the billion-laughs of YAML anchors and aliases."""
    n = int(a.get("levels", 9))
    lines = ['a0: &a0 ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    for i in range(1, n):
        lines.append("a%d: &a%d [%s]" % (i, i, ",".join(["*a%d" % (i - 1)] * 9)))
    return ("\n".join(lines) + "\n").encode()


GENERATORS = {
    "repeat": gen_repeat,
    "random_bytes": gen_random_bytes,
    "hex": gen_hex,
    "npy": gen_npy,
    "deep_yaml": gen_deep_yaml,
    "alias_bomb": gen_alias_bomb,
    "cut": gen_cut,
    "cut_to": gen_cut_to,
    "replace": gen_replace,
    "patch": gen_patch,
    "lines": gen_lines,
    "csv_cell": gen_csv_cell,
    "line_edit": gen_line_edit,
    "json_edit": gen_json_edit,
}


# ---------------------------------------------------------------------------------------------
# Fixtures: valid inputs, made once per catalogue run by the program itself where it can.


def state_data_log(peak=30.0, freq=1.0, cycles=3, rate=100.0, pause_after=0, pause_s=0.0):
    """The data.log of an iCub head's state:o (Stamp: tx+rx): the head swings in neck_yaw with
    peak velocity `peak` for `cycles` periods, the eyes counter-rotate (gain 0.5), 0.2 s of rest
    before and after; with `pause_after` k > 0 the head rests `pause_s` after cycle k."""
    import math

    t0 = 1.7e9
    w = 2 * math.pi * freq
    amp = peak / w
    period = 1.0 / freq
    end = cycles * period + pause_s

    def motion_time(t):  # the time into the swing, standing still during the pause
        t = min(max(t, 0.0), end)
        k = pause_after * period
        if pause_after and t > k:
            t = k if t < k + pause_s else t - pause_s
        return t

    lines = []
    n = int(round((end + 0.4) * rate))
    for i in range(n + 1):
        t = -0.2 + i / rate
        head = -amp * math.cos(w * motion_time(t))
        q = [0.0, 0.0, head, 0.0, -0.5 * head, 5.0]
        lines.append("%d %.6f %.6f %s\n" % (i, t0 + t, t0 + t + 0.003,
                                            " ".join("%.6f" % x for x in q)))
    return "".join(lines)


def gen_state_data_log(a, d):
    """{"cycles", "peak", "pause_after", "pause_s"}: a state:o data.log (state_data_log)."""
    kw = {k: a[k] for k in ("peak", "freq", "cycles", "rate", "pause_after", "pause_s") if k in a}
    return state_data_log(**kw).encode()


def gen_stamp_shift(a, d):
    """{"from": FILE, "line": L, "by": S}: a data.log whose stamps jump by S seconds from line L."""
    lines = read_from(a, d).decode().split("\n")
    for i in range(a["line"] - 1, len(lines)):
        f = lines[i].split(" ")
        if len(f) > 2:
            f[1] = "%.6f" % (float(f[1]) + a["by"])
            f[2] = "%.6f" % (float(f[2]) + a["by"])
            lines[i] = " ".join(f)
    return "\n".join(lines).encode()


GENERATORS.update(state_data_log=gen_state_data_log, stamp_shift=gen_stamp_shift)


def make_session(path):
    """A valid yarpdatadumper session of scenario h30: the head's state:o, 3 cycles."""
    folder = os.path.join(path, "icub", "head", "state_o")
    os.makedirs(folder)
    t0 = 1.7e9
    with open(os.path.join(folder, "info.log"), "w") as f:
        f.write("Type: Bottle;\nStamp: tx+rx;\n[%.6f] /icub/head/state:o [connected]\n"
                "[%.6f] /icub/head/state:o [disconnected]\n" % (t0, t0 + 4))
    with open(os.path.join(folder, "data.log"), "w") as f:
        f.write(state_data_log())


def make_fixtures(binary, root, needed):
    made = {}
    runs = {
        "run_h30": ["h30", "1"],
        "run_h30b": ["h30", "2"],
        "run_v30": ["v30", "1"],
        "run_h30_state": ["h30", "1", "--save-state"],
    }
    for name in sorted(needed):
        dest = os.path.join(root, "fixtures", name)
        if name in runs:
            scenario, seed = runs[name][:2]
            cmd = [binary, "run", scenario, "--trials", "2", "--seed", seed, "--no-plots",
                   "--out", dest] + runs[name][2:]
            p = subprocess.run(cmd, capture_output=True, text=True, timeout=300,
                               cwd=os.path.join(root))
            if p.returncode != 0:
                raise RuntimeError("fixture %s: %s exited %d: %s" % (
                    name, " ".join(cmd), p.returncode, (p.stderr + p.stdout)[-600:]))
        elif name == "session":
            make_session(dest)
            # The fixture must import, so that every entry fails for its own bad input.
            cmd = [binary, "import", dest, "--scenario", "h30", "--out",
                   os.path.join(root, "fixtures", "session_import")]
            p = subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=root)
            if p.returncode != 0:
                raise RuntimeError("fixture session: %s exited %d: %s" % (
                    " ".join(cmd), p.returncode, (p.stderr + p.stdout)[-600:]))
        else:
            raise RuntimeError("unknown fixture '%s'" % name)
        made[name] = dest
    return made


FIXTURE_PLACE = {"run_h30": "a", "run_h30b": "b", "run_v30": "v", "run_h30_state": "s",
                 "session": "session"}


# ---------------------------------------------------------------------------------------------


def snapshot(path):
    """Every file under `path` with its size and modification time."""
    out = {}
    for base, dirs, files in os.walk(path):
        for n in dirs + files:
            p = os.path.join(base, n)
            try:
                st = os.lstat(p)
            except OSError:
                continue
            out[p] = (st.st_size, st.st_mtime_ns)
    return out


def subst(s, d):
    return s.replace("{dir}", d)


def write_files(d, files):
    for rel, content in files.items():
        p = os.path.join(d, rel)
        if content is None:
            if os.path.isdir(p):
                shutil.rmtree(p)
            elif os.path.lexists(p):
                os.remove(p)
            continue
        os.makedirs(os.path.dirname(p) or d, exist_ok=True)
        if isinstance(content, dict):
            data = GENERATORS[content["generator"]](content, d)
        else:
            data = content.encode()
        with open(p, "wb") as f:
            f.write(data)


def check_entry(e):
    problems = []
    for k in ("id", "what", "argv", "expect"):
        if k not in e:
            problems.append("missing '%s'" % k)
    if e.get("exit", "nonzero") == 0:
        problems.append("exit 0: a bad input must fail")
    for rel, c in (e.get("files") or {}).items():
        if isinstance(c, dict) and c.get("generator") not in GENERATORS:
            problems.append("file %s: unknown generator %r" % (rel, c.get("generator")))
    for f in e.get("fixtures", []):
        if f not in FIXTURE_PLACE:
            problems.append("unknown fixture %r" % f)
    return problems


def run_entry(binary, e, d, fixtures):
    for f in e.get("fixtures", []):
        shutil.copytree(fixtures[f], os.path.join(d, FIXTURE_PLACE[f]), symlinks=True)
    write_files(d, e.get("files") or {})
    argv = [binary] + [subst(a, d) for a in e["argv"]]
    env = dict(os.environ, HOME=d, TMPDIR=d, LC_ALL="C")
    timeout = e.get("timeout", 60)
    t = time.monotonic()
    try:
        p = subprocess.run(argv, cwd=d, capture_output=True, timeout=timeout, env=env,
                           stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired:
        return ["timed out after %g s" % timeout], "", time.monotonic() - t
    wall = time.monotonic() - t
    out = (p.stderr.decode("utf-8", "replace") + p.stdout.decode("utf-8", "replace"))
    fails = []
    want = e.get("exit", "nonzero")
    if p.returncode < 0:
        fails.append("killed by signal %d" % -p.returncode)
    elif want == "nonzero":
        if p.returncode == 0:
            fails.append("exit 0, expected non-zero")
    elif p.returncode != want:
        fails.append("exit %d, expected %d" % (p.returncode, want))
    for s in e["expect"]:
        if subst(s, d) not in out:
            fails.append("no %r" % subst(s, d))
    for s in CRASH_MARKERS + e.get("forbid", []):
        if subst(s, d) in out:
            fails.append("has %r" % subst(s, d))
    for a in e.get("absent", []):
        if os.path.lexists(subst(a, d)):
            fails.append("wrote %s" % subst(a, d))
    return fails, out, wall


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("binary")
    ap.add_argument("catalogue")
    ap.add_argument("--only", default="", help="comma-separated ids to run")
    ap.add_argument("--verbose", action="store_true", help="print every entry's output")
    args = ap.parse_args()

    binary = os.path.abspath(args.binary)
    with open(args.catalogue) as f:
        entries = json.load(f)["entries"]
    source = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(args.catalogue))))
    results_dir = os.path.join(source, "results")

    bad = []
    ids = set()
    for e in entries:
        problems = check_entry(e)
        if e.get("id") in ids:
            problems.append("duplicate id")
        ids.add(e.get("id"))
        if problems:
            bad.append("%s: catalogue entry: %s" % (e.get("id", "?"), "; ".join(problems)))
    if bad:
        print("\n".join(bad))
        return 1
    if args.only:
        keep = set(args.only.split(","))
        entries = [e for e in entries if e["id"] in keep]

    start = time.monotonic()
    root = tempfile.mkdtemp(prefix="vorbench_bad_inputs_")
    failures = []
    slow = []
    try:
        needed = {f for e in entries for f in e.get("fixtures", [])}
        fixtures = make_fixtures(binary, root, needed)
        before_results = snapshot(results_dir)
        scratch_root = os.path.join(root, "scratch")
        os.makedirs(scratch_root)
        for e in entries:
            d = os.path.join(scratch_root, e["id"])
            os.makedirs(d)
            outside_before = snapshot(root)
            try:
                fails, out, wall = run_entry(binary, e, d, fixtures)
            except (OSError, ValueError, KeyError, IndexError) as x:
                fails, out, wall = ["setting up its files failed: %r" % x], "", 0.0
            outside = [p for p in set(snapshot(root)) - set(outside_before)
                       if not p.startswith(d + os.sep) and p != d]
            if outside:
                fails.append("wrote outside its scratch dir: %s" % ", ".join(sorted(outside)[:3]))
            after_results = snapshot(results_dir)
            if after_results != before_results:
                changed = sorted(set(after_results.items()) ^ set(before_results.items()))
                fails.append("changed %s" % changed[0][0])
                before_results = after_results
            slow.append((wall, e["id"]))
            if args.verbose:
                print("--- %s (%.2f s)\n%s" % (e["id"], wall, out.rstrip()))
            if fails:
                flat = " ".join(out.split())
                failures.append(e["id"])
                print("FAIL %s: %s | expected: %s | got: %s" % (
                    e["id"], "; ".join(fails), " + ".join(e["expect"]), flat[:300]))
            shutil.rmtree(d, ignore_errors=True)
    finally:
        shutil.rmtree(root, ignore_errors=True)
    total = time.monotonic() - start
    slow.sort(reverse=True)
    print("bad inputs: %d entries, %d failed, %.1f s (slowest: %s)" % (
        len(entries), len(failures), total,
        ", ".join("%s %.1f s" % (i, w) for w, i in slow[:3])))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
