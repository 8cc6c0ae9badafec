"""What the FMU base gives every FMU: a vendor-quality model description, outputs valid
in initialization, and a complete FMU state (get/set and serialized)."""

import math
import tomllib
import xml.etree.ElementTree as ET
import zipfile

import pytest
from fmpy.validation import validate_fmu

from support.fmu_loop import H, Loop
from support.fmu_slave import Slave
from harness.core import build
from plant_fmu import physics

ALL = [s.identifier for s in build.SPECS]
CONTROLLERS = ("CvSmc", "RvSmc", "Sfc", "Pid")

# SI exponents of every unit the FMUs use, written out by hand (independent of fmu_base.base_unit).
SI = {
    "kg": {"kg": 1}, "m": {"m": 1}, "s": {"s": 1}, "rad": {"rad": 1},
    "N": {"kg": 1, "m": 1, "s": -2}, "N.m": {"kg": 1, "m": 2, "s": -2},
    "N.m.s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1},
    "m/s": {"m": 1, "s": -1}, "m/s2": {"m": 1, "s": -2}, "rad/s": {"rad": 1, "s": -1},
    "1/s": {"s": -1}, "1/s2": {"s": -2}, "1/s3": {"s": -3},
    "rad.s": {"rad": 1, "s": 1}, "m.s": {"m": 1, "s": 1}, "m2": {"m": 2},
    "rad/(m.s2)": {"rad": 1, "m": -1, "s": -2}, "rad/(m.s3)": {"rad": 1, "m": -1, "s": -3},
}
POSITIVE = {"Manipulator": ("m1", "m2", "l1", "l2", "max_step"),
            "Manipulator3": ("m1", "m2", "m3", "l1", "l2", "l3", "max_step"),
            **{c: ("m1", "m2", "l1", "l2") for c in CONTROLLERS},
            "Trajectory": ("period",)}


def _root(fmu_dir, ident):
    with zipfile.ZipFile(fmu_dir / (ident + ".fmu")) as z:
        return ET.fromstring(z.read("modelDescription.xml"))


def _variables(root):
    return root.find("ModelVariables").findall("ScalarVariable")


@pytest.mark.parametrize("ident", ALL)
def test_fmpy_validation_finds_no_problem(fmu_dir, ident):
    assert validate_fmu(str(fmu_dir / (ident + ".fmu"))) == []


@pytest.mark.parametrize("ident", ALL)
def test_model_level_attributes(fmu_dir, ident):
    root = _root(fmu_dir, ident)
    with open(build.ROOT / "pyproject.toml", "rb") as f:
        version = tomllib.load(f)["project"]["version"]
    assert root.get("version") == version
    for key in ("author", "license", "copyright", "description", "generationTool"):
        assert root.get(key), key
    assert len(root.get("description")) > 60  # says what the model is, not just its name
    de = root.find("DefaultExperiment")
    assert float(de.get("stepSize")) > 0 and float(de.get("stopTime")) > float(de.get("startTime"))
    cs = root.find("CoSimulation")
    assert cs.get("canGetAndSetFMUstate") == "true" and cs.get("canSerializeFMUstate") == "true"


@pytest.mark.parametrize("ident", ALL)
def test_units_on_every_real_with_si_base_units(fmu_dir, ident):
    root = _root(fmu_dir, ident)
    units = {u.get("name"): u for u in root.find("UnitDefinitions").findall("Unit")}
    for v in _variables(root):
        real = v.find("Real")
        if real is None:
            continue
        unit = real.get("unit")
        assert unit, "%s.%s has no unit" % (ident, v.get("name"))
        base = units[unit].find("BaseUnit")
        got = {k: int(x) for k, x in base.attrib.items() if k not in ("factor", "offset")}
        assert got == SI[unit], unit


@pytest.mark.parametrize("ident", ALL)
def test_descriptions_variabilities_and_physical_minimum(fmu_dir, ident):
    for v in _variables(_root(fmu_dir, ident)):
        name = v.get("name")
        assert v.get("description") and len(v.get("description")) > 5, name
        if v.get("causality") == "parameter":
            assert v.get("variability") in ("fixed", "tunable"), name
        typed = v[0]
        if name in POSITIVE.get(ident, ()):
            assert typed.get("min") == "0.0", name  # inclusive; validate refuses exactly 0
            assert float(typed.get("start")) > 0.0
        if typed.get("min") is not None:
            assert float(typed.get("start")) >= float(typed.get("min"))


@pytest.mark.parametrize("ident", ALL)
def test_model_structure_is_consistent(fmu_dir, ident):
    root = _root(fmu_dir, ident)
    variables = _variables(root)
    outputs = [i for i, v in enumerate(variables, 1) if v.get("causality") == "output"]
    knowns = {i for i, v in enumerate(variables, 1) if v.get("causality") in ("input", "parameter")}
    structure = root.find("ModelStructure")
    listed = structure.find("Outputs").findall("Unknown")
    assert [int(u.get("index")) for u in listed] == outputs
    assert all(u.get("dependencies") == "" for u in listed)  # no direct feedthrough in doStep
    initial = structure.find("InitialUnknowns").findall("Unknown")
    assert [int(u.get("index")) for u in initial] == outputs
    for u in initial:
        deps = [int(i) for i in u.get("dependencies").split()]
        assert deps == sorted(set(deps)) and set(deps) <= knowns
    if ident == "Manipulator":
        names = {i: v.get("name") for i, v in enumerate(variables, 1)}
        by_output = {names[int(u.get("index"))]: {names[int(i)] for i in u.get("dependencies").split()}
                     for u in initial}
        assert by_output["x"] == by_output["y"] == {"l1", "l2", "theta1_0", "theta2_0"}
        assert by_output["omega2"] == {"omega2_0"}


# --- outputs during initialization --------------------------------------------------------

def test_plant_outputs_follow_parameters_in_initialization(fmu_dir):
    s = Slave(fmu_dir, "Manipulator", initialize=False)
    try:
        s.set(l1=0.3, l2=0.25, theta1_0=0.7, theta2_0=-0.4, omega1_0=1.5)
        arm = physics.ArmParams(l1=0.3, l2=0.25)
        expected = physics.tcp_xy(arm, 0.7, -0.4)
        assert s.get("x", "y") == pytest.approx(expected, abs=1e-15)   # during initialization
        assert s.get("theta1", "theta2", "omega1", "omega2") == [0.7, -0.4, 1.5, 0.0]
        s.fmu.exitInitializationMode()
        assert s.get("x", "y") == pytest.approx(expected, abs=1e-15)   # right after
    finally:
        s.close()


@pytest.mark.parametrize("ident", CONTROLLERS)
def test_controller_outputs_are_the_law_of_the_initial_inputs(fmu_dir, ident):
    inputs = dict(theta1=0.4, theta2=1.1, omega1=0.3, omega2=-0.2, x_ref=0.12, y_ref=0.15,
                  vx_ref=0.05, vy_ref=-0.02, ax_ref=0.1, ay_ref=0.0)
    s = Slave(fmu_dir, ident, initialize=False)
    try:
        s.set(m1=1.8, l2=0.22)
        s.set(**inputs)
        during = s.get("tau1", "tau2")
        s.fmu.exitInitializationMode()
        after = s.get("tau1", "tau2")
        s.step(0.0)              # doStep(0, h) publishes the law of the inputs at t = 0
        first = s.get("tau1", "tau2")
    finally:
        s.close()
    assert during == after == first
    assert all(math.isfinite(v) and v != 0.0 for v in first)


# --- FMU state -------------------------------------------------------------------------

@pytest.mark.parametrize("controller", CONTROLLERS)
def test_state_saved_at_half_time_replays_identically(fmu_dir, controller):
    loop = Loop(Slave, fmu_dir, controller)
    try:
        loop.run(0, 500)
        saved = [s.fmu.getFMUstate() for s in loop.all]
        serialized = [s.fmu.serializeFMUstate(state) for s, state in zip(loop.all, saved)]
        first = loop.run(500, 1000)
        for s, state in zip(loop.all, saved):
            s.fmu.setFMUstate(state)
        again = loop.run(500, 1000)
        for s, blob in zip(loop.all, serialized):  # the serialized state restores the same
            s.fmu.setFMUstate(s.fmu.deSerializeFMUstate(blob))
        third = loop.run(500, 1000)
        for s, state in zip(loop.all, saved):
            s.fmu.freeFMUstate(state)
    finally:
        loop.close()
    assert again == first and third == first
    assert first[0] != first[-1]  # the loop moved; integral and noise states took part


def test_noise_state_restores_the_generator(fmu_dir):
    s = Slave(fmu_dir, "SensorNoise", params=dict(std_theta1=1.0))
    try:
        for k in range(3):
            s.step(k * H, H)
        state = s.fmu.getFMUstate()
        draws = []
        for k in range(3, 6):
            s.step(k * H, H)
            draws.append(s.get("theta1_meas")[0])
        s.fmu.setFMUstate(state)
        replay = []
        for k in range(3, 6):
            s.step(k * H, H)
            replay.append(s.get("theta1_meas")[0])
    finally:
        s.close()
    assert replay == draws and len(set(draws)) == 3


def test_integer_and_string_values_are_checked(fmu_dir):
    s = Slave(fmu_dir, "SensorNoise", initialize=False)
    try:
        s.fmu.setInteger([s.vr["seed"]], [12345])
        assert s.fmu.getInteger([s.vr["seed"]]) == [12345]
        s.fmu.setInteger([s.vr["std_theta1"]], [1])           # a Real, by Integer
        s.fmu.exitInitializationMode()
        s.fmu.setInteger([s.vr["seed"]], [7])                 # fixed: refused once stepping
        assert s.fmu.getInteger([s.vr["seed"]]) == [12345]
    finally:
        s.close()
    errors = s.errors()
    assert any("value reference %d is not an Integer variable" % s.vr["std_theta1"] in m for m in errors)
    assert any("seed is a fixed parameter" in m for m in errors)
    t = Slave(fmu_dir, "Trajectory", initialize=False)
    try:
        t.fmu.setString([t.vr["shape"]], ["spiral"])
    finally:
        t.close()
    assert any("shape = 'spiral' is not one of 'point', 'thesis_tracking', 'circle', 'table'" in m
               for m in t.errors())
