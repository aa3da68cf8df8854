"""The acceptance line with the python3 first on PATH (ctest python_path_interpreter).

The python3 that comes first on PATH may be another interpreter than the one the build used (a
pyenv Python of the same version, without numpy). This makes a 3-trial h150 run with the program
into SCRATCH/results/h150, sets the package up for that python3 with the README's command
(`python3 python/install.py`, into a venv of that interpreter with its site-packages, so the
check leaves the interpreter's own site-packages alone), and runs, in a new shell from SCRATCH,
    python3 -c "import vorbench; print(vorbench.Run('results/h150').summary['last']['gain'])"
Its printed gain must be summary.json's, read here with json. Without numpy in that interpreter,
Run(...).trials must raise an ImportError naming the build's interpreter.

Environment: VORBENCH_PROGRAM, VORBENCH_BUILD_PYTHON, VORBENCH_PYTHON_DIR (BUILD/python),
VORBENCH_TEST_DIR. Exit 0 passed, 1 failed.
"""
import json
import os
import shutil
import subprocess
import sys

SOURCE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
ACCEPTANCE = ("python3 -c \"import vorbench; "
              "print(vorbench.Run('results/h150').summary['last']['gain'])\"")


def fail(message):
    print(f"python_path_interpreter: FAILED: {message}")
    sys.exit(1)


def sh(command, env, cwd):
    """One command in a new bash (no rc files), as a person's fresh shell would run it."""
    done = subprocess.run(["bash", "--noprofile", "--norc", "-c", command], env=env, cwd=cwd,
                          capture_output=True, text=True)
    print(f"$ {command}\n{done.stdout}{done.stderr}", end="")
    return done


def main():
    program, build_python = os.environ["VORBENCH_PROGRAM"], os.environ["VORBENCH_BUILD_PYTHON"]
    build_dir = os.path.dirname(os.environ["VORBENCH_PYTHON_DIR"])
    scratch = os.environ["VORBENCH_TEST_DIR"]
    path_python = shutil.which("python3")
    if not path_python:
        fail("no python3 on PATH")
    real = subprocess.run([path_python, "-c", "import sys; print(sys.executable)"],
                          capture_output=True, text=True, check=True).stdout.strip()
    same = os.path.realpath(real) == os.path.realpath(build_python)
    print(f"python3 on PATH: {path_python} ({real}); the build's: {build_python}")
    if same:
        print("note: only one interpreter here (python3 on PATH is the build's): the acceptance "
              "line is checked with it; another interpreter's case is not exercised")

    shutil.rmtree(scratch, ignore_errors=True)
    os.makedirs(os.path.join(scratch, "results"))
    subprocess.run([program, "run", "h150", "--trials", "3", "--no-plots", "--out",
                    os.path.join(scratch, "results", "h150")], check=True,
                   stdout=subprocess.DEVNULL)
    with open(os.path.join(scratch, "results", "h150", "summary.json")) as f:
        expected = json.load(f)["last"]["gain"]

    # A venv of the PATH interpreter that sees its site-packages: install.py writes its .pth
    # into the venv's, as it would into that interpreter's own.
    venv = os.path.join(scratch, "venv")
    subprocess.run([path_python, "-m", "venv", "--without-pip", "--system-site-packages", venv],
                   check=True)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env["PATH"] = os.path.join(venv, "bin") + os.pathsep + env.get("PATH", "")
    done = sh(f"python3 python/install.py {build_dir}", env, SOURCE)
    if done.returncode != 0:
        fail("python3 python/install.py failed")
    done = sh(ACCEPTANCE, env, scratch)
    if done.returncode != 0:
        fail("the acceptance line failed")
    printed = done.stdout.strip()
    if float(printed) != expected:
        fail(f"printed gain {printed}, summary.json says {expected!r}")
    print(f"gain {printed} == summary.json's last.gain {expected!r}")

    has_numpy = sh("python3 -c \"import importlib.util; "
                   "print(bool(importlib.util.find_spec('numpy')))\"", env, scratch)
    if has_numpy.stdout.strip() == "False":
        done = sh("python3 -c \"import vorbench; vorbench.Run('results/h150').trials\"", env,
                  scratch)
        if done.returncode == 0 or "ImportError" not in done.stderr or \
                build_python not in done.stderr:
            fail("Run.trials without numpy did not raise an ImportError naming " + build_python)
        done = sh("python3 -c \"import vorbench, sys; vorbench.Run('results/h150').status; "
                  "print('numpy' in sys.modules)\"", env, scratch)
        if done.stdout.strip() != "False":
            fail("reading a summary imported numpy")
    shutil.rmtree(venv)
    print("python_path_interpreter: passed")


if __name__ == "__main__":
    main()
