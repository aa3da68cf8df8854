"""pip's entry point for the package built by CMake: `pip install ./python` installs the
build tree's python/vorbench/ (the compiled _core module, the Python files, _paths.py) as a
platform wheel. Offline on Debian 12 (python3-pip, python3-setuptools, python3-wheel):

    ./vorbench version
    /usr/bin/python3 -m pip install --no-build-isolation --no-index --break-system-packages ./python

VORBENCH_BUILD_DIR names another build folder (default: build/ of the source tree). Nothing is
compiled here and nothing is downloaded; the setuptools scratch files go into the build folder.
The package still reads scenarios/ and results/plot_*.py from the source tree it was built from.
"""
import glob
import os
import sys

from setuptools import Distribution, setup

HERE = os.path.dirname(os.path.abspath(__file__))
BUILD = os.path.abspath(os.environ.get("VORBENCH_BUILD_DIR") or os.path.join(HERE, "..", "build"))
PACKAGE = os.path.join(BUILD, "python", "vorbench")

if not glob.glob(os.path.join(PACKAGE, "_core.*")):
    sys.exit(f"setup.py: error: {PACKAGE} has no compiled _core module. Fix: build first "
             "(./vorbench version; the build needs pybind11-dev, python3-dev and python3-numpy), "
             "or set VORBENCH_BUILD_DIR to the build folder")


class BinaryDistribution(Distribution):
    """The wheel holds a compiled module: tag it for this interpreter and platform."""

    def has_ext_modules(self):
        return True


setup(
    name="vorbench",
    version="0.1",
    description="vorbench's run readers, engine and loop (the program's C++ code, pybind11)",
    packages=["vorbench"],
    package_dir={"vorbench": PACKAGE},
    package_data={"vorbench": ["_core.*"]},
    distclass=BinaryDistribution,
    zip_safe=False,
    options={"build": {"build_base": os.path.join(BUILD, "python", "pip-build")},
             "egg_info": {"egg_base": os.path.join(BUILD, "python")}},
)
