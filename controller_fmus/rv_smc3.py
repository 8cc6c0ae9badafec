"""The RvSmc3 FMU: the real-valued Cartesian sliding mode controller of a 3-joint planar chain."""

from . import implicit, laws_chain
from .chain_base import ChainControllerSlave
from .controller_base import SEMANTICS, Gain


class RvSmc3(ChainControllerSlave):
    """Real-valued Cartesian SMC for 3 joints, FMI 2.0 co-simulation; see laws_chain.rv_smc_chain."""

    description = ("Real-valued sliding mode controller of the TCP of a 3-joint planar chain "
                   "(thesis 4.2.2; docs/models.md, The n-joint RV-SMC): e = p - p_d, "
                   "sigma = e + lam (pdot - pdot_d), Psi = (pdot - pdot_d) + lam (Jdot w - pdd_d), "
                   "qdd_cmd = -J+ (Psi + k sign(sigma)) / lam - d_null N w, "
                   "tau = M qdd_cmd + C w + G (nominal model; with an exact one sigmadot = -k sign(sigma)), "
                   "J = [Re xi; Im xi], J+ = J^T (J J^T)^-1, N = I - J+ J the null-space projector; "
                   "d_null in 1/s (joint acceleration per joint rate) damps the self-motion. J+ damped "
                   "near singularity, flagged by singular. " + SEMANTICS)
    GAINS = (
        # a time constant: a loop a times faster has lam / a
        Gain("lam", "s", "sliding-surface time constant lambda (> 0)", 0.05, 0.0, time_exponent=-1),
        # a rate of sigma (m/s): a times faster reaching
        Gain("k", "m/s", "switching gain k (>= 0): sigmadot = -k sign(sigma)", 25.0, 0.0, time_exponent=1),
        # a width of sigma in m: no time in it
        Gain("eps", "m", "boundary-layer width: sign(sigma) becomes clip(sigma/eps, -1, 1) "
                         "(0 = the pure sign law)", 0.0, 0.0),
        # an acceleration per rate: accelerations scale with a^2, rates with a, so d_null with a^1
        Gain("d_null", "1/s", "null-space damping (>= 0), a joint acceleration per joint rate: "
                              "qdd_cmd gets -d_null N w (0 = none)", 0.0, 0.0, time_exponent=1),
    )
    DIAGNOSTICS = (
        ("sigma1", "m", "sliding surface, x component"),
        ("sigma2", "m", "sliding surface, y component"),
    )

    def law(self, q, w):
        if not self._implicit:
            tau, s1, s2, flags = laws_chain.rv_smc_chain(
                self.model, self.lam, self.k, self.eps, self.d_null, q, w,
                self.x_ref, self.y_ref, self.vx_ref, self.vy_ref, self.ax_ref, self.ay_ref)
            return tau, flags, (s1, s2)
        # docs/models.md, "Implicit sliding modes": v = clip(st / (h k), -1, 1), st = sigma_k + d h D + h R sum(sent),
        # passed to the law as the offset o = sigma_k - st
        h = self._h
        hk = h * self.k
        sent = self.sent_torques()
        o1 = o2 = a1 = a2 = 0.0
        if sent or self._bounded:
            drift, rows = laws_chain.chain_surface(self.model, self.lam, q, w, self.vx_ref + 1j * self.vy_ref,
                                                   self.ax_ref + 1j * self.ay_ref)
            if sent:
                a1, a2 = implicit.delay_ahead(h, drift, rows, sent)
                o1, o2 = -a1, -a2
        tau, s1, s2, flags = laws_chain.rv_smc_chain(
            self.model, self.lam, self.k, hk, self.d_null, q, w,
            self.x_ref, self.y_ref, self.vx_ref, self.vy_ref, self.ax_ref, self.ay_ref, o1, o2)
        if self._bounded:
            step = ((s1 + h * drift[0] + a1, s2 + h * drift[1] + a2), tuple(tuple(h * r for r in row) for row in rows))
            tau = self.within_bound(tau, step)
        return tau, flags, (s1, s2)
