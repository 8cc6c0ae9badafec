"""A URDF read into a chain table (plant_fmu.chain_table): the serial arm from a base link to a tool link.

The rules are docs/arms.md's, "Reading a URDF". In short: the chain's joints are the
moving (revolute, continuous, prismatic) joints on the path from the base to the tool,
in order; every other joint is held (a fixed joint, a joint named in `locked` at its
value, any joint off the path at its `locked` value or 0) and what it carries is merged
into the link it hangs from: masses, centres of mass and inertias combined, origins
composed into the next joint's origin or the tool frame. The base frame is the base
link's, gravity along its -z.

yourdfpy reads the file (no meshes). It keeps origins as matrices only, so the file's
own xyz and rpy are read from its text too: where an origin is not composed with
another, the table holds the file's numbers rather than ones recovered from a matrix
(a built-in arm's table then equals the constants written in from the same file).
"""

import math
import random
import re
import xml.etree.ElementTree as ElementTree

import numpy as np

from plant_fmu import chain_table, spatial_dynamics

__all__ = ["UrdfError", "read", "identifier"]

MOVING = ("revolute", "continuous", "prismatic")
_IDENTITY = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


class UrdfError(ValueError):
    """A URDF that is not a serial arm this reader takes: one line naming the file and the joint or link."""


def identifier(robot_name):
    """The arm's name from a URDF robot name: every run of characters other than ASCII letters and digits
    becomes one "_" (none at either end), the first letter upper case, "Arm_" in front of a name that
    does not start with a letter ("ur10" -> "Ur10", "panda" -> "Panda", "kinova-gen3" -> "Kinova_gen3")."""
    stem = re.sub(r"[^A-Za-z0-9]+", "_", robot_name or "").strip("_")
    if not stem or not stem[0].isalpha():
        stem = "Arm_" + stem if stem else "Arm"
    return stem[0].upper() + stem[1:]


# --- transforms (4 x 4 arrays) and the file's own numbers --------------------------------------

def _rpy_matrix(rpy):
    # URDF's rpy: fixed-axis X-Y-Z, R = Rz(yaw) Ry(pitch) Rx(roll)
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _rpy_of(rot):
    """URDF rpy of a rotation matrix (inverse of _rpy_matrix); pitch in [-pi/2, pi/2]. At pitch = +-pi/2
    roll and yaw turn about the same axis: roll is taken 0 and the turn given to yaw."""
    cp = math.hypot(rot[0, 0], rot[1, 0])
    pitch = math.atan2(-rot[2, 0], cp)
    if cp > 1e-12:
        return (math.atan2(rot[2, 1], rot[2, 2]), pitch, math.atan2(rot[1, 0], rot[0, 0]))
    # gimbal lock: R = Rz(yaw) Ry(+-pi/2) Rx(roll) depends on yaw -+ roll only
    return (0.0, pitch, math.atan2(-rot[0, 1], rot[1, 1]))


def _transform(xyz, rpy):
    t = np.eye(4)
    t[:3, :3] = _rpy_matrix(rpy)
    t[:3, 3] = xyz
    return t


def _motion(joint, value):
    """The joint's own motion at value [rad or m]: a turn about, or a slide along, its axis."""
    t = np.eye(4)
    axis = np.asarray(joint.axis if joint.axis is not None else (1.0, 0.0, 0.0), float)
    axis = axis / np.linalg.norm(axis)
    if joint.type == "prismatic":
        t[:3, 3] = value * axis
    elif joint.type in ("revolute", "continuous"):
        # Rodrigues: R = E + sin(v) [a]x + (1 - cos(v)) [a]x^2
        k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
        t[:3, :3] = np.eye(3) + math.sin(value) * k + (1.0 - math.cos(value)) * (k @ k)
    return t


class _Factor:
    """One factor of a composed transform: its matrix, and the file's (xyz, rpy) when it is an origin."""

    __slots__ = ("matrix", "raw")

    def __init__(self, matrix, raw=None):
        self.matrix, self.raw = matrix, raw


def _compose(factors):
    """(xyz, rpy) of a product of factors (identities dropped beforehand): the file's numbers for a single
    origin, else those of the product's matrix."""
    if not factors:
        return _IDENTITY
    if len(factors) == 1 and factors[0].raw is not None:
        return factors[0].raw
    t = np.eye(4)
    for f in factors:
        t = t @ f.matrix
    # + 0.0: a -0.0 from the matrix is written 0.0
    return tuple(float(v) + 0.0 for v in t[:3, 3]), tuple(float(v) + 0.0 for v in _rpy_of(t[:3, :3]))


def _product(factors):
    t = np.eye(4)
    for f in factors:
        t = t @ f.matrix
    return t


def _floats(text, default):
    return tuple(float(v) for v in (text if text is not None else default).split())


def _raw_origins(path):
    """The file's origins as written: {("joint", name): (xyz, rpy)} and {("inertial", link): (xyz, rpy)}."""
    root = ElementTree.parse(path).getroot()
    out = {}
    for kind, tag, inner in (("joint", "joint", None), ("inertial", "link", "inertial")):
        for element in root.findall(tag):
            holder = element.find(inner) if inner else element
            if holder is None:
                continue
            origin = holder.find("origin")
            if origin is None:
                out[(kind, element.get("name"))] = _IDENTITY
            else:
                out[(kind, element.get("name"))] = (_floats(origin.get("xyz"), "0 0 0"),
                                                    _floats(origin.get("rpy"), "0 0 0"))
    return out


def _is_identity(raw):
    return raw is not None and not any(raw[0]) and not any(raw[1])


# --- the reader ----------------------------------------------------------------------------------

def read(path, tool=None, base=None, locked=None, name=None):
    """The chain table (plant_fmu.chain_table, checked) of the URDF file at path.

    tool, base: link names (None: the end of the one serial path, the root link); locked: {joint name:
    value [rad or m]} held like fixed joints; name: the table's name (None: identifier(robot name)).
    Raises UrdfError, one line naming the file and the joint or link at fault.
    """
    where = str(path)

    def fail(message):
        raise UrdfError("%s: %s" % (where, message))

    import yourdfpy  # the harness's URDF reader; plant_fmu never reads a URDF

    try:
        robot = yourdfpy.URDF.load(where, build_scene_graph=False, load_meshes=False,
                                   build_collision_scene_graph=False, load_collision_meshes=False).robot
        raw = _raw_origins(where)
    except Exception as e:  # yourdfpy and the XML parser raise many kinds; the caller gets one
        fail("not a readable URDF (%s)" % " ".join(str(e).split()))
    links = {link.name: link for link in robot.links}
    joints = {joint.name: joint for joint in robot.joints}
    parent_joint = {joint.child: joint for joint in robot.joints}
    children = {link: [] for link in links}
    for joint in robot.joints:
        for end in (joint.parent, joint.child):
            if end not in links:
                fail("joint %r names link %r, which the file does not have" % (joint.name, end))
        children[joint.parent].append(joint)
    locked = dict(locked or {})
    for joint_name, value in locked.items():
        if joint_name not in joints:
            fail("locked joint %r is not a joint of the file" % (joint_name,))
        if joints[joint_name].type not in MOVING + ("fixed",):
            fail("joint %r is %s: only a revolute, continuous or prismatic joint can be locked"
                 % (joint_name, joints[joint_name].type))
        if not (isinstance(value, (int, float)) and math.isfinite(value)):
            fail("locked joint %r: value %r is not a finite number" % (joint_name, value))
    roots = [link for link in links if link not in parent_joint]
    if base is None:
        if len(roots) != 1:
            fail("the file has %d root links (%s); name the base" % (len(roots), ", ".join(roots)))
        base = roots[0]
    elif base not in links:
        fail("base %r is not a link of the file" % (base,))

    def held(joint):
        return joint.type == "fixed" or joint.name in locked

    def members(head, cut):
        """The links of the rigid body headed by link head: reached through every joint but those in cut."""
        out, stack = [], [head]
        while stack:
            link = stack.pop()
            out.append(link)
            stack.extend(j.child for j in reversed(children[link]) if j.name not in cut)
        return out

    if tool is None:
        # the bodies after merging held joints; a leaf is a body with no moving joint below it
        moving_names = {j.name for j in robot.joints if not held(j)}
        leaves, heads = [], [base]
        while heads:
            head = heads.pop(0)
            body = members(head, moving_names)
            below = [j for link in body for j in children[link] if j.name in moving_names]
            if not below and head != base:
                leaves.append(body)
            heads.extend(j.child for j in below)
        if not leaves:
            fail("no moving joint below the base %r" % (base,))
        if len(leaves) > 1:
            fail("the tree below the base %r has %d leaves after merging fixed joints; name the tool, one of: %s"
                 % (base, len(leaves), ", ".join(link for body in leaves for link in body)))
        tool = leaves[0][0]
    elif tool not in links:
        fail("tool %r is not a link of the file" % (tool,))

    path_joints, link = [], tool
    while link != base:
        if link not in parent_joint:
            fail("the tool %r is not below the base %r" % (tool, base))
        path_joints.append(parent_joint[link])
        link = parent_joint[link].parent
    path_joints.reverse()
    for joint in path_joints:
        if joint.type in ("floating", "planar"):
            fail("joint %r on the path from %r to %r is %s, which a serial chain cannot hold"
                 % (joint.name, base, tool, joint.type))
        if joint.type not in MOVING + ("fixed",):
            fail("joint %r on the path from %r to %r has the unknown type %r" % (joint.name, base, tool, joint.type))
        if joint.mimic is not None and not held(joint):
            fail("joint %r on the path from %r to %r mimics %r; a chain's joints are independent (lock it)"
                 % (joint.name, base, tool, joint.mimic.joint))
    moving = [j for j in path_joints if not held(j)]
    if not moving:
        fail("no moving joint on the path from %r to %r" % (base, tool))
    cut = {j.name for j in moving}

    def frames(head):
        """{link: factors of its transform from head's frame} over the body headed by head."""
        out, stack = {head: []}, [head]
        while stack:
            link = stack.pop()
            for j in children[link]:
                if j.name in cut:
                    continue
                factors = list(out[link])
                origin = raw.get(("joint", j.name), _IDENTITY)
                if not _is_identity(origin):
                    factors.append(_Factor(_transform(*origin), origin))
                # off the path, a moving joint is held at its locked value or 0; floating and planar at 0
                value = float(locked.get(j.name, 0.0))
                if j.type in MOVING and value != 0.0:
                    factors.append(_Factor(_motion(j, value)))
                out[j.child] = factors
                stack.append(j.child)
        return out

    heads = [base] + [j.child for j in moving]
    bodies = [frames(head) for head in heads]
    table_joints = []
    for k, joint in enumerate(moving):
        origin = raw.get(("joint", joint.name), _IDENTITY)
        factors = bodies[k][joint.parent] + ([] if _is_identity(origin) else [_Factor(_transform(*origin), origin)])
        xyz, rpy = _compose(factors)
        limit = joint.limit
        lower = upper = velocity = effort = None
        if limit is not None:
            velocity, effort = limit.velocity, limit.effort
            if joint.type != "continuous":
                lower, upper = limit.lower, limit.upper
        axis = tuple(float(v) for v in (joint.axis if joint.axis is not None else (1.0, 0.0, 0.0)))
        if not math.sqrt(sum(v * v for v in axis)) > 0.0:
            fail("joint %r has a zero axis" % (joint.name,))
        table_joints.append({"name": joint.name, "type": joint.type, "xyz": list(xyz), "rpy": list(rpy),
                             "axis": list(axis), "lower": _number(lower), "upper": _number(upper),
                             "velocity": _number(velocity), "effort": _number(effort)})
    table_links = [_merged_link(links, raw, head, bodies[k + 1]) for k, head in enumerate(heads[1:])]
    tool_xyz, tool_rpy = _compose(bodies[-1][tool]) if tool in bodies[-1] else _IDENTITY
    table = {"format": chain_table.FORMAT, "name": name if name is not None else identifier(robot.name),
             "source": where, "base": base, "joints": table_joints, "links": table_links,
             "tool": {"name": tool, "xyz": list(tool_xyz), "rpy": list(tool_rpy)}}
    try:
        chain_table.check(table)
    except ValueError as e:
        fail(" ".join(str(e).split()))
    stuck = _singular_joint(table)
    if stuck is not None:
        fail("joint %r moves no mass: the chain's mass matrix is singular there (the links beyond it are "
             "massless, or their mass sits on its axis); give them mass or lock it" % (stuck,))
    return table


def _number(value):
    return None if value is None else float(value)


def _merged_link(links, raw, head, body):
    """The table's link for the body headed by link head: every member's inertial in head's frame.

    One massive member keeps the file's inertia tensor and gives its inertial origin as com, com_rpy;
    several are summed about their common centre of mass (parallel-axis theorem) in head's axes.
    """
    items = []
    for link_name, factors in body.items():
        inertial = links[link_name].inertial
        if inertial is None or inertial.mass is None:
            continue  # a link without <inertial> is massless, as Pinocchio reads it
        inertia = np.zeros((3, 3)) if inertial.inertia is None else np.asarray(inertial.inertia, float)
        if inertial.mass == 0.0 and not inertia.any():
            continue
        origin = raw.get(("inertial", link_name), _IDENTITY)
        full = list(factors) + ([] if _is_identity(origin) else [_Factor(_transform(*origin), origin)])
        items.append((float(inertial.mass), full, inertia))
    if not items:
        return {"name": head, "mass": 0.0, "com": [0.0] * 3, "com_rpy": [0.0] * 3, "inertia": [0.0] * 6}
    if len(items) == 1:
        mass, factors, inertia = items[0]
        com, com_rpy = _compose(factors)
        return {"name": head, "mass": mass, "com": list(com), "com_rpy": list(com_rpy),
                "inertia": [float(inertia[0, 0]), float(inertia[0, 1]), float(inertia[0, 2]),
                            float(inertia[1, 1]), float(inertia[1, 2]), float(inertia[2, 2])]}
    # docs/arms.md, "Reading a URDF": m = sum m_i, c = sum m_i c_i / m,
    #   I_c = sum R_i I_i R_i^T + m_i (|d_i|^2 E - d_i d_i^T), d_i = c_i - c
    placed = []
    for mass, factors, inertia in items:
        t = _product(factors)
        placed.append((mass, t[:3, 3], t[:3, :3] @ inertia @ t[:3, :3].T))
    total = sum(m for m, _, _ in placed)
    com = sum(m * c for m, c, _ in placed) / total if total > 0.0 else np.zeros(3)
    inertia = np.zeros((3, 3))
    for m, c, i in placed:
        d = c - com
        inertia += i + m * (d @ d * np.eye(3) - np.outer(d, d))
    inertia = 0.5 * (inertia + inertia.T)
    return {"name": head, "mass": total, "com": [float(v) for v in com], "com_rpy": [0.0] * 3,
            "inertia": [float(inertia[0, 0]), float(inertia[0, 1]), float(inertia[0, 2]),
                        float(inertia[1, 1]), float(inertia[1, 2]), float(inertia[2, 2])]}


def _singular_joint(table, states=3, tolerance=1e-12):
    """The first joint at which M(q) has no positive pivot (Cholesky) at one of a few seeded random states
    within the joint limits (+-pi rad or +-0.5 m where none), or None."""
    chain = chain_table.chain(table, g=0.0)
    rng = random.Random(0)
    for _ in range(states):
        q = []
        for j in table["joints"]:
            span = 0.5 if j["type"] == "prismatic" else math.pi
            lo = -span if j["lower"] is None else j["lower"]
            hi = span if j["upper"] is None else j["upper"]
            q.append(rng.uniform(lo, hi))
        m = spatial_dynamics.mass_matrix(chain, q)
        n = len(m)
        scale = max(abs(m[i][i]) for i in range(n))
        low = [[0.0] * n for _ in range(n)]
        for j in range(n):
            s = m[j][j] - sum(low[j][k] * low[j][k] for k in range(j))
            if not s > tolerance * scale:
                return table["joints"][j]["name"]
            low[j][j] = math.sqrt(s)
            for i in range(j + 1, n):
                low[i][j] = (m[i][j] - sum(low[i][k] * low[j][k] for k in range(j))) / low[j][j]
    return None
