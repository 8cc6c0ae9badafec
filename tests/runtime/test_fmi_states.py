"""The FMI state machine of every FMU (fmu_runtime/fmi_states.py): a call in the wrong state, or a
doStep with a wrong argument, is refused through FMPy's low-level calls on the built FMUs of both
versions: logged at Error naming the function and the state, answered with fmi3Error (FMI 2.0:
fmi2Discard for doStep, the most pythonfmu allows; OK for the rest), and changes nothing: the
instance then runs on as if the call had not been made."""

import math

import pytest

from fmu_runtime import fmi_states
from support import chain_tables
from support.fmu3_slave import Slave3
from support.fmu_slave import Slave
from support.raw_fmi import DISCARD, ERROR, FATAL, OK, Raw

H = 1e-4
OUTPUTS = ("theta1", "theta2", "omega1", "omega2", "x", "y")
START = dict(theta1_0=0.3, theta2_0=0.5)
# the planar plant and the test tables' arm plants (arms/<Name>-<hash>/<Name>): OUTPUTS and START are theirs too
PLANTS = ["Manipulator"] + chain_tables.arm_plants()


def make(dirs, version, ident="Manipulator", **kwargs):
    slave = (Slave if version == 2 else Slave3)(dirs[version], ident, **kwargs)
    return slave, Raw(slave, version)


def _refused_step(version):
    return DISCARD if version == 2 else ERROR


def _run(raw, slave, n=20, t0=0.0):
    """n legal steps from t0; (statuses, outputs after each)."""
    out = []
    for k in range(n):
        out.append((raw.do_step(t0 + k * H, H), raw.get_real([slave.vr[o] for o in OUTPUTS])))
    return out


def _clean(dirs, version, ident="Manipulator"):
    slave, raw = make(dirs, version, ident, params=START)
    try:
        return _run(raw, slave)
    finally:
        slave.close()


# (name, how to get there, the misuse, the function and state the message names)
STATE_MISUSES = [
    ("doStep in instantiated", "instantiated", lambda r, s: r.do_step(0.0, H), "DoStep", "instantiated"),
    ("doStep in initialization", "initialization", lambda r, s: r.do_step(0.0, H), "DoStep",
     "initialization mode"),
    ("exitInitializationMode in instantiated", "instantiated", lambda r, s: r.call("ExitInitializationMode"),
     "ExitInitializationMode", "instantiated"),
    ("exitInitializationMode twice", "step", lambda r, s: r.call("ExitInitializationMode"),
     "ExitInitializationMode", "step mode"),
    ("enterInitializationMode in step mode", "step", lambda r, s: r.enter(), "EnterInitializationMode",
     "step mode"),
    ("getReal in instantiated", "instantiated", lambda r, s: r.get_real([s.vr["x"]])[0], "GetReal", "instantiated"),
    ("terminate in initialization", "initialization", lambda r, s: r.call("Terminate"), "Terminate",
     "initialization mode"),
]


def _to(raw, slave, where):
    """From instantiated to `where`, legally (with the test's parameters)."""
    if where == "instantiated":
        return
    assert raw.enter() == OK
    slave.set(**START)
    if where == "step":
        assert raw.call("ExitInitializationMode") == OK


@pytest.mark.parametrize("ident", PLANTS)
@pytest.mark.parametrize("what, where, misuse, function, state", STATE_MISUSES, ids=[m[0] for m in STATE_MISUSES])
def test_a_call_in_the_wrong_state_is_refused_and_changes_nothing(dirs, version, what, where, misuse, function,
                                                                  state, ident):
    slave, raw = make(dirs, version, ident, enter=False)
    try:
        _to(raw, slave, where)
        status = misuse(raw, slave)
        # then on, legally, from where it was
        if where == "instantiated":
            _to(raw, slave, "step")
        elif where == "initialization":
            assert raw.call("ExitInitializationMode") == OK
        after = _run(raw, slave)
    finally:
        slave.close()
    name = fmi_states.function(function).replace("fmi2", "fmi%d" % version)
    if function == "GetReal" and version == 3:
        name = "fmi3GetFloat64"
    expected = _refused_step(version) if function == "DoStep" else OK
    assert status == expected
    errors = slave.errors()
    assert any(m.startswith(name + ": not allowed") and m.endswith("(state: %s)" % state) for m in errors), errors
    assert FATAL not in [s for s, _ in slave.messages]
    assert after == _clean(dirs, version, ident)


def test_the_message_names_the_function_and_the_state():
    assert fmi_states.refusal("DoStep", fmi_states.INSTANTIATED) == (
        "fmi2DoStep: not allowed before fmi2ExitInitializationMode (state: instantiated)")
    assert fmi_states.refusal("ExitInitializationMode", fmi_states.INSTANTIATED) == (
        "fmi2ExitInitializationMode: not allowed before fmi2EnterInitializationMode (state: instantiated)")
    assert fmi_states.refusal("set", fmi_states.TERMINATED, "fmi2SetReal") == (
        "fmi2SetReal: not allowed after fmi2Terminate (state: terminated)")
    for call, states in fmi_states.ALLOWED.items():
        for state in states:
            assert fmi_states.refusal(call, state) is None


def test_a_getter_refused_returns_nan_not_a_made_up_number(dirs, version):
    slave, raw = make(dirs, version, enter=False)
    try:
        status, values = raw.get_real([slave.vr["x"], slave.vr["m1"]])
    finally:
        slave.close()
    assert status == OK and all(math.isnan(v) for v in values)


@pytest.mark.parametrize("t, h, text", [
    (None, 0.0, "communication step size 0.0 is not a positive finite number"),
    (None, -H, "communication step size -0.0001 is not a positive finite number"),
    (None, math.nan, "communication step size nan is not a positive finite number"),
    (0.5, H, "currentCommunicationPoint 0.5 s is not this FMU's time 0.0001 s"),
    (-H, H, "currentCommunicationPoint -0.0001 s is not this FMU's time 0.0001 s"),
    (math.nan, H, "currentCommunicationPoint nan s is not this FMU's time 0.0001 s"),
])
def test_a_step_with_a_wrong_argument_is_refused_and_changes_nothing(dirs, version, t, h, text):
    slave, raw = make(dirs, version, params=START)
    try:
        assert raw.do_step(0.0, H) == OK            # FMI 3.0: the first step sets the FMU's time
        status = raw.do_step(H if t is None else t, h)       # None: the FMU's time
        after = [(raw.do_step(k * H, H), raw.get_real([slave.vr[o] for o in OUTPUTS])) for k in range(1, 20)]
    finally:
        slave.close()
    assert status == _refused_step(version)
    assert any(m.startswith("fmi%dDoStep: %s" % (version, text)) for m in slave.errors()), slave.errors()
    assert after == _clean(dirs, version)[1:]


def test_communication_points_within_the_tolerance_are_taken(dirs, version):
    slave, raw = make(dirs, version, params=START)
    try:
        t, statuses = 0.0, []
        for _ in range(1000):   # a running sum of 0.1 ms steps drifts from k h by some ulps
            statuses.append(raw.do_step(t, H))
            t += H
        statuses.append(raw.do_step(1000 * H * (1 + 5e-10), H))   # within 1e-9 of max(1 s, |t|)
    finally:
        slave.close()
    assert statuses == [OK] * 1001 and slave.errors() == []
