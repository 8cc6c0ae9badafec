"""Quaternion helpers that only the tests use (the FMUs ship plant_fmu.quaternion without them):
the identity, rotating a vector, and the quaternion of a rotation matrix."""

import math

from plant_fmu import quaternion as qt

IDENTITY = (1.0, 0.0, 0.0, 0.0)


def rotate(q, v):
    """q v q* for a unit quaternion q: v' = v + 2 w (u x v) + 2 u x (u x v), u = (x, y, z)."""
    w, x, y, z = q
    vx, vy, vz = v
    # t = 2 u x v
    tx = 2.0 * (y * vz - z * vy)
    ty = 2.0 * (z * vx - x * vz)
    tz = 2.0 * (x * vy - y * vx)
    return (vx + w * tx + (y * tz - z * ty),
            vy + w * ty + (z * tx - x * tz),
            vz + w * tz + (x * ty - y * tx))


def from_matrix(r):
    """The unit quaternion (w >= 0) of a rotation matrix (rows); Shepperd's branch on the largest term."""
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = r
    trace = r00 + r11 + r22
    if trace >= max(r00, r11, r22):
        s = 2.0 * math.sqrt(max(0.0, 1.0 + trace))
        q = (0.25 * s, (r21 - r12) / s, (r02 - r20) / s, (r10 - r01) / s)
    elif r00 >= r11 and r00 >= r22:
        s = 2.0 * math.sqrt(max(0.0, 1.0 + r00 - r11 - r22))
        q = ((r21 - r12) / s, 0.25 * s, (r01 + r10) / s, (r02 + r20) / s)
    elif r11 >= r22:
        s = 2.0 * math.sqrt(max(0.0, 1.0 + r11 - r00 - r22))
        q = ((r02 - r20) / s, (r01 + r10) / s, 0.25 * s, (r12 + r21) / s)
    else:
        s = 2.0 * math.sqrt(max(0.0, 1.0 + r22 - r00 - r11))
        q = ((r10 - r01) / s, (r02 + r20) / s, (r12 + r21) / s, 0.25 * s)
    return qt.normalize(q if q[0] >= 0.0 else (-q[0], -q[1], -q[2], -q[3]))
