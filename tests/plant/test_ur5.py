"""The built UR5 plant FMU (fmus/Ur5.fmu, fmus/fmi3/Ur5.fmu) driven through FMPy.

Its dynamics are plant_fmu.spatial.integrate's (tests/plant/test_spatial.py checks those
against Pinocchio); here the FMU, both FMI versions, is checked against that function
run in the test, and for what every plant FMU owes an importer: FMPy's validation, the
variables of the contract, error reporting by name in one message, the last finite state
held, and an FMU state that replays bit for bit.
"""

import contextlib
import math
import re

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from plant_fmu import spatial, ur5_model
from support.fmu3_slave import Slave3
from support.plant_slave import DISCARD, ERROR, OK, Plant

JOINTS = range(1, 7)
STATE = tuple("theta%d" % i for i in JOINTS) + tuple("omega%d" % i for i in JOINTS)
POSE = ("x", "y", "z", "qw", "qx", "qy", "qz")
DRAWING = tuple("joint%d_%s" % (i, c) for i in JOINTS for c in "xyz")
OUTPUTS = STATE + POSE + DRAWING
Q0 = (0.3, -1.2, 1.0, -0.6, 0.8, 0.2)
START = {"theta%d_0" % i: q for i, q in zip(JOINTS, Q0)}


@pytest.fixture(scope="module")
def unzipped(fmu_dir):
    path = fmu_dir / "Ur5.fmu"
    return read_model_description(str(path)), extract(str(path))


@pytest.fixture
def make_plant(unzipped):
    """Factory of FMI 2.0 Ur5 instances, each terminated and freed at teardown."""
    made = []

    def make(name="ur5"):
        p = Plant(*unzipped, "%s%d" % (name, len(made)), OUTPUTS)
        made.append(p)
        return p

    yield make
    for p in made:
        with contextlib.suppress(FMICallException):
            p.close()


def expected_outputs(chain, state):
    """The outputs of a state, from spatial's kinematics."""
    frames = spatial.frames(chain, state[:6])
    p, quat = frames[-1]
    return tuple(state) + tuple(p) + tuple(quat) + tuple(c for origin, _ in frames[:6] for c in origin)


def test_both_versions_validate_and_declare_the_contracts_variables(fmu_dir, fmu3_dir):
    for directory in (fmu_dir, fmu3_dir):
        path = str(directory / "Ur5.fmu")
        assert validate_fmu(path) == []
        md = read_model_description(path)
        by_name = {v.name: v for v in md.modelVariables}
        for name in OUTPUTS:
            assert by_name[name].causality == "output", name
        inputs = tuple("tau%d" % i for i in JOINTS) + tuple("tau_d%d" % i for i in JOINTS)
        assert {v.name for v in md.modelVariables if v.causality == "input"} == set(inputs)
        params = {v.name for v in md.modelVariables if v.causality == "parameter"}
        assert params == ({"theta%d_0" % i for i in JOINTS} | {"omega%d_0" % i for i in JOINTS}
                          | {"b%d" % i for i in JOINTS} | {"g", "payload", "max_step"})
        units = {v.name: v.unit for v in md.modelVariables}
        assert (units["theta1"], units["omega6"], units["tau4"], units["b2"], units["payload"], units["z"],
                units["qw"], units["joint3_y"], units["g"]) == (
            "rad", "rad/s", "N.m", "N.m.s/rad", "kg", "m", "1", "m", "m/s2")
        assert by_name["payload"].min == "0.0" and by_name["b6"].min == "0.0"


@pytest.mark.parametrize("params", [{}, dict(b1=0.3, b4=0.05, payload=1.5, g=9.5, omega2_0=0.4)])
def test_free_fall_equals_spatial_integrate_in_both_versions(make_plant, fmu3_dir, params):
    values = dict(START, **params)
    plant = make_plant()
    plant.init(**values)
    three = Slave3(fmu3_dir, "Ur5", params=values)
    chain = ur5_model.ur5(values.get("g", 9.81), [values.get("b%d" % i, 0.0) for i in JOINTS],
                          values.get("payload", 0.0))
    state = tuple(values.get("%s_0" % n, 0.0) for n in STATE)
    h = 1e-3
    assert tuple(plant.outputs()) == expected_outputs(chain, state)
    try:
        for k in range(40):
            state = spatial.integrate(chain, state, (0.0,) * 6, None, h, 1e-4)[0]
            assert plant.step(h) == OK
            plant.t = (k + 1) * h
            three.fmu.doStep(k * h, h)
            assert tuple(plant.outputs()) == expected_outputs(chain, state)
            assert tuple(three.get(*OUTPUTS)) == expected_outputs(chain, state)
        assert state[1] != Q0[1]        # it fell
        assert plant.errors() == [] and three.errors() == []
    finally:
        three.close()


def test_fmu_state_get_set_and_serialized_replays_bit_identically(make_plant):
    plant = make_plant()
    plant.init(**START, b2=0.1, payload=0.5)

    def drive(k0, k1, h=1e-3):
        out = []
        for k in range(k0, k1):
            assert plant.set(tau1=5.0 * math.sin(0.1 * k), tau_d3=0.5, tau5=-0.2) == OK
            plant.t = k * h
            out.append((plant.step(h), plant.get(*OUTPUTS)))
        return out

    drive(0, 5)
    saved = plant.fmu.getFMUstate()
    blob = plant.fmu.serializeFMUstate(saved)
    first = drive(5, 15)
    plant.fmu.setFMUstate(saved)
    assert drive(5, 15) == first
    plant.fmu.setFMUstate(plant.fmu.deSerializeFMUstate(blob))
    assert drive(5, 15) == first
    plant.fmu.freeFMUstate(saved)
    assert all(status == OK for status, _ in first) and first[0][1] != first[-1][1]


@pytest.mark.parametrize("when, name, value, text", [
    ("after", "tau1", math.nan, "nan"),
    ("after", "tau_d6", math.inf, "inf"),
    ("before", "b3", -1.0, "friction must not be negative"),
    ("before", "payload", -0.5, "a payload must not be negative"),
    ("before", "max_step", 0.0, "must be positive"),
    ("before", "theta2_0", math.inf, "inf"),
    ("after", "payload", 2.0, "2.0"),          # a fixed parameter, after initialization
])
def test_bad_value_is_refused_in_one_message_naming_it(make_plant, when, name, value, text):
    plant = make_plant()
    if when == "before":
        plant.init(**dict(START, **{name: value}))
    else:
        plant.init(**START)
        assert plant.step(1e-3) == OK
    before = plant.outputs()
    if when == "after":
        plant.set(**{name: value})
    errors = plant.errors()
    assert len(errors) == 1 and "\n" not in errors[0], plant.log
    assert re.search(r"\b%s\b" % name, errors[0]) and text in errors[0], errors[0]
    if name != "payload" or when == "before":
        assert plant.step(1e-3) == DISCARD   # latched: outputs held
        np.testing.assert_array_equal(plant.outputs(), before)
    assert np.all(np.isfinite(plant.outputs()))


def test_state_overflow_is_reported_and_the_last_finite_state_held(make_plant):
    plant = make_plant()
    plant.init(**START)
    assert plant.step(1e-4) == OK
    held = plant.outputs()
    assert plant.set(tau2=1e300) == OK
    assert plant.step(1e-2) == DISCARD
    (message,) = plant.errors()
    assert "non-finite" in message and "t = 0.0001" in message, message
    if "substep" in message:
        assert re.search(r"\b(theta|omega)[1-6] = (nan|inf|-inf)\b", message), message
    np.testing.assert_array_equal(plant.outputs(), held)
    assert plant.step(1e-2) == DISCARD and "not stepping" in plant.errors()[-1]
    assert [s for s, _, _ in plant.log].count(ERROR) == 2
