#!/usr/bin/python3
"""Makes `import vorbench` work in the interpreter that runs this script: writes vorbench.pth into
its site-packages (the system's when writable, as root, or a venv's; else the user's), naming
BUILD/python, where the build puts the package. Offline, no pip needed; rerun after moving the
build folder, and once per interpreter (`python3 python/install.py` for the python3 first on
PATH, `/usr/bin/python3 python/install.py` for Debian's, which has numpy and matplotlib).

The compiled module (_core) is built for one Python version and ABI (the build's interpreter,
found by CMake); an interpreter of another one cannot load it, and this script says so.

Usage: python3 python/install.py [BUILD_DIR]   (default: build/ of the source tree)
       python3 python/install.py --uninstall
"""
import importlib.machinery
import os
import site
import subprocess
import sys
import tempfile

PTH = "vorbench.pth"


def site_dirs():
    """Where a .pth is read from at start-up: the system's site-packages, then the user's."""
    dirs = [d for d in site.getsitepackages() if d.startswith(sys.prefix + "/local")]
    dirs += [d for d in site.getsitepackages() if d not in dirs]
    return dirs + [site.getusersitepackages()]


def build_python(folder):
    """The interpreter the build used (BUILD/python/vorbench/_paths.py says), or None."""
    names = {}
    try:
        with open(os.path.join(folder, "_paths.py")) as f:
            exec(f.read(), names)  # two string assignments written by the build
    except OSError:
        return None
    return names.get("BUILD_PYTHON")


def check_abi(folder):
    """None when this interpreter can load the compiled _core, else the error to print."""
    cores = sorted(n for n in os.listdir(folder) if n.startswith("_core."))
    if any(n == "_core" + s for n in cores for s in importlib.machinery.EXTENSION_SUFFIXES):
        return None
    built = build_python(folder) or "the build's interpreter"
    return (f"install.py: error: {os.path.join(folder, cores[0])} is built for {built}'s Python "
            f"version and ABI; this interpreter, {sys.executable} (Python "
            f"{sys.version.split()[0]}), loads only _core{importlib.machinery.EXTENSION_SUFFIXES[0]}"
            f" and cannot import it. Fix: run `{built} python/install.py` and use {built}; or "
            f"rebuild for this one: cmake -S . -B build -DPython_EXECUTABLE={sys.executable} "
            "(it needs its development headers, numpy and pybind11)")


def check_import(pth, folder):
    """Imports vorbench in a new process of this interpreter (which reads the .pth at start-up)."""
    probe = ("import vorbench, importlib.util; print(vorbench.__file__); "
             "print('numpy' if importlib.util.find_spec('numpy') else '')")
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                          cwd="/")
    if done.returncode != 0:
        os.remove(pth)
        print(f"install.py: error: {sys.executable} cannot import vorbench from {folder}; "
              f"removed {pth}:\n{done.stderr.strip()}", file=sys.stderr)
        return 1
    found = done.stdout.split("\n")
    print(f"install.py: {sys.executable} imports {found[0]}")
    if found[1] != "numpy":
        print(f"install.py: note: this interpreter has no numpy: Run(...).summary, .status and "
              f".config, Batch and Sweep.status() work; arrays (.trials, .trace, .weights, "
              f"tables, Network, figures) need numpy, which {build_python(folder)} has")
    return 0


def main(argv):
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    if argv[1:] == ["--uninstall"]:
        for d in site_dirs():
            if os.path.exists(os.path.join(d, PTH)):
                os.remove(os.path.join(d, PTH))
                print(f"install.py: removed {os.path.join(d, PTH)}")
        return 0
    if len(argv) > 2 or (len(argv) == 2 and argv[1].startswith("-")):
        print(__doc__, file=sys.stderr)
        return 2
    build = os.path.abspath(argv[1] if len(argv) == 2 else os.path.join(root, "build"))
    package = os.path.join(build, "python")
    folder = os.path.join(package, "vorbench")
    built = os.path.isdir(folder) and any(n.startswith("_core.") for n in os.listdir(folder))
    if not built:
        print(f"install.py: error: {package}/vorbench has no compiled _core module. Fix: build "
              "first (./vorbench version; the build needs pybind11-dev, python3-dev and "
              "python3-numpy)", file=sys.stderr)
        return 1
    error = check_abi(folder)
    if error:
        print(error, file=sys.stderr)
        return 1
    for d in site_dirs():
        try:
            os.makedirs(d, exist_ok=True)
            fd, tmp = tempfile.mkstemp(dir=d, prefix="." + PTH + ".", suffix=".tmp")
        except OSError:
            continue
        with os.fdopen(fd, "w") as f:
            f.write(package + "\n")
        os.chmod(tmp, 0o644)  # mkstemp's 0600 would hide it from other users' interpreters
        os.replace(tmp, os.path.join(d, PTH))  # atomic: a half-written .pth is never read
        print(f"install.py: wrote {os.path.join(d, PTH)} -> {package} (for {sys.executable}, "
              f"Python {sys.version.split()[0]})")
        return check_import(os.path.join(d, PTH), folder)
    print("install.py: error: no writable site-packages folder. Fix: run as root, or set "
          f"PYTHONPATH={package}", file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
