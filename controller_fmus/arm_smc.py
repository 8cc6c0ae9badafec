"""The spatial sliding-mode controller FMUs of any chain table's arm: the quaternion CV-SMC and the RV-SMC.

quat_smc_class(table, identifier) and rv_smc_class(table, identifier) make the class of a
table's arm from the UR5's controllers (quat_smc.QuatSmc, rv_smc6.RvSmc6) with
spatial_base.arm_attributes(table): the table's n joints, their units and names, tau_max_k
defaulting to the table's effort limits, the nominal model chain_table.chain(table). On the
UR5's table they are QuatSmc and RvSmc6 bit for bit.

The quaternion CV-SMC's J^T law works for any n. The RV-SMC solves J qdd = a - Jdot w for the
joint accelerations: for n = 6 with rv_smc6's guarded J^-1; for n > 6 with the damped
pseudo-inverse and null-space damping d_null (laws_spatial.rv_smc_redundant; docs/models.md,
"The redundant RV-SMC"); for n < 6 it cannot set six task coordinates and is not built
(RV_SMC_TOO_FEW says why). An arm FMU's stub calls shipped_quat_smc / shipped_rv_smc, which read
the table the build shipped (plant_fmu.arm_table).
"""

from plant_fmu import arm_table, chain_table

from . import laws_spatial
from .controller_base import SEMANTICS, Gain
from .quat_smc import QuatSmc
from .rv_smc6 import RvSmc6
from .spatial_base import arm_attributes

__all__ = ["RV_SMC_MIN_JOINTS", "RV_SMC_TOO_FEW", "D_NULL", "RvSmcRedundant", "quat_smc_class",
           "rv_smc_class", "rv_smc_buildable", "shipped_quat_smc", "shipped_rv_smc"]

RV_SMC_MIN_JOINTS = 6
RV_SMC_TOO_FEW = ("the RV-SMC needs at least 6 joints: it commands the tool's six task accelerations "
                  "(3 of position, 3 of orientation) through J qdd = a - Jdot w, which an arm of fewer "
                  "joints cannot follow in general (use the quaternion CV-SMC, whose J^T law works for any n)")

# docs/models.md, "The redundant RV-SMC": the self-motion decays as e^(-d_null t) under the exact
# model; 10/s is a time constant of 0.1 s, twice the default surfaces' lam = 0.05 s, so the damping
# settles the self-motion within the task's transient without fighting it (it acts in the null
# space only), and d_null h = 0.01 at the 1 ms step keeps its forward-Euler-like sampling far from
# the stability bound d_null h < 2
D_NULL = 10.0


class RvSmcRedundant(RvSmc6):
    """RV-SMC of an arm of n > 6 joints (a class per table: rv_smc_class); see
    laws_spatial.rv_smc_redundant."""

    GAINS = RvSmc6.GAINS + (
        # an acceleration per rate: accelerations scale with a^2, rates with a, so d_null with a^1
        Gain("d_null", "1/s", "null-space damping (>= 0), a joint acceleration per joint rate: "
                              "qdd gets -d_null N w, N = I - J+ J (0 = none)", D_NULL, 0.0, time_exponent=1),
    )
    LAW = staticmethod(laws_spatial.rv_smc_redundant)


def _described(base, table, identifier, text):
    attrs = arm_attributes(table)
    n = attrs["N"]
    attrs.update({
        "__doc__": "%s of the %d-joint arm %s, FMI co-simulation (controller_fmus.arm_smc)." % (text, n, table["name"]),
        "__module__": __name__,
    })
    return type(identifier, (base,), attrs), n


def quat_smc_class(table, identifier):
    """The quaternion CV-SMC FMU class of the chain table's arm (any n), named `identifier`."""
    cls, n = _described(QuatSmc, table, identifier, "Quaternion CV-SMC")
    cls.description = (
        "%s: sliding mode controller of the tool pose of the %d-joint arm %s (chain table), the thesis's "
        "simplified CV-SMC carried to space (docs/models.md, The quaternion CV-SMC): "
        "sigma_p = (p - p_d) + lam_p (pdot - pdot_d), q q_d* = (eta, v), "
        "sigma_o = lam_o (omega - omega_d) + s v with s = sgn(eta) with hysteresis delta, "
        "tau = -k_p J_p^T sigma_p / max(|sigma_p|, eps_p) - k_o J_o^T sigma_o / max(|sigma_o|, eps_o) + G(q), "
        "all in the base frame (nominal gravity of the table's model). %s" % (identifier, n, table["name"], SEMANTICS))
    return cls


def rv_smc_buildable(table):
    """None if the RV-SMC can be built for the table's arm, else why not (RV_SMC_TOO_FEW)."""
    return None if len(chain_table.check(table)["joints"]) >= RV_SMC_MIN_JOINTS else RV_SMC_TOO_FEW


def rv_smc_class(table, identifier):
    """The RV-SMC FMU class of the chain table's arm, named `identifier`: RvSmc6's law for n = 6,
    the redundant law (d_null) for n > 6; ValueError(RV_SMC_TOO_FEW) for n < 6."""
    why = rv_smc_buildable(table)
    if why is not None:
        raise ValueError("%s: %s" % (table["name"], why))
    n = len(table["joints"])
    base = RvSmc6 if n == RV_SMC_MIN_JOINTS else RvSmcRedundant
    cls, n = _described(base, table, identifier, "RV-SMC")
    if n == RV_SMC_MIN_JOINTS:
        inverse = "qdd = J^-1 (a - Jdot w) (docs/models.md, The 6-joint RV-SMC), J^-1 damped near singularity"
    else:
        inverse = ("qdd = J+ (a - Jdot w) - d_null N w, J+ = J^T (J J^T)^-1, N = I - J+ J (docs/models.md, "
                   "The redundant RV-SMC), J+ damped near singularity")
    cls.description = (
        "%s: real-valued sliding mode controller of the tool pose of the %d-joint arm %s (chain table): "
        "sigma_p = (p - p_d) + lam_p (pdot - pdot_d), sigma_o = lam_o (omega - omega_d) + s v "
        "(q q_d* = (eta, v), s = sgn(eta) with hysteresis delta); the task acceleration a that makes "
        "sigma' = -k sign(sigma) per component (clip(sigma/eps, -1, 1) in a boundary layer), %s, "
        "flagged by singular; tau = M qdd + C w + G (nominal model of the table). %s"
        % (identifier, n, table["name"], inverse, SEMANTICS))
    return cls


def shipped_quat_smc(identifier):
    """The quaternion CV-SMC class of the table this FMU ships (an arm FMU's stub calls it)."""
    return quat_smc_class(arm_table.shipped(), identifier)


def shipped_rv_smc(identifier):
    """The RV-SMC class of the table this FMU ships (an arm FMU's stub calls it)."""
    return rv_smc_class(arm_table.shipped(), identifier)
