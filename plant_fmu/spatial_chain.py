"""The spatial serial chain's description (joints, links, tool, gravity, friction, payload) and its
forward kinematics, plain Python: the data plant_fmu.spatial's kinematics and
plant_fmu.spatial_dynamics work on (docs/models.md, "The spatial chain").

The chain is the URDF's: joint k sits at a fixed origin (xyz, rpy) in link k-1's
frame (link 0 = the base) and turns link k about its axis (in joint k's frame), or,
a prismatic joint, slides it along that axis;
the tool frame is fixed in link n's frame. Base frame = the URDF's root frame,
gravity along -z. Units: angles rad, lengths m, masses kg, inertias kg.m^2.
"""

import math

from . import quaternion as qt

__all__ = ["Joint", "Link", "SpatialChain", "kinematics", "tool"]


class Joint:
    """A joint: origin (xyz [m], URDF rpy [rad]) in the parent link's frame, axis in its own frame, and
    its kind: "revolute" (turns about the axis, rad) or "prismatic" (slides along it, m)."""

    __slots__ = ("origin_xyz", "origin_rpy", "axis", "kind")

    KINDS = ("revolute", "prismatic")

    def __init__(self, origin_xyz, origin_rpy, axis, kind="revolute"):
        if kind not in self.KINDS:
            raise ValueError("Joint: kind %r is not one of %s" % (kind, ", ".join(self.KINDS)))
        self.kind = kind
        self.origin_xyz = tuple(float(v) for v in origin_xyz)
        self.origin_rpy = tuple(float(v) for v in origin_rpy)
        self.axis = tuple(float(v) for v in axis)
        if len(self.origin_xyz) != 3 or len(self.origin_rpy) != 3 or len(self.axis) != 3:
            raise ValueError("Joint: origin_xyz, origin_rpy and axis must be 3-vectors")
        if not qt.norm(self.axis) > 0.0:
            raise ValueError("Joint: the axis %r must not be zero" % (self.axis,))

    def __repr__(self):
        return "Joint(%r, %r, %r, kind=%r)" % (self.origin_xyz, self.origin_rpy, self.axis, self.kind)


class Link:
    """A rigid link: mass [kg], centre of mass com [m] in the link's frame, and the inertia about the
    centre of mass [kg.m^2] (ixx, ixy, ixz, iyy, iyz, izz) in the axes of URDF's inertial origin,
    which com_rpy [rad] rotates from the link's axes (URDF's inertial origin rpy)."""

    __slots__ = ("mass", "com", "inertia", "com_rpy")

    def __init__(self, mass, com, inertia, com_rpy=(0.0, 0.0, 0.0)):
        self.mass = float(mass)
        self.com = tuple(float(v) for v in com)
        self.inertia = tuple(float(v) for v in inertia)
        self.com_rpy = tuple(float(v) for v in com_rpy)
        if len(self.com) != 3 or len(self.inertia) != 6 or len(self.com_rpy) != 3:
            raise ValueError("Link: com and com_rpy must be 3-vectors, inertia 6 values (ixx, ixy, ixz, iyy, iyz, izz)")

    def inertia_matrix(self):
        """The inertia about the centre of mass in the link's axes, 3 x 3 rows: R I R^T, R = rpy(com_rpy)."""
        xx, xy, xz, yy, yz, zz = self.inertia
        i = ((xx, xy, xz), (xy, yy, yz), (xz, yz, zz))
        r = qt.to_matrix(qt.from_rpy(*self.com_rpy))
        ri = [[sum(r[a][k] * i[k][b] for k in range(3)) for b in range(3)] for a in range(3)]
        return tuple(tuple(sum(ri[a][k] * r[b][k] for k in range(3)) for b in range(3)) for a in range(3))

    def __repr__(self):
        return "Link(%r, %r, %r, com_rpy=%r)" % (self.mass, self.com, self.inertia, self.com_rpy)


class SpatialChain:
    """A serial chain of n joints (revolute or prismatic) and links, a tool frame, gravity, friction and a
    payload.

    joints, links: n Joint and n Link; tool_xyz [m], tool_rpy [rad]: the tool frame in link n's
    frame; g [m/s^2] along -z of the base; friction: n viscous coefficients b_k [N.m.s/rad, or
    N.s/m for a prismatic joint] (None: zero); payload [kg]: a point mass at the tool point. Values are not validated beyond
    their counts (the FMU validates and names bad ones).

    Derived once, for the kinematics and dynamics: origin_q (each joint origin's rotation as a
    quaternion), unit_axes, tool_q, prismatic (per joint, whether it slides: the kinematics and
    dynamics take a separate branch for those, so an all-revolute chain's operations are the same
    as ever), any_prismatic, and per link its mass, first moment m c [kg.m] and inertia
    about its frame's origin (xx, xy, xz, yy, yz, zz) [kg.m^2] in its axes, the payload included:
    body_mass, body_moment, body_inertia.
    """

    __slots__ = ("n", "joints", "links", "tool_xyz", "tool_rpy", "g", "friction", "payload",
                 "origin_q", "unit_axes", "body_mass", "body_moment", "body_inertia", "tool_q",
                 "prismatic", "any_prismatic")

    def __init__(self, joints, links, tool_xyz, tool_rpy, g=9.81, friction=None, payload=0.0):
        self.joints, self.links = tuple(joints), tuple(links)
        n = self.n = len(self.joints)
        self.friction = (0.0,) * n if friction is None else tuple(float(b) for b in friction)
        if n < 1 or len(self.links) != n or len(self.friction) != n:
            raise ValueError("SpatialChain: need n >= 1 joints, links and friction coefficients, got %d, %d, %d"
                             % (n, len(self.links), len(self.friction)))
        self.tool_xyz = tuple(float(v) for v in tool_xyz)
        self.tool_rpy = tuple(float(v) for v in tool_rpy)
        self.g, self.payload = float(g), float(payload)
        self.origin_q = tuple(qt.from_rpy(*j.origin_rpy) for j in self.joints)
        self.unit_axes = tuple(qt.scale(1.0 / qt.norm(j.axis), j.axis) for j in self.joints)
        self.tool_q = qt.from_rpy(*self.tool_rpy)
        self.prismatic = tuple(j.kind == "prismatic" for j in self.joints)
        self.any_prismatic = any(self.prismatic)
        # each link's inertia about its frame's origin, in its axes: mass, first moment h = m c and
        # J = I_c + m (|c|^2 E - c c^T); the payload is a point mass at the tool point of link n
        bodies = [(link.mass, link.com, link.inertia_matrix()) for link in self.links]
        masses, moments, inertias = [], [], []
        for k, (m, c, ic) in enumerate(bodies):
            parts = [(m, c, ic)]
            if k == n - 1 and self.payload != 0.0:
                parts.append((self.payload, self.tool_xyz, ((0.0,) * 3,) * 3))
            mass, h, j = 0.0, (0.0, 0.0, 0.0), [0.0] * 6
            for mp, cp, icp in parts:
                mass += mp
                h = qt.add(h, qt.scale(mp, cp))
                cc = qt.dot(cp, cp)
                shifted = (icp[0][0] + mp * (cc - cp[0] * cp[0]), icp[0][1] - mp * cp[0] * cp[1],
                           icp[0][2] - mp * cp[0] * cp[2], icp[1][1] + mp * (cc - cp[1] * cp[1]),
                           icp[1][2] - mp * cp[1] * cp[2], icp[2][2] + mp * (cc - cp[2] * cp[2]))
                j = [a + b for a, b in zip(j, shifted)]
            masses.append(mass)
            moments.append(h)
            inertias.append(tuple(j))  # (xx, xy, xz, yy, yz, zz) about the link origin
        self.body_mass, self.body_moment, self.body_inertia = tuple(masses), tuple(moments), tuple(inertias)

    def replace(self, **changes):
        """A copy with some of g, friction, payload, joints, links, tool_xyz, tool_rpy changed."""
        values = dict(joints=self.joints, links=self.links, tool_xyz=self.tool_xyz, tool_rpy=self.tool_rpy,
                      g=self.g, friction=self.friction, payload=self.payload)
        values.update(changes)
        return SpatialChain(**values)

    def __repr__(self):
        return ("SpatialChain(n=%d, g=%r, friction=%r, payload=%r)" % (self.n, self.g, self.friction, self.payload))


# --- kinematics ------------------------------------------------------------------

def kinematics(chain, q):
    """(quats, mats, origins, axes): per link k, q_0k, its rotation matrix as 9 floats (rows), the
    origin of joint k's frame [m] and joint k's axis (unit) in the base frame.

    # docs/models.md, "The spatial chain": q_0k = q_0,k-1 q_origin,k exp(theta_k a_k / 2),
    #   o_k = o_k-1 + R_0,k-1 p_k, z_k = R_0k a_k; a prismatic joint: q_0k = q_0,k-1 q_origin,k,
    #   o_k = o_k-1 + R_0,k-1 p_k + theta_k z_k
    """
    quats, mats, origins, axes = [], [], [], []
    w, x, y, z = 1.0, 0.0, 0.0, 0.0
    r = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
    ox = oy = oz = 0.0
    sin, cos = math.sin, math.cos
    for joint, (fw, fx, fy, fz), (ax, ay, az), angle, slides in zip(
            chain.joints, chain.origin_q, chain.unit_axes, q, chain.prismatic):
        px, py, pz = joint.origin_xyz
        ox, oy, oz = (ox + r[0] * px + r[1] * py + r[2] * pz, oy + r[3] * px + r[4] * py + r[5] * pz,
                      oz + r[6] * px + r[7] * py + r[8] * pz)
        if slides:
            # the joint's factor is its origin rotation alone: sliding does not turn the link
            jw, jx, jy, jz = fw, fx, fy, fz
        else:
            c, s = cos(0.5 * angle), sin(0.5 * angle)
            sx, sy, sz = s * ax, s * ay, s * az
            jw, jx = fw * c - fx * sx - fy * sy - fz * sz, fw * sx + fx * c + fy * sz - fz * sy
            jy, jz = fw * sy - fx * sz + fy * c + fz * sx, fw * sz + fx * sy - fy * sx + fz * c
        w, x, y, z = (w * jw - x * jx - y * jy - z * jz, w * jx + x * jw + y * jz - z * jy,
                      w * jy - x * jz + y * jw + z * jx, w * jz + x * jy - y * jx + z * jw)
        quats.append((w, x, y, z))
        xx, yy, zz, xy, xz, yz, wx, wy, wz = x * x, y * y, z * z, x * y, x * z, y * z, w * x, w * y, w * z
        r = (1.0 - 2.0 * (yy + zz), 2.0 * (xy - wz), 2.0 * (xz + wy),
             2.0 * (xy + wz), 1.0 - 2.0 * (xx + zz), 2.0 * (yz - wx),
             2.0 * (xz - wy), 2.0 * (yz + wx), 1.0 - 2.0 * (xx + yy))
        mats.append(r)
        zx, zy, zz_ = (r[0] * ax + r[1] * ay + r[2] * az, r[3] * ax + r[4] * ay + r[5] * az,
                       r[6] * ax + r[7] * ay + r[8] * az)
        if slides:
            # the slide is along the joint's axis in its own (un-turned) frame, z_k
            ox, oy, oz = ox + angle * zx, oy + angle * zy, oz + angle * zz_
        origins.append((ox, oy, oz))
        axes.append((zx, zy, zz_))
    return quats, mats, origins, axes


def tool(chain, quats, mats, origins):
    """(p, quat) of the tool frame from link n's pose."""
    r, o = mats[-1], origins[-1]
    tx, ty, tz = chain.tool_xyz
    p = (o[0] + r[0] * tx + r[1] * ty + r[2] * tz, o[1] + r[3] * tx + r[4] * ty + r[5] * tz,
         o[2] + r[6] * tx + r[7] * ty + r[8] * tz)
    return p, qt.mul(quats[-1], chain.tool_q)
