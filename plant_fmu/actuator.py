"""The Actuator FMUs: the drive between controller and plant, per joint delay, saturation,
quantisation, first-order lag and slew limit; `Actuator` for 2 joints, `Actuator3` for 3, and for the
spatial arms `Actuator6` and `Actuator7`, whose joints have a torque limit each (tau_max1..N).

The model is plant_fmu.devices' (docs/models.md, "Encoder and actuator"); this module keeps
its state: the delay line of commands and the torques.
"""

import operator

from fmu_runtime.fmu_base import Bound, DefaultExperiment, FmuSlave, attribute_setter

from . import devices


class ActuatorSlave(FmuSlave):
    """Base of the actuator FMUs: N joints; a subclass sets N."""

    N = 0
    PER_JOINT = False   # a torque limit per joint, tau_max1..N (0: the common tau_max), as a spatial arm's motors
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
        self._limit_names = tuple("tau_max%d" % i for i in joints) if self.PER_JOINT else ()
        for i, name in enumerate(self._limit_names, 1):
            self.declare(name, "parameter", 0.0, "N.m", "torque limit of joint %d: its command is clipped to "
                         "[-tau_max%d, tau_max%d] (0 = the common tau_max)" % (i, i, i), minimum=0.0)
        commands = tuple("tau_cmd%d" % i for i in joints)
        for i, name in enumerate(commands, 1):
            self.declare(name, "input", 0.0, "N.m", "commanded torque of joint %d (the controller's)" % i)
        torques = tuple("tau%d" % i for i in joints)
        for i, (name, command) in enumerate(zip(torques, commands), 1):
            self.declare(name, "output", 0.0, "N.m", "torque applied at joint %d (to the plant)" % i,
                         depends=(command, "tau_max", "bits") + self._limit_names[i - 1:i])
        self.declare("saturated", "output", False, None,
                     "true when tau_max clipped any joint's command in the last step (in initialization: "
                     "the initial command)", depends=commands + ("tau_max",) + self._limit_names)
        self._read_commands = operator.attrgetter(*commands)
        self._store_torques = attribute_setter(torques)
        self.line = self.torques = ()
        self.parameters_changed()

    BOUNDS = {name: Bound(message=text) for name, text in devices.ACTUATOR_REFUSALS.items()}

    def limits(self):
        """The torque limit [N.m] of every joint (one float for all, or a tuple per joint)."""
        if not self._limit_names:
            return self.tau_max
        return devices.joint_limits(self.tau_max, tuple(getattr(self, n) for n in self._limit_names))

    def rules(self):
        limits = self.limits()
        return devices.bits_refusal(self.bits, min(limits) if isinstance(limits, tuple) else limits)

    def refresh(self):
        """In initialization: the delay line filled with the command set now, the torques settled
        at its reference (lag and slew at rest)."""
        if not self._stepping:
            command = self._read_commands(self)
            self.line = devices.delay_line(command, self.delay)
            self.torques, self.saturated = devices.actuator_command(command, self.limits(), self.bits)
        self._store_torques(self, self.torques)
        return True

    def step(self, t, h):
        self.line, command = devices.delay_push(self.line, self._read_commands(self))
        refs, self.saturated = devices.actuator_command(command, self.limits(), self.bits)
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


class Actuator6(ActuatorSlave):
    """The 6-joint actuator of the spatial arms, a torque limit per joint."""

    N = 6
    PER_JOINT = True
    description = Actuator.description.replace("of 2 joints", "of 6 joints").replace(
        "plus/minus tau_max", "plus/minus tau_max<i> (where > 0, else tau_max)")


class Actuator7(Actuator6):
    """The 7-joint actuator of the spatial arms (the Panda)."""

    N = 7
    description = Actuator6.description.replace("of 6 joints", "of 7 joints")
