"""The PoseTrajectory FMU: a tool pose reference source for the UR5's loop in tools without our harness."""

import math

from fmu_runtime.fmu_base import Bound, DefaultExperiment

from . import pose_references
from .reference_source import ReferenceSource

SHAPES = ("pose", "pose_circle")
QUATERNION = ("qw", "qx", "qy", "qz")
# name, unit, description, start, minimum; the defaults are the UR5 study's poses (docs/scenarios.md, "The UR5")
PARAMETERS = (
    ("x", "m", "set point x, base frame (shape = pose)", 0.626, None),
    ("y", "m", "set point y, base frame (shape = pose)", 0.309, None),
    ("z", "m", "set point z, base frame (shape = pose)", 0.513, None),
    ("center_x", "m", "circle centre x, base frame (shape = pose_circle)", 0.2825, None),
    ("center_y", "m", "circle centre y, base frame (shape = pose_circle)", 0.2051, None),
    ("center_z", "m", "circle centre z, base frame (shape = pose_circle)", 0.2411, None),
    ("radius", "m", "circle radius, >= 0 (shape = pose_circle)", 0.1, 0.0),
    ("period", "s", "circle period, > 0 (shape = pose_circle)", 2.0, 0.0),
    ("ramp", "s", "time over which the phase speed ramps in from 0 to 2 pi / period, >= 0; 0: no ramp "
     "(shape = pose_circle)", 1.0, 0.0),
    ("phase", "rad", "circle angle at t = 0, from the tool's y axis about its x (shape = pose_circle)", 0.0, None),
    ("qw", "1", "tool orientation quaternion, scalar part (normalized; both shapes)", 1.0, None),
    ("qx", "1", "tool orientation quaternion, x part (normalized; both shapes)", 0.0, None),
    ("qy", "1", "tool orientation quaternion, y part (normalized; both shapes)", 0.0, None),
    ("qz", "1", "tool orientation quaternion, z part (normalized; both shapes)", 0.0, None),
)
CIRCLE = ("shape", ("pose_circle",))   # a bound that holds while shape = pose_circle
MIN_NORM = 1e-9   # a quaternion this short is no rotation (harness.core.pose_signals refuses it alike)


class PoseTrajectory(ReferenceSource):
    """Tool pose reference p_d(t), q_d(t) and their rates (SPATIAL_SIGNALS), FMI co-simulation."""

    description = ("Tool pose reference source for the spatial controllers (QuatSmc, RvSmc6): outputs "
                   "the tool point's position, velocity, acceleration and the tool orientation, angular "
                   "velocity and acceleration, base frame, at the FMU's current time (after doStep(t, h): "
                   "at t + h; after initialization: at the start time). shape = pose (x, y, z, "
                   "qw..qz: a set point at rest) | pose_circle (a circle of radius about center_x..z in "
                   "the y-z plane of the constant orientation qw..qz, period, phase, its phase speed "
                   "ramped in over ramp seconds by a quintic smoothstep).")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=5.0, step_size=1e-3)
    SIGNALS = pose_references.SPATIAL_SIGNALS
    BOUNDS = {"period": Bound(strict=True, message="%s = %r s must be positive", when=CIRCLE),
              "radius": Bound(message="%s = %r m must not be negative", when=CIRCLE),
              "ramp": Bound(message="%s = %r s must not be negative", when=CIRCLE)}

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.declare("shape", "parameter", "pose_circle", None,
                     "reference shape: " + " | ".join(SHAPES), choices=SHAPES)
        for name, unit, text, start, minimum in PARAMETERS:
            self.declare(name, "parameter", start, unit, text, minimum=minimum)
        self.declare_outputs()
        self.parameters_changed()

    def _quaternion(self):
        return tuple(getattr(self, k) for k in QUATERNION)

    def rules(self):
        q = self._quaternion()
        if not math.sqrt(sum(c * c for c in q)) >= MIN_NORM:
            return ("qw, qx, qy, qz = %r, %r, %r, %r is no rotation: a quaternion of norm 0 (or not finite)"
                    % q)
        return None

    def make_shape(self):
        n = math.sqrt(sum(c * c for c in self._quaternion()))
        q = tuple(c / n for c in self._quaternion())
        if self.shape == "pose":
            return pose_references.pose((self.x, self.y, self.z), q)
        return pose_references.pose_circle((self.center_x, self.center_y, self.center_z), self.radius, q,
                                           self.period, self.ramp, self.phase)
