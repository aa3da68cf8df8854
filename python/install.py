#!/usr/bin/python3
"""Makes `import vorbench` work in this interpreter: writes vorbench.pth into its site-packages
(the system's when writable, as root; else the user's), naming BUILD/python, where the build
puts the package. Offline, no pip needed; rerun after moving the build folder.

Usage: /usr/bin/python3 python/install.py [BUILD_DIR]   (default: build/ of the source tree)
       /usr/bin/python3 python/install.py --uninstall
"""
import os
import site
import sys
import tempfile

PTH = "vorbench.pth"


def site_dirs():
    """Where a .pth is read from at start-up: the system's site-packages, then the user's."""
    dirs = [d for d in site.getsitepackages() if d.startswith(sys.prefix + "/local")]
    dirs += [d for d in site.getsitepackages() if d not in dirs]
    return dirs + [site.getusersitepackages()]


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
    for d in site_dirs():
        try:
            os.makedirs(d, exist_ok=True)
            fd, tmp = tempfile.mkstemp(dir=d, prefix="." + PTH + ".", suffix=".tmp")
        except OSError:
            continue
        with os.fdopen(fd, "w") as f:
            f.write(package + "\n")
        os.replace(tmp, os.path.join(d, PTH))  # atomic: a half-written .pth is never read
        print(f"install.py: wrote {os.path.join(d, PTH)} -> {package} (for {sys.executable})")
        return 0
    print("install.py: error: no writable site-packages folder. Fix: run as root, or set "
          f"PYTHONPATH={package}", file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
