"""The built 3-link plant FMU (fmus/Manipulator3.fmu) driven through FMPy.

Its dynamics are plant_fmu.chain.integrate's (tests/plant/test_chain.py checks
those against sympy's Euler-Lagrange equations); here the FMU is checked against that
function run in the test, against the 2-link plant FMU where the two arms coincide, and
for what every plant FMU owes an importer: error reporting by name and an FMU state that
replays bit for bit (its units, descriptions, minima and dependencies:
tests/runtime/test_model_description.py).
"""

import contextlib
import math
import re

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException

from plant_fmu import chain

from support.plant_slave import DISCARD, ERROR, OK, Plant

JOINTS = (1, 2, 3)
MASSES, LENGTHS = (1.5, 1.0, 1.0), (0.1, 0.1, 0.1)    # the 3-link arm's defaults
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


def model(**params):
    """chain.ChainParams of the FMU's parameter values `params` (defaults otherwise)."""
    get = lambda k, d: params.get(k, d)  # noqa: E731
    return chain.ChainParams([get("m%d" % i, MASSES[i - 1]) for i in JOINTS],
                               [get("l%d" % i, LENGTHS[i - 1]) for i in JOINTS],
                               get("g", 9.81), [get("b%d" % i, 0.0) for i in JOINTS])


def tcp(p, q):
    z = chain.tcp(p, q)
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
    p = model(**params)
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
        state, failure = chain.integrate(p, state, [u["tau1"], u["tau2"], u["tau3"]],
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
    expected = tcp(model(l1=0.15, l2=0.25, l3=0.05), (0.7, -1.1, 0.9))
    assert plant.get("x", "y") == pytest.approx(expected, abs=1e-15)
    plant.fmu.exitInitializationMode()
    assert plant.get(*STATE) == [0.7, -1.1, 0.9, 0.4, -0.2, 0.1]
    assert plant.get("x", "y") == pytest.approx(expected, abs=1e-15)
    other = make_plant()
    other.init(theta3_0=-0.4)                   # theta3_0 alone moves the TCP
    assert other.get("theta3", "x", "y") == pytest.approx([-0.4, *tcp(model(), (0.0, 0.0, -0.4))], abs=1e-15)
    for p in (default, plant, other):
        assert p.errors() == []


def test_max_step_sets_the_substeps_and_is_tunable(make_plant):
    coarse, fine = make_plant(), make_plant()
    coarse.init(max_step=1e-2, **START)
    fine.init(**START)
    for plant in (coarse, fine):
        assert plant.step(1e-2) == OK
    p = model()
    state0 = (0.3, 0.5, -0.4, 0.0, 0.0, 0.0)
    one, _ = chain.integrate(p, state0, (0.0,) * 3, None, 1e-2, 1e-2)
    hundred, _ = chain.integrate(p, state0, (0.0,) * 3, None, 1e-2, 1e-4)
    assert coarse.get(*STATE) == list(one) and fine.get(*STATE) == list(hundred)
    assert one != hundred
    assert coarse.set(max_step=1e-4) == OK     # tunable: accepted while stepping, and used
    assert coarse.step(1e-2) == OK
    assert coarse.get(*STATE) == list(chain.integrate(p, one, (0.0,) * 3, None, 1e-2, 1e-4)[0])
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
    assert tuple(after[6:]) == pytest.approx(tcp(model(), after[:3]), abs=1e-15)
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
    assert tuple(out[6:]) == pytest.approx(tcp(model(), out[:3]), abs=1e-15)
    assert plant.step(1e-2) == DISCARD
    assert np.array_equal(plant.outputs(), out)
    assert "not stepping" in plant.errors()[-1]


def test_two_instances_run_independently(make_plant):
    a, b = make_plant("a"), make_plant("b")
    a.init(**START)
    b.init(theta1_0=-1.0, theta2_0=1.2, theta3_0=0.3, m3=0.5)
    pa, pb = model(), model(m3=0.5)
    sa, sb = (0.3, 0.5, -0.4, 0.0, 0.0, 0.0), (-1.0, 1.2, 0.3, 0.0, 0.0, 0.0)
    for k in range(100):                    # interleaved stepping
        assert a.step(1e-3) == OK and b.step(1e-3) == OK
        a.t = b.t = (k + 1) * 1e-3
        sa = chain.integrate(pa, sa, (0.0,) * 3, None, 1e-3, 1e-4)[0]
        sb = chain.integrate(pb, sb, (0.0,) * 3, None, 1e-3, 1e-4)[0]
        assert a.get(*STATE) == list(sa) and b.get(*STATE) == list(sb)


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
