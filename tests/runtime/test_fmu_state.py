"""FMU state restore is safe (fmu_runtime/fmu_state.py): bytes that are not a serialized state of this
FMU, build and FMI version (truncated, another FMU's, another build's, the other version's, garbage,
empty) are refused without Fatal, through FMPy's low-level calls on the built FMUs of both versions:
the instance keeps its own state, runs on, and reproduces a clean run's outputs bit for bit; and a
state restored into a fresh instance with other parameters steps on as the saved one, bit for bit,
for every FMU (what derives from the parameters is rebuilt)."""

import importlib
import json
import struct

import pytest

from fmu_runtime import fmu_state
from harness.fmus import build
from support import chain_tables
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


# --- a state restored into an instance with other parameters -----------------------------
# An FMU state restored into an instance with other parameters is the saved instance's, bit for bit.
#
# For every FMU class (in-process, as pythonfmu instantiates it): instance A, with its default
# parameters, stepped k steps and its state serialized; a fresh instance B with other parameters
# (every Real parameter moved, every String choice changed where the rules allow) that takes A's
# serialized state; both stepped on with the same inputs: every variable of B equals A's, bit for
# bit. Whatever the FMU derives from its parameters (a model, a shape function, cached options)
# must so be recomputed from the restored parameters, never kept from B's own.

RESTORE_STEPS = 4


def _fmu_classes():
    # every FMU's class, and the test tables' arm FMUs' (support.chain_tables), as their stubs make them
    return {**{s.identifier: getattr(importlib.import_module(s.module), s.identifier) for s in build.SPECS},
            **chain_tables.arm_classes()}


def _names(slave, table, params):
    return [n for vr, n in table.items() if (vr in slave._parameter_vrs) == params]


def _other(value, name):
    """A parameter value not the default, inside the usual bounds."""
    if name.startswith("q") and len(name) == 2:     # a quaternion component: turned, not zero
        return value + 0.3
    return value * 1.25 if value else 0.01


def _instance(cls, other=False):
    slave = cls(instance_name="restore")
    slave.setup_experiment(0.0)
    slave.enter_initialization_mode()
    if other:
        strings = {n: vr for vr, n in slave._string_names.items()}
        for name, choices in slave._declared.choices.items():
            for choice in reversed(choices):
                if choice != getattr(slave, name) and choice != "table":
                    slave.set_string([strings[name]], [choice])
                    if slave.validate() is None:
                        break
                    slave.set_string([strings[name]], [getattr(type(slave)(instance_name="x"), name)])
        for vr in sorted(set(slave._real_names) & slave._parameter_vrs):
            name = slave._real_names[vr]
            before = getattr(slave, name)
            slave.set_real([vr], [_other(before, name)])
            if slave.validate() is not None:
                slave.set_real([vr], [before])
    # inputs away from the singular zero pose, the same for A and B
    for i, vr in enumerate(sorted(vr for vr in slave._real_names if vr not in slave._parameter_vrs
                                  and vr not in slave._readonly)):
        slave.set_real([vr], [0.05 * (i % 7) + 0.1])
    slave.exit_initialization_mode()
    assert slave._error is None, (cls.__name__, other, slave._error)
    return slave


def _variables(slave):
    names = {**slave._real_names, **slave._bool_names, **slave._int_names, **slave._string_names}
    out = {}
    for name in names.values():
        value = getattr(slave, name)
        out[name] = struct.pack("d", value).hex() if isinstance(value, float) else value
    return out


def _step_n(slave, k0, n, h):
    for k in range(k0, k0 + n):
        assert slave.do_step(k * h, h) is True, (type(slave).__name__, slave._error)


@pytest.mark.parametrize("identifier", sorted(_fmu_classes()))
def test_a_restored_state_is_the_saved_instance_whatever_its_parameters(identifier):
    cls = _fmu_classes()[identifier]
    h = cls.default_experiment.step_size
    a = _instance(cls)
    _step_n(a, 0, RESTORE_STEPS, h)
    data = a._fmu_state_to_bytes(a._get_fmu_state())
    b = _instance(cls, other=True)
    _step_n(b, 0, 1, h)
    b._set_fmu_state(cls._fmu_state_from_bytes(data))
    assert [m.msg for m in b.log_queue if m.status.name == "error"] == []
    _step_n(a, RESTORE_STEPS, RESTORE_STEPS, h)
    _step_n(b, RESTORE_STEPS, RESTORE_STEPS, h)
    assert _variables(b) == _variables(a)


def test_the_other_parameters_differ():
    # else the test above would prove nothing of an FMU
    for identifier, cls in _fmu_classes().items():
        a, b = _variables(_instance(cls)), _variables(_instance(cls, other=True))
        params = _names(cls(instance_name="x"), {**cls(instance_name="x")._real_names}, True)
        assert any(a[n] != b[n] for n in params) or not params, identifier
