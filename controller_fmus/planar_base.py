"""What the planar arms' controllers share (the 2-link arm's CvSmc, RvSmc, Sfc, Pid and the
n-link chain's CvSmc3, RvSmc3): their variable tables, the 2-link base ArmControllerSlave and the
sliding modes' options (SlidingMode), all on controller_base.ControllerSlave.

Apart from controller_base so that a spatial controller, on ControllerSlave too, ships no planar
law or model.
"""

from fmu_runtime.fmu_base import Bound
from plant_fmu import physics
from plant_fmu.planar import angle_origin

from . import implicit, laws, references
from .controller_base import ControllerSlave

__all__ = ["ArmControllerSlave", "variables", "nominal_bounds", "SlidingMode", "DISCRETIZATION", "SATURATION",
           "DELAY"]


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
        return self._published(diag, flags, t)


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
