"""The Trajectory FMU: a TCP reference source for tools without our harness."""

import os

from fmu_runtime.fmu_base import Bound, DefaultExperiment

from . import references
from .reference_source import ReferenceSource

SHAPES = ("point", "thesis_tracking", "circle", "table")
SHIPPED_TABLE = "reference_table.csv"   # shipped beside this module: the thesis stand-in, every 0.1 s
# name, unit, description, start, minimum, the shapes it applies to
PARAMETERS = (
    ("x", "m", "set point x (shape = point)", 0.1, None, "point"),
    ("y", "m", "set point y (shape = point)", 0.2, None, "point"),
    ("center_x", "m", "circle centre x (shape = circle)", 0.15, None, "circle"),
    ("center_y", "m", "circle centre y (shape = circle)", 0.0, None, "circle"),
    ("radius", "m", "circle radius (shape = circle)", 0.05, 0.0, "circle"),
    ("period", "s", "circle period, > 0 (shape = circle)", 2.0, 0.0, "circle"),
    ("phase", "rad", "circle angle at t = 0, counter-clockwise from +x (shape = circle)", 0.0, None, "circle"),
)


CIRCLE = ("shape", ("circle",))   # a bound that holds while shape = circle


class Trajectory(ReferenceSource):
    """TCP reference p_d(t), velocity and acceleration, FMI 2.0 co-simulation."""

    description = ("TCP reference source: outputs p_d(t), its velocity and acceleration at the FMU's "
                   "current time (after doStep(t, h): at t + h; after initialization: at the start "
                   "time). shape = point (x, y) | thesis_tracking (the thesis's Figure 5.1 stand-in, "
                   "harness.core.signals.thesis_tracking) | circle (center_x, center_y, radius, period, "
                   "phase) | table (not-a-knot cubic spline through a t,x,y CSV: table_file, or the "
                   "shipped thesis_tracking samples every 0.1 s over [0, 7.5] s when empty; a time "
                   "outside the table is an error).")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=7.5, step_size=1e-4)
    SIGNALS = references.SIGNALS
    BOUNDS = {"period": Bound(strict=True, message="%s = %r s must be positive", when=CIRCLE),
              "radius": Bound(message="%s = %r m must not be negative", when=CIRCLE)}

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.declare("shape", "parameter", "thesis_tracking", None,
                     "reference shape: " + " | ".join(SHAPES), choices=SHAPES)
        for name, unit, text, start, minimum, _ in PARAMETERS:
            self.declare(name, "parameter", start, unit, text, minimum=minimum)
        self.declare("table_file", "parameter", "", None,
                     "t,x,y CSV (s, m, m; header row) for shape = table: an absolute path, or relative "
                     "to the importer's working directory; empty = the table shipped in the FMU")
        self.declare_outputs()
        self.parameters_changed()

    def table_path(self):
        if self.table_file:
            return self.table_file
        return os.path.join(os.path.dirname(os.path.abspath(__file__)), SHIPPED_TABLE)

    def rules(self):
        # the table, which only reading tells (the shape of every other choice is made from bounds)
        if self.shape == "table":
            try:
                self.make_shape()
            except references.TableError as exc:
                return str(exc)
        return None

    def make_shape(self):
        if self.shape == "point":
            return references.point(self.x, self.y)
        if self.shape == "thesis_tracking":
            return references.thesis_tracking
        if self.shape == "circle":
            return references.circle(self.center_x, self.center_y, self.radius, self.period, self.phase)
        return references.Table(*references.read_table(self.table_path()))

    def outside(self, t):
        fn = self.shape_fn
        if isinstance(fn, references.Table) and not fn.covers(t):
            return ("%s: t = %.9g s is outside the reference table %s, which covers [%g, %g] s"
                    % (self.instance_name, t, self.table_path(), fn.span[0], fn.span[1]))
        return None
