"""The PID FMU: PD on joint 1, PID on joint 2, after feedback linearisation."""

from . import laws
from .controller_base import SEMANTICS, Gain
from .planar_base import ArmControllerSlave


class Pid(ArmControllerSlave):
    """PD/PID with feedback linearisation (thesis 4.1.2), FMI 2.0 co-simulation; see laws.pid."""

    description = ("PD on joint 1 and PID on joint 2 of the joint error e = q_d - q (q_d by inverse "
                   "kinematics, elbow theta2 >= 0; qd_d = J(q_d)^-1 pdot_d), after feedback "
                   "linearisation tau = M v + C w + G (thesis 4.1.2); no acceleration feed-forward. "
                   "J(q_d)^-1 damped near singularity and unreachable references clamped, both "
                   "flagged by singular. " + SEMANTICS)
    # v is an angular acceleration: a gain on the error's rate scales with a, on the error
    # with a^2, on its integral with a^3 (the closed-loop poles scale with a)
    GAINS = (
        Gain("Kp1", "1/s2", "proportional gain of joint 1 (PD)", 500.0, time_exponent=2),
        Gain("Kd1", "1/s", "derivative gain of joint 1 (PD)", 50.0, time_exponent=1),
        Gain("Kp2", "1/s2", "proportional gain of joint 2 (PID)", 500.0, time_exponent=2),
        Gain("Ki2", "1/s3", "integral gain of joint 2 (PID)", 10.0, time_exponent=3),
        Gain("Kd2", "1/s", "derivative gain of joint 2 (PID)", 50.0, time_exponent=1),
    )
    DIAGNOSTICS = (
        ("int_e2", "rad.s", "integral of the joint-2 error used in this step's torque "
                            "(advanced by e2 h after the step)"),
    )

    STATE = ArmControllerSlave.STATE + ("_int_e2", "_e2")

    def reset_states(self):
        self._int_e2 = 0.0
        self._e2 = 0.0

    def advance(self, h):
        self._int_e2 += self._e2 * h   # forward Euler, after use

    def evaluate(self):
        int_e2 = self._int_e2
        tau1, tau2, self._e2, flags = laws.pid(
            self.model, self.Kp1, self.Kd1, self.Kp2, self.Ki2, self.Kd2, int_e2,
            self.theta1, self.theta2, self.omega1, self.omega2,
            self.x_ref, self.y_ref, self.vx_ref, self.vy_ref)
        return tau1, tau2, flags, (int_e2,)
