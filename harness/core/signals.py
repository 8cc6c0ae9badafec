"""Injected signals on the time grid: references, disturbance torques, sensor noise.

Every function takes the communication points t [s] (a numpy array) and
returns arrays over them, so a run's signals are computed once, before
stepping. Random signals draw from numpy's PCG64 generator seeded from the
scenario, so the same scenario gives the same samples on any machine.
"""

import math
from pathlib import Path

import numpy as np

from . import schema

__all__ = ["SignalError", "Reference", "reference", "disturbance", "sensor_noise", "reach", "check_reachable"]


class SignalError(ValueError):
    """A signal's specification is invalid (message names the key)."""


class Reference:
    """TCP reference p_d(t), its velocity and acceleration, each (x, y) arrays [m, m/s, m/s^2]."""

    def __init__(self, x, y, vx, vy, ax, ay):
        self.x, self.y, self.vx, self.vy, self.ax, self.ay = x, y, vx, vy, ax, ay

    def columns(self):
        """Signals by the controllers' input names."""
        return {"x_ref": self.x, "y_ref": self.y, "vx_ref": self.vx, "vy_ref": self.vy,
                "ax_ref": self.ax, "ay_ref": self.ay}


def _checked(section, spec):
    """spec, if its keys and values are those harness.core.schema allows for the section; else SignalError."""
    problem = schema.signal_problem(section, spec)
    if problem:
        raise SignalError(problem)
    return spec


def _num(spec, key, default=None):
    """A checked number of spec as a float (the check ran: a missing key has a default)."""
    return float(spec.get(key, default))


# --- references ----------------------------------------------------------------

def point(t, x, y):
    """Constant set point."""
    z = np.zeros_like(t)
    return Reference(np.full_like(t, x), np.full_like(t, y), z, z.copy(), z.copy(), z.copy())


def thesis_tracking(t):
    """The project's stand-in for the thesis's Figure 5.1 trajectory, derivatives analytic.

    # docs/models.md, Reference trajectories: thesis_tracking, z_d = r e^{j phi}, r = 0.22 + 0.07 cos(2 pi (t - 4.7)/7.5),
    #               phi = atan2(0.2, 0.1) + 0.8 sin(2 pi t / 7.5)
    """
    w = 2.0 * math.pi / 7.5
    r = 0.22 + 0.07 * np.cos(w * (t - 4.7))
    dr = -0.07 * w * np.sin(w * (t - 4.7))
    ddr = -0.07 * w * w * np.cos(w * (t - 4.7))
    phi = math.atan2(0.2, 0.1) + 0.8 * np.sin(w * t)
    dphi = 0.8 * w * np.cos(w * t)
    ddphi = -0.8 * w * w * np.sin(w * t)
    return _polar(r, dr, ddr, phi, dphi, ddphi)


def circle(t, center_x, center_y, radius, period, phase=0.0):
    """Uniform circle, counter-clockwise, angle phase [rad] at t = 0."""
    w = 2.0 * math.pi / period
    phi = phase + w * t
    r = np.full_like(t, radius)
    zero = np.zeros_like(t)
    ref = _polar(r, zero, zero, phi, np.full_like(t, w), zero)
    ref.x = ref.x + center_x
    ref.y = ref.y + center_y
    return ref


def _polar(r, dr, ddr, phi, dphi, ddphi):
    # z = r e^{j phi}: zdot = (dr + j r dphi) e^{j phi},
    # zddot = (ddr - r dphi^2 + j (2 dr dphi + r ddphi)) e^{j phi}
    e = np.exp(1j * phi)
    z = r * e
    zd = (dr + 1j * r * dphi) * e
    zdd = (ddr - r * dphi ** 2 + 1j * (2.0 * dr * dphi + r * ddphi)) * e
    return Reference(z.real, z.imag, zd.real, zd.imag, zdd.real, zdd.imag)


def read_table(path):
    """Read a `t,x,y` CSV (header row; s, m, m); returns three arrays."""
    try:
        with open(path, newline="") as f:
            header = f.readline().strip().replace(" ", "").lower()
            data = np.loadtxt(f, delimiter=",", ndmin=2)
    except OSError as exc:
        raise SignalError("cannot read reference table %s: %s" % (path, exc.strerror or exc)) from None
    except ValueError as exc:
        raise SignalError("reference table %s is not numeric CSV: %s" % (path, exc)) from None
    if header != "t,x,y":
        raise SignalError("reference table %s: header must be 't,x,y', got %r" % (path, header))
    if data.shape[1] != 3 or data.shape[0] < 2:
        raise SignalError("reference table %s: need at least 2 rows of 3 columns t,x,y" % path)
    if not np.isfinite(data).all():
        raise SignalError("reference table %s holds non-finite values" % path)
    t, x, y = data.T
    if not (np.diff(t) > 0).all():
        i = int(np.argmax(~(np.diff(t) > 0)))
        raise SignalError("reference table %s: time is not strictly increasing at row %d (t = %g after %g)"
                          % (path, i + 3, t[i + 1], t[i]))
    return t, x, y


def table(t, path):
    """C2 cubic spline (not-a-knot ends) through a t,x,y table; must cover [t[0], t[-1]]."""
    from scipy.interpolate import CubicSpline

    tt, x, y = read_table(path)
    if tt[0] > t[0] + 1e-12 or tt[-1] < t[-1] - 1e-12:
        raise SignalError("reference table %s covers [%g, %g] s, the run needs [%g, %g] s"
                          % (path, tt[0], tt[-1], t[0], t[-1]))
    if len(tt) < 4:
        raise SignalError("reference table %s: a not-a-knot cubic spline needs at least 4 rows" % path)
    sx, sy = CubicSpline(tt, x), CubicSpline(tt, y)
    return Reference(sx(t), sy(t), sx(t, 1), sy(t, 1), sx(t, 2), sy(t, 2))


def reference(spec, t, base_dir="."):
    """The reference described by a scenario's [reference] table (keys: harness.core.schema.SIGNALS)."""
    kind = _checked("reference", spec).get("type", schema.default_type("reference"))
    if kind == "point":
        return point(t, _num(spec, "x"), _num(spec, "y"))
    if kind == "thesis_tracking":
        return thesis_tracking(t)
    if kind in ("pose", "pose_circle"):
        raise SignalError("[reference] type = \"%s\" is a tool pose, the UR5's ([plant] model = \"ur5\"); "
                          "a planar arm follows point, thesis_tracking, circle or csv" % kind)
    if kind == "circle":
        return circle(t, _num(spec, "center_x"), _num(spec, "center_y"), _num(spec, "radius"),
                      _num(spec, "period"), _num(spec, "phase", 0.0))
    p = Path(spec["path"])  # kind == "csv"
    return table(t, p if p.is_absolute() else Path(base_dir) / p)


def reach(lengths):
    """The annulus (r_min, r_max) [m] a planar chain's TCP reaches: r_max = sum l_i,
    r_min = max(0, 2 max l_i - sum l_i) (|l1 - l2| for two links)."""
    total = float(sum(lengths))
    return max(0.0, 2.0 * max(lengths) - total), total


def check_reachable(ref, lengths, t):
    """Refuse a reference leaving the annulus the chain of link lengths [m] reaches."""
    r = np.hypot(ref.x, ref.y)
    lo, hi = reach(lengths)
    bad = (r > hi * (1 + 1e-12)) | (r < lo * (1 - 1e-12))
    if bad.any():
        i = int(np.argmax(bad))
        raise SignalError("the reference leaves the reachable annulus %.6g m <= |p| <= %.6g m "
                          "(plant %s): |p| = %.6g m at t = %.6g s (x = %.6g, y = %.6g)"
                          % (lo, hi, ", ".join("l%d = %g m" % (i + 1, v) for i, v in enumerate(lengths)),
                             r[i], t[i], ref.x[i], ref.y[i]))


# --- disturbance torques -------------------------------------------------------------

def disturbance(spec, t, seed, links=2):
    """Disturbance torques (tau_d1, ..., tau_dN) [N.m], N = links, from a scenario's [disturbance] table.

    type: none | constant (tau1, tau2, tau3) | step (tau<i> from `time` on) |
    sine (tau<i> amplitudes, frequency [Hz], phase [rad]) |
    white (std<i> [N.m], Gaussian, one draw per communication step; `seed`).
    A joint's key defaults to 0. Keys and their kinds: harness.core.schema.SIGNALS.
    """
    kind = _checked("disturbance", spec).get("type", schema.default_type("disturbance"))
    joints = range(1, links + 1)
    if kind == "none":
        return tuple(np.zeros_like(t) for _ in joints)
    if kind == "constant":
        return tuple(np.full_like(t, _num(spec, "tau%d" % i, 0.0)) for i in joints)
    if kind == "step":
        on = t >= _num(spec, "time") - 1e-12
        return tuple(on * _num(spec, "tau%d" % i, 0.0) for i in joints)
    if kind == "sine":
        s = np.sin(2.0 * math.pi * _num(spec, "frequency") * t + _num(spec, "phase", 0.0))
        return tuple(_num(spec, "tau%d" % i, 0.0) * s for i in joints)
    # kind == "white": row i of the draws is joint i's, whatever the number of joints
    rng = np.random.Generator(np.random.PCG64([spec.get("seed", seed), 1]))
    draws = rng.standard_normal((links, t.size))
    return tuple(_num(spec, "std%d" % i, 0.0) * draws[i - 1] for i in joints)


# --- sensor noise ----------------------------------------------------------------

CHANNELS = schema.NOISE_CHANNELS  # channel -> SI unit


def noise_std(spec):
    """Standard deviations [SI] of a scenario's [noise] table by channel, only those > 0; checked.

    Keys: `<channel>` = std in the channel's SI unit, or for angles and rates
    `<channel>_deg` = std in deg (deg/s); `seed` (int). Channels: theta1,
    theta2, omega1, omega2, and for the 3-link arm theta3, omega3 (harness.core.schema.NOISE).
    """
    _checked("noise", spec)
    out = {}
    for channel in CHANNELS:
        std = _num(spec, channel) if channel in spec else math.radians(_num(spec, channel + "_deg", 0.0))
        if std > 0.0:
            out[channel] = std
    return out


def sensor_noise(spec, t, seed):
    """Additive Gaussian noise per measured channel, {channel: array} in SI units.

    The [noise] keys are those of `noise_std`. Each channel draws from its
    own stream, so adding a channel does not change another's samples.
    """
    stds = noise_std(spec)
    seed = spec.get("seed", seed)
    out = {}
    for i, channel in enumerate(CHANNELS):
        if channel in stds:
            rng = np.random.Generator(np.random.PCG64([seed, 100 + i]))
            out[channel] = stds[channel] * rng.standard_normal(t.size)
    return out
