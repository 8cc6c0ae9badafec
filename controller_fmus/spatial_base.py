"""The base of the spatial controller FMUs (QuatSmc, RvSmc6) of the 6-joint UR5.

Beside controller_base.ControllerSlave's machinery (sampled-data semantics,
the checks, the outputs, the reports of a failed law and of a guard, the FMU
state), a spatial controller has: the inputs theta1..theta6 [rad],
omega1..omega6 [rad/s] and the pose reference (pose_references.SPATIAL_SIGNALS, handed
to the law as a pose_references.PoseReference);
the outputs tau1..tau6 [N.m], laws_spatial.DIAGNOSTICS and `singular`; its
nominal model, the UR5 of plant_fmu.ur5_model with the parameters g and
payload; a torque limit per joint, tau_max1..tau_max6 (defaults the UR5's
effort limits); and the orientation sign s (docs/models.md, "The quaternion
CV-SMC"), FMU state: set from the initial inputs, then carried from sample
to sample. A controller sets GAINS (in the order its law takes them) and LAW
(laws_spatial.quat_smc or rv_smc6).

The same class serves an arm of any chain table (plant_fmu.chain_table): arm_attributes(table)
gives the class attributes that depend on the arm (N, the variables, the limits' defaults, the
nominal model from the table), which controller_fmus.arm_smc sets on a subclass of a
controller; the UR5's controllers are the case N = 6 with the UR5's own tables.
"""

import operator

from fmu_runtime.fmu_base import Bound
from plant_fmu import chain_table, ur5_model

from . import guards, laws_spatial
from .controller_base import ControllerSlave
from .pose_references import SPATIAL_SIGNALS, PoseReference

__all__ = ["SpatialControllerSlave", "N", "JOINTS", "spatial_variables", "arm_variables", "arm_attributes"]

N = 6
JOINTS = tuple(range(1, N + 1))


def spatial_variables():
    """(INPUTS, TORQUES, NOMINAL) of a spatial controller, as planar_base.variables."""
    inputs = (tuple(("theta%d" % i, "rad", "measured angle of joint %d" % i) for i in JOINTS)
              + tuple(("omega%d" % i, "rad/s", "measured rate of joint %d" % i) for i in JOINTS)
              + SPATIAL_SIGNALS)
    torques = tuple(("tau%d" % i, "N.m", "torque command of joint %d, held over the step" % i) for i in JOINTS)
    nominal = (("g", "m/s2", "gravitational acceleration in the controller's model, along -z", 9.81, None),
               ("payload", "kg", "point mass at the tool point in the controller's model, >= 0", 0.0, 0.0))
    return inputs, torques, nominal


def arm_variables(table):
    """(INPUTS, TORQUES, NOMINAL) of a spatial controller of the chain table's arm: spatial_variables'
    names for its n joints, each joint's units (rad or m, rad/s or m/s, N.m or N) and name."""
    names = chain_table.joint_names(table)
    prismatic = chain_table.is_prismatic(table)
    joints = range(1, len(names) + 1)
    units = [("m", "m/s", "N", "position", "force") if p else ("rad", "rad/s", "N.m", "angle", "torque")
             for p in prismatic]
    inputs = (tuple(("theta%d" % i, units[i - 1][0], "measured %s of joint %d (%s)" % (units[i - 1][3], i, names[i - 1]))
                    for i in joints)
              + tuple(("omega%d" % i, units[i - 1][1], "measured rate of joint %d (%s)" % (i, names[i - 1]))
                      for i in joints)
              + SPATIAL_SIGNALS)
    torques = tuple(("tau%d" % i, units[i - 1][2], "%s command of joint %d (%s), held over the step"
                     % (units[i - 1][4], i, names[i - 1])) for i in joints)
    _, _, nominal = spatial_variables()
    return inputs, torques, nominal


def _limit_bounds(names):
    return {name: Bound(message="%s = %r must not be negative (0 = no limit)") for name in names}


def _table_model(self):
    """The nominal model of a table's arm: chain_table.chain with the parameters g and payload."""
    return chain_table.chain(self.TABLE, g=self.g, payload=self.payload)


def arm_attributes(table):
    """The class attributes of a spatial controller for the chain table's arm (checked): N, the
    variables, POSE and the getters, the torque limits' names, defaults (the table's effort limits,
    0 = no limit where it gives none) and units, TABLE and the nominal model from it."""
    chain_table.check(table)
    inputs, torques, nominal = arm_variables(table)
    n = len(torques)
    joints = range(1, n + 1)
    limit_names = tuple("tau_max%d" % i for i in joints)
    efforts = chain_table.effort_limits(table)
    units = tuple(unit for _, unit, _ in torques)
    return {
        "N": n, "INPUTS": inputs, "TORQUES": torques, "NOMINAL": nominal, "TABLE": table,
        "POSE": tuple("theta%d" % i for i in joints),
        "_get_q": operator.attrgetter(*("theta%d" % i for i in joints)),
        "_get_w": operator.attrgetter(*("omega%d" % i for i in joints)),
        "_limit_names": limit_names, "_get_limits": operator.attrgetter(*limit_names),
        "LIMITS": tuple(0.0 if e is None else float(e) for e in efforts),
        "LIMIT_UNITS": units,
        "LIMIT_TEXTS": tuple("the table's effort limit" if e is not None else "no limit: the table gives none"
                             for e in efforts),
        "LIMIT_UNIT_TEXT": " / ".join(sorted(set(units), reverse=True)),
        "BOUNDS": _limit_bounds(limit_names),
        "nominal_model": _table_model,
    }


class SpatialControllerSlave(ControllerSlave):
    """Base of the spatial controller FMUs (see the module docstring)."""

    INPUTS, TORQUES, NOMINAL = spatial_variables()
    INPUT_STARTS = {"qw_ref": 1.0}  # the identity: a reference orientation before any is set
    DIAGNOSTICS = laws_spatial.DIAGNOSTICS
    STATE = ControllerSlave.STATE + ("_s",)
    GUARD_TEXT = {
        guards.GUARD_JACOBIAN: "near-singular Jacobian (1/cond(J) < %g): damped least squares replaces "
                             "J^-1" % guards.RHO_MIN,
        guards.GUARD_REACH: "reference point farther from the shoulder than the nominal arm reaches",
    }
    POSE = tuple("theta%d" % i for i in JOINTS)
    FORMULA = "the law's formula"
    LAW = None                      # laws_spatial.quat_smc or rv_smc6 (a staticmethod)

    _get_q = operator.attrgetter(*POSE)
    _get_w = operator.attrgetter(*("omega%d" % i for i in JOINTS))
    _get_ref = operator.attrgetter(*(name for name, _, _ in SPATIAL_SIGNALS))
    _limit_names = tuple("tau_max%d" % i for i in JOINTS)
    _get_limits = operator.attrgetter(*_limit_names)
    N = N
    TABLE = None                    # an arm's chain table (arm_attributes), None for the UR5's
    LIMITS = ur5_model.EFFORT_LIMITS          # tau_max1..N's defaults
    LIMIT_UNITS = ("N.m",) * N
    LIMIT_TEXTS = ("the UR5's effort limit",) * N
    LIMIT_UNIT_TEXT = "N.m"         # what the limit's warning quotes the limits in
    # the gains of both laws (laws_spatial.GAIN_NAMES): lam > 0 though declared with minimum 0,
    # k >= 0, eps >= 0, delta in [0, 1)
    BOUNDS = {
        **{name: Bound(message="%s = %r must not be negative (0 = no limit)") for name in _limit_names},
        "payload": Bound(message="%s = %r kg must not be negative (0 = none)"),
        **{name: Bound(strict=True, message="%s = %r must be positive (a time constant in s)")
           for name in ("lam_p", "lam_o")},
        **{name: Bound(message="%s = %r must not be negative (0 = no boundary layer)") for name in ("eps_p", "eps_o")},
        "delta": Bound(maximum=1.0, strict_max=True, message="%s = %r must lie in [0, 1) (|eta| <= 1)"),
    }

    def __init__(self, **kwargs):
        self._s = None
        self._get_gains = operator.attrgetter(*(g.name for g in self.GAINS))
        super().__init__(**kwargs)

    def declare_limits(self):
        for i, limit, unit, default in zip(range(1, self.N + 1), self.LIMITS, self.LIMIT_UNITS, self.LIMIT_TEXTS):
            self.declare("tau_max%d" % i, "parameter", float(limit), unit,
                         "torque limit of joint %d, |tau%d| <= tau_max%d (0 = no limit; default %s)"
                         % (i, i, i, default), variability="tunable", minimum=0.0)

    def nominal_model(self):
        return ur5_model.ur5(g=self.g, payload=self.payload)

    def reset_states(self):
        self._s = None              # the next evaluation sets s from sgn(eta)

    def evaluate(self):
        ref = PoseReference.of(self._get_ref(self))
        tau, self._s, diag, flags = self.LAW(self.model, self._get_gains(self), self._get_q(self),
                                             self._get_w(self), ref, self._s)
        return tau, flags, diag

    def limit(self, tau, t):
        """tau clipped per joint to [-tau_max_i, tau_max_i] (0: unclipped), with a warning once."""
        limits = self._get_limits(self)
        if any(m > 0.0 and (v > m or v < -m) for v, m in zip(tau, limits)):
            tau = tuple(v if m <= 0.0 else (m if v > m else (-m if v < -m else v)) for v, m in zip(tau, limits))
            if t is not None:
                self.warn_once("tau_max", "%s: torque limited to tau_max1..%d = %s %s at t = %.9g s "
                               "(first time this episode)" % (self.instance_name, self.N,
                                                              ", ".join("%g" % m for m in limits),
                                                              self.LIMIT_UNIT_TEXT, t))
        return tau

    def reference_text(self):
        return "reference point (%r, %r, %r) m" % (self.x_ref, self.y_ref, self.z_ref)
