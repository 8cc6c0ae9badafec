"""The controllers' one base (controller_fmus.controller_base; planar_base, chain_base): the tables of
`variables(n, ...)` for the 2-link arm and the 3-link chain, and the reports every controller
FMU shares (the guard's warning, a non-finite result), for both joint counts.
"""

import math

import pytest
from fmpy.fmi1 import FMICallException

from controller_fmus import chain_base, planar_base, references
from plant_fmu import physics
from support.fmu_slave import Slave

H = 1e-4
REGULAR2 = dict(theta1=0.4, theta2=1.1, omega1=0.3, omega2=-0.2, x_ref=0.12, y_ref=0.15,
                vx_ref=0.05, vy_ref=-0.02, ax_ref=0.1, ay_ref=0.0)
REGULAR3 = dict(REGULAR2, theta3=-0.7, omega3=0.5)


def test_two_link_tables_are_the_arms():
    base = planar_base.ArmControllerSlave
    assert base.INPUTS == (
        ("theta1", "rad", "measured angle of joint 1, from +x"),
        ("theta2", "rad", "measured angle of joint 2, relative to link 1"),
        ("omega1", "rad/s", "measured rate of joint 1"),
        ("omega2", "rad/s", "measured rate of joint 2"),
    ) + references.SIGNALS
    assert base.TORQUES == (("tau1", "N.m", "torque command of joint 1, held over the step"),
                            ("tau2", "N.m", "torque command of joint 2, held over the step"))
    # docs/models.md, The 2-link controllers: Nominal model (the nominal values)
    assert base.NOMINAL == (
        ("m1", "kg", "nominal mass of link 1 in the controller's model (uniform bar), > 0", 1.5, 0.0),
        ("m2", "kg", "nominal mass of link 2 in the controller's model (uniform bar), > 0", 2.0, 0.0),
        ("l1", "m", "nominal length of link 1 in the controller's model, > 0", 0.1, 0.0),
        ("l2", "m", "nominal length of link 2 in the controller's model, > 0", 0.2, 0.0),
        ("g", "m/s2", "gravitational acceleration in the controller's model, along -y", 9.81, None),
    )
    arm = physics.ArmParams()
    assert [row[3] for row in base.NOMINAL] == [arm.m1, arm.m2, arm.l1, arm.l2, arm.g]


def test_chain_tables_are_the_three_link_plants():
    base = chain_base.ChainControllerSlave
    inputs, torques, nominal = planar_base.variables(3, chain_base.MASSES, chain_base.LENGTHS)
    assert (base.INPUTS, base.TORQUES, base.NOMINAL) == (inputs, torques, nominal)
    assert [row[0] for row in inputs] == ["theta1", "theta2", "theta3", "omega1", "omega2", "omega3",
                                          "x_ref", "y_ref", "vx_ref", "vy_ref", "ax_ref", "ay_ref"]
    assert inputs[2] == ("theta3", "rad", "measured angle of joint 3, relative to link 2")
    assert [row[0] for row in torques] == ["tau1", "tau2", "tau3"]
    assert [(row[0], row[3], row[4]) for row in nominal] == [
        ("m1", 1.5, 0.0), ("m2", 1.0, 0.0), ("m3", 1.0, 0.0),
        ("l1", 0.1, 0.0), ("l2", 0.1, 0.0), ("l3", 0.1, 0.0), ("g", 9.81, None)]
    assert base.SHARED_DIAGNOSTICS == (chain_base.NULL_SPEED,)


@pytest.mark.parametrize("n", [1, 2, 4])
def test_tables_have_n_joints(n):
    inputs, torques, nominal = planar_base.variables(n, (1.0,) * n, (0.5,) * n)
    assert len(inputs) == 2 * n + 6 and len(torques) == n and len(nominal) == 2 * n + 1
    assert inputs[n - 1][0] == "theta%d" % n and inputs[2 * n - 1][0] == "omega%d" % n


# --- the shared reports, through the FMUs ---------------------------------------------------

@pytest.mark.parametrize("ident, params, inputs, pose", [
    ("RvSmc", {}, dict(REGULAR2, theta2=0.0), "theta2 = 0.0 rad"),
    ("RvSmc3", {"d_null": 1.0}, dict(REGULAR3, theta2=0.0, theta3=0.0),
     "theta1 = 0.4 rad, theta2 = 0.0 rad, theta3 = 0.0 rad"),
])
def test_guard_warning_quotes_the_pose_and_reference(fmu_dir, ident, params, inputs, pose):
    s = Slave(fmu_dir, ident, None, params, REGULAR2 if ident == "RvSmc" else REGULAR3)
    try:
        s.set(**inputs)
        s.step(0.0)
        s.step(H)
        warned = [m for m in s.warnings() if "singular is true" in m]
        assert warned == ["%s: near-singular Jacobian (1/cond(J) < 0.01): damped least squares replaces %s "
                          "at t = 0 s (%s, x_ref = 0.12 m, y_ref = 0.15 m); singular is true while guarding "
                          "(first time this episode)"
                          % (ident, "J^-1" if ident == "RvSmc" else "the pseudo-inverse J+", pose)]
    finally:
        s.close()


@pytest.mark.parametrize("ident, names", [("RvSmc", ("tau1", "tau2", "sigma1", "sigma2")),
                                          ("CvSmc3", ("tau1", "tau2", "tau3", "sigma_re", "sigma_im",
                                                      "null_speed"))])
def test_non_finite_result_names_every_output(fmu_dir, ident, names):
    regular = REGULAR2 if ident == "RvSmc" else REGULAR3
    s = Slave(fmu_dir, ident, None, None, regular)
    try:
        s.step(0.0)
        held = s.get(*names)
        s.set(omega1=1e200, omega2=1e200)
        with pytest.raises(FMICallException):
            s.step(H)
        (message,) = s.errors()
        assert message.startswith("%s: the law gave a non-finite or overflowing result (" % ident)
        listed = message.split("(", 1)[1].split(")", 1)[0]
        assert [part.split(" = ")[0] for part in listed.split(", ")] == list(names)
        assert "omega1 = 1e+200" in message and message.endswith("outputs hold their last finite values")
        assert s.get(*names) == held and all(math.isfinite(v) for v in held)
    finally:
        s.close()
