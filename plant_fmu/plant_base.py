"""What the plant FMUs share: the declaration of their tables, the integrator's state and the
report of a step that failed.

plant_fmu.manipulator (2 links) and plant_fmu.manipulator3 (3 links) declare the variables of
an n-link planar arm (plant_fmu.planar), plant_fmu.ur5 the UR5's; they differ in their model
(physics.ArmParams and integrate, chain.ChainParams and integrate, spatial.integrate): the hooks
`rebuild`, `integrate` and `_publish` of PlantSlave.
"""

import math

from fmu_runtime.fmu_base import Bound, FmuSlave

# a joint's viscous friction b_i >= 0, for any joint count (a name not declared is never looked up)
FRICTION = {"b%d" % i: Bound(message="%s = %r: friction must not be negative") for i in range(1, 10)}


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
    BOUNDS = {"max_step": Bound(strict=True), **FRICTION}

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
