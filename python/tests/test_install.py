"""python/install.py refuses an interpreter that cannot load the compiled module: a build folder
whose _core is for another Python version gets a clear error naming the build's interpreter and
the fix, and no .pth is written. (Its success path, with the python3 first on PATH, is the ctest
python_path_interpreter.)

Run by ctest (python_package) with test_vorbench.py's environment.
"""
import os
import site
import subprocess
import sys
import unittest

from test_vorbench import scratch

INSTALL = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "install.py")


class InstallChecksTheAbi(unittest.TestCase):
    def test_a_core_for_another_python_is_refused_with_the_fix(self):
        build = scratch("install_other_abi")
        folder = os.path.join(build, "python", "vorbench")
        os.makedirs(folder)
        # The name CPython 3.0 would load: no interpreter here loads it.
        open(os.path.join(folder, "_core.cpython-30-x86_64-linux-gnu.so"), "wb").close()
        with open(os.path.join(folder, "_paths.py"), "w") as f:
            f.write('SOURCE_DIR = "/src"\nBUILD_PYTHON = "/opt/python3.0/bin/python3"\n')
        pth = [os.path.join(d, "vorbench.pth")
               for d in site.getsitepackages() + [site.getusersitepackages()]]
        before = {p: os.path.exists(p) and open(p).read() for p in pth}
        done = subprocess.run([sys.executable, INSTALL, build], capture_output=True, text=True)
        self.assertEqual(done.returncode, 1, done.stdout + done.stderr)
        self.assertIn("_core.cpython-30-x86_64-linux-gnu.so is built for "
                      "/opt/python3.0/bin/python3's Python version and ABI", done.stderr)
        self.assertIn(f"this interpreter, {sys.executable} (Python {sys.version.split()[0]})",
                      done.stderr)
        self.assertIn("Fix: run `/opt/python3.0/bin/python3 python/install.py`", done.stderr)
        self.assertIn(f"-DPython_EXECUTABLE={sys.executable}", done.stderr)
        self.assertEqual(done.stdout, "")
        self.assertEqual({p: os.path.exists(p) and open(p).read() for p in pth}, before)

    def test_a_build_without_the_module_is_refused(self):
        build = scratch("install_unbuilt")
        os.makedirs(os.path.join(build, "python", "vorbench"))
        done = subprocess.run([sys.executable, INSTALL, build], capture_output=True, text=True)
        self.assertEqual(done.returncode, 1)
        self.assertIn("has no compiled _core module. Fix: build first", done.stderr)


if __name__ == "__main__":
    unittest.main()
