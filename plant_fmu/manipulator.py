"""The plant FMU: the 2-link planar arm driven by joint torques."""

from fmu_runtime.fmu_base import DefaultExperiment

from . import physics, planar, plant_base


class Manipulator(plant_base.PlantSlave):
    """2-link planar manipulator, FMI 2.0 co-simulation.

    Each doStep(t, h) integrates the equations of motion over [t, t + h]
    with the inputs held, in ceil(h / max_step) equal classical RK4
    substeps. Outputs are valid from initialization on.
    """

    description = ("2-link planar manipulator (uniform bars, gravity along -y): "
                   "M(q) qdd + C(q,w) w + diag(b) w + G(q) + tau_d = tau; each doStep "
                   "integrates over the step with inputs held in ceil(h/max_step) RK4 substeps")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0, step_size=1e-4)

    N = 2
    # docs/models.md, The 2-link arm: Parameters (nominal masses and lengths)
    PHYSICAL, INITIAL_STATE, INPUTS, OUTPUTS, STATE_NAMES = planar.variables(N, (1.5, 2.0), (0.1, 0.2))
    BOUNDS = planar.bounds(N)

    def rebuild(self):
        self.arm = physics.ArmParams(self.m1, self.m2, self.l1, self.l2, self.g, self.b1, self.b2)

    def _publish(self):
        q1, q2, self.omega1, self.omega2 = self.state
        self.theta1, self.theta2 = q1, q2
        self.x, self.y = physics.tcp_xy(self.arm, q1, q2)

    def integrate(self, h):
        return physics.integrate(self.arm, self.state, self.tau1, self.tau2, self.tau_d1, self.tau_d2, h,
                                 self.max_step)
