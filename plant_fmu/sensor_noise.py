"""The SensorNoise FMU: the measured joint state, with seeded additive Gaussian noise."""

import random

from fmu_runtime.fmu_base import DefaultExperiment, FmuSlave

CHANNELS = (
    ("theta1", "rad", "angle of joint 1"),
    ("theta2", "rad", "angle of joint 2"),
    ("omega1", "rad/s", "rate of joint 1"),
    ("omega2", "rad/s", "rate of joint 2"),
)


class SensorNoise(FmuSlave):
    """y_meas = y + n, n ~ N(0, std^2) per channel, sampled like the controllers (FMI 2.0 co-simulation)."""

    description = ("Sensor: <channel>_meas = <channel> + std_<channel> n_k, n_k standard normal from "
                   "Python's random.Random(seed) (Mersenne Twister; gauss), four draws per sample in "
                   "channel order theta1, theta2, omega1, omega2 (a channel with std 0 draws too, so "
                   "changing one std never changes another channel's samples). Sampled-data: "
                   "doStep(t, h) publishes the measurement of the inputs set for t with the next draw "
                   "and holds it over [t, t+h]; in initialization the outputs follow the inputs with "
                   "the first draw.")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0, step_size=1e-4)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.declare("seed", "parameter", 0, None, "seed of the noise generator")
        for name, unit, text in CHANNELS:
            self.declare("std_" + name, "parameter", 0.0, unit,
                         "standard deviation of the noise on %s (>= 0)" % name, minimum=0.0)
        for name, unit, text in CHANNELS:
            self.declare(name, "input", 0.0, unit, "true %s" % text)
        for name, unit, text in CHANNELS:
            self.declare(name + "_meas", "output", 0.0, unit, "measured %s: true value plus noise" % text)
        self.rng = random.Random()
        self.draw = (0.0, 0.0, 0.0, 0.0)
        self.parameters_changed()

    STATE = ("rng_state", "draw")

    @property
    def rng_state(self):
        """The generator's state (a tuple of ints), read only when an importer saves the FMU state."""
        return self.rng.getstate()

    @rng_state.setter
    def rng_state(self, value):
        self.rng.setstate(value)

    def _next_draw(self):
        gauss = self.rng.gauss
        self.draw = (gauss(), gauss(), gauss(), gauss())

    def refresh(self):
        if not self._stepping:
            self.rng.seed(self.seed, version=2)
            self._next_draw()
        self._publish()
        return True

    def _publish(self):
        n1, n2, n3, n4 = self.draw
        self.theta1_meas = self.theta1 + self.std_theta1 * n1
        self.theta2_meas = self.theta2 + self.std_theta2 * n2
        self.omega1_meas = self.omega1 + self.std_omega1 * n3
        self.omega2_meas = self.omega2 + self.std_omega2 * n4

    def step(self, t, h):
        self._publish()      # the measurement of the inputs at t, with sample k's draw ...
        self._next_draw()    # ... then the draw of sample k + 1
        return True
