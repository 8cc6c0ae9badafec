"""What the FMU base (fmu_runtime/fmu_base.py) gives every FMU at run time: outputs valid in
initialization, a complete FMU state (get/set and serialized), checked values, and errors
reported by name then latched (FMI 2.0: fmi2Discard; FMI 3.0: fmi3Discard with
terminateSimulation set, lastSuccessfulTime the step's start), never a crash. The model
description is tests/runtime/test_model_description.py's."""

import math

import pytest
from fmpy.fmi1 import FMICallException

from support.fmu3_slave import DISCARD, ERROR, FATAL, OK, Slave3
from support.fmu_loop import H, Loop
from support.fmu_slave import Slave
from plant_fmu import physics

CONTROLLERS = ("CvSmc", "RvSmc", "Sfc", "Pid")
INPUTS2 = dict(theta1=0.4, theta2=1.1, omega1=0.3, omega2=-0.2, x_ref=0.12, y_ref=0.15,
               vx_ref=0.05, vy_ref=-0.02, ax_ref=0.1, ay_ref=0.0)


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
    inputs = INPUTS2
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


# --- FMI 3.0: bad values are a logged error naming the variable, then fmi3Discard, never a crash ---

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
        assert math.isnan(s.fmu.getFloat64([vr["seed"]])[0])    # an Int32, by Float64: NaN, not a number made up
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
