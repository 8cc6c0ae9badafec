"""The FMI 3.0 FMUs (fmus/fmi3/, pythonfmu3) run as the FMI 2.0 FMUs do: the same model classes.

Through FMPy's FMI 3 API (fmpy.fmi3.FMU3Slave, simulate_fmu), on every FMU: the outputs
right after initialization equal the FMI 2.0 FMU's; closed loops of plant and controller
stepped by hand give the FMI 2.0 loop's outputs bit for bit (both versions in one
process); FMU state get/set and serialize/deserialize replay bit-identically. The model
descriptions are tests/runtime/test_model_description.py's; bad values and wrong calls,
tests/runtime/test_fmu_base.py's.
"""

import math

import pytest

from support.fmu3_slave import Slave3
from support.fmu_loop import H, REF, Loop
from support.fmu_slave import Slave
from harness.fmus import build

ALL = [s.identifier for s in build.SPECS]
CONTROLLERS = ("CvSmc", "RvSmc", "Sfc", "Pid")


# --- outputs after initialization -----------------------------------------------------------

INPUTS2 = dict(theta1=0.4, theta2=1.1, omega1=0.3, omega2=-0.2, x_ref=0.12, y_ref=0.15,
               vx_ref=0.05, vy_ref=-0.02, ax_ref=0.1, ay_ref=0.0)
INPUTS3 = dict(theta1=0.4, theta2=1.1, theta3=-0.7, omega1=0.3, omega2=-0.2, omega3=0.5,
               x_ref=0.12, y_ref=0.15, vx_ref=0.05, vy_ref=-0.02, ax_ref=0.1, ay_ref=0.0)
INPUTS6 = dict(theta1=0.3, theta2=-1.2, theta3=1.4, theta4=-1.7, theta5=-1.5708, theta6=0.4, omega2=0.3,
               omega5=-0.2, x_ref=0.55, y_ref=0.3, z_ref=0.35, vx_ref=0.05, qw_ref=0.7, qx_ref=0.1, qy_ref=0.7,
               qz_ref=0.0, wz_ref=0.2)
# strings, Float64 parameters and inputs, Int32 parameters
INITIAL = {
    "Manipulator": ({}, dict(l1=0.3, l2=0.25, theta1_0=0.7, theta2_0=-0.4, omega1_0=1.5, omega2_0=-0.3), {}),
    "Manipulator3": ({}, dict(l3=0.15, theta1_0=0.7, theta2_0=-0.4, theta3_0=0.9, omega3_0=0.2), {}),
    "Ur5": ({}, dict(theta2_0=-1.2, theta3_0=0.9, theta5_0=0.4, omega1_0=0.3, payload=1.0, b2=0.2), {}),
    "CvSmc": ({"law": "equivalent"}, dict(m1=1.8, l2=0.22, **INPUTS2), {}),
    "RvSmc": ({"space": "joint"}, dict(m2=2.2, **INPUTS2), {}),
    "Sfc": ({}, dict(m1=1.8, **INPUTS2), {}),
    "Pid": ({}, dict(l1=0.12, **INPUTS2), {}),
    "CvSmc3": ({}, dict(eps=0.01, d_null=0.5, **INPUTS3), {}),
    "RvSmc3": ({}, dict(eps=0.01, d_null=10.0, **INPUTS3), {}),
    "Trajectory": ({"shape": "circle"}, dict(center_x=0.12, radius=0.04, period=1.5, phase=0.3), {}),
    "SensorNoise": ({}, dict(std_theta1=0.1, std_omega2=0.2, theta1=0.3, theta2=-0.2, omega1=1.0, omega2=0.5),
                    {"seed": 7}),
    "Encoder": ({"rate": "difference"}, dict(cutoff=50.0, theta1=0.3, theta2=-0.2, omega1=1.0, omega2=0.5),
                {"counts": 4096, "delay": 1}),
    "Encoder3": ({}, dict(theta1=0.3, theta2=-0.2, theta3=0.7, omega1=1.0, omega2=0.5, omega3=-0.4),
                 {"counts": 1000}),
    "Actuator": ({}, dict(tau_max=2.0, tau_a=5e-3, slew=100.0, tau_cmd1=3.0, tau_cmd2=-0.7), {"bits": 8}),
    "Actuator3": ({}, dict(tau_max=1.0, tau_cmd1=0.4, tau_cmd2=-2.0, tau_cmd3=0.1), {"delay": 2}),
    "Encoder6": ({"rate": "difference"}, dict(cutoff=100.0, theta1=0.3, theta4=-1.2, theta6=2.0, omega5=1.0),
                 {"counts": 4096}),
    "Encoder7": ({}, dict(theta1=0.3, theta7=-0.2, omega7=1.0), {"counts": 2 ** 17, "delay": 1}),
    "Actuator6": ({}, dict(tau_max=2.0, tau_max4=0.5, tau_cmd1=3.0, tau_cmd4=-0.7, tau_cmd6=1.5), {"bits": 8}),
    "Actuator7": ({}, dict(tau_max7=12.0, tau_a=1e-3, tau_cmd7=30.0, tau_cmd1=-5.0), {}),
    "QuatSmc": ({}, dict(payload=0.5, k_o=15.0, **INPUTS6), {}),
    "RvSmc6": ({}, dict(g=9.8, eps_o=0.01, **INPUTS6), {}),
    "PoseTrajectory": ({"shape": "pose_circle"}, dict(radius=0.07, ramp=0.5, phase=0.3, qw=0.7, qy=0.7), {}),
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
