"""The 3-link plant FMU: the planar chain of three uniform bars driven by joint torques.

The variables are the 2-link plant's (plant_fmu.manipulator) extended to three
joints, with the same units, descriptions, physical minima, validation, FMU
state and error behaviour; the dynamics are physics.chain_integrate's.
"""

import math

from . import physics
from .fmu_base import ArmSlave, DefaultExperiment, angle_origin

N = 3
JOINTS = tuple(range(1, N + 1))
MASSES, LENGTHS = physics.THREE_LINK_MASSES, physics.THREE_LINK_LENGTHS


# name, unit, description, nominal value, physical minimum
# (FMI's min is inclusive: a zero mass or length passes it and is refused by validate)
PHYSICAL = (
    tuple(("m%d" % i, "kg", "mass of link %d (uniform bar), > 0" % i, MASSES[i - 1], 0.0) for i in JOINTS)
    + tuple(("l%d" % i, "m", "length of link %d, > 0" % i, LENGTHS[i - 1], 0.0) for i in JOINTS)
    + (("g", "m/s2", "gravitational acceleration, along -y", 9.81, None),)
    + tuple(("b%d" % i, "N.m.s/rad", "viscous friction of joint %d" % i, 0.0, 0.0) for i in JOINTS)
)
INITIAL_STATE = (
    tuple(("theta%d_0" % i, "rad", "initial angle of joint %d, %s" % (i, angle_origin(i)), 0.0, None)
          for i in JOINTS)
    + tuple(("omega%d_0" % i, "rad/s", "initial rate of joint %d" % i, 0.0, None) for i in JOINTS)
)
_EOM = "(EOM: M qdd + C w + b w + G + tau_d = tau)"
INPUTS = (
    tuple(("tau%d" % i, "N.m", "actuator torque at joint %d" % i) for i in JOINTS)
    + tuple(("tau_d%d" % i, "N.m", "disturbance torque at joint %d %s" % (i, _EOM)) for i in JOINTS)
)
STATE_NAMES = tuple("theta%d" % i for i in JOINTS) + tuple("omega%d" % i for i in JOINTS)
_TCP_DEPENDS = tuple("l%d" % i for i in JOINTS) + tuple("theta%d_0" % i for i in JOINTS)
# name, unit, description, what its initial value depends on
OUTPUTS = (
    tuple(("theta%d" % i, "rad", "angle of joint %d, %s" % (i, angle_origin(i)), ("theta%d_0" % i,))
          for i in JOINTS)
    + tuple(("omega%d" % i, "rad/s", "rate of joint %d" % i, ("omega%d_0" % i,)) for i in JOINTS)
    + (("x", "m", "TCP position, x", _TCP_DEPENDS),
       ("y", "m", "TCP position, y", _TCP_DEPENDS))
)


class Manipulator3(ArmSlave):
    """3-link planar manipulator, FMI 2.0 co-simulation.

    Each doStep(t, h) integrates the equations of motion over [t, t + h]
    with the inputs held, in ceil(h / max_step) equal classical RK4
    substeps (physics.chain_integrate). Outputs are valid from
    initialization on.
    """

    description = ("3-link planar manipulator (uniform bars, gravity along -y): "
                   "M(q) qdd + C(q,w) w + diag(b) w + G(q) + tau_d = tau; each doStep "
                   "integrates over the step with inputs held in ceil(h/max_step) RK4 substeps")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0, step_size=1e-4)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for name, unit, text, start, minimum in PHYSICAL + INITIAL_STATE:
            self.declare(name, "parameter", start, unit, text, minimum=minimum)
        self.declare("max_step", "parameter", 1e-4, "s", "largest internal RK4 substep, > 0",
                     variability="tunable", minimum=0.0)
        for name, unit, text in INPUTS:
            self.declare(name, "input", 0.0, unit, text)
        for name, unit, text, depends in OUTPUTS:
            self.declare(name, "output", 0.0, unit, text, depends=depends)
        self.chain = physics.ChainParams(MASSES, LENGTHS)
        self.state = (0.0,) * (2 * N)
        self.refresh()

    STATE = ("state",)  # (theta1..theta3, omega1..omega3): the integrator's state

    def rebuild(self):
        self.chain = physics.ChainParams((self.m1, self.m2, self.m3), (self.l1, self.l2, self.l3),
                                         self.g, (self.b1, self.b2, self.b3))

    def validate(self):
        for name in ("m1", "m2", "m3", "l1", "l2", "l3"):
            value = getattr(self, name)
            if not value > 0.0:
                return "%s = %r: a mass or length must be positive" % (name, value)
        for name in ("b1", "b2", "b3"):
            if getattr(self, name) < 0.0:
                return "%s = %r: friction must not be negative" % (name, getattr(self, name))
        if not self.max_step > 0.0:
            return "max_step = %r must be positive" % self.max_step
        return None

    def refresh(self):
        """Take parameters and initial state; set the outputs to it."""
        if not self._stepping:
            self.rebuild()
            self.state = (self.theta1_0, self.theta2_0, self.theta3_0,
                          self.omega1_0, self.omega2_0, self.omega3_0)
        self._publish()
        return True

    def _publish(self):
        state = self.state
        self.theta1, self.theta2, self.theta3, self.omega1, self.omega2, self.omega3 = state
        z = physics.chain_tcp(self.chain, state[:N])
        self.x, self.y = z.real, z.imag

    def step(self, t, h):
        try:
            state, failure = physics.chain_integrate(
                self.chain, self.state, (self.tau1, self.tau2, self.tau3),
                (self.tau_d1, self.tau_d2, self.tau_d3), h, self.max_step)
        except (ArithmeticError, ValueError) as exc:  # math.cos(inf) raises instead of giving NaN
            return self.fail("state became non-finite in the step from t = %.9g s (%s: %s); outputs hold "
                             "the last finite state, at the start of that step" % (t, type(exc).__name__, exc))
        self.state = state
        self._publish()
        if failure is not None:
            substep, bad = failure
            which = ", ".join("%s = %r" % (n, v) for n, v in zip(STATE_NAMES, bad) if not math.isfinite(v))
            return self.fail("state became non-finite in substep %d of the step from t = %.9g s: %s; "
                             "outputs hold the last finite state" % (substep + 1, t, which))
        return True
