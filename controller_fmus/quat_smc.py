"""The QuatSmc FMU: the quaternion complex-valued-style sliding mode controller of the 6-joint UR5."""

from . import laws_spatial
from .controller_base import SEMANTICS, Gain
from .spatial_base import SpatialControllerSlave


class QuatSmc(SpatialControllerSlave):
    """Quaternion CV-SMC of the UR5's tool pose, FMI co-simulation; see laws_spatial.quat_smc."""

    description = ("Sliding mode controller of the tool pose of a 6-joint arm (the UR5), the thesis's "
                   "simplified CV-SMC carried to space (docs/models.md, The quaternion CV-SMC): "
                   "sigma_p = (p - p_d) + lam_p (pdot - pdot_d), q q_d* = (eta, v), "
                   "sigma_o = lam_o (omega - omega_d) + s v with s = sgn(eta) with hysteresis delta "
                   "(the shorter way round), tau = -k_p J_p^T sigma_p / max(|sigma_p|, eps_p) "
                   "- k_o J_o^T sigma_o / max(|sigma_o|, eps_o) + G(q), all in the base frame "
                   "(nominal gravity torque of the UR5 model). " + SEMANTICS)
    GAINS = (
        # a time constant: a loop a times faster has lam / a
        Gain("lam_p", "s", "position sliding-surface time constant (> 0)", 0.03, 0.0, time_exponent=-1),
        # a force: accelerations, hence forces, scale with a^2
        Gain("k_p", "N", "position switching gain (>= 0): a force along -sigma_p", 400.0, 0.0, time_exponent=2),
        Gain("lam_o", "s", "orientation sliding-surface time constant (> 0)", 0.03, 0.0, time_exponent=-1),
        # a torque: scales with a^2
        Gain("k_o", "N.m", "orientation switching gain (>= 0): a torque about -sigma_o", 20.0, 0.0,
             time_exponent=2),
        # widths of sigma: no time in them
        Gain("eps_p", "m", "position boundary layer: divide by max(|sigma_p|, eps_p) (0 = none)", 0.006, 0.0),
        Gain("eps_o", "rad", "orientation boundary layer: divide by max(|sigma_o|, eps_o) (0 = none)",
             0.05, 0.0),
        Gain("delta", "1", "hysteresis of the orientation sign s: s changes only when eta crosses "
                            "-delta or +delta, in [0, 1)", 0.1, 0.0),
    )
    LAW = staticmethod(laws_spatial.quat_smc)
