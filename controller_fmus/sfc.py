"""The SFC FMU: state feedback on (omega1, x) and (omega2, y) after feedback linearisation."""

from . import laws
from .controller_base import SEMANTICS, Gain
from .planar_base import ArmControllerSlave


class Sfc(ArmControllerSlave):
    """State feedback with feedback linearisation (thesis 4.1.1), FMI 2.0 co-simulation; see laws.sfc."""

    description = ("State feedback after feedback linearisation tau = M v + C w + G (thesis 4.1.1): "
                   "v1 = -(K11 omega1 + K12 (x - x_d) + Ki1 int(x - x_d)), "
                   "v2 = -(K21 omega2 + K22 (y - y_d) + Ki2 int(y - y_d)). Inverts nothing, so it "
                   "never needs a guard: singular stays false. " + SEMANTICS)
    # v is an acceleration: a gain on a rate scales with a, on a position with a^2, on its
    # integral with a^3 (the closed-loop poles scale with a)
    GAINS = (
        Gain("K11", "1/s", "feedback gain of omega1 in v1", 255.5, time_exponent=1),
        Gain("K12", "rad/(m.s2)", "feedback gain of x - x_d in v1", -46352.0, time_exponent=2),
        Gain("K21", "1/s", "feedback gain of omega2 in v2", 196.7, time_exponent=1),
        Gain("K22", "rad/(m.s2)", "feedback gain of y - y_d in v2", -44838.0, time_exponent=2),
        Gain("Ki1", "rad/(m.s3)", "integral gain of x - x_d in v1 (0 for regulation)", 0.0, time_exponent=3),
        Gain("Ki2", "rad/(m.s3)", "integral gain of y - y_d in v2 (0 for regulation)", 0.0, time_exponent=3),
    )
    DIAGNOSTICS = (
        ("int_ex", "m.s", "integral of x - x_d used in this step's torque (advanced by (x - x_d) h after the step)"),
        ("int_ey", "m.s", "integral of y - y_d used in this step's torque (advanced by (y - y_d) h after the step)"),
    )

    STATE = ArmControllerSlave.STATE + ("_int_ex", "_int_ey", "_ex", "_ey")

    def reset_states(self):
        self._int_ex = self._int_ey = 0.0
        self._ex = self._ey = 0.0

    def advance(self, h):
        self._int_ex += self._ex * h   # forward Euler, after use
        self._int_ey += self._ey * h

    def evaluate(self):
        int_ex, int_ey = self._int_ex, self._int_ey
        tau1, tau2, self._ex, self._ey, flags = laws.sfc(
            self.model, self.K11, self.K12, self.K21, self.K22, self.Ki1, self.Ki2, int_ex, int_ey,
            self.theta1, self.theta2, self.omega1, self.omega2, self.x_ref, self.y_ref)
        return tau1, tau2, flags, (int_ex, int_ey)
