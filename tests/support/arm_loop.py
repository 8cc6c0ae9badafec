"""A closed loop of an arm plant FMU and a spatial controller FMU, stepped by hand with fmpy (either
FMI version), for the arm FMUs' tests: Gauss-Seidel at a fixed step, the controller first (it takes
the plant's outputs at t and its torque is held over [t, t + h]), the reference held."""

from controller_fmus import pose_references
from support.fmu3_slave import Slave3
from support.fmu_slave import Slave

REF = tuple(name for name, _, _ in pose_references.SPATIAL_SIGNALS)


def open_fmu(version, path, **kwargs):
    """An instance of the FMU at `path` (fmi 2 or 3) through fmu_slave.Slave or fmu3_slave.Slave3."""
    return (Slave if version == 2 else Slave3)(path.parent, path.stem, **kwargs)


def variables(slave, causality):
    return [v.name for v in slave.md.modelVariables if v.causality == causality and v.type in ("Real", "Float64")]


class Loop:
    """plant + controller with the plant's start state `q0`, `w0` and a pose held as the reference."""

    def __init__(self, version, plant, controller, q0, reference, w0=None, plant_params=None, gains=None):
        n = len(q0)
        self.n = n
        start = {"theta%d_0" % i: v for i, v in enumerate(q0, 1)}
        start.update({"omega%d_0" % i: v for i, v in enumerate(w0 or (0.0,) * n, 1)})
        self.plant = open_fmu(version, plant, params={**start, **(plant_params or {})})
        self.ctrl = open_fmu(version, controller, params=gains or {}, inputs=dict(zip(REF, reference)))
        self.measured = tuple("theta%d" % i for i in range(1, n + 1)) + tuple("omega%d" % i for i in range(1, n + 1))
        self.taus = tuple("tau%d" % i for i in range(1, n + 1))
        self.plant_out = variables(self.plant, "output")
        self.ctrl_out = variables(self.ctrl, "output")

    def step(self, t, h):
        """One step from t; returns the plant's and the controller's Real outputs after it."""
        self.ctrl.set(**dict(zip(self.measured, self.plant.get(*self.measured))))
        self.ctrl.step(t, h)
        self.plant.set(**dict(zip(self.taus, self.ctrl.get(*self.taus))))
        self.plant.step(t, h)
        return self.plant.get(*self.plant_out) + self.ctrl.get(*self.ctrl_out) + [self.ctrl.singular()]

    def run(self, steps, h):
        return [self.step(k * h, h) for k in range(steps)]

    def messages(self):
        return self.plant.errors() + self.ctrl.errors()

    def close(self):
        self.plant.close()
        self.ctrl.close()
