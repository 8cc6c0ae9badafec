"""FMU state restore is safe (fmu_runtime/fmu_state.py): bytes that are not a serialized state of this
FMU, build and FMI version (truncated, another FMU's, another build's, the other version's, garbage,
empty) are refused without Fatal, through FMPy's low-level calls on the built FMUs of both versions:
the instance keeps its own state, runs on, and reproduces a clean run's outputs bit for bit."""

import json

import pytest

from fmu_runtime import fmu_state
from support.fmu3_slave import Slave3
from support.fmu_slave import Slave
from support.raw_fmi import FATAL, OK, Raw

H = 1e-4
OUTPUTS = ("theta1", "theta2", "omega1", "omega2", "x", "y")
START = dict(theta1_0=0.3, theta2_0=0.5)
INPUTS = dict(tau1=0.4, tau2=-0.2)


def _slave(dirs, version, ident="Manipulator"):
    return (Slave if version == 2 else Slave3)(dirs[version], ident, params=START if ident == "Manipulator"
                                               else None, inputs=INPUTS if ident == "Manipulator" else None)


def _serialized(dirs, version, ident="Manipulator", steps=5):
    slave = _slave(dirs, version, ident)
    try:
        for k in range(steps):
            slave.step(k * H)
        if version == 2:
            state = slave.fmu.getFMUstate()
            return slave.fmu.serializeFMUstate(state)
        state = slave.fmu.getFMUState()
        return slave.fmu.serializeFMUState(state)
    finally:
        slave.close()


def _edited(data, **header):
    state = json.loads(data)
    state["header"].update(header)
    return json.dumps(state).encode()


def _bad_bytes(dirs, version, case):
    good = _serialized(dirs, version)
    return {
        "truncated": lambda: good[: len(good) // 2],
        "another FMU's": lambda: _serialized(dirs, version, "Pid"),
        "another build's": lambda: _edited(good, build="_manipulator_000000000000"),
        "the other FMI version's": lambda: _serialized(dirs, 5 - version),
        "another format's": lambda: _edited(good, format=99),
        "no header": lambda: json.dumps({k: v for k, v in json.loads(good).items() if k != "header"}).encode(),
        "garbage": lambda: bytes(range(256)) * 3,
        "a JSON list": lambda: b"[1, 2, 3]",
        "empty": lambda: b"",
    }[case]()


def _run(slave, raw, k0, k1):
    return [(raw.do_step(k * H, H), raw.get_real([slave.vr[o] for o in OUTPUTS])) for k in range(k0, k1)]


CASES = ("truncated", "another FMU's", "another build's", "the other FMI version's", "another format's",
         "no header", "garbage", "a JSON list", "empty")


@pytest.mark.parametrize("case", CASES)
def test_bytes_that_are_not_a_state_of_this_fmu_are_refused_and_the_run_goes_on(dirs, version, case):
    data = _bad_bytes(dirs, version, case)
    clean = _slave(dirs, version)
    try:
        expected = _run(clean, Raw(clean, version), 0, 40)
    finally:
        clean.close()
    slave = _slave(dirs, version)
    raw = Raw(slave, version)
    try:
        first = _run(slave, raw, 0, 20)
        status, state = raw.deserialize(data)
        restored = raw.set_state(state)
        raw.free_state(state)
        rest = _run(slave, raw, 20, 40)
    finally:
        slave.close()
    assert (status, restored) == (OK, OK)
    assert first + rest == expected
    assert FATAL not in [s for s, _ in slave.messages]
    name = "fmi2SetFMUstate" if version == 2 else "fmi3SetFMUState"
    assert any(m.startswith(name + ": cannot restore this FMU state") for m in slave.errors()), slave.errors()


def test_a_state_of_this_fmu_still_restores(dirs, version):
    data = _serialized(dirs, version, steps=20)
    clean = _slave(dirs, version)
    try:
        expected = _run(clean, Raw(clean, version), 0, 40)[20:]
    finally:
        clean.close()
    slave = _slave(dirs, version)
    raw = Raw(slave, version)
    try:
        status, state = raw.deserialize(data)
        assert raw.set_state(state) == OK and status == OK
        raw.free_state(state)
        again = _run(slave, raw, 20, 40)
    finally:
        slave.close()
    assert again == expected and slave.errors() == []


def test_the_header_names_fmu_build_version_and_format():
    assert fmu_state.header("Manipulator") == {"fmu": "Manipulator", "build": "source", "fmi": "2.0", "format": 1}
    assert fmu_state.mismatch(fmu_state.from_bytes(b"\xff"), "Manipulator").startswith("not a serialized FMU state")
    assert fmu_state.mismatch({"header": fmu_state.header("Pid")}, "Manipulator") == (
        "the state is of FMU 'Pid', this instance's is 'Manipulator'")
