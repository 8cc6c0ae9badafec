"""Tool pose references in plain Python: p_d(t), q_d(t) and their rates.

The spatial controllers' (QuatSmc, RvSmc6) reference inputs, SPATIAL_SIGNALS:
the tool point's position, velocity and acceleration in the base frame and the
tool frame's orientation (a unit quaternion (w, x, y, z)), angular velocity
and angular acceleration, both in the base frame (docs/models.md, "The
quaternion CV-SMC"). A sample of them is a PoseReference, the 19 values
grouped by what they are, so that a law reads each part by its name (ref.q).
"""

import math
from collections import namedtuple

from plant_fmu import quaternion

__all__ = ["SPATIAL_SIGNALS", "LAYOUT", "PoseReference", "hold", "pose", "pose_circle", "ramp_phase"]

# The pose reference signals: the spatial controllers' inputs, in this order.
SPATIAL_SIGNALS = (
    ("x_ref", "m", "reference tool position, x (base frame)"),
    ("y_ref", "m", "reference tool position, y (base frame)"),
    ("z_ref", "m", "reference tool position, z (base frame)"),
    ("vx_ref", "m/s", "reference tool velocity, x (base frame)"),
    ("vy_ref", "m/s", "reference tool velocity, y (base frame)"),
    ("vz_ref", "m/s", "reference tool velocity, z (base frame)"),
    ("ax_ref", "m/s2", "reference tool acceleration, x (base frame)"),
    ("ay_ref", "m/s2", "reference tool acceleration, y (base frame)"),
    ("az_ref", "m/s2", "reference tool acceleration, z (base frame)"),
    ("qw_ref", "1", "reference tool orientation, unit quaternion, scalar part"),
    ("qx_ref", "1", "reference tool orientation, unit quaternion, x part"),
    ("qy_ref", "1", "reference tool orientation, unit quaternion, y part"),
    ("qz_ref", "1", "reference tool orientation, unit quaternion, z part"),
    ("wx_ref", "rad/s", "reference tool angular velocity, x (base frame)"),
    ("wy_ref", "rad/s", "reference tool angular velocity, y (base frame)"),
    ("wz_ref", "rad/s", "reference tool angular velocity, z (base frame)"),
    ("awx_ref", "rad/s2", "reference tool angular acceleration, x (base frame)"),
    ("awy_ref", "rad/s2", "reference tool angular acceleration, y (base frame)"),
    ("awz_ref", "rad/s2", "reference tool angular acceleration, z (base frame)"),
)

# SPATIAL_SIGNALS grouped, in their order: (PoseReference's field, how many signals it holds), the
# fields named as harness.core.pose_signals.PoseReference's arrays are
LAYOUT = (("p", 3), ("v", 3), ("a", 3), ("q", 4), ("w", 3), ("aw", 3))
_SLICES = tuple(slice(start, start + n) for start, (_, n) in
                zip([sum(n for _, n in LAYOUT[:k]) for k in range(len(LAYOUT))], LAYOUT))
_ZERO = (0.0, 0.0, 0.0)


class PoseReference(namedtuple("PoseReference", [field for field, _ in LAYOUT])):
    """One sample of the pose reference, each field a tuple: p [m], v [m/s], a [m/s2] of the tool
    point; q, the tool frame's unit quaternion (w, x, y, z); w [rad/s] and aw [rad/s2], its angular
    velocity and acceleration; all in the base frame."""

    __slots__ = ()

    @classmethod
    def of(cls, values):
        """The PoseReference of the 19 values in SPATIAL_SIGNALS' order (a tuple or list)."""
        values = tuple(values)
        return cls(*(values[s] for s in _SLICES))

    def values(self):
        """The 19 values in SPATIAL_SIGNALS' order."""
        return self.p + self.v + self.a + self.q + self.w + self.aw


def hold(p, q):
    """A constant pose: the point p [m] and the unit quaternion q, at rest (the 19 values)."""
    values = PoseReference(tuple(p), _ZERO, _ZERO, tuple(q), _ZERO, _ZERO).values()
    return lambda t: values


def pose(position, q):
    """docs/scenarios.md, "The UR5": the `pose` shape, a set point at rest: position [m] and the
    unit quaternion q (w, x, y, z) constant, every rate zero (the 19 values)."""
    return hold(position, q)


def ramp_phase(t, period, ramp, phase=0.0):
    """(phi, dphi, ddphi) of the circle's phase at t [s] (rad, rad/s, rad/s2): speed 2 pi / period
    reached at t = ramp [s] through the quintic smoothstep b(s) = 10 s^3 - 15 s^4 + 6 s^5,
    phi = phase + w int_0^t b(u / ramp) du (ramp <= 0: no ramp)."""
    w = 2.0 * math.pi / period
    if ramp <= 0.0:
        return phase + w * t, w, 0.0
    s = min(max(t / ramp, 0.0), 1.0)
    b = s ** 3 * (10.0 - 15.0 * s + 6.0 * s * s)
    db = 30.0 * s * s * (1.0 - s) ** 2 / ramp
    # int_0^s b = s^4 (2.5 - 3 s + s^2); beyond the ramp the speed is w
    integral = ramp * s ** 4 * (2.5 - 3.0 * s + s * s) + max(t - ramp, 0.0)
    return phase + w * integral, w * b, w * db


def pose_circle(center, radius, q, period, ramp, phase=0.0):
    """docs/scenarios.md, "The UR5": the `pose_circle` shape. The tool point on the circle of
    `radius` [m] about `center` [m] in the y-z plane of the constant unit quaternion q, phase 0
    along the tool's y axis, counter-clockwise about its x; the phase ramps in (ramp_phase:
    period [s], ramp [s], phase [rad]); the orientation is q, at rest."""
    r = quaternion.to_matrix(q)
    ey, ez = (r[0][1], r[1][1], r[2][1]), (r[0][2], r[1][2], r[2][2])
    q = tuple(q)

    def shape(t):
        phi, dphi, ddphi = ramp_phase(t, period, ramp, phase)
        c, s = math.cos(phi), math.sin(phi)
        radial = tuple(c * ey[i] + s * ez[i] for i in range(3))
        tangent = tuple(-s * ey[i] + c * ez[i] for i in range(3))
        p = tuple(center[i] + radius * radial[i] for i in range(3))
        v = tuple(radius * dphi * tangent[i] for i in range(3))
        a = tuple(radius * (ddphi * tangent[i] - dphi * dphi * radial[i]) for i in range(3))
        return PoseReference(p, v, a, q, _ZERO, _ZERO).values()
    return shape
