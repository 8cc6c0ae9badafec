"""Building and validating the FMI 3.0 FMUs: every FMU also built with pythonfmu3, into fmus/fmi3/,
reported and validated beside its FMI 2.0 build, with its own private names, and FMUs of both versions
and of different builds side by side in one process."""

import json
import re
import shutil
import subprocess
import sys
import textwrap
import xml.etree.ElementTree as ET
import zipfile

import pytest

from harness.fmus import build
from support.build_copy import (PLANT, ROOT, assert_ships_private_sources, plant_source_copy,
                                run_harness as _harness, shift_tcp_x, slave_module as _slave_module)


@pytest.fixture
def source_copy3(tmp_path, monkeypatch):
    """A copy of the plant's shipped sources, the FMU folder in it: both versions build into copy/fmus/, fmus/fmi3/."""
    return plant_source_copy(tmp_path, monkeypatch)


def test_build_writes_both_versions_and_reports_them_up_to_date(fmu_dir, fmu3_dir):
    res = _harness("build")
    assert res.returncode == 0, res.stderr
    lines = res.stdout.strip().splitlines()
    if not all(line.startswith("up to date") for line in lines):   # a source edited meanwhile
        lines = _harness("build").stdout.strip().splitlines()
    for spec in build.SPECS:
        assert "up to date  fmus/%s.fmu" % spec.identifier in lines, lines
        assert "up to date  fmus/fmi3/%s.fmu" % spec.identifier in lines, lines
        assert build.is_current(spec, "3.0") and spec.path_for("3.0") == fmu3_dir / (spec.identifier + ".fmu")
    assert all(line.startswith("up to date") for line in lines), lines


def test_validate_checks_both_versions(fmu_dir, fmu3_dir):
    res = _harness("validate")
    assert res.returncode == 0, res.stdout + res.stderr
    for spec in build.SPECS:
        assert re.search(r"^ok\s+%s\.fmu$" % spec.identifier, res.stdout, re.M), res.stdout
        assert re.search(r"^ok\s+fmi3/%s\.fmu$" % spec.identifier, res.stdout, re.M), res.stdout
    assert "FAIL" not in res.stdout


def test_fmi3_rebuild_only_when_a_shipped_file_changes(source_copy3):
    out = []
    build.build_all(out=out.append, versions=("3.0",))
    assert len(out) == 1 and out[0].startswith("built       fmus/fmi3/Manipulator.fmu"), out
    fmu = source_copy3 / "fmus" / "fmi3" / "Manipulator.fmu"
    name1 = _slave_module(fmu)
    assert re.fullmatch(r"Manipulator_fmi3_[0-9a-f]{12}", name1), name1
    out = []
    build.build_all(out=out.append, versions=build.FMI_VERSIONS)   # the 2.0 one is built on its own
    assert out == ["built       fmus/Manipulator.fmu  (build %s)" % build.digest(PLANT),
                   "up to date  fmus/fmi3/Manipulator.fmu"], out
    physics = source_copy3 / "plant_fmu" / "physics.py"
    physics.write_text(physics.read_text() + "\n# a change\n")
    out = []
    build.build_all(out=out.append, versions=build.FMI_VERSIONS)
    assert [line[:12] for line in out] == ["built       "] * 2, out
    name2 = _slave_module(fmu)
    assert name2 != name1 and name2.rsplit("_", 1)[1] in out[1]
    out = []
    build.build_all(out=out.append, versions=build.FMI_VERSIONS)
    assert all(line.startswith("up to date") for line in out), out


def test_the_versions_have_their_own_private_names():
    for spec in build.SPECS:
        assert build.digest(spec, "2.0") != build.digest(spec, "3.0")
        assert build.private_package(spec, "3.0") == "_%s_fmi3_%s" % (spec.identifier.lower(),
                                                                        build.digest(spec, "3.0"))
        assert build.slave_module(spec, "3.0") != build.slave_module(spec, "2.0")
        assert build.VERSION_MODULE in spec.files
    assert build.version_module("2.0") == (ROOT / "fmu_runtime" / "fmi_version.py").read_text()
    assert 'FMI_VERSION = "3.0"' in build.version_module("3.0")
    with pytest.raises(ValueError):
        build.build_one(PLANT, fmi="1.0")


def _fmi3_source(rel):
    """A shipped file's source as the FMI 3.0 build ships it."""
    source = (ROOT / rel).read_text()
    if rel == build.VERSION_MODULE:   # the one line that makes it an FMI 3.0 FMU
        source = source.replace('FMI_VERSION = "2.0"', 'FMI_VERSION = "3.0"')
    return source


def test_built_fmi3_fmu_ships_a_private_copy_of_its_sources(fmu3_dir):
    fmu = fmu3_dir / "Manipulator.fmu"
    module = _slave_module(fmu)
    assert build.is_current(PLANT, "3.0"), "fmus/fmi3/Manipulator.fmu is stale"
    assert module == build.slave_module(PLANT, "3.0")
    pkg = build.private_package(PLANT, "3.0")
    with zipfile.ZipFile(fmu) as z:
        names = set(z.namelist())
        stub = z.read("resources/%s.py" % module).decode()
        assert re.search(r"^class Manipulator\(Fmi3Slave\):", stub, re.M)   # pythonfmu3's loader needs it
        assert "from %s.plant_fmu.manipulator import" % pkg in stub
        assert_ships_private_sources(z, pkg, module, "pythonfmu3", _fmi3_source)
        assert 'FMI_VERSION = "3.0"' in z.read("resources/%s/%s" % (pkg, build.VERSION_MODULE)).decode()
        assert "binaries/x86_64-linux/Manipulator.so" in names
        assert ET.fromstring(z.read("modelDescription.xml")).get("fmiVersion") == "3.0"


_THREE_BUILDS = textwrap.dedent("""
    import json, os, sys
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    from fmpy.fmi3 import FMU3Slave

    def load(path, name):
        md = read_model_description(path)
        fmi3 = md.fmiVersion == "3.0"
        cls = FMU3Slave if fmi3 else FMU2Slave
        fmu = cls(guid=md.guid, unzipDirectory=extract(path), modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName=name)
        fmu.instantiate()
        vr = {v.name: v.valueReference for v in md.modelVariables}
        if fmi3:
            fmu.enterInitializationMode(startTime=0.0)
            fmu.setFloat64([vr["theta1_0"], vr["theta2_0"]], [0.3, 0.5])
            get = fmu.getFloat64
        else:
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()
            fmu.setReal([vr["theta1_0"], vr["theta2_0"]], [0.3, 0.5])
            get = fmu.getReal
        fmu.exitInitializationMode()
        return fmu, lambda: get([vr["x"], vr["y"], vr["theta1"]])

    loaded = {key: load(path, key) for key, path in zip(("a2", "a3", "b3"), sys.argv[1:4])}
    out = {key: [get()] for key, (fmu, get) in loaded.items()}
    for k in range(10):              # interleaved steps
        for key, (fmu, get) in loaded.items():
            fmu.doStep(k * 1e-3, 1e-3)
            out[key].append(get())
    print(json.dumps(out), flush=True)
    os._exit(0)
""")


def test_fmi3_fmus_of_different_builds_and_versions_run_their_own_code_in_one_process(
        fmu_dir, fmu3_dir, source_copy3):
    shift_tcp_x(source_copy3)   # a variant build whose TCP x is offset by 1 m
    variant = build.build_one(PLANT, fmi="3.0")
    assert variant.parent == source_copy3 / "fmus" / "fmi3"
    assert _slave_module(variant) != _slave_module(fmu3_dir / "Manipulator.fmu")
    res = subprocess.run([sys.executable, "-c", _THREE_BUILDS, str(fmu_dir / "Manipulator.fmu"),
                          str(fmu3_dir / "Manipulator.fmu"), str(variant)],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stdout + res.stderr
    out = json.loads(res.stdout.strip().splitlines()[-1])
    for (xa, ya, qa), (x3, y3, q3), (xb, yb, qb) in zip(out["a2"], out["a3"], out["b3"]):
        assert (x3, y3, q3) == (xa, ya, qa)                    # FMI 3.0 = FMI 2.0, one process
        assert qb == qa and yb == ya                           # same dynamics in the variant ...
        assert xb == pytest.approx(xa + 1.0, abs=1e-12)        # ... and its own tcp_xy
    assert out["a3"][-1][2] != out["a3"][0][2]


def test_fmi3_fmus_are_ignored_by_git_and_pythonfmu3_is_a_dependency():
    import tomllib

    import pythonfmu3

    with open(ROOT / "pyproject.toml", "rb") as f:
        deps = tomllib.load(f)["project"]["dependencies"]
    assert "pythonfmu3==0.3.4" in deps and pythonfmu3.__version__ == "0.3.4"
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    for path in ("fmus/fmi3/Manipulator.fmu", "fmus/fmi3/CvSmc.fmu.part", "fmus/Manipulator.fmu"):
        res = subprocess.run(["git", "check-ignore", "-q", path], cwd=ROOT)
        assert res.returncode == 0, path
