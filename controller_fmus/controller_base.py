"""The base of every controller FMU, for N joints: interface, sampled-data semantics, limits, errors.

A controller of an N-joint arm has the inputs theta1..thetaN [rad], omega1..omegaN
[rad/s] and the TCP reference (references.SIGNALS); the outputs tau1..tauN [N.m], its
diagnostics and a Boolean `singular`; its own nominal model m1..mN, l1..lN, g
(independent of the plant's), its tunable gains and the torque limit tau_max; all
from the tables of `variables(N, masses, lengths)`, as plant_fmu.planar.variables for the
plants. ControllerSlave declares them and does the rest: the checks, the limit, the
outputs, the reports of a law that failed and of a guard. Its subclasses per joint
count add the nominal model and how the law's result arrives: ArmControllerSlave
(here) for the 2-link arm, chain_base.ChainControllerSlave for the n-link chain. A
controller then declares its GAINS, DIAGNOSTICS and String OPTIONS, checks its gains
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
from plant_fmu import physics
from plant_fmu.planar import angle_origin

from . import implicit, laws, references

__all__ = ["ControllerSlave", "ArmControllerSlave", "Gain", "SEMANTICS", "variables", "nominal_bounds",
           "SlidingMode", "DISCRETIZATION", "SATURATION"]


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


def variables(n, masses, lengths):
    """(INPUTS, TORQUES, NOMINAL) of the controller of an n-joint arm whose nominal model has
    the masses [kg] and lengths [m] as start values.

    INPUTS: (name, unit, description), the measured joint state and the reference;
    TORQUES: (name, unit, description), the outputs tau1..taun; NOMINAL: the controller's
    own model, no friction (name, unit, description, start, physical minimum; FMI's min
    is inclusive: a zero mass or length passes it and is refused, nominal_bounds(n)).
    """
    joints = range(1, n + 1)
    inputs = (
        tuple(("theta%d" % i, "rad", "measured angle of joint %d, %s" % (i, angle_origin(i))) for i in joints)
        + tuple(("omega%d" % i, "rad/s", "measured rate of joint %d" % i) for i in joints)
        + references.SIGNALS
    )
    torques = tuple(("tau%d" % i, "N.m", "torque command of joint %d, held over the step" % i) for i in joints)
    nominal = (
        tuple(("m%d" % i, "kg", "nominal mass of link %d in the controller's model (uniform bar), > 0" % i,
               masses[i - 1], 0.0) for i in joints)
        + tuple(("l%d" % i, "m", "nominal length of link %d in the controller's model, > 0" % i,
                 lengths[i - 1], 0.0) for i in joints)
        + (("g", "m/s2", "gravitational acceleration in the controller's model, along -y", 9.81, None),)
    )
    return inputs, torques, nominal


def nominal_bounds(n):
    """How the bounds of the nominal masses and lengths of an n-joint controller are checked: each
    declared with minimum 0, each must be positive."""
    positive = Bound(strict=True, message="%s = %r: a nominal mass or length must be positive")
    return {"%s%d" % (c, i): positive for c in "ml" for i in range(1, n + 1)}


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
    GUARD_TEXT = {}          # laws.GUARD_* bit -> what the guard did, for its warning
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


class ArmControllerSlave(ControllerSlave):
    """Base of the 2-link arm's controller FMUs (CvSmc, RvSmc, Sfc, Pid).

    Their laws (laws.py) take physics.ArmParams and give the torques as two scalars:
    `evaluate` returns (tau1, tau2, flags, diagnostics tuple), and _publish takes
    them without building a tuple (the hot path of doStep).
    """

    # docs/models.md, The 2-link controllers: Nominal model (nominal masses and lengths, defaults those of the plant)
    INPUTS, TORQUES, NOMINAL = variables(2, (1.5, 2.0), (0.1, 0.2))
    BOUNDS = nominal_bounds(2)
    GUARD_TEXT = {
        laws.GUARD_JACOBIAN: "near-singular Jacobian (1/cond(J) < %g): damped least squares replaces "
                             "J^-1" % laws.RHO_MIN,
        laws.GUARD_REACH: "reference outside the reachable annulus: inverse kinematics clamped to "
                          "the nearest stretched or folded pose",
    }
    POSE = ("theta2",)            # the elbow angle decides the 2-link arm's singularity
    FORMULA = "the law's formula"  # docs/models.md, The 2-link controllers: Guards (with the flags clear, each law is its formula)

    def nominal_model(self):
        return physics.ArmParams(self.m1, self.m2, self.l1, self.l2, self.g)

    def evaluate(self):
        """The law on the current inputs: (tau1, tau2, flags, diagnostics tuple)."""
        raise NotImplementedError

    def _publish(self, t):
        # ControllerSlave._publish for two scalar torques: no allocation beyond the law's tuples
        tau1, tau2, flags, diag = self.evaluate()
        check = tau1 + tau2 + sum(diag)   # NaN or inf if any is (or, harmlessly, at ~1e308)
        if check - check != 0.0:
            return self._non_finite((tau1, tau2), diag)
        tmax = self.tau_max
        if tmax > 0.0 and (tau1 > tmax or tau1 < -tmax or tau2 > tmax or tau2 < -tmax):
            tau1 = tmax if tau1 > tmax else (-tmax if tau1 < -tmax else tau1)
            tau2 = tmax if tau2 > tmax else (-tmax if tau2 < -tmax else tau2)
            self._limited(t)
        self.tau1 = tau1
        self.tau2 = tau2
        self._store_diagnostics(self, diag)
        self._flags = flags
        self.singular = flags != 0
        if flags and t is not None:
            self._warn_guard(flags, t)
        return True


# docs/models.md, "Implicit sliding modes": the sliding-mode controllers' String options and delay
DISCRETIZATION = ("discretization", "explicit", implicit.DISCRETIZATIONS,
                  "discretisation of the switching term: explicit (the sampled sign, as in the thesis) or "
                  "implicit (backward Euler: each doStep(t, h) the switching value that puts the predicted "
                  "sigma of the next sample on the surface, saturated; docs/models.md, Implicit sliding modes)")
SATURATION = ("saturation", "clip", implicit.SATURATIONS,
              "how the implicit law meets tau_max: clip (its torque clipped per joint) or bounded (where clipping "
              "would act, the torque in the box |tau_i| <= tau_max that brings the predicted sigma nearest the "
              "surface by the nominal model; docs/models.md, Implicit sliding modes, Within the bound)")
DELAY = ("delay", 0, "known loop delay in controller samples between a measurement and its torque taking "
                     "effect, >= 0: the implicit law predicts sigma through the nominal model over the torques "
                     "already sent after tau_max (0 = none; unused by the explicit law)", 0)


class SlidingMode:
    """Mixin of the sliding-mode FMUs (before their ControllerSlave base): the options `discretization`,
    `saturation`, `delay` and the line of torques sent after the limit (`_sent`, oldest first; None until
    the first doStep fills it with the torque of initialization, which a delayed actuator holds at first)."""

    INTEGERS = (DELAY,)
    STATE = ("_sent",)
    # docs/models.md, The 2-link controllers: lam [s] > 0 (declared with minimum 0), k >= 0, eps >= 0
    BOUNDS = {"lam": Bound(strict=True), "eps": Bound(message="%s = %r must not be negative (0 = no boundary layer)")}

    def rules(self):
        """The options' rules, of the gains and options together: a message or None."""
        if self.discretization == "implicit" and self.eps != 0.0:
            return ("eps = %r: the implicit law has no boundary layer (set eps = 0 with "
                    "discretization = implicit)" % self.eps)
        if self.saturation == "bounded" and self.discretization != "implicit":
            return ("saturation = \"bounded\": only the implicit law solves its step within tau_max "
                    "(set discretization = implicit, or saturation = clip)")
        return None

    def configure(self):
        self._implicit = self.discretization == "implicit"
        self._bounded = self.saturation == "bounded"

    def reset_states(self):
        self._sent = None

    def sent_torques(self):
        """The torques already sent after the limit and not yet acting, oldest first (delay of them)."""
        if self._sent is None:
            line = (tuple(getattr(self, name) for name in self._tau_names),) * self.delay
            if self._h > 0.0:    # the first doStep: the outputs hold the torque of initialization
                self._sent = line
            return line
        return self._sent

    def within_bound(self, tau, step):
        """tau, or with saturation = bounded where tau leaves |tau_i| <= tau_max, box_step's for step = (s, B)."""
        tmax = self.tau_max
        if not (self._bounded and tmax > 0.0 and any(v > tmax or v < -tmax for v in tau)):
            return tau
        return implicit.box_step(step[0], step[1], tmax, tuple(min(max(v, -tmax), tmax) for v in tau))

    def advance(self, h):
        if self._implicit:
            self._sent = implicit.delay_push(self._sent, tuple(getattr(self, name) for name in self._tau_names))
