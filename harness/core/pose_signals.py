"""Tool pose references on the time grid: p_d(t), q_d(t) and their rates, for the spatial arm.

The spatial controllers' reference inputs are SPATIAL_SIGNALS
(controller_fmus/pose_references.py): position, velocity and acceleration of the tool point in
the base frame [m, m/s, m/s2]; the tool frame's orientation as a unit quaternion (w, x, y, z),
its angular velocity and angular acceleration in the base frame [rad/s, rad/s2]. Two shapes
(docs/scenarios.md, "The UR5"):

* `pose`: a set point, p_d and q_d constant, every rate zero (regulation);
* `pose_circle`: a circle of `radius` about a centre in the y-z plane of a constant tool
  orientation q_c, so the tool axis (the tool frame's x, the UR5's flange normal) stays normal
  to the circle's plane. The phase
  speed ramps in from 0 to 2 pi / period over `ramp` seconds with the quintic smoothstep
  b(s) = 10 s^3 - 15 s^4 + 6 s^5, so the phase's first and second derivatives, and with them
  the velocity and the acceleration of the tool point, are continuous.
"""

import math

import numpy as np
from scipy.spatial.transform import Rotation

from . import schema
from .signals import SignalError

__all__ = ["PoseReference", "pose", "pose_circle", "reference", "ramp_phase", "SHAPES", "orientation_error"]

SHAPES = ("pose", "pose_circle")


class PoseReference:
    """A tool pose reference over the time grid: each attribute an array (n,) or (n, 3) / (n, 4)."""

    def __init__(self, p, v, a, q, w, aw):
        self.p, self.v, self.a, self.q, self.w, self.aw = p, v, a, q, w, aw

    def columns(self):
        """Signals by the spatial controllers' input names (SPATIAL_SIGNALS)."""
        out = {}
        for prefix, block in (("", self.p), ("v", self.v), ("a", self.a)):
            out.update({"%s%s_ref" % (prefix, c): block[:, i] for i, c in enumerate("xyz")})
        out.update({"q%s_ref" % c: self.q[:, i] for i, c in enumerate("wxyz")})
        for prefix, block in (("w", self.w), ("aw", self.aw)):
            out.update({"%s%s_ref" % (prefix, c): block[:, i] for i, c in enumerate("xyz")})
        return out


def _unit(spec, keys):
    """The unit quaternion (w, x, y, z) of spec's keys, normalized; SignalError if it is zero."""
    q = np.array([float(spec[k]) for k in keys])
    n = float(np.linalg.norm(q))
    if n < 1e-9:
        raise SignalError("[reference] %s = %s is no rotation: a quaternion of norm 0"
                          % (", ".join(keys), ", ".join(schema.as_toml(spec[k]) for k in keys)))
    return q / n


def pose(t, position, quaternion):
    """A constant pose: position (3,) [m], quaternion (w, x, y, z) unit; every rate zero."""
    n = len(t)
    zero = np.zeros((n, 3))
    return PoseReference(np.tile(np.asarray(position, float), (n, 1)), zero, zero.copy(),
                         np.tile(np.asarray(quaternion, float), (n, 1)), zero.copy(), zero.copy())


def ramp_phase(t, period, ramp, phase=0.0):
    """(phi, dphi, ddphi) of the circle's phase [rad, rad/s, rad/s2]: speed 2 pi / period reached
    at t = ramp [s] through the quintic smoothstep b (phi = w int_0^t b(s/ramp) ds; ramp 0: none)."""
    w = 2.0 * math.pi / period
    if ramp <= 0.0:
        return phase + w * t, np.full_like(t, w), np.zeros_like(t)
    s = np.clip(t / ramp, 0.0, 1.0)
    b = s ** 3 * (10.0 - 15.0 * s + 6.0 * s * s)
    db = 30.0 * s * s * (1.0 - s) ** 2 / ramp
    # int_0^s b = s^4 (2.5 - 3 s + s^2); beyond the ramp the speed is w
    integral = ramp * s ** 4 * (2.5 - 3.0 * s + s * s) + np.maximum(t - ramp, 0.0)
    return phase + w * integral, w * b, w * db


def pose_circle(t, center, radius, quaternion, period, ramp, phase=0.0):
    """The circle of radius [m] about center (3,) in the y-z plane of the constant tool
    orientation quaternion, phase 0 along the tool's y axis, counter-clockwise about its x."""
    R = Rotation.from_quat(quaternion, scalar_first=True).as_matrix()
    ey, ez = R[:, 1], R[:, 2]
    phi, dphi, ddphi = ramp_phase(t, period, ramp, phase)
    c, s = np.cos(phi)[:, None], np.sin(phi)[:, None]
    radial, tangent = c * ey + s * ez, -s * ey + c * ez
    p = np.asarray(center, float) + radius * radial
    v = radius * dphi[:, None] * tangent
    a = radius * (ddphi[:, None] * tangent - (dphi ** 2)[:, None] * radial)
    n = len(t)
    zero = np.zeros((n, 3))
    return PoseReference(p, v, a, np.tile(np.asarray(quaternion, float), (n, 1)), zero, zero.copy())


def reference(spec, t):
    """The pose reference of a UR5 scenario's [reference] table (keys: schema.SIGNALS)."""
    problem = schema.signal_problem("reference", spec)
    if problem:
        raise SignalError(problem)
    kind = spec.get("type")
    if kind not in SHAPES:
        raise SignalError("[reference] type = %s is a planar reference; the UR5 follows a tool pose: "
                          "type = %s" % (schema.as_toml(kind), " or ".join('"%s"' % s for s in SHAPES)))
    q = _unit(spec, ("qw", "qx", "qy", "qz"))
    if kind == "pose":
        return pose(t, [float(spec[k]) for k in ("x", "y", "z")], q)
    return pose_circle(t, [float(spec[k]) for k in ("center_x", "center_y", "center_z")], float(spec["radius"]),
                       q, float(spec["period"]), float(spec.get("ramp", 0.0)), float(spec.get("phase", 0.0)))


def orientation_error(q, q_ref):
    """The angle [rad] of the rotation between two orientations, 2 acos(|eta|) with (eta, eps) =
    q_ref* q (rows of (n, 4) arrays of unit quaternions; q and -q are one rotation). Computed as
    2 atan2(|eps|, |eta|), the same angle, exact near 0 where acos loses digits."""
    q, r = np.asarray(q, float), np.asarray(q_ref, float)
    eta = np.sum(q * r, axis=1)
    # vector part of conj(r) q: r_w q_v - q_w r_v - r_v x q_v
    eps = r[:, :1] * q[:, 1:] - q[:, :1] * r[:, 1:] - np.cross(r[:, 1:], q[:, 1:])
    return 2.0 * np.arctan2(np.linalg.norm(eps, axis=1), np.abs(eta))
