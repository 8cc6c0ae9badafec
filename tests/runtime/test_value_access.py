"""Checked values (fmu_runtime/value_access.py), through FMPy's low-level calls on the built FMUs of
both versions: a set call with a wrong argument is refused whole (nothing of it is taken), logged
at Error with the function and the state, and latches the instance (neither binary lets a setter
answer Error: the next doStep discards); a getter never makes a number up."""

import math

import pytest

from support.fmu3_slave import Slave3
from support.fmu_slave import Slave
from support.raw_fmi import DISCARD, FATAL, OK, Raw

H = 1e-4


def _names(version):
    return ("SetReal", "Real") if version == 2 else ("SetFloat64", "Float64")


# (name, FMU, the call on (raw, vr, version), what stays, the message's text; "{T}" the type's name)
SET_MISUSES = [
    ("unknown value reference", "Manipulator", lambda r, vr, v: r.set_real([vr["tau1"], 999], [1.0, 2.0]),
     "tau1", "value reference 999 is not a {T} variable"),
    ("a String by setReal", "Trajectory", lambda r, vr, v: r.set_real([vr["x"], vr["shape"]], [0.3, 1.0]),
     "x", "value reference %s is not a {T} variable"),
    ("an output", "Manipulator", lambda r, vr, v: r.set_real([vr["tau1"], vr["x"]], [1.0, 0.5]),
     "tau1", "x is an output: an importer cannot set it (got 0.5)"),
    ("a fixed parameter after initialization", "Manipulator",
     lambda r, vr, v: r.set_real([vr["tau1"], vr["m1"]], [1.0, 3.0]), "m1",
     "m1 is a fixed parameter: it can only be set before exitInitializationMode (got 3.0)"),
    ("a fixed Integer parameter after initialization", "SensorNoise",
     lambda r, vr, v: r.set_integer([vr["seed"]], [7]), "seed", "seed is a fixed parameter"),
    ("a fixed String parameter after initialization", "Trajectory",
     lambda r, vr, v: r.set_string([vr["shape"]], ["circle"]), "shape", "shape is a fixed parameter"),
    ("a Real by setInteger", "SensorNoise", lambda r, vr, v: r.set_integer([vr["std_theta1"]], [1]),
     "std_theta1", "is not an {I} variable"),
]


@pytest.mark.parametrize("what, ident, misuse, kept, text", SET_MISUSES, ids=[m[0] for m in SET_MISUSES])
def test_a_set_with_a_wrong_argument_is_refused_whole_and_latched(dirs, version, what, ident, misuse, kept,
                                                                  text):
    slave = (Slave if version == 2 else Slave3)(dirs[version], ident)
    raw = Raw(slave, version)
    try:
        before = _value(slave, kept)
        status = misuse(raw, slave.vr, version)
        after = _value(slave, kept)
        step = raw.do_step(0.0, H)
    finally:
        slave.close()
    type_name = _names(version)[1]
    text = text.replace("{T}", type_name).replace("{I}", "Integer" if version == 2 else "Int32")
    if "%s" in text:
        text = text % slave.vr["shape"]
    assert status == OK and after == before and step == DISCARD
    assert any(text in m and "(state: step mode)" in m for m in slave.errors()), slave.errors()
    assert FATAL not in [s for s, _ in slave.messages]


def _value(slave, name):
    var = next(v for v in slave.md.modelVariables if v.name == name)
    if var.type == "String":
        return slave.fmu.getString([var.valueReference])
    if var.type in ("Integer", "Int32"):
        return slave.fmu.getInteger([var.valueReference]) if hasattr(slave.fmu, "getInteger") \
            else slave.fmu.getInt32([var.valueReference])
    return slave.get(name)


def test_fmi3_a_value_count_that_is_not_the_reference_count_is_refused(fmu3_dir):
    slave = Slave3(fmu3_dir, "Manipulator")
    raw = Raw(slave, 3)
    try:
        before = slave.get("tau1", "tau2")
        status = raw.set_real([slave.vr["tau1"], slave.vr["tau2"]], [1.0, 2.0, 3.0], n_values=3)
        after = slave.get("tau1", "tau2")
    finally:
        slave.close()
    assert status == OK and after == before
    assert any("fmi3SetFloat64: 3 values for 2 value references (state: step mode)" in m for m in slave.errors())


def test_a_set_after_terminate_is_refused(dirs, version):
    slave = (Slave if version == 2 else Slave3)(dirs[version], "Manipulator")
    raw = Raw(slave, version)
    try:
        assert raw.call("Terminate") == OK
        status = raw.set_real([slave.vr["tau1"]], [1.0])
        value = raw.get_real([slave.vr["tau1"]])
    finally:
        slave.fmu.fmi2FreeInstance(slave.fmu.component) if version == 2 else \
            slave.fmu.fmi3FreeInstance(slave.fmu.component)
    assert status == OK and value == (OK, [0.0])   # terminated: getters allowed, the old value
    name = "fmi%d%s" % (version, _names(version)[0])
    assert any(m == "%s: not allowed after fmi%dTerminate (state: terminated)" % (name, version)
               for m in slave.errors()), slave.errors()


@pytest.mark.parametrize("ident, bad", [("Manipulator", None), ("Trajectory", "shape")])
def test_a_getter_of_an_unknown_or_another_type_returns_nan(dirs, version, ident, bad):
    slave = (Slave if version == 2 else Slave3)(dirs[version], ident)
    raw = Raw(slave, version)
    try:
        wrong = 999 if bad is None else slave.vr[bad]
        status, values = raw.get_real([slave.vr["x" if ident == "Manipulator" else "x_ref"], wrong])
    finally:
        slave.close()
    assert status == OK and all(math.isnan(v) for v in values)
    assert any("value reference(s) [%d] are not %s variables" % (wrong, _names(version)[1]) in m
               for m in slave.errors())
