"""The Actuator FMUs: the drive between controller and plant, per joint delay, saturation,
quantisation, first-order lag and slew limit; `Actuator` for 2 joints, `Actuator3` for 3.

The model is plant_fmu.devices' (docs/models.md, "Encoder and actuator"); this module keeps
its state: the delay line of commands and the torques.
"""

import operator

from fmu_runtime.fmu_base import Bound, DefaultExperiment, FmuSlave, attribute_setter

from . import devices


class ActuatorSlave(FmuSlave):
    """Base of the actuator FMUs: N joints; a subclass sets N."""

    N = 0
    STATE = ("line", "torques")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0, step_size=1e-4)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.declare("tau_max", "parameter", 0.0, "N.m",
                     "torque limit: each command is clipped to [-tau_max, tau_max] (0 = none)", minimum=0.0)
        self.declare("bits", "parameter", 0, None,
                     "bits of the command's quantiser over [-tau_max, tau_max], 2^bits - 1 levels "
                     "(0 = none; else at least 2, and tau_max > 0)", minimum=0)
        self.declare("slew", "parameter", 0.0, "N.m/s",
                     "largest rate of change of each output torque (0 = none)", minimum=0.0)
        self.declare("tau_a", "parameter", 0.0, "s",
                     "time constant of the first-order lag from reference to torque (0 = none)", minimum=0.0)
        self.declare("delay", "parameter", 0, None,
                     "delay of the commands in whole steps (doSteps); before enough steps, the first "
                     "command", minimum=0)
        joints = range(1, self.N + 1)
        commands = tuple("tau_cmd%d" % i for i in joints)
        for i, name in enumerate(commands, 1):
            self.declare(name, "input", 0.0, "N.m", "commanded torque of joint %d (the controller's)" % i)
        torques = tuple("tau%d" % i for i in joints)
        for i, (name, command) in enumerate(zip(torques, commands), 1):
            self.declare(name, "output", 0.0, "N.m", "torque applied at joint %d (to the plant)" % i,
                         depends=(command, "tau_max", "bits"))
        self.declare("saturated", "output", False, None,
                     "true when tau_max clipped any joint's command in the last step (in initialization: "
                     "the initial command)", depends=commands + ("tau_max",))
        self._read_commands = operator.attrgetter(*commands)
        self._store_torques = attribute_setter(torques)
        self.line = self.torques = ()
        self.parameters_changed()

    BOUNDS = {name: Bound(message=text) for name, text in devices.ACTUATOR_REFUSALS.items()}

    def rules(self):
        return devices.bits_refusal(self.bits, self.tau_max)

    def refresh(self):
        """In initialization: the delay line filled with the command set now, the torques settled
        at its reference (lag and slew at rest)."""
        if not self._stepping:
            command = self._read_commands(self)
            self.line = devices.delay_line(command, self.delay)
            self.torques, self.saturated = devices.actuator_command(command, self.tau_max, self.bits)
        self._store_torques(self, self.torques)
        return True

    def step(self, t, h):
        self.line, command = devices.delay_push(self.line, self._read_commands(self))
        refs, self.saturated = devices.actuator_command(command, self.tau_max, self.bits)
        self.torques = devices.actuator_step(self.torques, refs, self.tau_a, self.slew, h)
        self._store_torques(self, self.torques)
        return True


class Actuator(ActuatorSlave):
    """The 2-joint actuator."""

    N = 2
    description = ("Actuator of 2 joints: each command tau_cmd is delayed by `delay` steps, clipped to "
                   "plus/minus tau_max, quantised to 2^bits - 1 levels over that range, then followed by "
                   "a first-order lag tau_a (exact over the step, reference held) whose output moves at "
                   "most slew h per step: doStep(t, h) gives the torque at t + h for the command set for t.")


class Actuator3(ActuatorSlave):
    """The 3-joint actuator."""

    N = 3
    description = Actuator.description.replace("of 2 joints", "of 3 joints")
