"""The base of the reference source FMUs (Trajectory, PoseTrajectory): a shape sampled at the FMU's time."""

from fmu_runtime.fmi_states import INSTANTIATED
from fmu_runtime.fmu_base import FmuSlave


class ReferenceSource(FmuSlave):
    """Outputs SIGNALS = shape_fn(t) at the FMU's current time: after doStep(t, h) at t + h, after
    initialization at the start time. Subclasses declare their parameters, then declare_outputs(),
    and implement make_shape: the shape function of the parameters, which the base's rebuild
    makes whenever they were taken and after every restore of an FMU state."""

    SIGNALS = ()      # (name, unit, description) of the outputs, in shape_fn's order
    STATE = ("time",)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.time = 0.0
        self.shape_fn = None

    def make_shape(self):
        """The shape function t -> SIGNALS values of the (valid) parameters; ValueError if it
        cannot be made (a table that cannot be read)."""
        raise NotImplementedError

    def rebuild(self):
        try:
            self.shape_fn = self.make_shape()
        except ValueError:   # refused by validate (the subclass's rules) before any step
            self.shape_fn = None

    def refresh(self):
        return self._publish(self.time)

    def declare_outputs(self):
        for name, unit, text in self.SIGNALS:
            self.declare(name, "output", 0.0, unit, text)

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        super().setup_experiment(start_time, stop_time, tolerance)
        if self._state == INSTANTIATED:   # else refused by the base
            self.time = start_time
            self.refresh()

    def outside(self, t):
        """An error message if the shape is not defined at t [s], else None."""
        return None

    def _publish(self, t):
        if self.shape_fn is None:
            return False
        problem = self.outside(t)
        if problem is not None:
            return self.fail(problem)
        for (name, _, _), value in zip(self.SIGNALS, self.shape_fn(t)):
            setattr(self, name, value)
        return True

    def step(self, t, h):
        if not self._publish(t + h):
            return False
        self.time = t + h
        return True
