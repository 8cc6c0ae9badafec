"""The 3-link plant FMU: the planar chain of three uniform bars driven by joint torques.

The variables are the 2-link plant's (plant_fmu.manipulator) extended to three
joints, with the same units, descriptions, physical minima, validation, FMU
state and error behaviour (plant_base.PlantSlave); the dynamics are
chain.integrate's.
"""

from fmu_runtime.fmu_base import DefaultExperiment

from . import chain, planar, plant_base

MASSES, LENGTHS = chain.THREE_LINK_MASSES, chain.THREE_LINK_LENGTHS


class Manipulator3(plant_base.PlantSlave):
    """3-link planar manipulator, FMI 2.0 co-simulation.

    Each doStep(t, h) integrates the equations of motion over [t, t + h]
    with the inputs held, in ceil(h / max_step) equal classical RK4
    substeps (chain.integrate). Outputs are valid from
    initialization on.
    """

    description = ("3-link planar manipulator (uniform bars, gravity along -y): "
                   "M(q) qdd + C(q,w) w + diag(b) w + G(q) + tau_d = tau; each doStep "
                   "integrates over the step with inputs held in ceil(h/max_step) RK4 substeps")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0, step_size=1e-4)

    N = 3
    PHYSICAL, INITIAL_STATE, INPUTS, OUTPUTS, STATE_NAMES = planar.variables(N, MASSES, LENGTHS)
    BOUNDS = planar.bounds(N)

    def rebuild(self):
        self.chain = chain.ChainParams((self.m1, self.m2, self.m3), (self.l1, self.l2, self.l3),
                                         self.g, (self.b1, self.b2, self.b3))

    def _publish(self):
        state = self.state
        self.theta1, self.theta2, self.theta3, self.omega1, self.omega2, self.omega3 = state
        z = chain.tcp(self.chain, state[:self.N])
        self.x, self.y = z.real, z.imag

    def integrate(self, h):
        return chain.integrate(self.chain, self.state, (self.tau1, self.tau2, self.tau3),
                                       (self.tau_d1, self.tau_d2, self.tau_d3), h, self.max_step)
