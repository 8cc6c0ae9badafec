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

Two more are defined relative to the arm's start (docs/scenarios.md, "Problems relative to the
start"), so that one problem serves every arm: `pose_move`, the start's tool pose moved by
(dx, dy, dz) [m] in the base frame and turned by the rotation vector (rx, ry, rz) [deg] in the
base frame; `pose_circle_start`, the `pose_circle` through the start's tool point in the start's
tool y-z plane (its first point, phase 0 along the tool's y, is the start). `absolute` turns them
into the `pose` and `pose_circle` they are.
"""

import math

import numpy as np
from scipy.spatial.transform import Rotation

from . import schema
from .signals import SignalError

__all__ = ["PoseReference", "pose", "pose_circle", "reference", "ramp_phase", "SHAPES", "orientation_error"]

SHAPES = ("pose", "pose_circle")
RELATIVE = ("pose_move", "pose_circle_start")   # relative to the start's tool pose (absolute)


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
        raise SignalError("[reference] type = %s is a planar reference; a spatial arm follows a tool pose: "
                          "type = %s" % (schema.as_toml(kind), ", ".join('"%s"' % s for s in SHAPES + RELATIVE)))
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


def absolute(spec, start):
    """The `pose` or `pose_circle` table a relative [reference] is at the start pose start() (a
    callable giving (p [m], q (w, x, y, z)), called only for a relative one); other tables as given."""
    kind = spec.get("type")
    if kind not in RELATIVE:
        return spec
    problem = schema.signal_problem("reference", spec)
    if problem:
        raise SignalError(problem)
    p0, q0 = start()
    p0, q0 = np.asarray(p0, float), np.asarray(q0, float)
    start_rotation = Rotation.from_quat(q0, scalar_first=True)
    if kind == "pose_move":
        p = p0 + [float(spec.get(k, 0.0)) for k in ("dx", "dy", "dz")]
        turn = Rotation.from_rotvec(np.radians([float(spec.get(k, 0.0)) for k in ("rx", "ry", "rz")]))
        q = (turn * start_rotation).as_quat(scalar_first=True, canonical=False)
        if float(np.dot(q, q0)) < 0.0:   # the same rotation, on the start's side (the shorter way)
            q = -q
        return dict({"type": "pose"}, **dict(zip("xyz", map(float, p))), **dict(zip(("qw", "qx", "qy", "qz"),
                                                                                   map(float, q))))
    radius, phase = float(spec["radius"]), float(spec.get("phase", 0.0))
    frame = start_rotation.as_matrix()
    center = p0 - radius * (math.cos(phase) * frame[:, 1] + math.sin(phase) * frame[:, 2])
    out = {"type": "pose_circle", "center_x": float(center[0]), "center_y": float(center[1]),
           "center_z": float(center[2]), "qw": float(q0[0]), "qx": float(q0[1]), "qy": float(q0[2]),
           "qz": float(q0[3]), "radius": radius, "period": float(spec["period"])}
    out.update({k: float(spec[k]) for k in ("ramp", "phase") if k in spec})
    return out


def check_reach(ref, shoulder, radius, title, t):
    """SignalError, in one line, if the reference point leaves the sphere of `radius` [m] about the
    shoulder [m] that bounds every tool point of the arm (harness.core.arms.reach)."""
    distance = np.linalg.norm(np.asarray(ref.p, float) - np.asarray(shoulder, float), axis=1)
    beyond = np.flatnonzero(distance > radius)
    if beyond.size:
        k = int(beyond[0])
        raise SignalError("[reference] the tool point (%.4g, %.4g, %.4g) m at t = %.6g s is %.4g m from the "
                          "shoulder, beyond %s's reach of %.4g m (the sum of its link offsets): unreachable"
                          % (*ref.p[k], t[k], distance[k], title, radius))
