"""The FMI 3.0 FMUs (fmus/fmi3/, pythonfmu3; issue 14): the same model classes as the FMI 2.0 FMUs.

Through FMPy's FMI 3 API (fmpy.fmi3.FMU3Slave, read_model_description, simulate_fmu),
on every FMU: FMPy's validation; the model description says what the FMI 2.0 one says
(variables, types, descriptions, starts, units with their SI base units, min, tool
annotations, ModelStructure, model-level attributes), in FMI 3.0's elements; the
outputs right after initialization equal the FMI 2.0 FMU's; closed loops of plant and
controller stepped by hand give the FMI 2.0 loop's outputs bit for bit (both versions
in one process); FMU state get/set and serialize/deserialize replay bit-identically;
a bad value is a logged error naming it, then fmi3Discard from doStep
(terminateSimulation set, lastSuccessfulTime the step's start), never a crash.
"""

import math
import tomllib
import xml.etree.ElementTree as ET
import zipfile

import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from support.fmu3_slave import DISCARD, ERROR, FATAL, OK, Slave3
from support.fmu_loop import H, REF, Loop
from support.fmu_slave import Slave
from harness.core import build

ALL = [s.identifier for s in build.SPECS]
CONTROLLERS = ("CvSmc", "RvSmc", "Sfc", "Pid")
TYPE3 = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String"}


def _root(directory, ident):
    with zipfile.ZipFile(directory / (ident + ".fmu")) as z:
        return ET.fromstring(z.read("modelDescription.xml"))


def _vars2(root):
    return {v.get("name"): v for v in root.find("ModelVariables").findall("ScalarVariable")}


def _vars3(root):
    return {v.get("name"): v for v in root.find("ModelVariables")}


def _md(directory, ident):
    return read_model_description(str(directory / (ident + ".fmu")))


# --- the model description ------------------------------------------------------------

@pytest.mark.parametrize("ident", ALL)
def test_fmpy_validation_finds_no_problem(fmu3_dir, ident):
    assert validate_fmu(str(fmu3_dir / (ident + ".fmu"))) == []


@pytest.mark.parametrize("ident", ALL)
def test_model_level_attributes_are_the_fmi2_fmus(fmu_dir, fmu3_dir, ident):
    r2, r3 = _root(fmu_dir, ident), _root(fmu3_dir, ident)
    assert r2.get("fmiVersion") == "2.0" and r3.get("fmiVersion") == "3.0"
    assert r3.get("generationTool").startswith("PythonFMU3 ")
    assert r3.get("instantiationToken")
    with open(build.ROOT / "pyproject.toml", "rb") as f:
        assert r3.get("version") == tomllib.load(f)["project"]["version"]
    for key in ("description", "author", "version", "license", "copyright", "modelName"):
        assert r3.get(key) and r3.get(key) == r2.get(key), key
    assert r3.find("DefaultExperiment").attrib == r2.find("DefaultExperiment").attrib
    cs = r3.find("CoSimulation")
    assert cs.get("modelIdentifier") == ident
    for key in ("canGetAndSetFMUState", "canSerializeFMUState", "canHandleVariableCommunicationStepSize",
                "needsExecutionTool"):
        assert cs.get(key) == "true", key
    assert cs.get("canGetAndSetFMUstate") is None   # FMI 2.0's spelling


@pytest.mark.parametrize("ident", ALL)
def test_variables_are_the_fmi2_fmus_variables(fmu_dir, fmu3_dir, ident):
    v2, v3 = _vars2(_root(fmu_dir, ident)), _vars3(_root(fmu3_dir, ident))
    assert list(v3) == ["time"] + list(v2)     # the independent variable first, then the same order
    for name, sv in v2.items():
        typed, node = sv[0], v3[name]
        assert node.tag == TYPE3[typed.tag], name
        for key in ("causality", "variability", "initial", "description"):
            assert node.get(key) == sv.get(key), (name, key)
        # value references: those of FMI 2.0 plus one (time is 0)
        assert int(node.get("valueReference")) == int(sv.get("valueReference")) + 1, name
        if typed.tag == "String":
            starts = node.findall("Start")
            assert [s.get("value") for s in starts] == ([typed.get("start")] if typed.get("start") is not None else [])
        else:
            assert node.get("start") == typed.get("start"), name
        for key in ("unit", "min"):
            assert node.get(key) == typed.get(key), (name, key)


@pytest.mark.parametrize("ident", ALL)
def test_time_is_the_one_independent_variable(fmu3_dir, ident):
    md = _md(fmu3_dir, ident)
    independent = [v for v in md.modelVariables if v.causality == "independent"]
    assert len(independent) == 1
    (t,) = independent
    assert (t.name, t.valueReference, t.type, t.variability, t.unit, t.start) == (
        "time", 0, "Float64", "continuous", "s", None)


@pytest.mark.parametrize("ident", ALL)
def test_units_on_every_float64_as_in_fmi2_with_si_base_units(fmu_dir, fmu3_dir, ident):
    md2, md3 = _md(fmu_dir, ident), _md(fmu3_dir, ident)
    units2 = {v.name: v.unit for v in md2.modelVariables if v.type == "Real"}
    floats = [v for v in md3.modelVariables if v.type == "Float64" and v.causality != "independent"]
    assert {v.name for v in floats} == set(units2)
    for v in floats:
        assert v.causality in ("input", "output", "parameter")
        assert v.unit and v.unit == units2[v.name], v.name        # every Real has one in 2.0

    def base(md):
        out = {}
        for u in md.unitDefinitions:
            b = u.baseUnit
            out[u.name] = {k: getattr(b, k) for k in ("kg", "m", "s", "A", "K", "mol", "cd", "rad",
                                                     "factor", "offset")}
        return out

    b2, b3 = base(md2), base(md3)
    assert {u: b3[u] for u in b2} == b2
    assert set(b3) - set(b2) <= {"s"}                       # time's, if no other variable has it
    assert set(b3) == {v.unit for v in floats} | {"s"}


@pytest.mark.parametrize("ident", ALL)
def test_descriptions_and_min_as_in_fmi2(fmu_dir, fmu3_dir, ident):
    md2 = {v.name: v for v in _md(fmu_dir, ident).modelVariables}
    for v in _md(fmu3_dir, ident).modelVariables:
        assert v.description and len(v.description) > 5, v.name
        if v.name != "time":
            assert v.description == md2[v.name].description
            assert v.min == md2[v.name].min, v.name
            if v.min is not None:
                assert float(v.start) >= float(v.min)


def _annotation(node, tag, key):
    """The content of this project's tool annotation of a variable, or None."""
    annotations = node.find("Annotations")
    if annotations is None:
        return None
    (tool,) = [a for a in annotations if a.tag == tag and a.get(key) == "arm-cosim"]
    return [(c.tag, dict(c.attrib), [(g.tag, dict(g.attrib)) for g in c]) for c in tool]


@pytest.mark.parametrize("ident", ALL)
def test_tool_annotations_as_in_fmi2_in_fmi3s_place(fmu_dir, fmu3_dir, ident):
    v2, v3 = _vars2(_root(fmu_dir, ident)), _vars3(_root(fmu3_dir, ident))
    seen = 0
    for name, sv in v2.items():
        expected = _annotation(sv, "Tool", "name")
        got = _annotation(v3[name], "Annotation", "type")
        assert got == expected, name
        if got is not None:
            seen += 1
            assert v3[name][0].tag == "Annotations"   # fmi3AbstractVariable: the first child
    if ident in CONTROLLERS + ("CvSmc3", "RvSmc3", "Trajectory"):
        assert seen  # gains' TimeScaling, String Choices


@pytest.mark.parametrize("ident", ALL)
def test_model_structure_as_in_fmi2(fmu_dir, fmu3_dir, ident):
    root = _root(fmu3_dir, ident)
    structure = root.find("ModelStructure")
    vr = {v.get("name"): v.get("valueReference") for v in root.find("ModelVariables")}
    outputs = [n for n, v in _vars3(root).items() if v.get("causality") == "output"]
    assert [u.tag for u in structure] == ["Output"] * len(outputs) + ["InitialUnknown"] * len(outputs)
    assert [u.get("valueReference") for u in structure.findall("Output")] == [vr[n] for n in outputs]
    assert all(u.get("dependencies") == "" for u in structure.findall("Output"))   # no direct feedthrough
    initial = structure.findall("InitialUnknown")
    assert [u.get("valueReference") for u in initial] == [vr[n] for n in outputs]
    for u in initial:
        deps = [int(i) for i in u.get("dependencies").split()]
        assert deps == sorted(set(deps))

    def by_name(md):
        return {u.variable.name: sorted(d.name for d in u.dependencies) for u in md.initialUnknowns}

    md2, md3 = _md(fmu_dir, ident), _md(fmu3_dir, ident)
    assert [u.variable.name for u in md3.outputs] == [u.variable.name for u in md2.outputs] == outputs
    assert by_name(md3) == by_name(md2)
    if ident == "Manipulator":
        assert by_name(md3)["x"] == ["l1", "l2", "theta1_0", "theta2_0"]


# --- outputs after initialization -----------------------------------------------------------

INPUTS2 = dict(theta1=0.4, theta2=1.1, omega1=0.3, omega2=-0.2, x_ref=0.12, y_ref=0.15,
               vx_ref=0.05, vy_ref=-0.02, ax_ref=0.1, ay_ref=0.0)
INPUTS3 = dict(theta1=0.4, theta2=1.1, theta3=-0.7, omega1=0.3, omega2=-0.2, omega3=0.5,
               x_ref=0.12, y_ref=0.15, vx_ref=0.05, vy_ref=-0.02, ax_ref=0.1, ay_ref=0.0)
# strings, Float64 parameters and inputs, Int32 parameters
INITIAL = {
    "Manipulator": ({}, dict(l1=0.3, l2=0.25, theta1_0=0.7, theta2_0=-0.4, omega1_0=1.5, omega2_0=-0.3), {}),
    "Manipulator3": ({}, dict(l3=0.15, theta1_0=0.7, theta2_0=-0.4, theta3_0=0.9, omega3_0=0.2), {}),
    "CvSmc": ({"law": "equivalent"}, dict(m1=1.8, l2=0.22, **INPUTS2), {}),
    "RvSmc": ({"space": "joint"}, dict(m2=2.2, **INPUTS2), {}),
    "Sfc": ({}, dict(m1=1.8, **INPUTS2), {}),
    "Pid": ({}, dict(l1=0.12, **INPUTS2), {}),
    "CvSmc3": ({}, dict(eps=0.01, d_null=0.5, **INPUTS3), {}),
    "RvSmc3": ({}, dict(eps=0.01, d_null=10.0, **INPUTS3), {}),
    "Trajectory": ({"shape": "circle"}, dict(center_x=0.12, radius=0.04, period=1.5, phase=0.3), {}),
    "SensorNoise": ({}, dict(std_theta1=0.1, std_omega2=0.2, theta1=0.3, theta2=-0.2, omega1=1.0, omega2=0.5),
                    {"seed": 7}),
}


def _outputs(s):
    """Every output of an instance: Float64/Real by name, then the Booleans."""
    reals = [v.name for v in s.md.modelVariables if v.causality == "output" and v.type in ("Real", "Float64")]
    bools = [v.name for v in s.md.modelVariables if v.causality == "output" and v.type == "Boolean"]
    values = dict(zip(reals, s.get(*reals)))
    if bools:
        get = s.fmu.getBoolean
        values.update(zip(bools, map(bool, get([s.vr[b] for b in bools]))))
    return values


def _initialized(make, directory, ident):
    strings, params, ints = INITIAL[ident]
    s = make(directory, ident, strings, params, initialize=False)
    for name, value in ints.items():
        (s.fmu.setInt32 if isinstance(s, Slave3) else s.fmu.setInteger)([s.vr[name]], [value])
    s.fmu.exitInitializationMode()
    return s


def test_every_fmu_has_an_initial_case():
    assert set(INITIAL) == set(ALL)


@pytest.mark.parametrize("ident", ALL)
def test_outputs_after_initialization_equal_the_fmi2_fmus(fmu_dir, fmu3_dir, ident):
    s2 = _initialized(Slave, fmu_dir, ident)
    s3 = _initialized(Slave3, fmu3_dir, ident)
    try:
        out2, out3 = _outputs(s2), _outputs(s3)
        h = 1e-3
        s2.step(0.0, h)
        s3.step(0.0, h)
        after2, after3 = _outputs(s2), _outputs(s3)
    finally:
        s2.close()
        s3.close()
    assert out3 == out2
    assert after3 == after2
    assert any(v != 0.0 for v in out3.values() if not isinstance(v, bool))   # the case is not trivial
    assert s2.errors() == [] and s3.errors() == []


# --- closed loops: FMI 3.0 equals FMI 2.0 bit for bit -------------------------------------------

H3 = 1e-4
MEASURED3 = ("theta1", "theta2", "theta3", "omega1", "omega2", "omega3")
GAINS3 = {"CvSmc3": dict(eps=0.01, d_null=0.5), "RvSmc3": dict(eps=0.01, d_null=10.0)}
DIAGNOSTICS3 = {"CvSmc3": ("sigma_re", "sigma_im", "null_speed"), "RvSmc3": ("sigma1", "sigma2", "null_speed")}


class Loop3:
    """Manipulator3 + a 3-joint controller, Gauss-Seidel (tests/controllers/test_smc3_fmus.py's Loop)."""

    def __init__(self, make, directory, controller):
        q0 = dict(theta1_0=8 * math.pi / 9, theta2_0=math.pi / 12, theta3_0=0.0)
        self.plant = make(directory, "Manipulator3", params=q0)
        self.ref = dict(x_ref=0.1 * math.cos(math.pi / 6), y_ref=0.25, vx_ref=0.0, vy_ref=0.0, ax_ref=0.0, ay_ref=0.0)
        self.ctrl = make(directory, controller, params=GAINS3[controller],
                         inputs=dict(zip(MEASURED3, self.plant.get(*MEASURED3)), **self.ref))
        self.diag = DIAGNOSTICS3[controller]
        self.all = (self.plant, self.ctrl)

    def step(self, t):
        self.ctrl.set(**dict(zip(MEASURED3, self.plant.get(*MEASURED3))), **self.ref)
        self.ctrl.step(t, H3)
        tau = self.ctrl.get("tau1", "tau2", "tau3")
        self.plant.set(**dict(zip(("tau1", "tau2", "tau3"), tau)))
        self.plant.step(t, H3)
        return self.plant.get("x", "y", *MEASURED3) + tau + self.ctrl.get(*self.diag) + [self.ctrl.singular()]

    def run(self, k0, k1):
        return [self.step(k * H3) for k in range(k0, k1)]

    def close(self):
        for s in self.all:
            assert s.errors() == []
            s.close()


LOOPS = [(Loop, c) for c in CONTROLLERS] + [(Loop3, c) for c in ("CvSmc3", "RvSmc3")]


@pytest.mark.parametrize("loop_class, controller", LOOPS, ids=[c for _, c in LOOPS])
def test_closed_loop_equals_the_fmi2_loop_bit_for_bit(fmu_dir, fmu3_dir, loop_class, controller):
    loop2 = loop_class(Slave, fmu_dir, controller)      # both versions in one process
    loop3 = loop_class(Slave3, fmu3_dir, controller)
    try:
        rows2 = loop2.run(0, 1000)
        rows3 = loop3.run(0, 1000)
    finally:
        loop2.close()
        loop3.close()
    worst = max(abs(a - b) for r2, r3 in zip(rows2, rows3) for a, b in zip(r2, r3))
    print("%s: max |FMI 3.0 - FMI 2.0| over 1000 steps = %.3g" % (controller, worst))
    assert worst <= 1e-12
    assert rows3 == rows2                  # the same Python arithmetic: bit-identical
    assert rows3[0] != rows3[-1]           # the loop moved


@pytest.mark.parametrize("loop_class, controller", LOOPS, ids=[c for _, c in LOOPS])
def test_state_saved_at_half_time_replays_identically(fmu3_dir, loop_class, controller):
    loop = loop_class(Slave3, fmu3_dir, controller)
    try:
        loop.run(0, 500)
        saved = [s.fmu.getFMUState() for s in loop.all]
        serialized = [s.fmu.serializeFMUState(state) for s, state in zip(loop.all, saved)]
        first = loop.run(500, 1000)
        for s, state in zip(loop.all, saved):
            s.fmu.setFMUState(state)
        again = loop.run(500, 1000)
        for s, blob in zip(loop.all, serialized):   # the serialized state restores the same
            s.fmu.setFMUState(s.fmu.deserializeFMUState(blob))
        third = loop.run(500, 1000)
        times = [s.get("time")[0] for s in loop.all]
        for s, state in zip(loop.all, saved):
            s.fmu.freeFMUState(state)
    finally:
        loop.close()
    assert again == first and third == first
    assert first[0] != first[-1]  # the loop moved; integral and noise states took part
    h = H if loop_class is Loop else H3
    assert times == pytest.approx([1000 * h] * len(times), rel=1e-12)   # the independent variable too


def test_noise_state_restores_the_generator(fmu3_dir):
    s = Slave3(fmu3_dir, "SensorNoise", params=dict(std_theta1=1.0))
    try:
        for k in range(3):
            s.step(k * H, H)
        state = s.fmu.getFMUState()
        draws = []
        for k in range(3, 6):
            s.step(k * H, H)
            draws.append(s.get("theta1_meas")[0])
        s.fmu.setFMUState(s.fmu.deserializeFMUState(s.fmu.serializeFMUState(state)))
        replay = []
        for k in range(3, 6):
            s.step(k * H, H)
            replay.append(s.get("theta1_meas")[0])
    finally:
        s.close()
    assert replay == draws and len(set(draws)) == 3


def test_simulate_fmu_equals_the_fmi2_fmu(fmu_dir, fmu3_dir):
    from fmpy import simulate_fmu

    outputs = ["theta1", "theta2", "omega1", "omega2", "x", "y"]
    kwargs = dict(start_values=dict(theta1_0=0.3, theta2_0=0.5, m2=1.0, tau1=0.2), stop_time=0.5,
                  step_size=1e-2, output_interval=1e-2, output=outputs)
    r2 = simulate_fmu(str(fmu_dir / "Manipulator.fmu"), **kwargs)
    r3 = simulate_fmu(str(fmu3_dir / "Manipulator.fmu"), **kwargs)
    assert len(r3) == len(r2) == 51
    for name in ["time"] + outputs:
        assert list(r3[name]) == list(r2[name]), name
    assert r3["theta1"][-1] != r3["theta1"][0]


def test_trajectory_table_and_time_follow_the_steps(fmu_dir, fmu3_dir):
    s2 = Slave(fmu_dir, "Trajectory", {"shape": "table"})
    s3 = Slave3(fmu3_dir, "Trajectory", {"shape": "table"})   # the table shipped in the FMU
    try:
        assert s3.get("time") == [0.0]
        rows2, rows3 = [s2.get(*REF)], [s3.get(*REF)]
        for k in range(100):
            s2.step(k * 0.01, 0.01)
            s3.step(k * 0.01, 0.01)
            rows2.append(s2.get(*REF))
            rows3.append(s3.get(*REF))
            assert s3.get("time") == [k * 0.01 + 0.01]
    finally:
        s2.close()
        s3.close()
    assert rows3 == rows2 and rows3[0] != rows3[-1]


def test_trajectory_start_time_is_not_passed_by_pythonfmu3(fmu_dir, fmu3_dir):
    """A limit of pythonfmu3 0.3.4, pinned: its fmi3EnterInitializationMode drops startTime (the
    Python side has no setup_experiment call), so the FMI 3.0 Trajectory's outputs after
    initialization are p_d(0) whatever the start time; from the first doStep(t0, h) on, p_d(t + h)
    as in FMI 2.0. (Every other FMU's outputs do not depend on time.)"""
    s2 = Slave(fmu_dir, "Trajectory", start_time=0.5)
    s3 = Slave3(fmu3_dir, "Trajectory", start_time=0.5)
    at0 = Slave(fmu_dir, "Trajectory")
    try:
        initial2, initial3, zero = s2.get(*REF), s3.get(*REF), at0.get(*REF)
        s2.step(0.5, 0.01)
        s3.step(0.5, 0.01)
        stepped2, stepped3 = s2.get(*REF), s3.get(*REF)
        time3 = s3.get("time")
    finally:
        for s in (s2, s3, at0):
            s.close()
    assert initial3 == zero != initial2
    assert stepped3 == stepped2 and time3 == [0.51]


# --- bad values: a logged error naming the variable, then fmi3Discard, never a crash -------------

START = dict(theta1_0=0.3, theta2_0=0.5)
OUTPUTS = ("theta1", "theta2", "omega1", "omega2", "x", "y")


@pytest.mark.parametrize("when, name, value, text", [
    ("after", "tau1", math.nan, "nan"),
    ("after", "tau2", math.inf, "inf"),
    ("after", "tau_d1", -math.inf, "-inf"),
    ("before", "m1", -1.0, "-1.0"),
    ("before", "m1", 0.0, "0.0"),
    ("before", "l2", -0.1, "-0.1"),
    ("before", "m2", math.nan, "nan"),
    ("before", "b1", -1.0, "-1.0"),
    ("before", "max_step", 0.0, "0.0"),
    ("after", "m1", 3.0, "3.0"),            # a fixed parameter, after initialization
])
def test_bad_value_is_reported_by_name_then_the_step_is_discarded(fmu3_dir, when, name, value, text):
    bystander = Slave3(fmu3_dir, "Manipulator", params=START, instance_name="ok")   # a healthy instance
    if when == "before":
        plant = Slave3(fmu3_dir, "Manipulator", params=dict(START, **{name: value}), instance_name="bad")
        t = 0.0
    else:
        plant = Slave3(fmu3_dir, "Manipulator", params=START, instance_name="bad")
        assert plant.do_step(0.0, 1e-3) == (OK, False, 1e-3)
        t = 1e-3
    before = plant.get(*OUTPUTS)
    if when == "after":
        plant.set(**{name: value})          # fmi3SetFloat64 itself returns fmi3OK (pythonfmu3 cannot refuse)
    # the message comes at once (fmi3Error), names the variable and its value
    errors = plant.errors()
    assert len(errors) == 1, plant.messages
    assert name in errors[0] and text in errors[0], errors[0]
    assert [s for s, _ in plant.messages] == [ERROR]
    # the bad value was not used: doStep returns fmi3Discard, asks to terminate, and reports
    # the step's start as the last successful time; the outputs stay finite, unchanged
    assert plant.do_step(t, 1e-3) == (DISCARD, True, t)
    after = plant.get(*OUTPUTS)
    assert all(math.isfinite(v) for v in after) and after == before
    assert plant.do_step(t, 1e-3) == (DISCARD, True, t)      # latched
    assert len(plant.errors()) == 3 and all(name in m for m in plant.errors())
    if name == "m1" and when == "after":
        assert plant.get("m1") == [1.5]     # refused: the fixed parameter kept its value
    with pytest.raises(FMICallException) as info:   # what fmpy's doStep makes of it
        plant.step(t, 1e-3)
    assert info.value.status == DISCARD
    # no crash: the failing instance terminates normally, the other one steps on
    plant.close()
    assert bystander.do_step(0.0, 1e-3) == (OK, False, 1e-3) and bystander.errors() == []
    bystander.close()
    assert FATAL not in [s for s, _ in plant.messages + bystander.messages]


def test_non_finite_state_is_reported_and_discarded(fmu3_dir):
    plant = Slave3(fmu3_dir, "Manipulator", params=dict(START, max_step=1.0))
    try:
        plant.set(tau1=1e300, tau2=-1e300)
        status, terminate, last = plant.do_step(0.0, 1.0)
        outputs = plant.get(*OUTPUTS)
    finally:
        plant.close()
    assert (status, terminate, last) == (DISCARD, True, 0.0)
    assert all(math.isfinite(v) for v in outputs)
    assert any("non-finite" in m for m in plant.errors()), plant.messages


@pytest.mark.parametrize("ident, strings, params, name", [
    ("CvSmc", {}, {"lam": -0.05}, "lam"),
    ("CvSmc", {"law": "exact"}, {}, "law"),
    ("RvSmc", {"space": "polar"}, {}, "space"),
    ("RvSmc", {}, {"k": -25.0}, "k"),
    ("Sfc", {}, {"m1": 0.0}, "m1"),
    ("Pid", {}, {"tau_max": -1.0}, "tau_max"),
    ("CvSmc3", {}, {"d_null": -1.0}, "d_null"),
    ("RvSmc3", {}, {"m3": -1.0}, "m3"),
    ("Trajectory", {"shape": "circle"}, {"period": 0.0}, "period"),
    ("SensorNoise", {}, {"std_omega1": -0.1}, "std_omega1"),
])
def test_invalid_parameters_are_an_error_naming_them(fmu3_dir, ident, strings, params, name):
    s = Slave3(fmu3_dir, ident, strings, params)
    try:
        assert s.do_step(0.0, H)[:2] == (DISCARD, True)
    finally:
        s.close()
    assert any(m.startswith(name + " = ") or (" %s = " % name) in m for m in s.errors()), s.errors()
    assert FATAL not in [st for st, _ in s.messages]


@pytest.mark.parametrize("ident", CONTROLLERS)
def test_non_finite_controller_input_is_an_error_naming_it(fmu3_dir, ident):
    s = Slave3(fmu3_dir, ident, inputs=INPUTS2)
    try:
        s.step(0.0, H)
        tau = s.get("tau1", "tau2")
        s.set(omega2=math.nan)
        assert s.do_step(H, H) == (DISCARD, True, H)
        held = s.get("tau1", "tau2")
    finally:
        s.close()
    assert any("omega2" in m for m in s.errors()), s.messages
    assert held == tau        # outputs hold their last finite values


def test_restoring_an_earlier_state_clears_the_error_latch(fmu3_dir):
    s = Slave3(fmu3_dir, "Manipulator", params=START)
    try:
        s.step(0.0, 1e-3)
        state = s.fmu.getFMUState()
        good = s.do_step(1e-3, 1e-3), s.get(*OUTPUTS)
        s.fmu.setFMUState(state)
        s.set(tau1=math.nan)
        assert s.do_step(1e-3, 1e-3)[0] == DISCARD
        s.fmu.setFMUState(state)          # back to before the error
        again = s.do_step(1e-3, 1e-3), s.get(*OUTPUTS)
        s.fmu.freeFMUState(state)
    finally:
        s.close()
    assert again == good and good[0] == (OK, False, 2e-3)


def test_wrong_calls_are_errors_not_fatal(fmu3_dir):
    s = Slave3(fmu3_dir, "SensorNoise", initialize=False)
    try:
        vr = s.vr
        s.fmu.setInt32([vr["seed"]], [12345])
        assert s.fmu.getInt32([vr["seed"]]) == [12345]
        s.fmu.setInt32([vr["std_theta1"]], [1])                # a Float64, by Int32
        assert s.fmu.getInt64([vr["seed"]]) == [0]             # no Int64 variable in this FMU
        s.fmu.setInt64([vr["seed"]], [1])
        s.fmu.getUInt64([vr["seed"]])
        assert s.fmu.getFloat64([vr["seed"]]) == [0.0]          # an Int32, by Float64
        s.fmu.setFloat64([vr["time"]], [5.0])                   # the independent variable
        s.fmu.exitInitializationMode()
        s.fmu.setInt32([vr["seed"]], [7])                       # fixed: refused once stepping
        assert s.fmu.getInt32([vr["seed"]]) == [12345]
        assert s.get("time") == [0.0]
        assert s.do_step(0.0, H)[0] == DISCARD
    finally:
        s.close()
    errors = s.errors()
    for expected in ("value reference %d is not an Int32 variable" % vr["std_theta1"],
                     "[%d] are not Int64 variables" % vr["seed"], "are not UInt64 variables",
                     "value reference(s) [%d] are not Float64 variables" % vr["seed"],
                     "time is the independent variable: an importer cannot set it (got 5.0)",
                     "seed is a fixed parameter"):
        assert any(expected in m for m in errors), (expected, errors)
    assert FATAL not in [st for st, _ in s.messages]
    t = Slave3(fmu3_dir, "Trajectory", initialize=False)
    try:
        t.fmu.setString([t.vr["shape"]], ["spiral"])
        assert t.fmu.getString([t.vr["shape"]]) == ["thesis_tracking"]
        t.fmu.getString([t.vr["x"]])                            # a Float64, by String
    finally:
        t.close()
    assert any("shape = 'spiral' is not one of 'point', 'thesis_tracking', 'circle', 'table'" in m
               for m in t.errors())
    assert any("are not String variables" in m for m in t.errors())
