"""The Trajectory FMU: a TCP reference source for tools without our harness."""

import os

from fmu_runtime.fmu_base import DefaultExperiment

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
        self.refresh()

    def table_path(self):
        if self.table_file:
            return self.table_file
        return os.path.join(os.path.dirname(os.path.abspath(__file__)), SHIPPED_TABLE)

    def validate(self):
        if self.shape == "circle":
            if not self.period > 0.0:
                return "period = %r s must be positive" % self.period
            if self.radius < 0.0:
                return "radius = %r m must not be negative" % self.radius
        if self.shape == "table":
            return self.rebuild()
        return None

    def rebuild(self):
        """Make the shape function from the parameters; an error message for a bad table, else None."""
        if self.shape == "point":
            self.shape_fn = references.point(self.x, self.y)
        elif self.shape == "thesis_tracking":
            self.shape_fn = references.thesis_tracking
        elif self.shape == "circle":
            self.shape_fn = references.circle(self.center_x, self.center_y, self.radius,
                                              self.period if self.period > 0.0 else 1.0, self.phase)
        else:
            try:
                self.shape_fn = references.Table(*references.read_table(self.table_path()))
            except references.TableError as exc:
                self.shape_fn = None
                return str(exc)
        return None

    def refresh(self):
        # A table is read by validate, which runs first whenever parameters change.
        if not self._stepping and self.shape != "table" and self.rebuild() is not None:
            return False
        return self._publish(self.time)

    def outside(self, t):
        fn = self.shape_fn
        if isinstance(fn, references.Table) and not fn.covers(t):
            return ("%s: t = %.9g s is outside the reference table %s, which covers [%g, %g] s"
                    % (self.instance_name, t, self.table_path(), fn.span[0], fn.span[1]))
        return None
