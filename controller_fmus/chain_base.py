"""Base of the n-joint controller FMUs (issue 12): controller_base.py's interface for N joints.

Inputs theta1..thetaN [rad], omega1..omegaN [rad/s] and the TCP reference
(references.SIGNALS); outputs tau1..tauN [N.m], the subclass's DIAGNOSTICS,
`null_speed` (the self-motion's joint speed |N w|) and a Boolean `singular`;
the controller's own nominal model m1..mN, l1..lN, g (defaults: the 3-link plant's, chain.THREE_LINK_MASSES and _LENGTHS); tunable GAINS
(controller_base.Gain, with their time exponents) and tau_max. Sampled-data
semantics, validation, torque limit, error and guard reporting are the
2-link controllers' (controller_base.ControllerSlave, SEMANTICS), for N
torques; the parameter checks and the law's failure report are theirs
(controller_base.LawSlave). A subclass declares GAINS and DIAGNOSTICS, checks its gains in
`validate_gains` and implements `evaluate` (the law on the current inputs:
(tau n-tuple, flags, diagnostics tuple)).
"""

import operator

from plant_fmu import chain
from plant_fmu.fmu_base import DefaultExperiment, angle_origin, attribute_setter

from . import laws, laws_chain, references
from .controller_base import SEMANTICS, Gain, LawSlave, smc_gain_error

__all__ = ["ChainControllerSlave", "Gain", "SEMANTICS", "smc_gain_error", "N", "JOINTS",
           "INPUTS", "NOMINAL"]

N = 3
JOINTS = tuple(range(1, N + 1))
MASSES, LENGTHS = chain.THREE_LINK_MASSES, chain.THREE_LINK_LENGTHS  # the 3-link plant's defaults


INPUTS = (
    tuple(("theta%d" % i, "rad", "measured angle of joint %d, %s" % (i, angle_origin(i))) for i in JOINTS)
    + tuple(("omega%d" % i, "rad/s", "measured rate of joint %d" % i) for i in JOINTS)
    + references.SIGNALS
)
# The controller's own nominal model (no friction); defaults = the 3-link plant's.
# name, unit, description, start, physical minimum (inclusive; validate refuses a zero)
NOMINAL = (
    tuple(("m%d" % i, "kg", "nominal mass of link %d in the controller's model (uniform bar), > 0" % i,
           MASSES[i - 1], 0.0) for i in JOINTS)
    + tuple(("l%d" % i, "m", "nominal length of link %d in the controller's model, > 0" % i,
             LENGTHS[i - 1], 0.0) for i in JOINTS)
    + (("g", "m/s2", "gravitational acceleration in the controller's model, along -y", 9.81, None),)
)
# A diagnostic of every N-joint controller: how fast the arm moves in its self-motion.
NULL_SPEED = ("null_speed", "rad/s", "|N w|, the 2-norm of the self-motion part of the measured joint "
                                     "rates (N = I - J+ J of the nominal chain): joint speed that leaves the TCP still")
_THETAS = tuple("theta%d" % i for i in JOINTS)
_OMEGAS = tuple("omega%d" % i for i in JOINTS)
_TAUS = tuple("tau%d" % i for i in JOINTS)
_GUARD_TEXT = {
    laws.GUARD_JACOBIAN: "near-singular Jacobian (1/cond(J) < %g): damped least squares replaces "
                         "the pseudo-inverse J+" % laws.RHO_MIN,
    laws.GUARD_REACH: "reference outside the reachable annulus of the nominal chain",
}


class ChainControllerSlave(LawSlave):
    """Base of the N-joint controller FMUs (see the module docstring)."""

    GAINS = ()        # Gain(...): tunable Real parameters
    DIAGNOSTICS = ()  # (name, unit, description): Real outputs beside tau1..tauN
    INPUTS = INPUTS
    POSITIVE = tuple("m%d" % i for i in JOINTS) + tuple("l%d" % i for i in JOINTS)
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0, step_size=1e-4)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for name, unit, text in INPUTS:
            self.declare(name, "input", 0.0, unit, text)
        for i in JOINTS:
            self.declare("tau%d" % i, "output", 0.0, "N.m", "torque command of joint %d, held over the step" % i)
        for name, unit, text in self.DIAGNOSTICS + (NULL_SPEED,):
            self.declare(name, "output", 0.0, unit, text)
        self.declare("singular", "output", False, None,
                     "true while the law had to guard a near-singular configuration or an "
                     "unreachable reference (finite torque, not the formula)")
        self.declare_parameters(NOMINAL)
        self._diag_names = tuple(d[0] for d in self.DIAGNOSTICS + (NULL_SPEED,))
        self._store_diagnostics = attribute_setter(self._diag_names)
        self._store_taus = attribute_setter(_TAUS)
        self._get_q = operator.attrgetter(*_THETAS)
        self._get_w = operator.attrgetter(*_OMEGAS)
        self._flags = 0
        self.chain = chain.ChainParams(MASSES, LENGTHS)
        self.refresh()

    # --- subclass hooks ---------------------------------------------------

    def evaluate(self):
        """The law on the current inputs: (tau n-tuple, flags, diagnostics tuple)."""
        raise NotImplementedError

    def validate_gains(self):
        """Error message for invalid gains, or None: the sliding-mode gains lam, k, eps and the
        null-space damping d_null that both 3-joint laws have."""
        if self.d_null < 0.0:
            return "d_null = %r must not be negative (0 = no null-space damping)" % self.d_null
        return smc_gain_error(self.lam, self.k, self.eps)

    def measured(self):
        """(q, w): the measured joint angles and rates as N-tuples."""
        return self._get_q(self), self._get_w(self)

    # --- ArmSlave hooks ----------------------------------------------------

    STATE = ("_flags",)

    def rebuild(self):
        # The nominal model is fixed: build it once, not per step.
        self.chain = chain.ChainParams(tuple(getattr(self, "m%d" % i) for i in JOINTS),
                                         tuple(getattr(self, "l%d" % i) for i in JOINTS), self.g)

    def refresh(self):
        """Take the parameters; in initialization mode, also the outputs for the current inputs."""
        if not self._stepping:
            self.rebuild()
            try:
                return self._publish(None)
            except Exception as exc:  # never fmi2Fatal
                return self._law_failed(None, exc)
        return True

    def step(self, t, h):
        """ArmSlave's hook: the torque of the inputs at t (no integral states here)."""
        try:
            return self._publish(t)
        except Exception as exc:  # e.g. math.cos(inf) after an overflow: never fmi2Fatal
            return self._law_failed(t, exc)

    # --- internals ---------------------------------------------------------

    def _publish(self, t):
        """Evaluate the law on the current inputs; check, limit and publish the outputs."""
        tau, flags, diag = self.evaluate()
        diag += (laws_chain.null_speed(self.chain, *self.measured()),)
        check = sum(tau) + sum(diag)   # NaN or inf if any is (or, harmlessly, at ~1e308)
        if check - check != 0.0:
            return self.fail("%s: the law gave a non-finite or overflowing result (%s, %s) for the inputs %s; "
                             "outputs hold their last finite values"
                             % (self.instance_name, ", ".join("%s = %r" % nv for nv in zip(_TAUS, tau)),
                                ", ".join("%s = %r" % nv for nv in zip(self._diag_names, diag)),
                                self._inputs_text()))
        tmax = self.tau_max
        if tmax > 0.0 and any(v > tmax or v < -tmax for v in tau):
            tau = tuple(tmax if v > tmax else (-tmax if v < -tmax else v) for v in tau)
            if t is not None:
                self.warn_once("tau_max", "%s: torque limited to tau_max = %g N.m at t = %.9g s "
                               "(first time this episode)" % (self.instance_name, tmax, t))
        self._store_taus(self, tau)
        self._store_diagnostics(self, diag)
        self._flags = flags
        self.singular = flags != 0
        if flags and t is not None:
            self._warn_guard(flags, t)
        return True

    def _warn_guard(self, flags, t):
        when = "after initialization" if t is None else "at t = %.9g s" % t
        pose = ", ".join("%s = %r rad" % (n, getattr(self, n)) for n in _THETAS)
        for bit, text in _GUARD_TEXT.items():
            if flags & bit:
                self.warn_once(("guard", bit),
                               "%s: %s %s (%s, x_ref = %r m, y_ref = %r m); "
                               "singular is true while guarding (first time this episode)"
                               % (self.instance_name, text, when, pose, self.x_ref, self.y_ref))
