"""Shared base of the controller FMUs: interface, sampled-data semantics, limits, errors.

Every controller has the same inputs (measured joint state, TCP reference),
outputs (tau1, tau2, its diagnostics, a Boolean `singular`), nominal model
(m1, m2, l1, l2, g: the controller's own, independent of the plant's) and
optional torque limit tau_max. A subclass declares its GAINS, DIAGNOSTICS
and String OPTIONS, checks its gains in `validate_gains`, and implements
`evaluate` (call the law on the current inputs) and, if it integrates,
`reset_states` / `advance`.

Sampled-data semantics (SEMANTICS below, quoted in every FMU's description):
doStep(t, h) computes tau from the inputs set for time t and holds it as the
output over [t, t + h]; integral states advance by h after use (forward
Euler). Setting inputs does not change the outputs once stepping has begun
(the master reads, after doStep(t, h), the torque of the inputs at t, even
if it has already set the inputs for t + h). In initialization mode the
outputs follow the inputs and parameters at once, so after initialization
they hold the torque for the initial inputs (a Jacobi master reading them
before the first step gets a real value).
"""

from typing import NamedTuple

from plant_fmu import physics
from plant_fmu.fmu_base import ArmSlave, DefaultExperiment, attribute_setter

from . import laws, references

__all__ = ["ControllerSlave", "LawSlave", "Gain", "SEMANTICS", "INPUTS", "NOMINAL", "smc_gain_error"]


class Gain(NamedTuple):
    """A controller's tunable gain, as the FMU declares it.

    time_exponent n: to make the closed loop run a times faster (its
    response r(t) becomes r(a t)), the gain scales by a^n; every gain of a
    controller scaled so is the harness's `[controller] time_scale = a`.
    None for what time scaling leaves alone (a boundary layer's width).
    """

    name: str
    unit: str
    description: str
    start: float
    minimum: float = None        # inclusive physical lower bound, or None
    time_exponent: int = None

SEMANTICS = ("Sampled-data: doStep(t, h) computes tau from the inputs set for time t and holds it "
             "as the output over [t, t+h]; integral states advance by h after use (forward Euler); "
             "no hidden one-step delay. After initialization the outputs already hold the torque "
             "for the initial inputs.")

INPUTS = (
    ("theta1", "rad", "measured angle of joint 1, from +x"),
    ("theta2", "rad", "measured angle of joint 2, relative to link 1"),
    ("omega1", "rad/s", "measured rate of joint 1"),
    ("omega2", "rad/s", "measured rate of joint 2"),
) + references.SIGNALS
# The controller's own nominal model (thesis-notes: nominal values; no friction).
# name, unit, description, start, physical minimum (inclusive; validate refuses a zero)
NOMINAL = (
    ("m1", "kg", "nominal mass of link 1 in the controller's model (uniform bar), > 0", 1.5, 0.0),
    ("m2", "kg", "nominal mass of link 2 in the controller's model (uniform bar), > 0", 2.0, 0.0),
    ("l1", "m", "nominal length of link 1 in the controller's model, > 0", 0.1, 0.0),
    ("l2", "m", "nominal length of link 2 in the controller's model, > 0", 0.2, 0.0),
    ("g", "m/s2", "gravitational acceleration in the controller's model, along -y", 9.81, None),
)
_GUARD_TEXT = {
    laws.GUARD_JACOBIAN: "near-singular Jacobian (1/cond(J) < %g): damped least squares replaces "
                         "J^-1" % laws.RHO_MIN,
    laws.GUARD_REACH: "reference outside the reachable annulus: inverse kinematics clamped to "
                      "the nearest stretched or folded pose",
}


def smc_gain_error(lam, k, eps):
    """The sliding-mode gains' check: lam [s] > 0, k >= 0, eps >= 0; a message or None."""
    if not lam > 0.0:
        return "lam = %r must be positive" % lam
    if k < 0.0:
        return "k = %r must not be negative" % k
    if eps < 0.0:
        return "eps = %r must not be negative (0 = no boundary layer)" % eps
    return None


class LawSlave(ArmSlave):
    """What every controller FMU shares, 2-link (ControllerSlave) or N-joint (chain_base): the
    parameter checks, the report of a law that failed, the guard's warning after initialization.

    A subclass names its INPUTS (name, unit, description), its GAINS and its nominal masses and
    lengths (POSITIVE), declares its parameters with declare_parameters, and has validate_gains
    and _warn_guard.
    """

    INPUTS = ()
    POSITIVE = ()

    def declare_parameters(self, nominal):
        """Declare the controller's nominal model (name, unit, description, start, minimum each), its
        GAINS (tunable, with their time exponents) and tau_max."""
        for name, unit, text, start, minimum in nominal:
            self.declare(name, "parameter", start, unit, text, minimum=minimum)
        for gain in self.GAINS:
            self.declare(gain.name, "parameter", gain.start, gain.unit, gain.description, variability="tunable",
                         minimum=gain.minimum, time_exponent=gain.time_exponent)
        self.declare("tau_max", "parameter", 0.0, "N.m",
                     "torque limit per joint, |tau_i| <= tau_max (0 = no limit)",
                     variability="tunable", minimum=0.0)

    def validate(self):
        for name in self.POSITIVE:
            value = getattr(self, name)
            if not value > 0.0:
                return "%s = %r: a nominal mass or length must be positive" % (name, value)
        for name in ("g", "tau_max") + tuple(gain.name for gain in self.GAINS):
            value = getattr(self, name)
            if value - value != 0.0:
                return "%s = %r is not finite" % (name, value)
        if self.tau_max < 0.0:
            return "tau_max = %r must not be negative (0 = no limit)" % self.tau_max
        return self.validate_gains()

    def exit_initialization_mode(self):
        super().exit_initialization_mode()
        if self._error is None and self._flags:
            self._warn_guard(self._flags, None)

    def _inputs_text(self):
        return ", ".join("%s = %r" % (name, getattr(self, name)) for name, _, _ in self.INPUTS)

    def _law_failed(self, t, exc):
        return self.fail("%s: the law failed %s (%s: %s) for the inputs %s; outputs hold their "
                         "last finite values" % (self.instance_name, "in initialization" if t is None
                                                 else "at t = %.9g s" % t, type(exc).__name__, exc,
                                                 self._inputs_text()))


class ControllerSlave(LawSlave):
    """Base of the four controller FMUs (see the module docstring)."""

    GAINS = ()        # Gain(...): tunable Real parameters
    DIAGNOSTICS = ()  # (name, unit, description): Real outputs beside tau1, tau2
    OPTIONS = ()      # (name, start, choices, description): fixed String parameters
    INPUTS = INPUTS
    POSITIVE = ("m1", "m2", "l1", "l2")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0, step_size=1e-4)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for name, unit, text in INPUTS:
            self.declare(name, "input", 0.0, unit, text)
        self.declare("tau1", "output", 0.0, "N.m", "torque command of joint 1, held over the step")
        self.declare("tau2", "output", 0.0, "N.m", "torque command of joint 2, held over the step")
        for name, unit, text in self.DIAGNOSTICS:
            self.declare(name, "output", 0.0, unit, text)
        self.declare("singular", "output", False, None,
                     "true while the law had to guard a near-singular configuration or an "
                     "unreachable reference (finite torque, not the notes' formula)")
        self.declare_parameters(NOMINAL)
        for name, start, choices, text in self.OPTIONS:
            self.declare(name, "parameter", start, None, text, choices=choices)
        self._diag_names = tuple(d[0] for d in self.DIAGNOSTICS)
        self._store_diagnostics = attribute_setter(self._diag_names)
        self.arm = physics.ArmParams()
        self.refresh()

    # --- subclass hooks ---------------------------------------------------

    def evaluate(self):
        """The law on the current inputs: (tau1, tau2, flags, diagnostics tuple)."""
        raise NotImplementedError

    def validate_gains(self):
        """Error message for invalid gains, or None."""
        return None

    def reset_states(self):
        """Set integral states to their initial values."""

    def advance(self, h):
        """Advance integral states by h [s], using the integrands of the last evaluate."""

    # --- ArmSlave hooks ----------------------------------------------------

    STATE = ("_flags",)  # subclasses add their integral states

    def rebuild(self):
        # The nominal model is fixed: build it once, not per step.
        self.arm = physics.ArmParams(self.m1, self.m2, self.l1, self.l2, self.g)
        self.configure()

    def refresh(self):
        """Take the parameters; in initialization mode, also the outputs for the current inputs."""
        if not self._stepping:
            self.rebuild()
            self.reset_states()
            try:
                return self._publish(None)
            except Exception as exc:  # never fmi2Fatal
                return self._law_failed(None, exc)
        return True

    def configure(self):
        """Cache derived settings of fixed parameters (String options); called by refresh."""

    def step(self, t, h):
        """ArmSlave's hook: the torque of the inputs at t, then the integral states advance."""
        try:
            if not self._publish(t):
                return False
        except Exception as exc:  # e.g. math.cos(inf) after an overflow: never fmi2Fatal
            return self._law_failed(t, exc)
        self.advance(h)
        return True

    # --- internals ---------------------------------------------------------

    def _publish(self, t):
        """Evaluate the law on the current inputs; check, limit and publish the outputs.

        t = None in initialization (no warnings then: the inputs may still be
        placeholders). The hot path of doStep: no allocation beyond the law's tuples.
        """
        tau1, tau2, flags, diag = self.evaluate()
        check = tau1 + tau2 + sum(diag)   # NaN or inf if any is (or, harmlessly, at ~1e308)
        if check - check != 0.0:
            return self.fail("%s: the law gave a non-finite or overflowing result (tau1 = %r, tau2 = %r, %s) "
                             "for the inputs %s; outputs hold their last finite values"
                             % (self.instance_name, tau1, tau2,
                                ", ".join("%s = %r" % nv for nv in zip(self._diag_names, diag)),
                                self._inputs_text()))
        tmax = self.tau_max
        if tmax > 0.0 and (tau1 > tmax or tau1 < -tmax or tau2 > tmax or tau2 < -tmax):
            tau1 = tmax if tau1 > tmax else (-tmax if tau1 < -tmax else tau1)
            tau2 = tmax if tau2 > tmax else (-tmax if tau2 < -tmax else tau2)
            if t is not None:
                self.warn_once("tau_max", "%s: torque limited to tau_max = %g N.m at t = %.9g s "
                               "(first time this episode)" % (self.instance_name, tmax, t))
        self.tau1 = tau1
        self.tau2 = tau2
        self._store_diagnostics(self, diag)
        self._flags = flags
        self.singular = flags != 0
        if flags and t is not None:
            self._warn_guard(flags, t)
        return True

    def _warn_guard(self, flags, t):
        when = "after initialization" if t is None else "at t = %.9g s" % t
        for bit, text in _GUARD_TEXT.items():
            if flags & bit:
                self.warn_once(("guard", bit),
                               "%s: %s %s (theta2 = %r rad, x_ref = %r m, y_ref = %r m); "
                               "singular is true while guarding (first time this episode)"
                               % (self.instance_name, text, when, self.theta2, self.x_ref, self.y_ref))
