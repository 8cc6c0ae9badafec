"""Installed, not cloned: the project's wheel in a fresh venv (this venv's packages reused, nothing
downloaded) builds the FMUs and the native loop where the user chose, reads the sources from the
installed package, writes nothing into site-packages, and runs the README's first run from an empty
folder; the other commands and the API find the FMUs there, and a missing or unwritable folder is one line."""

import importlib.metadata
import os
import re
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

from harness.fmus import build, locations

ROOT = locations.ROOT
MARK = "# the installed copy (tests/fmus/test_build_install.py)\n"   # only the wheel's physics has it
FIRST_RUN = re.search(r"^## A first run\n.*?^    \$ (python -m harness run [^\n]*)\n    ([^\n]*)$",
                      (ROOT / "README.md").read_text(encoding="utf-8"), re.M | re.S)


def _sources(dest):
    """The files a wheel is built from, copied (the build leaves nothing in this tree), the plant's physics marked."""
    for name in ("pyproject.toml", "README.md"):
        shutil.copyfile(ROOT / name, dest / name)
    for package in build.RUNTIME_PACKAGES + ("harness",):
        shutil.copytree(ROOT / package, dest / package, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    physics = dest / "plant_fmu" / "physics.py"
    physics.write_text(physics.read_text() + "\n" + MARK)


def _offline():
    """pip's options to build the wheel with this venv's setuptools (the test extra), not one it downloads.

    setuptools builds wheels by itself from 70.1; an older one (a venv set up before the extra) leaves
    pip's isolated build, which fetches its build backend.
    """
    try:
        major, minor = (int(x) for x in importlib.metadata.version("setuptools").split(".")[:2])
    except (importlib.metadata.PackageNotFoundError, ValueError):
        return []
    return ["--no-build-isolation", "--no-index"] if (major, minor) >= (70, 1) else []


@pytest.fixture(scope="module")
def venv(tmp_path_factory):
    """A venv holding the project's wheel: {"python", "site", "env"} (env: its python first on PATH)."""
    tmp = tmp_path_factory.mktemp("install")
    (tmp / "src").mkdir()
    _sources(tmp / "src")
    wheel = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", *_offline(), "-q", "-w",
                            str(tmp / "dist"), str(tmp / "src")], capture_output=True, text=True, timeout=300)
    assert wheel.returncode == 0, wheel.stderr
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", "--without-pip", str(tmp / "venv")],
                   check=True, timeout=120)
    python = tmp / "venv" / "bin" / "python"
    site = Path(subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                               capture_output=True, text=True, check=True).stdout.strip())
    # This venv's site-packages as plain paths (its .pth files, the editable checkout's among them, are not run):
    # the dependencies, pip too, without a download.
    (site / "test-venv.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    install = subprocess.run([str(python), "-m", "pip", "install", "--no-deps", "--no-index", "-q",
                              *map(str, (tmp / "dist").glob("*.whl"))], capture_output=True, text=True, timeout=300)
    assert install.returncode == 0, install.stderr
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV", locations.ENV)}
    env["PATH"] = str(python.parent) + os.pathsep + env.get("PATH", "")
    return {"python": python, "site": site, "env": env}


def harness(venv, cwd, *args, env=None):
    """`python -m harness ARGS` of the installed package, in cwd."""
    return subprocess.run(["python", "-m", "harness", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=600, env=dict(venv["env"], **(env or {})))


def _empty(tmp_path, name):
    path = tmp_path / name
    path.mkdir()
    return path


def _one_line(res, code, *phrases):
    assert res.returncode == code, res.stdout + res.stderr
    assert "Traceback" not in res.stderr and len(res.stderr.strip().splitlines()) == 1, res.stderr
    for phrase in phrases:
        assert phrase in res.stderr, res.stderr


def test_the_package_is_the_installed_wheel(venv, tmp_path):
    where = subprocess.run(["python", "-c", "import harness, plant_fmu; print(harness.__file__, plant_fmu.__file__)"],
                           capture_output=True, text=True, env=venv["env"], cwd=tmp_path)
    assert where.stdout.split() == [str(venv["site"] / "harness" / "__init__.py"),
                                    str(venv["site"] / "plant_fmu" / "__init__.py")], where.stderr
    for spec in build.SPECS:   # every file an FMU ships is in the wheel (a missing one would drop the FMU)
        for rel in spec.files:
            assert (venv["site"] / rel).is_file(), rel


@pytest.fixture(scope="module")
def first(venv, tmp_path_factory):
    """The README's first run of the installed package in an empty folder: (folder, build, run)."""
    here = tmp_path_factory.mktemp("first")
    built = harness(venv, here, "build")
    command, _ = FIRST_RUN.groups()
    return here, built, harness(venv, here, *command.split()[3:])


def _binaries(fmu):
    with zipfile.ZipFile(fmu) as z:
        return sorted(n for n in z.namelist() if n.startswith("binaries/"))


def test_the_readmes_first_run_from_an_empty_folder(venv, first, fmu_dir, fmu3_dir):
    here, built, res = first
    assert built.returncode == 0, built.stderr
    assert "built       fmus/Manipulator.fmu" in built.stdout and "built       fmus/fmi3/Ur5.fmu" in built.stdout
    assert res.returncode == 0, res.stderr
    expected = FIRST_RUN.group(2)
    assert re.fullmatch(".*?".join(map(re.escape, expected.split("..."))), res.stdout.strip()), (expected, res.stdout)
    assert (here / "out" / "first" / "kpis.json").is_file()
    # the FMUs and the native loop are here, the FMUs built from the installed sources (the marked physics)
    every = sorted(s.identifier + ".fmu" for s in build.SPECS)
    assert sorted(p.name for p in (here / "fmus").glob("*.fmu")) == every
    assert sorted(p.name for p in (here / "fmus" / "fmi3").glob("*.fmu")) == every
    loops = list((here / "fmus" / "build" / "native").glob("armloop-*"))   # none without a C compiler
    assert ("(native loop)" if loops else "(python loop)") in res.stdout and len(loops) <= 1
    with zipfile.ZipFile(here / "fmus" / "Manipulator.fmu") as z:
        shipped = [n for n in z.namelist() if n.endswith("/plant_fmu/physics.py")]
        assert len(shipped) == 1 and z.read(shipped[0]).decode().endswith(MARK)
    # the FMUs' binaries (the loader, the wrappers) compiled from the installed package's sources, as here
    for installed, checkout in ((here / "fmus", fmu_dir), (here / "fmus" / "fmi3", fmu3_dir)):
        assert _binaries(installed / "Manipulator.fmu") == _binaries(checkout / "Manipulator.fmu")
    assert not [p for p in ("fmus", "build") if (venv["site"] / p).exists()]   # nothing in site-packages
    assert sorted(p.name for p in here.iterdir()) == ["fmus", "out"]


def test_a_chosen_folder_serves_every_command_and_the_api(venv, first, tmp_path):
    chosen, elsewhere = tmp_path / "my fmus", _empty(tmp_path, "elsewhere")
    shutil.copytree(first[0] / "fmus", chosen, ignore=shutil.ignore_patterns("native"))   # all but the loop
    res = harness(venv, _empty(tmp_path, "build here"), "build", "--out", str(chosen))
    assert res.returncode == 0, res.stderr
    assert "up to date  %s" % (chosen / "fmi3" / "Pid.fmu") in res.stdout.splitlines(), res.stdout
    assert not list((tmp_path / "build here").iterdir())
    loops = [len(list((folder / "build" / "native").glob("armloop-*"))) for folder in (chosen, first[0] / "fmus")]
    assert loops[0] == loops[1], loops   # the native loop built into the chosen folder too (if a compiler is there)
    use = {locations.ENV: str(chosen)}
    res = harness(venv, elsewhere, "validate", env=use)
    assert res.returncode == 0 and "ok    fmi3/Ur5.fmu" in res.stdout, res.stdout + res.stderr   # and the C host
    res = harness(venv, elsewhere, "export-ssp", "thesis/regulation/ideal/pid", "loop.ssp", env=use)
    assert res.returncode == 0 and (elsewhere / "loop.ssp").is_file(), res.stderr
    (elsewhere / "c.toml").write_text('name = "c"\nproblems = ["regulation"]\nvariants = ["ideal"]\n'
                                      'controllers = ["pid"]\nset = ["simulation.stop=0.05"]\n')
    res = harness(venv, elsewhere, "campaign", "c.toml", "--out", "c", "--jobs", "1", "--quiet", "--no-report", env=use)
    assert res.returncode == 0 and '"ok": 1' in (elsewhere / "c" / "summary.json").read_text(), res.stderr
    api = subprocess.run(["python", "-c", "import harness; r = harness.run_scenario('thesis/regulation/ideal/cv_smc', "
                          "set={'simulation.stop': 0.05}); print(r.status)"], cwd=elsewhere, capture_output=True,
                         text=True, timeout=300, env=dict(venv["env"], **use))
    assert api.stdout.strip().splitlines()[-1:] == ["ok"], api.stderr
    assert sorted(p.name for p in elsewhere.iterdir()) == ["c", "c.toml", "loop.ssp"]


@pytest.mark.parametrize("args", [["run", "thesis/regulation/ideal/cv_smc", "--out", "o"], ["validate"],
                                  ["campaign", "smoke", "--out", "o"],
                                  ["export-ssp", "thesis/regulation/ideal/cv_smc", "o.ssp"]])
def test_no_fmus_where_they_are_looked_for_is_one_line(venv, tmp_path, args):
    here = _empty(tmp_path, "nothing built")
    _one_line(harness(venv, here, *args), 2, str(here / "fmus"),
              "run `python -m harness build --out %s`, or set ARMCOSIM_FMUS" % (here / "fmus"))
    assert sorted(p.name for p in here.iterdir()) in ([], ["o"])


def test_a_folder_that_cannot_be_written_is_one_line(venv, tmp_path):
    (tmp_path / "a file").write_text("")
    _one_line(harness(venv, tmp_path, "build", "--out", str(tmp_path / "a file" / "fmus")), 2,
              "cannot write the FMUs to %s (Not a directory)" % (tmp_path / "a file" / "fmus"),
              "`python -m harness build --out DIR`")
