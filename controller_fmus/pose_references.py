"""Tool pose references in plain Python: p_d(t), q_d(t) and their rates.

The spatial controllers' (QuatSmc, RvSmc6) reference inputs, SPATIAL_SIGNALS:
the tool point's position, velocity and acceleration in the base frame and the
tool frame's orientation (a unit quaternion (w, x, y, z)), angular velocity
and angular acceleration, both in the base frame (docs/models.md, "The
quaternion CV-SMC").
"""

import math

from plant_fmu import quaternion

__all__ = ["SPATIAL_SIGNALS", "hold", "circle_and_turn"]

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
    ("qw_ref", None, "reference tool orientation, unit quaternion, scalar part"),
    ("qx_ref", None, "reference tool orientation, unit quaternion, x part"),
    ("qy_ref", None, "reference tool orientation, unit quaternion, y part"),
    ("qz_ref", None, "reference tool orientation, unit quaternion, z part"),
    ("wx_ref", "rad/s", "reference tool angular velocity, x (base frame)"),
    ("wy_ref", "rad/s", "reference tool angular velocity, y (base frame)"),
    ("wz_ref", "rad/s", "reference tool angular velocity, z (base frame)"),
    ("awx_ref", "rad/s2", "reference tool angular acceleration, x (base frame)"),
    ("awy_ref", "rad/s2", "reference tool angular acceleration, y (base frame)"),
    ("awz_ref", "rad/s2", "reference tool angular acceleration, z (base frame)"),
)


def hold(p, q):
    """A constant pose: the point p [m] and the unit quaternion q, at rest (the 19 values)."""
    values = tuple(p) + (0.0,) * 6 + tuple(q) + (0.0,) * 6
    return lambda t: values


def circle_and_turn(center, radius, period, q0, axis, amplitude, phase=0.0):
    """The tool point on a circle in the base frame's y-z plane about `center` [m] (radius [m],
    period [s], angle `phase` [rad] at t = 0), the tool frame turning q_d = exp(theta a) q0 about
    the fixed base-frame unit axis a with theta = amplitude sin(2 pi t / period) [rad].

    docs/models.md, "The quaternion CV-SMC": a rotation about a fixed base axis has
    omega_d = theta' a and omegadot_d = theta'' a.
    """
    w = 2.0 * math.pi / period
    ax = quaternion.scale(1.0 / quaternion.norm(axis), axis)

    def shape(t):
        c, s = math.cos(phase + w * t), math.sin(phase + w * t)
        p = (center[0], center[1] + radius * c, center[2] + radius * s)
        v = (0.0, -radius * w * s, radius * w * c)
        a = (0.0, -radius * w * w * c, -radius * w * w * s)
        st, ct = math.sin(w * t), math.cos(w * t)
        theta, rate, accel = amplitude * st, amplitude * w * ct, -amplitude * w * w * st
        q = quaternion.mul(quaternion.exp(quaternion.scale(theta, ax)), q0)
        return p + v + a + q + quaternion.scale(rate, ax) + quaternion.scale(accel, ax)
    return shape
