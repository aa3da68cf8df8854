#!/usr/bin/env python3
"""The module layout of DEVELOPERS.md, checked.

Every `#include "x/..."` in the repository's C++ files (git ls-files *.h *.cpp) must stay inside
the layout: a module includes itself and the modules it may include (ALLOWED below). The script
also checks that DEVELOPERS.md's layout table lists the same allowed modules ("may include"
column, module names in backticks). Usage: layout_check.py SOURCE_DIR. Exit 1 naming file:line
for every crossing.
"""
import re
import subprocess
import sys
from pathlib import Path

# Only this engine header is open to the backend modules (the head-backend interface).
ENGINE_INTERFACE = "engine/head_backend.h"

# Module -> what it may include besides itself: a module name (all of its headers) or one header.
ALLOWED = {
    "common": set(),
    "engine": {"common"},
    "models": {"common"},
    "sim": {ENGINE_INTERFACE, "common"},
    "vision": {ENGINE_INTERFACE, "common"},
    "robot": {ENGINE_INTERFACE, "common"},
    "experiment": {"engine", "common", "vision", "robot"},
    "apps": {"common", "engine", "models", "sim", "vision", "robot", "experiment"},
    # The Python package's extension: the readers, the engine and the loop; the sim backend's
    # factory to register it, as apps/ does.
    "python": {"experiment", "engine", "common", "sim/sim_backend.h"},
}
MODULES = set(ALLOWED)

# tests/<module>/ may include what <module> may, <module> itself, these, and the extras.
TESTS_COMMON = {"engine", "common", "tests"}  # the kinematic backend as a stand-in head
TESTS_EXTRA = {"sim": {"models"}}  # tests/sim builds the MJCF it loads

INCLUDE = re.compile(r'^\s*#\s*include\s+"([A-Za-z0-9_]+)/([^"]*)"')


def module_of(name):
    return name.split("/", 1)[0]


def allowed_for(path):
    """The include targets open to the file at `path` (None: not checked)."""
    parts = path.split("/")
    top = parts[0]
    if top in ALLOWED:
        return {top} | ALLOWED[top]
    if top == "tests":
        if len(parts) > 2 and parts[1] in ALLOWED:
            m = parts[1]
            return {m} | ALLOWED[m] | TESTS_COMMON | TESTS_EXTRA.get(m, set())
        return {"tests"} | MODULES  # helpers at the top of tests/
    return None


def permitted(target_dir, target_path, allowed):
    return target_dir in allowed or f"{target_dir}/{target_path}" in allowed


def check_includes(root):
    files = subprocess.run(["git", "-C", str(root), "ls-files", "*.h", "*.cpp"], check=True,
                           capture_output=True, text=True).stdout.split()
    errors = []
    for rel in files:
        allowed = allowed_for(rel)
        if allowed is None:
            continue
        try:
            lines = (root / rel).read_text(errors="replace").splitlines()
        except FileNotFoundError:
            continue
        for number, line in enumerate(lines, 1):
            m = INCLUDE.match(line)
            if not m:
                continue
            target_dir, target_path = m.group(1), m.group(2)
            if target_dir not in MODULES and target_dir != "tests":
                continue  # not a module folder (a generated or third-party header)
            if not permitted(target_dir, target_path, allowed):
                where = "/".join(rel.split("/")[:2]) if rel.startswith("tests/") else module_of(rel)
                errors.append(f"{rel}:{number}: includes \"{target_dir}/{target_path}\", but "
                              f"{where}/ may include only {', '.join(sorted(allowed))} "
                              "(DEVELOPERS.md, Layout)")
    return errors, len(files)


def check_table(root):
    """DEVELOPERS.md's table must list, per module, the modules ALLOWED has."""
    text = (root / "DEVELOPERS.md").read_text()
    documented = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) < 3 or not cells[0].endswith("/"):
            continue
        folder = cells[0].rstrip("/")
        if folder not in MODULES:
            continue
        documented[folder] = {n for n in re.findall(r"`([A-Za-z0-9_]+)`", cells[2]) if n in MODULES}
    errors = []
    for module, allowed in sorted(ALLOWED.items()):
        expected = {module_of(a) for a in allowed}
        if module not in documented:
            errors.append(f"DEVELOPERS.md: the layout table has no row for {module}/")
        elif documented[module] != expected:
            errors.append(f"DEVELOPERS.md: {module}/ may include {sorted(documented[module])} in "
                          f"the table but {sorted(expected)} in tests/layout_check.py")
    return errors


def main():
    root = Path(sys.argv[1] if len(sys.argv) > 1 else ".").resolve()
    include_errors, count = check_includes(root)
    errors = include_errors + check_table(root)
    for e in errors:
        print(e)
    if errors:
        print(f"layout_check: {len(errors)} problem(s)")
        return 1
    print(f"layout_check: {count} files, every include inside the layout")
    return 0


if __name__ == "__main__":
    sys.exit(main())
