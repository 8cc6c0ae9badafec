"""The CvSmc3 FMU: the complex-valued sliding mode controller of a 3-joint planar chain."""

from . import laws_chain
from .chain_base import ChainControllerSlave
from .controller_base import SEMANTICS, Gain


class CvSmc3(ChainControllerSlave):
    """Complex-valued SMC for 3 joints, FMI 2.0 co-simulation; see laws_chain.cv_smc_chain."""

    description = ("Complex-valued sliding mode controller of the TCP z = x + j y of a 3-joint planar "
                   "chain (thesis 4.3, simplified law; docs/models.md, The n-joint CV-SMC): "
                   "sigma = (z - z_d) + lam (zdot - zdot_d), gamma = Re(conj(sigma) xi) / max(|sigma|, eps) "
                   "(a 3-vector), tau = -k gamma - d_null N w with N = I - J+ J the null-space projector of "
                   "J = [Re xi; Im xi], J+ = J^T (J J^T)^-1; d_null in N.m.s/rad (torque per joint rate) damps "
                   "the self-motion (J+ damped near singularity when d_null > 0, flagged by singular). "
                   + SEMANTICS)
    GAINS = (
        # a time constant: a loop a times faster has lam / a
        Gain("lam", "s", "sliding-surface time constant lambda (> 0)", 0.05, 0.0, time_exponent=-1),
        # a torque gain (gamma is a length): accelerations, hence torques, scale with a^2
        Gain("k", "N", "switching gain k (>= 0): tau = -k gamma, gamma in m", 750.0, 0.0, time_exponent=2),
        # a width of sigma in m: no time in it
        Gain("eps", "m", "boundary-layer width: gamma divides by max(|sigma|, eps) "
                         "(0 = the pure discontinuous law)", 0.0, 0.0),
        # a torque per joint rate: torques scale with a^2, rates with a, so d_null with a^1
        Gain("d_null", "N.m.s/rad", "null-space damping (>= 0), a torque per joint rate: "
                                    "tau gets -d_null N w (0 = none)", 0.0, 0.0, time_exponent=1),
    )
    DIAGNOSTICS = (
        ("sigma_re", "m", "sliding surface sigma, real part"),
        ("sigma_im", "m", "sliding surface sigma, imaginary part"),
    )

    def law(self, q, w):
        if self._implicit:
            tau, sigma, flags, step = laws_chain.cv_smc_chain_implicit(
                self.model, self.lam, self.k, self.d_null, self._h, self.sent_torques(), q, w,
                self.x_ref + 1j * self.y_ref, self.vx_ref + 1j * self.vy_ref, self.ax_ref + 1j * self.ay_ref,
                self._bounded)
            if step is not None:
                tau = self.within_bound(tau, step)
            return tau, flags, (sigma.real, sigma.imag)
        tau, sigma, flags = laws_chain.cv_smc_chain(
            self.model, self.lam, self.k, self.eps, self.d_null, q, w,
            # x + 1j y: exact for finite x, y, and cheaper than complex(x, y)
            self.x_ref + 1j * self.y_ref, self.vx_ref + 1j * self.vy_ref)
        return tau, flags, (sigma.real, sigma.imag)
