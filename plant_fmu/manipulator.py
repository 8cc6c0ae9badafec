"""The plant FMU: the 2-link planar arm driven by joint torques."""

import math

from . import physics
from .fmu_base import ArmSlave, DefaultExperiment

# name, unit, description, nominal value (thesis-notes, "Plant"), physical minimum
# (FMI's min is inclusive: a zero mass or length passes it and is refused by validate)
PHYSICAL = (
    ("m1", "kg", "mass of link 1 (uniform bar), > 0", 1.5, 0.0),
    ("m2", "kg", "mass of link 2 (uniform bar), > 0", 2.0, 0.0),
    ("l1", "m", "length of link 1, > 0", 0.1, 0.0),
    ("l2", "m", "length of link 2, > 0", 0.2, 0.0),
    ("g", "m/s2", "gravitational acceleration, along -y", 9.81, None),
    ("b1", "N.m.s/rad", "viscous friction of joint 1", 0.0, 0.0),
    ("b2", "N.m.s/rad", "viscous friction of joint 2", 0.0, 0.0),
)
INITIAL_STATE = (
    ("theta1_0", "rad", "initial angle of joint 1, from +x", 0.0, None),
    ("theta2_0", "rad", "initial angle of joint 2, relative to link 1", 0.0, None),
    ("omega1_0", "rad/s", "initial rate of joint 1", 0.0, None),
    ("omega2_0", "rad/s", "initial rate of joint 2", 0.0, None),
)
INPUTS = (
    ("tau1", "N.m", "actuator torque at joint 1"),
    ("tau2", "N.m", "actuator torque at joint 2"),
    ("tau_d1", "N.m", "disturbance torque at joint 1 (EOM: M qdd + C w + b w + G + tau_d = tau)"),
    ("tau_d2", "N.m", "disturbance torque at joint 2 (EOM: M qdd + C w + b w + G + tau_d = tau)"),
)
# name, unit, description, what its initial value depends on
OUTPUTS = (
    ("theta1", "rad", "angle of joint 1, from +x", ("theta1_0",)),
    ("theta2", "rad", "angle of joint 2, relative to link 1", ("theta2_0",)),
    ("omega1", "rad/s", "rate of joint 1", ("omega1_0",)),
    ("omega2", "rad/s", "rate of joint 2", ("omega2_0",)),
    ("x", "m", "TCP position, x", ("l1", "l2", "theta1_0", "theta2_0")),
    ("y", "m", "TCP position, y", ("l1", "l2", "theta1_0", "theta2_0")),
)


class Manipulator(ArmSlave):
    """2-link planar manipulator, FMI 2.0 co-simulation.

    Each doStep(t, h) integrates the equations of motion over [t, t + h]
    with the inputs held, in ceil(h / max_step) equal classical RK4
    substeps. Outputs are valid from initialization on.
    """

    description = ("2-link planar manipulator (uniform bars, gravity along -y): "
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
        self.arm = physics.ArmParams()
        self.state = (0.0, 0.0, 0.0, 0.0)
        self.refresh()

    STATE = ("state",)  # (theta1, theta2, omega1, omega2): the integrator's state

    def rebuild(self):
        self.arm = physics.ArmParams(self.m1, self.m2, self.l1, self.l2, self.g, self.b1, self.b2)

    def validate(self):
        for name in ("m1", "m2", "l1", "l2"):
            value = getattr(self, name)
            if not value > 0.0:
                return "%s = %r: a mass or length must be positive" % (name, value)
        for name in ("b1", "b2"):
            if getattr(self, name) < 0.0:
                return "%s = %r: friction must not be negative" % (name, getattr(self, name))
        if not self.max_step > 0.0:
            return "max_step = %r must be positive" % self.max_step
        return None

    def refresh(self):
        """Take parameters and initial state; set the outputs to it."""
        if not self._stepping:
            self.rebuild()
            self.state = (self.theta1_0, self.theta2_0, self.omega1_0, self.omega2_0)
        self._publish()
        return True

    def _publish(self):
        q1, q2, self.omega1, self.omega2 = self.state
        self.theta1, self.theta2 = q1, q2
        self.x, self.y = physics.tcp_xy(self.arm, q1, q2)

    def step(self, t, h):
        try:
            state, failure = physics.integrate(self.arm, self.state, self.tau1, self.tau2,
                                               self.tau_d1, self.tau_d2, h, self.max_step)
        except (ArithmeticError, ValueError) as exc:  # math.cos(inf) raises instead of giving NaN
            return self.fail("state became non-finite in the step from t = %.9g s (%s: %s); outputs hold "
                             "the last finite state, at the start of that step" % (t, type(exc).__name__, exc))
        self.state = state
        self._publish()
        if failure is not None:
            substep, bad = failure
            which = ", ".join("%s = %r" % (n, v) for n, v in
                              zip(("theta1", "theta2", "omega1", "omega2"), bad) if not math.isfinite(v))
            return self.fail("state became non-finite in substep %d of the step from t = %.9g s: %s; "
                             "outputs hold the last finite state" % (substep + 1, t, which))
        return True
