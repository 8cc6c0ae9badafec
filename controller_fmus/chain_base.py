"""Base of the n-joint chain's controller FMUs (CvSmc3, RvSmc3): controller_base.ControllerSlave for N joints.

The tables are planar_base.variables(N, ...) with the 3-link plant's nominal model
(chain.THREE_LINK_MASSES and _LENGTHS); beside a controller's DIAGNOSTICS every one
outputs `null_speed`, the self-motion's joint speed |N w| (docs/models.md, "Pseudo-inverse
and null space"). A controller declares GAINS (lam, k, eps and d_null, checked here) and
DIAGNOSTICS and implements `law(q, w)`: (tau N-tuple, flags, diagnostics tuple) of the
measured joint angles and rates.
"""

import operator

from fmu_runtime.fmu_base import Bound
from plant_fmu import chain

from . import laws, laws_chain
from .controller_base import ControllerSlave
from .planar_base import DISCRETIZATION, SATURATION, SlidingMode, nominal_bounds, variables

__all__ = ["ChainControllerSlave", "N", "JOINTS", "MASSES", "LENGTHS", "NULL_SPEED"]

N = 3
JOINTS = tuple(range(1, N + 1))
MASSES, LENGTHS = chain.THREE_LINK_MASSES, chain.THREE_LINK_LENGTHS  # the 3-link plant's defaults

# A diagnostic of every N-joint controller: how fast the arm moves in its self-motion.
NULL_SPEED = ("null_speed", "rad/s", "|N w|, the 2-norm of the self-motion part of the measured joint "
                                     "rates (N = I - J+ J of the nominal chain): joint speed that leaves the TCP still")


class ChainControllerSlave(SlidingMode, ControllerSlave):
    """Base of the N-joint controller FMUs (see the module docstring); both are sliding-mode
    laws, with the options `discretization` and `delay` (planar_base.SlidingMode)."""

    INPUTS, TORQUES, NOMINAL = variables(N, MASSES, LENGTHS)
    SHARED_DIAGNOSTICS = (NULL_SPEED,)
    OPTIONS = (DISCRETIZATION, SATURATION)
    STATE = ControllerSlave.STATE + SlidingMode.STATE
    BOUNDS = {**nominal_bounds(N),
              "d_null": Bound(message="%s = %r must not be negative (0 = no null-space damping)")}
    GUARD_TEXT = {
        laws.GUARD_JACOBIAN: "near-singular Jacobian (1/cond(J) < %g): damped least squares replaces "
                             "the pseudo-inverse J+" % laws.RHO_MIN,
        laws.GUARD_REACH: "reference outside the reachable annulus of the nominal chain",
    }
    POSE = tuple("theta%d" % i for i in JOINTS)

    _get_q = operator.attrgetter(*POSE)
    _get_w = operator.attrgetter(*("omega%d" % i for i in JOINTS))

    def law(self, q, w):
        """The law of the joint angles q [rad] and rates w [rad/s] (N-tuples) and the current
        reference: (tau N-tuple, flags, diagnostics tuple)."""
        raise NotImplementedError

    def nominal_model(self):
        return chain.ChainParams(tuple(getattr(self, "m%d" % i) for i in JOINTS),
                                   tuple(getattr(self, "l%d" % i) for i in JOINTS), self.g)

    def evaluate(self):
        q, w = self._get_q(self), self._get_w(self)
        tau, flags, diag = self.law(q, w)
        return tau, flags, diag + (laws_chain.null_speed(self.model, q, w),)
