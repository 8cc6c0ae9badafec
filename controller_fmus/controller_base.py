"""The base of every controller FMU, for N joints: interface, sampled-data semantics, limits, errors.

A controller of an N-joint arm has the inputs theta1..thetaN [rad], omega1..omegaN
[rad/s] and the reference (a planar arm's: references.SIGNALS); the outputs tau1..tauN [N.m], its
diagnostics and a Boolean `singular`; its own nominal model m1..mN, l1..lN, g
(independent of the plant's), its tunable gains and the torque limit tau_max; all
from its tables (a planar arm's: planar_base.variables(N, masses, lengths), as
plant_fmu.planar.variables for the plants; the UR5's: spatial_base.spatial_variables).
ControllerSlave declares them and does the rest: the checks, the limit, the
outputs, the reports of a law that failed and of a guard. Its subclasses per arm
add the nominal model and how the law's result arrives: planar_base.ArmControllerSlave
for the 2-link arm, chain_base.ChainControllerSlave for the n-link chain,
spatial_base.SpatialControllerSlave for the UR5. A controller then declares its GAINS, DIAGNOSTICS and String OPTIONS, checks its gains
in `rules` (beyond the bounds the base checks) and implements `evaluate` (the law on the current inputs) and,
if it integrates, `reset_states` / `advance`.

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

from fmu_runtime.fmu_base import Bound, DefaultExperiment, FmuSlave, attribute_setter

__all__ = ["ControllerSlave", "Gain", "SEMANTICS"]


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


class ControllerSlave(FmuSlave):
    """Base of the controller FMUs (see the module docstring).

    A subclass per joint count sets the tables (INPUTS, TORQUES, NOMINAL from `variables`),
    what the guard's warnings say (GUARD_TEXT, POSE, FORMULA) and `nominal_model`; a
    controller sets GAINS, DIAGNOSTICS, OPTIONS and the hooks below.
    """

    INPUTS = TORQUES = NOMINAL = ()
    INPUT_STARTS = {}        # an input's start value where it is not 0.0
    GAINS = ()               # Gain(...): tunable Real parameters
    DIAGNOSTICS = ()         # (name, unit, description): Real outputs beside the torques
    SHARED_DIAGNOSTICS = ()  # the same, after DIAGNOSTICS: those of every controller of this joint count
    OPTIONS = ()             # (name, start, choices, description): fixed String parameters
    INTEGERS = ()            # (name, start, description, minimum): fixed Integer parameters
    GUARD_TEXT = {}          # guards.GUARD_* bit -> what the guard did, for its warning
    POSE = ()                # the joint angles a guard's warning quotes
    FORMULA = "the formula"  # what `singular` says the torque departs from
    BOUNDS = {"tau_max": Bound(message="%s = %r must not be negative (0 = no limit)")}
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0, step_size=1e-4)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for name, unit, text in self.INPUTS:
            self.declare(name, "input", self.INPUT_STARTS.get(name, 0.0), unit, text)
        diagnostics = self.DIAGNOSTICS + self.SHARED_DIAGNOSTICS
        for name, unit, text in self.TORQUES + diagnostics:
            self.declare(name, "output", 0.0, unit, text)
        self.declare("singular", "output", False, None,
                     "true while the law had to guard a near-singular configuration or an "
                     "unreachable reference (finite torque, not %s)" % self.FORMULA)
        for name, unit, text, start, minimum in self.NOMINAL:
            self.declare(name, "parameter", start, unit, text, minimum=minimum)
        for gain in self.GAINS:
            self.declare(gain.name, "parameter", gain.start, gain.unit, gain.description, variability="tunable",
                         minimum=gain.minimum, time_exponent=gain.time_exponent)
        self.declare_limits()
        for name, start, choices, text in self.OPTIONS:
            self.declare(name, "parameter", start, None, text, choices=choices)
        for name, start, text, minimum in self.INTEGERS:
            self.declare(name, "parameter", start, None, text, minimum=minimum)
        self._h = 0.0            # the step of the doStep being taken, s (0 in initialization)
        self._tau_names = tuple(t[0] for t in self.TORQUES)
        self._diag_names = tuple(d[0] for d in diagnostics)
        self._store_taus = attribute_setter(self._tau_names)
        self._store_diagnostics = attribute_setter(self._diag_names)
        self._flags = 0
        self.parameters_changed()

    # --- hooks ----------------------------------------------------------------

    def declare_limits(self):
        """Declare the torque limit (between the gains and the options): one tau_max for all joints."""
        self.declare("tau_max", "parameter", 0.0, "N.m",
                     "torque limit per joint, |tau_i| <= tau_max (0 = no limit)",
                     variability="tunable", minimum=0.0)

    def nominal_model(self):
        """The law's nominal model from the parameters (physics.ArmParams or ChainParams)."""
        raise NotImplementedError

    def evaluate(self):
        """The law on the current inputs: (tau N-tuple, flags, diagnostics tuple)."""
        raise NotImplementedError

    def configure(self):
        """Cache derived settings of fixed parameters (String options); called by rebuild."""

    def reset_states(self):
        """Set integral states to their initial values."""

    def advance(self, h):
        """Advance integral states by h [s], using the integrands of the last evaluate."""

    # --- FmuSlave hooks ---------------------------------------------------------

    STATE = ("_flags",)  # subclasses add their integral states

    def rebuild(self):
        # The nominal model is fixed: build it once, not per step.
        self.model = self.nominal_model()
        self.configure()

    def refresh(self):
        """Take the parameters; in initialization mode, also the outputs for the current inputs."""
        if not self._stepping:
            self._h = 0.0
            self.reset_states()
            try:
                return self._publish(None)
            except Exception as exc:  # never fmi2Fatal
                return self._law_failed(None, exc)
        return True

    def exit_initialization_mode(self):
        super().exit_initialization_mode()
        if self._error is None and self._flags:
            self._warn_guard(self._flags, None)

    def step(self, t, h):
        """FmuSlave's hook: the torque of the inputs at t, then the integral states advance."""
        self._h = h
        try:
            if not self._publish(t):
                return False
        except Exception as exc:  # e.g. math.cos(inf) after an overflow: never fmi2Fatal
            return self._law_failed(t, exc)
        self.advance(h)
        return True

    # --- the outputs ------------------------------------------------------------

    def _publish(self, t):
        """Evaluate the law on the current inputs; check, limit and publish the outputs.

        t = None in initialization (no warnings then: the inputs may still be placeholders).
        """
        tau, flags, diag = self.evaluate()
        check = sum(tau) + sum(diag)   # NaN or inf if any is (or, harmlessly, at ~1e308)
        if check - check != 0.0:
            return self._non_finite(tau, diag)
        tau = self.limit(tau, t)
        self._store_taus(self, tau)
        return self._published(diag, flags, t)

    def _published(self, diag, flags, t):
        """After the torques: the diagnostics and the guard flags published, a guard warned of; True."""
        self._store_diagnostics(self, diag)
        self._flags = flags
        self.singular = flags != 0
        if flags and t is not None:
            self._warn_guard(flags, t)
        return True

    def _non_finite(self, tau, diag):
        return self.fail("%s: the law gave a non-finite or overflowing result (%s, %s) for the inputs %s; "
                         "outputs hold their last finite values"
                         % (self.instance_name, ", ".join("%s = %r" % nv for nv in zip(self._tau_names, tau)),
                            ", ".join("%s = %r" % nv for nv in zip(self._diag_names, diag)),
                            self._inputs_text()))

    def limit(self, tau, t):
        """tau clipped to [-tau_max, tau_max] (tau_max = 0: unclipped), with a warning once."""
        tmax = self.tau_max
        if tmax > 0.0 and any(v > tmax or v < -tmax for v in tau):
            tau = tuple(tmax if v > tmax else (-tmax if v < -tmax else v) for v in tau)
            self._limited(t)
        return tau

    def _limited(self, t):
        if t is not None:
            self.warn_once("tau_max", "%s: torque limited to tau_max = %g N.m at t = %.9g s "
                           "(first time this episode)" % (self.instance_name, self.tau_max, t))

    def _warn_guard(self, flags, t):
        when = "after initialization" if t is None else "at t = %.9g s" % t
        pose = ", ".join("%s = %r rad" % (name, getattr(self, name)) for name in self.POSE)
        for bit, text in self.GUARD_TEXT.items():
            if flags & bit:
                self.warn_once(("guard", bit),
                               "%s: %s %s (%s, %s); singular is true while guarding (first time this episode)"
                               % (self.instance_name, text, when, pose, self.reference_text()))

    def reference_text(self):
        """The reference point, as a guard's warning quotes it."""
        return "x_ref = %r m, y_ref = %r m" % (self.x_ref, self.y_ref)

    def _inputs_text(self):
        return ", ".join("%s = %r" % (name, getattr(self, name)) for name, _, _ in self.INPUTS)

    def _law_failed(self, t, exc):
        return self.fail("%s: the law failed %s (%s: %s) for the inputs %s; outputs hold their "
                         "last finite values" % (self.instance_name, "in initialization" if t is None
                                                 else "at t = %.9g s" % t, type(exc).__name__, exc,
                                                 self._inputs_text()))
