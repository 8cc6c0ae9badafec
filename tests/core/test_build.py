"""Building and validating the FMUs: `python -m harness build / validate`, build
identity (private module names with a digest of the shipped files), FMUs of
different builds side by side in one process, and the plant's modelDescription."""

import json
import math
import re
import shutil
import subprocess
import sys
import textwrap
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import pytest

from harness.core import build

ROOT = Path(build.__file__).resolve().parents[2]
PLANT = next(s for s in build.SPECS if s.identifier == "Manipulator")


def _harness(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "harness", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=120)


# --- command line -------------------------------------------------------------------

def test_validate_reports_no_problems(fmu_dir):
    res = _harness("validate")
    assert res.returncode == 0, res.stdout + res.stderr
    assert re.search(r"^ok\s+Manipulator\.fmu$", res.stdout, re.M), res.stdout
    assert "FAIL" not in res.stdout and "problem" not in res.stdout + res.stderr


def test_validate_fails_on_a_broken_fmu(tmp_path):
    (tmp_path / "Broken.fmu").write_bytes(b"not a zip archive")
    res = _harness("validate", "--dir", str(tmp_path))
    assert res.returncode == 1
    assert "Broken.fmu" in res.stdout and "problem" in res.stderr


def test_build_twice_reports_up_to_date(fmu_dir):
    first = _harness("build")
    assert first.returncode == 0, first.stderr
    second = _harness("build")
    assert second.returncode == 0, second.stderr
    lines = second.stdout.strip().splitlines()
    assert "up to date  fmus/Manipulator.fmu" in lines, second.stdout
    if not all(line.startswith("up to date") for line in lines):
        # A controller source edited between the two runs (parallel work in a shared
        # tree) rebuilds once more; a build that is never current fails here too.
        third = _harness("build")
        lines = third.stdout.strip().splitlines()
    assert lines and all(line.startswith("up to date") for line in lines), lines


# --- build identity, in an isolated copy of the sources ----------------------------------

@pytest.fixture
def source_copy(tmp_path, monkeypatch):
    """A copy of the plant's shipped sources; harness.core.build pointed at it (FMUs into copy/fmus)."""
    root = tmp_path / "src"
    for rel in PLANT.files:
        dest = root / rel
        dest.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(ROOT / rel, dest)
    monkeypatch.setattr(build, "ROOT", root)
    monkeypatch.setattr(build, "FMU_DIR", root / "fmus")
    # build_one's default dest_dir was bound to the real fmus/ at import time: never
    # let a build of the copy land there.
    real_build_one = build.build_one
    monkeypatch.setattr(build, "build_one",
                        lambda spec, dest_dir=None: real_build_one(spec, dest_dir or build.FMU_DIR))
    return root


def _slave_module(path):
    with zipfile.ZipFile(path) as z:
        return z.read("resources/slavemodule.txt").decode().strip()


def test_rebuild_only_when_a_shipped_file_changes(source_copy):
    # only the plant's files exist in the copy, so only the plant is buildable there
    assert [s.identifier for s in build.available_specs()] == ["Manipulator"]
    out = []
    build.build_all(out=out.append)
    assert len(out) == 1 and out[0].startswith("built"), out
    fmu = source_copy / "fmus" / "Manipulator.fmu"
    name1 = _slave_module(fmu)
    assert re.fullmatch(r"Manipulator_[0-9a-f]{12}", name1), name1

    out = []
    build.build_all(out=out.append)
    assert out == ["up to date  fmus/Manipulator.fmu"], out
    assert _slave_module(fmu) == name1

    # a file that is not shipped does not matter ...
    (source_copy / "plant_fmu" / "notes.txt").write_text("not shipped\n")
    out = []
    build.build_all(out=out.append)
    assert out[0].startswith("up to date"), out

    # ... a shipped one does: rebuilt, under a new name
    physics = source_copy / "plant_fmu" / "physics.py"
    physics.write_text(physics.read_text() + "\n# a change\n")
    out = []
    build.build_all(out=out.append)
    assert out[0].startswith("built"), out
    name2 = _slave_module(fmu)
    assert re.fullmatch(r"Manipulator_[0-9a-f]{12}", name2) and name2 != name1
    assert name2.split("_")[1] in out[0]      # the build message names the digest
    out = []
    build.build_all(out=out.append)
    assert out[0].startswith("up to date"), out


def test_built_fmu_ships_a_private_copy_of_its_sources(fmu_dir):
    fmu = fmu_dir / "Manipulator.fmu"
    module = _slave_module(fmu)
    digest = module.split("_", 1)[1]
    assert build.is_current(PLANT), "fmus/Manipulator.fmu is stale"
    pkg = "_manipulator_%s" % digest
    with zipfile.ZipFile(fmu) as z:
        names = set(z.namelist())
        assert "resources/%s.py" % module in names
        stub = z.read("resources/%s.py" % module).decode()
        assert re.search(r"^class Manipulator\(Fmi2Slave\):", stub, re.M)   # pythonfmu's loader needs it
        assert "from %s.plant_fmu.manipulator import" % pkg in stub
        for rel in PLANT.files:
            shipped = z.read("resources/%s/%s" % (pkg, rel)).decode()
            # no absolute import of the shared names is left: they would collide across FMUs
            assert not re.search(r"^\s*(from|import)\s+(plant_fmu|controller_fmus)\b", shipped, re.M), rel
            source = (ROOT / rel).read_text()
            unprivate = shipped.replace("from %s.plant_fmu" % pkg, "from plant_fmu")
            assert unprivate == source, rel
        # every Python module of the FMU sits under the private package, the stub or pythonfmu
        for n in names:
            if n.endswith(".py"):
                assert (n.startswith("resources/%s/" % pkg) or n == "resources/%s.py" % module
                        or n.startswith("resources/pythonfmu/")), n


_TWO_BUILDS = textwrap.dedent("""
    import json, math, sys
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    def load(path, name):
        md = read_model_description(path)
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path),
                        modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        fmu.instantiate()
        vr = {v.name: v.valueReference for v in md.modelVariables}
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.setReal([vr["theta1_0"], vr["theta2_0"]], [0.3, 0.5])
        fmu.exitInitializationMode()
        return fmu, vr

    original, variant = sys.argv[1], sys.argv[2]
    a = load(original, "a")          # original loaded first ...
    b = load(variant, "b")           # ... then the other build ...
    a2 = load(original, "a2")        # ... then the original again
    out = {}
    for key, (fmu, vr) in (("a", a), ("b", b), ("a2", a2)):
        out[key] = [fmu.getReal([vr["x"], vr["y"], vr["theta1"]])]
    for k in range(10):              # interleaved steps
        for key, (fmu, vr) in (("a", a), ("b", b), ("a2", a2)):
            fmu.doStep(k * 1e-3, 1e-3)
            out[key].append(fmu.getReal([vr["x"], vr["y"], vr["theta1"]]))
    for fmu, _ in (a, b, a2):
        fmu.terminate()
        fmu.freeInstance()
    print(json.dumps(out))
""")


def test_fmus_of_different_builds_run_their_own_code_in_one_process(fmu_dir, source_copy):
    # A variant build whose physics module (same name, same package layout) behaves
    # differently: its TCP x is offset by 1 m.
    physics = source_copy / "plant_fmu" / "physics.py"
    physics.write_text(physics.read_text() + textwrap.dedent("""

        _tcp_xy_unshifted = tcp_xy


        def tcp_xy(p, theta1, theta2):  # test variant: x shifted by 1 m
            x, y = _tcp_xy_unshifted(p, theta1, theta2)
            return x + 1.0, y
        """))
    variant = build.build_one(PLANT, source_copy / "fmus")
    original = fmu_dir / "Manipulator.fmu"
    assert _slave_module(variant) != _slave_module(original)
    res = subprocess.run([sys.executable, "-c", _TWO_BUILDS, str(original), str(variant)],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stdout + res.stderr
    out = json.loads(res.stdout.strip().splitlines()[-1])
    for (xa, ya, qa), (xb, yb, qb), (xa2, ya2, qa2) in zip(out["a"], out["b"], out["a2"]):
        assert (xa2, ya2, qa2) == (xa, ya, qa)                 # two instances of one build agree
        assert qb == qa                                         # same dynamics in both builds ...
        assert xb == pytest.approx(xa + 1.0, abs=1e-12)         # ... and each its own tcp_xy
        assert yb == ya
    # the original build computes the unshifted forward kinematics of the start pose
    x0, y0, q0 = out["a"][0]
    assert (x0, y0) == pytest.approx((0.1 * math.cos(0.3) + 0.2 * math.cos(0.8),
                                      0.1 * math.sin(0.3) + 0.2 * math.sin(0.8)), abs=1e-15)
    assert out["a"][-1][2] != q0                                # and it moved


# --- modelDescription --------------------------------------------------------------

EXPECTED_UNITS = {
    "m1": "kg", "m2": "kg", "l1": "m", "l2": "m", "g": "m/s2",
    "b1": "N.m.s/rad", "b2": "N.m.s/rad",
    "theta1_0": "rad", "theta2_0": "rad", "omega1_0": "rad/s", "omega2_0": "rad/s", "max_step": "s",
    "tau1": "N.m", "tau2": "N.m", "tau_d1": "N.m", "tau_d2": "N.m",
    "theta1": "rad", "theta2": "rad", "omega1": "rad/s", "omega2": "rad/s", "x": "m", "y": "m",
}


@pytest.fixture(scope="module")
def model_description(fmu_dir):
    with zipfile.ZipFile(fmu_dir / "Manipulator.fmu") as z:
        return ET.fromstring(z.read("modelDescription.xml"))


def test_every_real_has_a_declared_unit(model_description):
    declared = {u.get("name") for u in model_description.iter("Unit")}
    variables = model_description.find("ModelVariables").findall("ScalarVariable")
    reals = [(v.get("name"), v.find("Real")) for v in variables if v.find("Real") is not None]
    assert len(reals) == len(EXPECTED_UNITS)
    for name, real in reals:
        unit = real.get("unit")
        assert unit, "%s has no unit" % name
        assert unit in declared, "%s: unit %s not in UnitDefinitions" % (name, unit)
        assert unit == EXPECTED_UNITS[name], name


def test_default_experiment(model_description):
    de = model_description.find("DefaultExperiment")
    assert de is not None
    assert float(de.get("startTime")) == 0.0
    assert float(de.get("stopTime")) == 1.0
    assert float(de.get("stepSize")) == 1e-4


def test_initial_unknowns_list_the_outputs(model_description):
    variables = model_description.find("ModelVariables").findall("ScalarVariable")
    outputs = {i + 1 for i, v in enumerate(variables) if v.get("causality") == "output"}
    assert {variables[i - 1].get("name") for i in outputs} == {
        "theta1", "theta2", "omega1", "omega2", "x", "y"}
    structure = model_description.find("ModelStructure")
    listed = [int(u.get("index")) for u in structure.find("Outputs").findall("Unknown")]
    initial = [int(u.get("index")) for u in structure.find("InitialUnknowns").findall("Unknown")]
    assert set(listed) == outputs and len(listed) == len(outputs)
    assert set(initial) == outputs and len(initial) == len(outputs)


def test_parameters_fixed_except_max_step_and_start_values(model_description):
    variables = {v.get("name"): v for v in model_description.find("ModelVariables").findall("ScalarVariable")}
    for name in ("m1", "m2", "l1", "l2", "g", "b1", "b2", "theta1_0", "theta2_0", "omega1_0", "omega2_0"):
        assert variables[name].get("causality") == "parameter"
        assert variables[name].get("variability") == "fixed"
    assert variables["max_step"].get("variability") == "tunable"
    starts = {n: float(variables[n].find("Real").get("start")) for n in
              ("m1", "m2", "l1", "l2", "g", "b1", "b2", "max_step")}
    assert starts == dict(m1=1.5, m2=2.0, l1=0.1, l2=0.2, g=9.81, b1=0.0, b2=0.0, max_step=1e-4)
    for name in ("tau1", "tau2", "tau_d1", "tau_d2"):
        assert variables[name].get("causality") == "input"


# --- FMI 3.0 (issue 14): every FMU also built with pythonfmu3, into fmus/fmi3/ -----------------

_BUILD_ONE = build.build_one   # before any test patches it


@pytest.fixture
def source_copy3(source_copy, monkeypatch):
    """source_copy, with build_one also building FMI 3.0 FMUs into the copy (copy/fmus/fmi3)."""
    monkeypatch.setattr(build, "build_one", lambda spec, dest_dir=None, fmi="2.0":
                        _BUILD_ONE(spec, dest_dir or build.fmu_dir(fmi), fmi))
    return source_copy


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
    assert build.version_module("2.0") == (ROOT / "plant_fmu" / "fmi_version.py").read_text()
    assert 'FMI_VERSION = "3.0"' in build.version_module("3.0")
    with pytest.raises(ValueError):
        build.build_one(PLANT, fmi="1.0")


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
        for rel in PLANT.files:
            shipped = z.read("resources/%s/%s" % (pkg, rel)).decode()
            assert not re.search(r"^\s*(from|import)\s+(plant_fmu|controller_fmus)\b", shipped, re.M), rel
            unprivate = shipped.replace("from %s.plant_fmu" % pkg, "from plant_fmu")
            source = (ROOT / rel).read_text()
            if rel == build.VERSION_MODULE:   # the one line that makes it an FMI 3.0 FMU
                source = source.replace('FMI_VERSION = "2.0"', 'FMI_VERSION = "3.0"')
                assert 'FMI_VERSION = "3.0"' in shipped
            assert unprivate == source, rel
        for n in names:
            if n.endswith(".py"):
                assert (n.startswith("resources/%s/" % pkg) or n == "resources/%s.py" % module
                        or n.startswith("resources/pythonfmu3/")), n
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
    physics = source_copy3 / "plant_fmu" / "physics.py"
    physics.write_text(physics.read_text() + textwrap.dedent("""

        _tcp_xy_unshifted = tcp_xy


        def tcp_xy(p, theta1, theta2):  # test variant: x shifted by 1 m
            x, y = _tcp_xy_unshifted(p, theta1, theta2)
            return x + 1.0, y
        """))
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
