"""The RV-SMC FMU: the real-valued sliding mode controller, Cartesian or joint space."""

from . import implicit, laws
from .controller_base import SEMANTICS, Gain
from .planar_base import DISCRETIZATION, SATURATION, ArmControllerSlave, SlidingMode

SPACES = ("cartesian", "joint")


class RvSmc(SlidingMode, ArmControllerSlave):
    """Real-valued SMC (thesis 4.2), FMI 2.0 co-simulation; see laws.rv_smc_cartesian / rv_smc_joint."""

    description = ("Real-valued sliding mode controller (thesis 4.2): space = cartesian: "
                   "sigma = e + lam edot on the TCP, tau = -M Gam^-1 Psi + C w + G - k M Gam^-1 "
                   "sign(sigma), Gam = lam J (the thesis's comparison); space = joint: sigma on "
                   "q - q_d from inverse kinematics, tau = M (qdd_d - (w - qd_d)/lam) + C w + G - "
                   "(k/lam) M sign(sigma). J^-1 damped near singularity and unreachable references "
                   "clamped, both flagged by singular. " + SEMANTICS)
    GAINS = (
        # a time constant: a loop a times faster has lam / a
        Gain("lam", "s", "sliding-surface time constant lambda (> 0)", 0.05, 0.0, time_exponent=-1),
        # a rate of sigma (m/s or rad/s): a times faster reaching
        Gain("k", "m/s", "switching gain k (>= 0): sigmadot = -k sign(sigma); "
                         "in m/s for space = cartesian, rad/s for space = joint", 25.0, 0.0, time_exponent=1),
        # a width of sigma in m or rad: no time in it
        Gain("eps", "m", "boundary-layer width: sign(sigma) becomes clip(sigma/eps, -1, 1) "
                         "(0 = the pure sign law, as in the thesis); m for cartesian, rad for joint", 0.0, 0.0),
    )
    DIAGNOSTICS = (
        ("sigma1", "m", "sliding surface, component 1 (x in m for cartesian, joint 1 in rad for joint)"),
        ("sigma2", "m", "sliding surface, component 2 (y in m for cartesian, joint 2 in rad for joint)"),
    )
    OPTIONS = (
        ("space", "cartesian", SPACES,
         "sliding surface on the TCP (cartesian, the thesis's comparison) or on the joints "
         "(joint, reference through inverse kinematics, elbow theta2 >= 0)"),
        DISCRETIZATION,
        SATURATION,
    )
    STATE = ArmControllerSlave.STATE + SlidingMode.STATE

    def configure(self):
        SlidingMode.configure(self)
        self._law = laws.rv_smc_joint if self.space == "joint" else laws.rv_smc_cartesian

    def evaluate(self):
        if self._implicit:
            return self._evaluate_implicit()
        tau1, tau2, s1, s2, flags = self._law(
            self.model, self.lam, self.k, self.eps,
            self.theta1, self.theta2, self.omega1, self.omega2,
            self.x_ref, self.y_ref, self.vx_ref, self.vy_ref, self.ax_ref, self.ay_ref)
        return tau1, tau2, flags, (s1, s2)

    def _evaluate_implicit(self):
        # docs/models.md, "Implicit sliding modes": v = clip(st / (h k), -1, 1), st = sigma_k + d h D + h R sum(sent),
        # passed to the law as the offset o = sigma_k - st
        h = self._h
        hk = h * self.k
        sent = self.sent_torques()
        o1 = o2 = a1 = a2 = 0.0
        refs = (self.x_ref, self.y_ref, self.vx_ref, self.vy_ref, self.ax_ref, self.ay_ref)
        state = (self.theta1, self.theta2, self.omega1, self.omega2)
        if sent or self._bounded:
            if self.space == "joint":
                drift, rows = implicit.joint_surface(self.model, self.lam, *state, *refs)
            else:
                drift, rows = implicit.cartesian_surface(self.model, self.lam, *state, *refs[2:])
            if sent:
                a1, a2 = implicit.delay_ahead(h, drift, rows, sent)
                o1, o2 = -a1, -a2
        tau1, tau2, s1, s2, flags = self._law(self.model, self.lam, self.k, hk, *state, *refs, o1, o2)
        if self._bounded:
            step = ((s1 + h * drift[0] + a1, s2 + h * drift[1] + a2), tuple(tuple(h * r for r in row) for row in rows))
            tau1, tau2 = self.within_bound((tau1, tau2), step)
        return tau1, tau2, flags, (s1, s2)
