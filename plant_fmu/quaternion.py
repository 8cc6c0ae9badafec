"""Unit quaternions and 3-vectors for the spatial chain, plain Python (tuples of floats).

A vector is a 3-tuple, a quaternion a 4-tuple (w, x, y, z) with the Hamilton
product; a unit quaternion q rotates v as q v q* (active rotation: a frame's
quaternion maps its own coordinates into the parent's). A matrix is a tuple
of row tuples. The formulas are docs/models.md's, "The spatial chain".
"""

import math

__all__ = [
    "mul", "conj", "from_axis_angle", "from_rpy", "to_matrix", "normalize", "slerp", "log", "exp",
    "cross", "dot", "add", "sub", "scale", "norm",
]

# --- vectors -------------------------------------------------------------------

def cross(a, b):
    """a x b."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dot(a, b):
    """a . b (vectors of any equal length)."""
    return sum(x * y for x, y in zip(a, b))


def add(a, b):
    """a + b (3-vectors)."""
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def sub(a, b):
    """a - b (3-vectors)."""
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def scale(s, a):
    """s a (a 3-vector times a scalar)."""
    return (s * a[0], s * a[1], s * a[2])


def norm(a):
    """Euclidean norm of a vector or a quaternion."""
    return math.sqrt(sum(x * x for x in a))


# --- quaternions ---------------------------------------------------------------

def mul(a, b):
    """Hamilton product a b."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw)


def conj(q):
    """Conjugate q* (the inverse of a unit quaternion)."""
    return (q[0], -q[1], -q[2], -q[3])


def from_axis_angle(axis, angle):
    """The rotation by angle [rad] about axis (any non-zero length; normalized here)."""
    n = norm(axis)
    s = math.sin(0.5 * angle) / n
    return (math.cos(0.5 * angle), axis[0] * s, axis[1] * s, axis[2] * s)


def from_rpy(roll, pitch, yaw):
    """URDF's fixed-axis rpy [rad]: R = Rz(yaw) Ry(pitch) Rx(roll), as q = qz qy qx."""
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    return (cy * cp * cr + sy * sp * sr,
            cy * cp * sr - sy * sp * cr,
            cy * sp * cr + sy * cp * sr,
            sy * cp * cr - cy * sp * sr)


def to_matrix(q):
    """The 3 x 3 rotation matrix (rows) of a unit quaternion."""
    w, x, y, z = q
    return ((1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)),
            (2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)),
            (2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)))


def normalize(q):
    """q / |q| (a zero quaternion raises ZeroDivisionError)."""
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


def log(q):
    """Rotation vector angle * axis of a unit quaternion, |angle| <= pi (q and -q give the same).

    docs/models.md, "The spatial chain": log q = 2 atan2(|u|, |w|) sign(w) u / |u|.
    """
    w, x, y, z = q
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    s = math.sqrt(x * x + y * y + z * z)
    if s < 1e-8:
        # 2 atan2(s, w) / s = 2 / w (1 - s^2 / (3 w^2)) + O(s^4): exact to rounding below 1e-8
        k = 2.0 / w * (1.0 - s * s / (3.0 * w * w))
    else:
        k = 2.0 * math.atan2(s, w) / s
    return (k * x, k * y, k * z)


def exp(v):
    """Unit quaternion of the rotation vector v = angle * axis [rad]."""
    angle = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    if angle < 1e-8:
        # sin(a/2)/a = 1/2 - a^2/48 + O(a^4)
        k = 0.5 - angle * angle / 48.0
        c = 1.0 - angle * angle / 8.0
    else:
        k = math.sin(0.5 * angle) / angle
        c = math.cos(0.5 * angle)
    return (c, k * v[0], k * v[1], k * v[2])


def slerp(a, b, s):
    """Spherical interpolation from a (s = 0) to b (s = 1) the shorter way round: a exp(s log(a* b))."""
    d = mul(conj(a), b)
    r = log(d)
    return mul(a, exp((s * r[0], s * r[1], s * r[2])))
