"""TCP reference shapes in plain Python: p_d(t), its velocity and acceleration.

Each shape maps a time t [s] to (x, y, vx, vy, ax, ay) [m, m/s, m/s^2]. They
mirror harness.core.signals (numpy, vectorised) so that the Trajectory FMU gives
a tool the same references the harness injects; a test compares the two.
"""

import bisect
import cmath
import math

__all__ = ["SIGNALS", "point", "thesis_tracking", "circle", "Table", "TableError", "read_table"]

# The reference signals: the Trajectory FMU's outputs, the controllers' inputs.
SIGNALS = (
    ("x_ref", "m", "reference TCP position, x"),
    ("y_ref", "m", "reference TCP position, y"),
    ("vx_ref", "m/s", "reference TCP velocity, x"),
    ("vy_ref", "m/s", "reference TCP velocity, y"),
    ("ax_ref", "m/s2", "reference TCP acceleration, x"),
    ("ay_ref", "m/s2", "reference TCP acceleration, y"),
)


def point(x, y):
    """Constant set point."""
    values = (x, y, 0.0, 0.0, 0.0, 0.0)
    return lambda t: values


def _polar(r, dr, ddr, phi, dphi, ddphi):
    # z = r e^{j phi}: zdot = (dr + j r dphi) e^{j phi},
    # zddot = (ddr - r dphi^2 + j (2 dr dphi + r ddphi)) e^{j phi}
    e = cmath.exp(1j * phi)
    z = r * e
    zd = (dr + 1j * r * dphi) * e
    zdd = (ddr - r * dphi * dphi + 1j * (2.0 * dr * dphi + r * ddphi)) * e
    return z.real, z.imag, zd.real, zd.imag, zdd.real, zdd.imag


def thesis_tracking(t):
    """The project's stand-in for the thesis's Figure 5.1 trajectory.

    # docs/models.md, Reference trajectories: thesis_tracking, z_d = r e^{j phi}, r = 0.22 + 0.07 cos(2 pi (t - 4.7)/7.5),
    #               phi = atan2(0.2, 0.1) + 0.8 sin(2 pi t / 7.5)
    """
    w = 2.0 * math.pi / 7.5
    c, s = math.cos(w * (t - 4.7)), math.sin(w * (t - 4.7))
    r, dr, ddr = 0.22 + 0.07 * c, -0.07 * w * s, -0.07 * w * w * c
    c, s = math.cos(w * t), math.sin(w * t)
    phi, dphi, ddphi = math.atan2(0.2, 0.1) + 0.8 * s, 0.8 * w * c, -0.8 * w * w * s
    return _polar(r, dr, ddr, phi, dphi, ddphi)


def circle(center_x, center_y, radius, period, phase=0.0):
    """Uniform circle, counter-clockwise, angle `phase` [rad] at t = 0."""
    w = 2.0 * math.pi / period

    def shape(t):
        x, y, vx, vy, ax, ay = _polar(radius, 0.0, 0.0, phase + w * t, w, 0.0)
        return x + center_x, y + center_y, vx, vy, ax, ay
    return shape


class TableError(ValueError):
    """A reference table cannot be read or splined (message names the file)."""


def read_table(path):
    """Rows of a `t,x,y` CSV (header row; s, m, m) as three lists, checked."""
    try:
        with open(path, newline="") as f:
            lines = f.read().splitlines()
    except OSError as exc:
        raise TableError("cannot read reference table %s: %s" % (path, exc.strerror or exc)) from None
    header = lines[0].replace(" ", "").lower() if lines else ""
    if header != "t,x,y":
        raise TableError("reference table %s: header must be 't,x,y', got %r" % (path, header))
    t, x, y = [], [], []
    for number, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        cells = line.split(",")
        try:
            values = [float(c) for c in cells]
        except ValueError:
            raise TableError("reference table %s, line %d: not numeric: %r" % (path, number, line)) from None
        if len(values) != 3 or not all(math.isfinite(v) for v in values):
            raise TableError("reference table %s, line %d: need 3 finite numbers t,x,y, got %r"
                             % (path, number, line))
        if t and not values[0] > t[-1]:
            raise TableError("reference table %s, line %d: time is not strictly increasing "
                             "(t = %g after %g)" % (path, number, values[0], t[-1]))
        t.append(values[0])
        x.append(values[1])
        y.append(values[2])
    if len(t) < 4:
        raise TableError("reference table %s: a not-a-knot cubic spline needs at least 4 rows, got %d"
                         % (path, len(t)))
    return t, x, y


def _not_a_knot(t, y):
    """Second derivatives M_i of the not-a-knot cubic spline through (t_i, y_i), n >= 4.

    Interior rows: h_{i-1} M_{i-1} + 2 (h_{i-1} + h_i) M_i + h_i M_{i+1} = 6 (d_i - d_{i-1}),
    d_i = (y_{i+1} - y_i) / h_i. Not-a-knot (third derivative continuous at t_1 and
    t_{n-2}) gives M_0 and M_{n-1} from their neighbours; substituting them leaves a
    tridiagonal system in M_1 .. M_{n-2}, solved by the Thomas algorithm.
    """
    n = len(t)
    h = [t[i + 1] - t[i] for i in range(n - 1)]
    d = [(y[i + 1] - y[i]) / h[i] for i in range(n - 1)]
    lower, diag, upper, rhs = [], [], [], []
    for i in range(1, n - 1):
        lower.append(h[i - 1])
        diag.append(2.0 * (h[i - 1] + h[i]))
        upper.append(h[i])
        rhs.append(6.0 * (d[i] - d[i - 1]))
    # M_0 = ((h0 + h1) M_1 - h0 M_2) / h1, into the first interior row
    h0, h1 = h[0], h[1]
    diag[0] += lower[0] * (h0 + h1) / h1
    upper[0] -= lower[0] * h0 / h1
    # M_{n-1} = ((a + b) M_{n-2} - b M_{n-3}) / a with a = h_{n-3}, b = h_{n-2}
    a, b = h[-2], h[-1]
    diag[-1] += upper[-1] * (a + b) / a
    lower[-1] -= upper[-1] * b / a
    m = len(diag)
    for i in range(1, m):
        w = lower[i] / diag[i - 1]
        diag[i] -= w * upper[i - 1]
        rhs[i] -= w * rhs[i - 1]
    inner = [0.0] * m
    inner[-1] = rhs[-1] / diag[-1]
    for i in range(m - 2, -1, -1):
        inner[i] = (rhs[i] - upper[i] * inner[i + 1]) / diag[i]
    first = ((h0 + h1) * inner[0] - h0 * inner[1]) / h1
    last = ((a + b) * inner[-1] - b * inner[-2]) / a
    return [first] + inner + [last]


class Table:
    """C2 not-a-knot cubic splines x(t), y(t) through a t,x,y table (scipy's CubicSpline default)."""

    def __init__(self, t, x, y):
        self.t, self.x, self.y = list(t), list(x), list(y)
        self.mx, self.my = _not_a_knot(self.t, self.x), _not_a_knot(self.t, self.y)
        self.span = (self.t[0], self.t[-1])

    def covers(self, t):
        lo, hi = self.span
        slack = 1e-12 * max(1.0, abs(lo), abs(hi))
        return lo - slack <= t <= hi + slack

    def _eval(self, i, t, y, m):
        h = self.t[i + 1] - self.t[i]
        a, b = self.t[i + 1] - t, t - self.t[i]
        ca, cb = y[i] / h - m[i] * h / 6.0, y[i + 1] / h - m[i + 1] * h / 6.0
        value = (m[i] * a ** 3 + m[i + 1] * b ** 3) / (6.0 * h) + ca * a + cb * b
        rate = (m[i + 1] * b * b - m[i] * a * a) / (2.0 * h) - ca + cb
        accel = (m[i] * a + m[i + 1] * b) / h
        return value, rate, accel

    def __call__(self, t):
        i = min(max(bisect.bisect_right(self.t, t) - 1, 0), len(self.t) - 2)
        x, vx, ax = self._eval(i, t, self.x, self.mx)
        y, vy, ay = self._eval(i, t, self.y, self.my)
        return x, y, vx, vy, ax, ay
