"""The built 3-link plant FMU (fmus/Manipulator3.fmu) driven through FMPy.

Its dynamics are plant_fmu.physics.chain_integrate's (tests/plant/test_chain.py checks
those against sympy's Euler-Lagrange equations); here the FMU is checked against that
function run in the test, against the 2-link plant FMU where the two arms coincide, and
for what every plant FMU owes an importer: units, descriptions, minima, dependencies,
error reporting by name, and an FMU state that replays bit for bit.
"""

import contextlib
import math
import re
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException

from plant_fmu import physics

from support.plant_slave import DISCARD, ERROR, OK, Plant

JOINTS = (1, 2, 3)
MASSES, LENGTHS = (1.5, 1.0, 1.0), (0.1, 0.1, 0.1)    # issue 12's defaults
STATE = ("theta1", "theta2", "theta3", "omega1", "omega2", "omega3")
OUTPUTS = STATE + ("x", "y")
START = dict(theta1_0=0.3, theta2_0=0.5, theta3_0=-0.4)
TAUS = ("tau1", "tau2", "tau3", "tau_d1", "tau_d2", "tau_d3")


# --- FMU driving --------------------------------------------------------------------

def _unzip(fmu_dir, ident):
    path = fmu_dir / (ident + ".fmu")
    return read_model_description(str(path)), extract(str(path))


@pytest.fixture(scope="module")
def fmus(fmu_dir):
    return {ident: _unzip(fmu_dir, ident) for ident in ("Manipulator3", "Manipulator")}


@pytest.fixture
def make_plant(fmus):
    """Factory of plant instances (3-link unless told), each terminated and freed at teardown."""
    made = []

    def make(name="plant3", ident="Manipulator3"):
        md, unzipdir = fmus[ident]
        p = Plant(md, unzipdir, "%s%d" % (name, len(made)), OUTPUTS)
        made.append(p)
        return p

    yield make
    for p in made:
        with contextlib.suppress(FMICallException):
            p.close()


def chain(**params):
    """physics.ChainParams of the FMU's parameter values `params` (defaults otherwise)."""
    get = lambda k, d: params.get(k, d)  # noqa: E731
    return physics.ChainParams([get("m%d" % i, MASSES[i - 1]) for i in JOINTS],
                               [get("l%d" % i, LENGTHS[i - 1]) for i in JOINTS],
                               get("g", 9.81), [get("b%d" % i, 0.0) for i in JOINTS])


def tcp(p, q):
    z = physics.chain_tcp(p, q)
    return z.real, z.imag


def inputs_at(k):
    """Torques and disturbances that change every step (the master's fast setReal path)."""
    return dict(tau1=0.8 + 0.2 * math.sin(0.01 * k), tau2=0.3 * math.cos(0.013 * k), tau3=-0.05 + 0.01 * k / 1000,
                tau_d1=0.2, tau_d2=-0.1 * math.sin(0.02 * k), tau_d3=0.03)


# --- trajectories ---------------------------------------------------------------------

@pytest.mark.parametrize("params, h", [
    (dict(b1=0.05, b2=0.02, b3=0.01, omega1_0=0.2, omega2_0=-0.1, omega3_0=0.3), 1e-4),
    (dict(m2=1.2, m3=0.7, l1=0.15, l3=0.12, g=3.7, b1=0.1, b2=0.03, b3=0.02, omega3_0=-1.0), 1e-3),
], ids=["thesis-step", "coarse-step-other-parameters"])
def test_outputs_equal_chain_integrate_over_1000_steps(make_plant, params, h):
    plant = make_plant()
    assert plant.init(**START, **params) == OK
    p = chain(**params)
    state = (START["theta1_0"], START["theta2_0"], START["theta3_0"],
             params.get("omega1_0", 0.0), params.get("omega2_0", 0.0), params.get("omega3_0", 0.0))
    worst = 0.0
    got = plant.outputs()
    worst = max(worst, np.abs(got - np.array(state + tcp(p, state[:3]))).max())
    for k in range(1000):
        u = inputs_at(k)
        assert plant.set(**u) == OK
        assert plant.step(h) == OK, plant.log
        plant.t = (k + 1) * h
        state, failure = physics.chain_integrate(p, state, [u["tau1"], u["tau2"], u["tau3"]],
                                                 [u["tau_d1"], u["tau_d2"], u["tau_d3"]], h, 1e-4)
        assert failure is None
        expected = np.array(state + tcp(p, state[:3]))
        got = plant.outputs()
        worst = max(worst, np.abs(got - expected).max())
    assert worst <= 1e-12, worst
    assert plant.errors() == []
    print("max |FMU - chain_integrate| over 1000 steps: %.3g" % worst)
    # it moved a long way: the comparison is not trivial
    assert np.abs(got[:3] - [0.3, 0.5, -0.4]).max() > 0.1


def test_tcp_equals_the_two_link_arm_at_the_initial_state(make_plant):
    """theta3_0 = 0, l = (0.1, 0.1, 0.1): links 2 and 3 are one bar of 0.2 m, the 2-link nominal."""
    for q1, q2 in [(0.0, 0.0), (0.3, 0.5), (8 * math.pi / 9, math.pi / 12), (-2.0, 2.7), (1.1, -0.6)]:
        three, two = make_plant(), make_plant("plant2", "Manipulator")
        for plant in (three, two):
            plant.enter()
            plant.set(theta1_0=q1, theta2_0=q2, omega1_0=0.4, omega2_0=-0.7)
        # during initialization, after it, and the same as the 2-link FMU
        during = three.get("x", "y")
        assert during == pytest.approx(two.get("x", "y"), abs=1e-15)
        for plant in (three, two):
            plant.fmu.exitInitializationMode()
        x3, y3 = three.get("x", "y")
        x2, y2 = two.get("x", "y")
        assert (x3, y3) == pytest.approx((x2, y2), abs=1e-15)
        assert (x3, y3) == tuple(during)
        assert (x3, y3) == pytest.approx((0.1 * math.cos(q1) + 0.2 * math.cos(q1 + q2),
                                          0.1 * math.sin(q1) + 0.2 * math.sin(q1 + q2)), abs=1e-15)
        assert three.get("theta1", "theta2", "theta3", "omega1", "omega2", "omega3") == [
            q1, q2, 0.0, 0.4, -0.7, 0.0]
        # only at the initial state: joint 3 is free, so the dynamics differ
        for _ in range(100):
            assert three.step(1e-3) == OK and two.step(1e-3) == OK
        assert abs(three.get("x")[0] - two.get("x")[0]) + abs(three.get("y")[0] - two.get("y")[0]) > 1e-4
        assert three.errors() == [] and two.errors() == []
        three.close()
        two.close()


def test_outputs_valid_in_initialization_and_follow_the_parameters(make_plant):
    default = make_plant()
    default.init()
    np.testing.assert_allclose(default.outputs(), [0, 0, 0, 0, 0, 0, 0.3, 0.0], atol=1e-15)
    plant = make_plant()
    plant.enter()
    start = dict(theta1_0=0.7, theta2_0=-1.1, theta3_0=0.9, omega1_0=0.4, omega2_0=-0.2, omega3_0=0.1)
    plant.set(l1=0.15, l2=0.25, l3=0.05, **start)
    expected = tcp(chain(l1=0.15, l2=0.25, l3=0.05), (0.7, -1.1, 0.9))
    assert plant.get("x", "y") == pytest.approx(expected, abs=1e-15)
    plant.fmu.exitInitializationMode()
    assert plant.get(*STATE) == [0.7, -1.1, 0.9, 0.4, -0.2, 0.1]
    assert plant.get("x", "y") == pytest.approx(expected, abs=1e-15)
    other = make_plant()
    other.init(theta3_0=-0.4)                   # theta3_0 alone moves the TCP
    assert other.get("theta3", "x", "y") == pytest.approx([-0.4, *tcp(chain(), (0.0, 0.0, -0.4))], abs=1e-15)
    for p in (default, plant, other):
        assert p.errors() == []


def test_max_step_sets_the_substeps_and_is_tunable(make_plant):
    coarse, fine = make_plant(), make_plant()
    coarse.init(max_step=1e-2, **START)
    fine.init(**START)
    for plant in (coarse, fine):
        assert plant.step(1e-2) == OK
    p = chain()
    state0 = (0.3, 0.5, -0.4, 0.0, 0.0, 0.0)
    one, _ = physics.chain_integrate(p, state0, (0.0,) * 3, None, 1e-2, 1e-2)
    hundred, _ = physics.chain_integrate(p, state0, (0.0,) * 3, None, 1e-2, 1e-4)
    assert coarse.get(*STATE) == list(one) and fine.get(*STATE) == list(hundred)
    assert one != hundred
    assert coarse.set(max_step=1e-4) == OK     # tunable: accepted while stepping, and used
    assert coarse.step(1e-2) == OK
    assert coarse.get(*STATE) == list(physics.chain_integrate(p, one, (0.0,) * 3, None, 1e-2, 1e-4)[0])
    assert coarse.errors() == [] and fine.errors() == []


# --- bad values -------------------------------------------------------------------------

def _names(message, name):
    return re.search(r"(?<![\w.])%s(?![\w])" % re.escape(name), message) is not None


@pytest.mark.parametrize("when, name, value, text", [
    ("after", "tau1", math.nan, "nan"),
    ("after", "tau3", math.inf, "inf"),
    ("after", "tau_d3", -math.inf, "-inf"),
    ("before", "m3", 0.0, "0.0"),
    ("before", "m1", -1.0, "-1.0"),
    ("before", "l3", -0.1, "-0.1"),
    ("before", "l2", 0.0, "0.0"),
    ("before", "m2", math.nan, "nan"),
    ("before", "theta3_0", math.inf, "inf"),
    ("before", "b3", -1.0, "-1.0"),
    ("before", "max_step", 0.0, "0.0"),
    ("after", "m3", 3.0, "3.0"),            # a fixed parameter, after initialization
    ("after", "l3", 0.2, "0.2"),
])
def test_bad_value_is_reported_by_name_and_the_run_stops_cleanly(make_plant, when, name, value, text):
    bystander = make_plant("ok")            # a healthy instance in the same process
    bystander.init(**START)
    plant = make_plant("bad")
    if when == "before":
        plant.init(**dict(START, **{name: value}))
    else:
        plant.init(**START)
        assert plant.step(1e-3) == OK
    before = plant.outputs()
    if when == "after":
        plant.set(**{name: value})
    # the message comes at once (fmi2Error), names the variable and its value
    errors = plant.errors()
    assert len(errors) == 1, plant.log
    assert _names(errors[0], name) and text in errors[0], errors[0]
    assert [s for s, _, _ in plant.log] == [ERROR]
    # the bad value was not used: the next doStep is refused (fmi2Discard), outputs stay finite
    assert plant.step(1e-3) == DISCARD
    after = plant.outputs()
    assert np.all(np.isfinite(after))
    np.testing.assert_array_equal(after, before)
    assert plant.step(1e-3) == DISCARD      # latched
    assert len(plant.errors()) == 3 and all(name in m for m in plant.errors())
    if when == "after" and name in ("m3", "l3"):
        assert plant.get(name) == [{"m3": 1.0, "l3": 0.1}[name]]   # refused: the fixed parameter kept its value
    # the outputs held are a consistent state: the TCP is the chain's FK of the joint outputs
    assert tuple(after[6:]) == pytest.approx(tcp(chain(), after[:3]), abs=1e-15)
    # no crash: the failing instance terminates normally, the other one steps on
    plant.close()
    assert bystander.step(1e-3) == OK and bystander.errors() == []


def test_bad_communication_step_is_reported(make_plant):
    plant = make_plant()
    plant.init(**START)
    assert plant.step(0.0) == DISCARD
    assert any("step" in m and "0.0" in m for m in plant.errors()), plant.log
    assert np.all(np.isfinite(plant.outputs()))


@pytest.mark.parametrize("torque", [1e300, 1e305])
def test_state_overflow_is_reported_and_outputs_hold_the_last_finite_state(make_plant, torque):
    plant = make_plant()
    plant.init(**START)
    assert plant.step(1e-4) == OK
    held = plant.outputs()
    assert plant.set(tau3=torque) == OK     # finite, so accepted
    assert plant.errors() == []
    assert plant.step(1e-2) == DISCARD
    errors = plant.errors()
    assert len(errors) == 1, plant.log
    message = errors[0]
    assert "non-finite" in message and "t = 0.0001" in message, message
    out = plant.outputs()
    assert np.all(np.isfinite(out)), out
    if "substep" in message:
        # names the state variable(s) that went non-finite, with the value
        assert re.search(r"\b(theta|omega)[123] = (nan|inf|-inf)\b", message), message
        assert "substep 1 of" in message and np.array_equal(out, held)   # the first substep blew up
    else:
        np.testing.assert_array_equal(out, held)   # raised inside the step: its start is held
    assert tuple(out[6:]) == pytest.approx(tcp(chain(), out[:3]), abs=1e-15)
    assert plant.step(1e-2) == DISCARD
    assert np.array_equal(plant.outputs(), out)
    assert "not stepping" in plant.errors()[-1]


def test_two_instances_run_independently(make_plant):
    a, b = make_plant("a"), make_plant("b")
    a.init(**START)
    b.init(theta1_0=-1.0, theta2_0=1.2, theta3_0=0.3, m3=0.5)
    pa, pb = chain(), chain(m3=0.5)
    sa, sb = (0.3, 0.5, -0.4, 0.0, 0.0, 0.0), (-1.0, 1.2, 0.3, 0.0, 0.0, 0.0)
    for k in range(100):                    # interleaved stepping
        assert a.step(1e-3) == OK and b.step(1e-3) == OK
        a.t = b.t = (k + 1) * 1e-3
        sa = physics.chain_integrate(pa, sa, (0.0,) * 3, None, 1e-3, 1e-4)[0]
        sb = physics.chain_integrate(pb, sb, (0.0,) * 3, None, 1e-3, 1e-4)[0]
        assert a.get(*STATE) == list(sa) and b.get(*STATE) == list(sb)


# --- model description --------------------------------------------------------------------

def _variables(fmu_dir, ident):
    with zipfile.ZipFile(fmu_dir / (ident + ".fmu")) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    return root, root.find("ModelVariables").findall("ScalarVariable")


def test_model_description_lists_the_variables_with_units_descriptions_and_minima(fmu_dir):
    root, variables = _variables(fmu_dir, "Manipulator3")
    by_name = {v.get("name"): v for v in variables}
    params = (["m%d" % i for i in JOINTS] + ["l%d" % i for i in JOINTS] + ["g"] + ["b%d" % i for i in JOINTS]
              + ["theta%d_0" % i for i in JOINTS] + ["omega%d_0" % i for i in JOINTS] + ["max_step"])
    assert [v.get("name") for v in variables] == params + list(TAUS) + list(OUTPUTS)
    for v in variables:
        name, real = v.get("name"), v.find("Real")
        assert real is not None and real.get("unit"), name            # a unit on every Real
        assert v.get("description") and len(v.get("description")) > 5, name
        causality = {"input": TAUS, "output": OUTPUTS}
        expected = next((c for c, names in causality.items() if name in names), "parameter")
        assert v.get("causality") == expected, name
        if expected == "parameter":
            assert v.get("variability") == ("tunable" if name == "max_step" else "fixed"), name
    minimum = [n for n in params if re.fullmatch(r"[mlb][123]|max_step", n)]
    assert len(minimum) == 10
    for name in params:
        real = by_name[name].find("Real")
        assert real.get("min") == ("0.0" if name in minimum else None), name
    starts = {n: float(by_name[n].find("Real").get("start")) for n in params}
    assert [starts["m%d" % i] for i in JOINTS] == list(MASSES)
    assert [starts["l%d" % i] for i in JOINTS] == list(LENGTHS)
    assert starts["g"] == 9.81 and starts["max_step"] == 1e-4
    assert "3-link" in root.get("description")


def test_units_and_descriptions_are_the_two_link_plants(fmu_dir):
    """Every 2-link variable has its 3-link namesake with the same unit, description, min,
    causality and variability; joint 3's variables read as joint 2's, one link further on."""
    _, three = _variables(fmu_dir, "Manipulator3")
    _, two = _variables(fmu_dir, "Manipulator")
    three = {v.get("name"): v for v in three}
    two = {v.get("name"): v for v in two}

    def signature(v):
        real = v.find("Real")
        return (v.get("description"), real.get("unit"), real.get("min"), v.get("causality"),
                v.get("variability"))

    for name, v in two.items():
        assert signature(three[name])[1:] == signature(v)[1:], name
        assert signature(three[name])[0] == signature(v)[0], name
    for name in three:
        if name in two:
            continue
        twin = name.replace("3", "2")
        assert twin in two, name
        text2, text3 = two[twin].get("description"), three[name].get("description")
        assert text3 == text2.replace("2", "3").replace("link 1", "link 2"), (name, text3)
        assert signature(three[name])[1:] == signature(two[twin])[1:], name


def test_initial_unknowns_dependencies(fmu_dir):
    root, variables = _variables(fmu_dir, "Manipulator3")
    names = {i: v.get("name") for i, v in enumerate(variables, 1)}
    structure = root.find("ModelStructure")
    outputs = [names[int(u.get("index"))] for u in structure.find("Outputs").findall("Unknown")]
    assert outputs == list(OUTPUTS)
    assert all(u.get("dependencies") == "" for u in structure.find("Outputs").findall("Unknown"))
    deps = {names[int(u.get("index"))]: {names[int(i)] for i in u.get("dependencies").split()}
            for u in structure.find("InitialUnknowns").findall("Unknown")}
    assert list(deps) == list(OUTPUTS)
    tcp_deps = {"l1", "l2", "l3", "theta1_0", "theta2_0", "theta3_0"}
    assert deps["x"] == deps["y"] == tcp_deps
    for i in JOINTS:
        assert deps["theta%d" % i] == {"theta%d_0" % i}
        assert deps["omega%d" % i] == {"omega%d_0" % i}


# --- FMU state ------------------------------------------------------------------------------

def _drive(plant, k0, k1, h=1e-4):
    out = []
    for k in range(k0, k1):
        assert plant.set(**inputs_at(k)) == OK
        plant.t = k * h
        status = plant.step(h)
        out.append((status, plant.get(*OUTPUTS)))
    return out


def test_fmu_state_get_set_and_serialized_replays_bit_identically(make_plant):
    plant = make_plant()
    plant.init(**START, b1=0.05, b2=0.02, b3=0.01, m3=0.8)
    _drive(plant, 0, 500)
    saved = plant.fmu.getFMUstate()
    blob = plant.fmu.serializeFMUstate(saved)
    first = _drive(plant, 500, 1000)
    plant.fmu.setFMUstate(saved)
    again = _drive(plant, 500, 1000)
    plant.fmu.setFMUstate(plant.fmu.deSerializeFMUstate(blob))
    third = _drive(plant, 500, 1000)
    # a fresh instance, with other parameters, restored from the serialized state
    fresh = make_plant("fresh")
    fresh.init(m1=3.0, l2=0.3)
    fresh.fmu.setFMUstate(fresh.fmu.deSerializeFMUstate(blob))
    fourth = _drive(fresh, 500, 1000)
    plant.fmu.freeFMUstate(saved)
    assert again == first and third == first and fourth == first
    assert all(status == OK for status, _ in first)
    assert first[0][1] != first[-1][1]      # it moved
    assert fresh.get("m3", "l2") == [0.8, 0.1]
    assert plant.errors() == [] and fresh.errors() == []


def test_fmu_state_saved_before_an_error_restores_a_healthy_instance(make_plant):
    plant = make_plant()
    plant.init(**START)
    _drive(plant, 0, 10)
    saved = plant.fmu.getFMUstate()
    healthy = _drive(plant, 10, 20)
    plant.fmu.setFMUstate(saved)
    plant.set(tau1=math.nan)                # latches the error ...
    assert plant.step(1e-4) == DISCARD
    plant.fmu.setFMUstate(saved)            # ... which the earlier state does not have
    assert _drive(plant, 10, 20) == healthy
    plant.fmu.freeFMUstate(saved)
