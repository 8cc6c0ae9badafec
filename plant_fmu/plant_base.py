"""What the plant FMUs share: the variables of an n-link planar arm, their checks, the
integrator's state and the report of a step that failed.

plant_fmu.manipulator (2 links) and plant_fmu.manipulator3 (3 links) declare the same
variables for their number of joints, from `variables`, and differ only in their model
(physics.ArmParams and integrate, chain.ChainParams and integrate): the hooks
`rebuild`, `integrate` and `_publish` of PlantSlave.
"""

import math

from fmu_runtime.fmu_base import Bound, FmuSlave

_EOM = "(EOM: M qdd + C w + b w + G + tau_d = tau)"


def angle_origin(joint):
    """What a planar arm's joint `joint`'s angle (1-based) is measured from, for variable descriptions."""
    return "from +x" if joint == 1 else "relative to link %d" % (joint - 1)


def variables(n, masses, lengths):
    """(PHYSICAL, INITIAL_STATE, INPUTS, OUTPUTS, STATE_NAMES) of an n-link plant with nominal masses [kg]
    and lengths [m].

    PHYSICAL, INITIAL_STATE: (name, unit, description, start, physical minimum; FMI's min is
    inclusive: a zero mass or length passes it and is refused by validate); INPUTS: (name, unit,
    description); OUTPUTS: (name, unit, description, what its initial value depends on).
    """
    joints = range(1, n + 1)
    physical = (
        tuple(("m%d" % i, "kg", "mass of link %d (uniform bar), > 0" % i, masses[i - 1], 0.0) for i in joints)
        + tuple(("l%d" % i, "m", "length of link %d, > 0" % i, lengths[i - 1], 0.0) for i in joints)
        + (("g", "m/s2", "gravitational acceleration, along -y", 9.81, None),)
        + tuple(("b%d" % i, "N.m.s/rad", "viscous friction of joint %d" % i, 0.0, 0.0) for i in joints)
    )
    initial_state = (
        tuple(("theta%d_0" % i, "rad", "initial angle of joint %d, %s" % (i, angle_origin(i)), 0.0, None)
              for i in joints)
        + tuple(("omega%d_0" % i, "rad/s", "initial rate of joint %d" % i, 0.0, None) for i in joints)
    )
    inputs = (
        tuple(("tau%d" % i, "N.m", "actuator torque at joint %d" % i) for i in joints)
        + tuple(("tau_d%d" % i, "N.m", "disturbance torque at joint %d %s" % (i, _EOM)) for i in joints)
    )
    state_names = tuple("theta%d" % i for i in joints) + tuple("omega%d" % i for i in joints)
    tcp_depends = tuple("l%d" % i for i in joints) + tuple("theta%d_0" % i for i in joints)
    outputs = (
        tuple(("theta%d" % i, "rad", "angle of joint %d, %s" % (i, angle_origin(i)), ("theta%d_0" % i,))
              for i in joints)
        + tuple(("omega%d" % i, "rad/s", "rate of joint %d" % i, ("omega%d_0" % i,)) for i in joints)
        + (("x", "m", "TCP position, x", tcp_depends),
           ("y", "m", "TCP position, y", tcp_depends))
    )
    return physical, initial_state, inputs, outputs, state_names


FRICTION = Bound(message="%s = %r: friction must not be negative")


def bounds(n):
    """How the bounds of an n-link plant's masses, lengths and friction are checked: a mass or
    a length is declared with minimum 0 and must be positive."""
    joints = range(1, n + 1)
    positive = Bound(strict=True, message="%s = %r: a mass or length must be positive")
    return {**{"%s%d" % (c, i): positive for c in "ml" for i in joints},
            **{"b%d" % i: FRICTION for i in joints}}


class PlantSlave(FmuSlave):
    """Base of the plant FMUs: the variables of `variables(N, ...)`, declared; validation; the
    integrator's state (theta1..thetaN, omega1..omegaN) from the initial-state parameters; a step
    that reports a non-finite state by name and holds the last finite one.

    A subclass sets N, the tables and BOUNDS, and implements rebuild (the model from the parameters),
    integrate(h) -> (state, failure) as physics.integrate / chain.integrate, and _publish (the
    outputs from self.state).
    """

    N = 0
    PHYSICAL = INITIAL_STATE = INPUTS = OUTPUTS = STATE_NAMES = ()
    STATE = ("state",)  # (theta1..thetaN, omega1..omegaN): the integrator's state
    MAX_STEP = 1e-4     # s: max_step's start value
    BOUNDS = {"max_step": Bound(strict=True)}

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for name, unit, text, start, minimum in self.PHYSICAL + self.INITIAL_STATE:
            self.declare(name, "parameter", start, unit, text, minimum=minimum)
        self.declare("max_step", "parameter", self.MAX_STEP, "s", "largest internal RK4 substep, > 0",
                     variability="tunable", minimum=0.0)
        for name, unit, text in self.INPUTS:
            self.declare(name, "input", 0.0, unit, text)
        for name, unit, text, depends in self.OUTPUTS:
            self.declare(name, "output", 0.0, unit, text, depends=depends)
        self.state = (0.0,) * (2 * self.N)
        self.parameters_changed()

    def refresh(self):
        """Take parameters and initial state; set the outputs to it."""
        if not self._stepping:
            self.state = tuple(getattr(self, name + "_0") for name in self.STATE_NAMES)
        self._publish()
        return True

    def step(self, t, h):
        try:
            state, failure = self.integrate(h)
        except (ArithmeticError, ValueError) as exc:  # math.cos(inf) raises instead of giving NaN
            return self.fail("state became non-finite in the step from t = %.9g s (%s: %s); outputs hold "
                             "the last finite state, at the start of that step" % (t, type(exc).__name__, exc))
        self.state = state
        self._publish()
        if failure is not None:
            substep, bad = failure
            which = ", ".join("%s = %r" % (n, v) for n, v in zip(self.STATE_NAMES, bad) if not math.isfinite(v))
            return self.fail("state became non-finite in substep %d of the step from t = %.9g s: %s; "
                             "outputs hold the last finite state" % (substep + 1, t, which))
        return True
