"""The RvSmc6 FMU: the real-valued resolved-acceleration sliding mode controller of the 6-joint UR5."""

from . import laws_spatial
from .controller_base import SEMANTICS, Gain
from .spatial_base import SpatialControllerSlave


class RvSmc6(SpatialControllerSlave):
    """6-joint Cartesian RV-SMC of the UR5's tool pose, FMI co-simulation; see laws_spatial.rv_smc6."""

    description = ("Real-valued sliding mode controller of the tool pose of a 6-joint arm (the UR5), the "
                   "thesis's Cartesian RV-SMC carried to sigma = [sigma_p; sigma_o] (docs/models.md, The "
                   "6-joint RV-SMC): sigma_p = (p - p_d) + lam_p (pdot - pdot_d), "
                   "sigma_o = lam_o (omega - omega_d) + s v (q q_d* = (eta, v), s = sgn(eta) with "
                   "hysteresis delta); the task acceleration a that makes sigma' = -k sign(sigma) per "
                   "component (clip(sigma/eps, -1, 1) in a boundary layer), qdd = J^-1 (a - Jdot w), "
                   "tau = M qdd + C w + G (nominal UR5 model). J^-1 damped near singularity, flagged by "
                   "singular. " + SEMANTICS)
    GAINS = (
        # a time constant: a loop a times faster has lam / a
        Gain("lam_p", "s", "position sliding-surface time constant (> 0)", 0.05, 0.0, time_exponent=-1),
        # a rate of sigma: a times faster reaching
        Gain("k_p", "m/s", "position switching gain (>= 0): sigma_p' = -k_p sign(sigma_p)", 0.5, 0.0,
             time_exponent=1),
        Gain("lam_o", "s", "orientation sliding-surface time constant (> 0)", 0.05, 0.0, time_exponent=-1),
        Gain("k_o", "rad/s", "orientation switching gain (>= 0): sigma_o' = -k_o sign(sigma_o)", 0.5, 0.0,
             time_exponent=1),
        # widths of sigma: no time in them
        Gain("eps_p", "m", "position boundary layer: sign(sigma) becomes clip(sigma/eps_p, -1, 1) "
                           "(0 = the pure sign law)", 0.005, 0.0),
        Gain("eps_o", "rad", "orientation boundary layer: sign(sigma) becomes clip(sigma/eps_o, -1, 1) "
                             "(0 = the pure sign law)", 0.005, 0.0),
        Gain("delta", "1", "hysteresis of the orientation sign s: s changes only when eta crosses "
                            "-delta or +delta, in [0, 1)", 0.1, 0.0),
    )
    LAW = staticmethod(laws_spatial.rv_smc6)
