"""Building and validating the FMUs: `python -m harness build / validate`, build
identity (private module names with a digest of the shipped files), FMUs of
different builds side by side in one process, and the plant's modelDescription.
The FMI 3.0 builds: test_build_fmi3.py."""

import json
import math
import re
import subprocess
import sys
import textwrap
import xml.etree.ElementTree as ET
import zipfile

import pytest

from harness.fmus import build
from support.build_copy import (PLANT, ROOT, assert_ships_private_sources, plant_source_copy,
                                run_harness as _harness, shift_tcp_x, slave_module as _slave_module)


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
    """A copy of the plant's shipped sources; harness.fmus.build pointed at it (FMUs into copy/fmus)."""
    return plant_source_copy(tmp_path, monkeypatch)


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
        assert_ships_private_sources(z, pkg, module, "pythonfmu", lambda rel: (ROOT / rel).read_text())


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
    shift_tcp_x(source_copy)   # a variant build whose TCP x is offset by 1 m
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


def test_each_fmu_ships_exactly_the_modules_its_slave_imports():
    for spec in build.SPECS:
        files = set(spec.files)
        assert spec.module.replace(".", "/") + ".py" in files, spec.identifier
        for rel in (f for f in files if f.endswith(".py")):
            assert build.project_imports(rel) <= files, (spec.identifier, rel)
        # nothing beyond the imports' closure: each module is the slave's or imported by a shipped one
        imported = set().union(*(build.project_imports(f) for f in files if f.endswith(".py")))
        extra = files - imported - {spec.module.replace(".", "/") + ".py", build.VERSION_MODULE}
        assert extra <= set().union(*build.DATA.values()) | {f for f in files if f.endswith("__init__.py")}, extra


def test_the_ur5_plant_ships_no_planar_physics():
    ur5 = next(s for s in build.SPECS if s.identifier == "Ur5")
    assert "plant_fmu/rk4.py" in ur5.files
    assert not {"plant_fmu/physics.py", "plant_fmu/fast.py", "plant_fmu/chain.py"} & set(ur5.files)
