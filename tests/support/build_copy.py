"""What the build tests of both FMI versions share: the plant's spec, `python -m harness` in a
subprocess, an isolated copy of the plant's sources to build from, and a variant of its physics."""

import re
import shutil
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

from harness.fmus import build, locations

ROOT = Path(build.__file__).resolve().parents[2]
PLANT = next(s for s in build.SPECS if s.identifier == "Manipulator")


def run_harness(*args, cwd=ROOT):
    """`python -m harness ARGS` from the project root, its output captured."""
    return subprocess.run([sys.executable, "-m", "harness", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=120)


def plant_source_copy(tmp_path, monkeypatch):
    """A copy of the plant's shipped sources; harness.fmus.build pointed at it (FMUs into copy/fmus)."""
    root = tmp_path / "src"
    for rel in PLANT.files:
        dest = root / rel
        dest.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(ROOT / rel, dest)
    monkeypatch.setattr(build, "ROOT", root)
    monkeypatch.setattr(locations, "_output", root / "fmus")   # the FMU folder of this process, for the test
    return root


def slave_module(path):
    """The private slave module name a built FMU names in resources/slavemodule.txt."""
    with zipfile.ZipFile(path) as z:
        return z.read("resources/slavemodule.txt").decode().strip()


def assert_ships_private_sources(z, pkg, module, pythonfmu, source_of):
    """A built plant FMU (open ZipFile z) ships each of the plant's files under the private package pkg, equal
    to source_of(rel) once un-privatized, and every Python module it has is under pkg, the stub `module` or
    the `pythonfmu` package."""
    for rel in PLANT.files:
        shipped = z.read("resources/%s/%s" % (pkg, rel)).decode()
        # no absolute import of the shared names is left: they would collide across FMUs
        assert not re.search(r"^\s*(from|import)\s+(%s)\b" % "|".join(build.RUNTIME_PACKAGES), shipped, re.M), rel
        unprivate = shipped
        for package in build.RUNTIME_PACKAGES:
            unprivate = unprivate.replace("from %s.%s" % (pkg, package), "from " + package)
        assert unprivate == source_of(rel), rel
    for n in z.namelist():
        if n.endswith(".py"):
            assert (n.startswith("resources/%s/" % pkg) or n == "resources/%s.py" % module
                    or n.startswith("resources/%s/" % pythonfmu)), n


def shift_tcp_x(root):
    """Make the copy's physics a variant (same module name, same package layout) whose TCP x is offset by 1 m."""
    physics = root / "plant_fmu" / "physics.py"
    physics.write_text(physics.read_text() + textwrap.dedent("""

        _tcp_xy_unshifted = tcp_xy


        def tcp_xy(p, theta1, theta2):  # test variant: x shifted by 1 m
            x, y = _tcp_xy_unshifted(p, theta1, theta2)
            return x + 1.0, y
        """))
