"""The CV-SMC FMU: the thesis's complex-valued sliding mode controller of the TCP."""

from . import implicit, laws
from .controller_base import SEMANTICS, Gain
from .planar_base import DISCRETIZATION, SATURATION, ArmControllerSlave, SlidingMode

LAWS = ("simplified", "equivalent")


class CvSmc(SlidingMode, ArmControllerSlave):
    """Complex-valued SMC (thesis 4.3), FMI 2.0 co-simulation; see laws.cv_smc."""

    description = ("Complex-valued sliding mode controller of the TCP z = x + j y (thesis 4.3): "
                   "sigma = (z - z_d) + lam (zdot - zdot_d), gamma = Re(conj(sigma) xi) / "
                   "max(|sigma|, eps); law = simplified: tau = -k gamma (the thesis's); "
                   "law = equivalent: tau = tau_eq - k gamma with xi^T M^-1 (tau_eq - C w - G) = "
                   "-Psi / lam (J^-1 damped near singularity, flagged by singular). " + SEMANTICS)
    GAINS = (
        # a time constant: a loop a times faster has lam / a
        Gain("lam", "s", "sliding-surface time constant lambda (> 0)", 0.05, 0.0, time_exponent=-1),
        # a torque gain (gamma is a length): accelerations, hence torques, scale with a^2
        Gain("k", "N", "switching gain k (>= 0): tau = -k gamma, gamma in m", 750.0, 0.0, time_exponent=2),
        # a width of sigma in m: no time in it
        Gain("eps", "m", "boundary-layer width: gamma divides by max(|sigma|, eps) "
                         "(0 = the pure discontinuous law, as in the thesis)", 0.0, 0.0),
    )
    DIAGNOSTICS = (
        ("sigma_re", "m", "sliding surface sigma, real part"),
        ("sigma_im", "m", "sliding surface sigma, imaginary part"),
    )
    OPTIONS = (
        ("law", "simplified", LAWS,
         "control law: simplified (tau = -k gamma, the thesis's) or equivalent (tau_eq - k gamma)"),
        DISCRETIZATION,
        SATURATION,
    )
    STATE = ArmControllerSlave.STATE + SlidingMode.STATE

    def configure(self):
        SlidingMode.configure(self)
        self._equivalent = self.law == "equivalent"

    def evaluate(self):
        if self._implicit:
            tau1, tau2, sigma, flags, step = implicit.cv_smc_implicit(
                self.model, self.lam, self.k, self._equivalent, self._h, self.sent_torques(),
                self.theta1, self.theta2, self.omega1, self.omega2, self.x_ref + 1j * self.y_ref,
                self.vx_ref + 1j * self.vy_ref, self.ax_ref + 1j * self.ay_ref, self._bounded)
            if step is not None:
                tau1, tau2 = self.within_bound((tau1, tau2), step)
            return tau1, tau2, flags, (sigma.real, sigma.imag)
        tau1, tau2, sigma, flags = laws.cv_smc(
            self.model, self.lam, self.k, self.eps, self._equivalent,
            self.theta1, self.theta2, self.omega1, self.omega2,
            # x + 1j y: exact for finite x, y, and cheaper than complex(x, y)
            self.x_ref + 1j * self.y_ref, self.vx_ref + 1j * self.vy_ref,
            self.ax_ref + 1j * self.ay_ref)
        return tau1, tau2, flags, (sigma.real, sigma.imag)
