"""A serial arm's chain as data: the table an arm FMU ships in its resources.

Plain Python (json, hashlib): the arm FMUs read the table their build wrote,
and never a URDF; the harness writes it from one (docs/arms.md, "The chain
table"). A table is a dict that JSON represents exactly (floats round-trip):

  format   1
  name     the arm's name (an FMU identifier stem: letters, digits, _)
  source   where its numbers came from (a URDF's path or package file)
  base     the base link's name; the base frame is its frame, gravity along -z
  joints   per moving joint on the base-to-tool path, in order:
           name, type ("revolute", "continuous" or "prismatic"),
           xyz [m], rpy [rad]: the joint's origin in the parent link's frame,
           axis: in the joint's frame (not zero),
           lower, upper [rad or m] (None: unlimited, as a continuous joint),
           velocity [rad/s or m/s], effort [N.m or N] (None: no limit given)
  links    per joint, its child link with every fixed or locked part merged in:
           name, mass [kg], com [m], com_rpy [rad] (the inertial origin in the
           link's frame), inertia (ixx, ixy, ixz, iyy, iyz, izz) [kg.m^2] about
           the centre of mass in the inertial origin's axes
  tool     name, xyz [m], rpy [rad]: the tool frame in the last link's frame
"""

import hashlib
import json
import math

from .spatial_chain import Joint, Link, SpatialChain

__all__ = ["FORMAT", "JOINT_TYPES", "check", "dumps", "loads", "load", "content_hash", "chain", "joint_names",
           "effort_limits", "velocity_limits", "position_limits", "is_prismatic"]

FORMAT = 1
JOINT_TYPES = ("revolute", "continuous", "prismatic")
_JOINT_KEYS = ("name", "type", "xyz", "rpy", "axis", "lower", "upper", "velocity", "effort")
_LINK_KEYS = ("name", "mass", "com", "com_rpy", "inertia")


def _vector(where, value, size):
    if not (isinstance(value, (list, tuple)) and len(value) == size
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value)):
        raise ValueError("%s must be %d finite numbers, got %r" % (where, size, value))


def _optional(where, value):
    if value is not None and not (isinstance(value, (int, float)) and not isinstance(value, bool)
                                  and math.isfinite(value)):
        raise ValueError("%s must be a finite number or null, got %r" % (where, value))


def check(table):
    """The table itself if well formed, else ValueError naming the first bad entry."""
    if not isinstance(table, dict) or table.get("format") != FORMAT:
        raise ValueError("a chain table must be a dict with format = %d" % FORMAT)
    for key in ("name", "source", "base", "joints", "links", "tool"):
        if key not in table:
            raise ValueError("the chain table has no %r" % key)
    name = table["name"]
    if not (isinstance(name, str) and name and (name[0].isalpha()) and name.replace("_", "").isalnum()
            and name.isascii()):
        raise ValueError("the chain table's name %r must start with a letter and hold only letters, digits, _"
                         % (name,))
    joints, links = table["joints"], table["links"]
    if not joints or len(joints) != len(links):
        raise ValueError("the chain table needs n >= 1 joints and as many links, got %d and %d"
                         % (len(joints), len(links)))
    for k, joint in enumerate(joints, 1):
        where = "joint %d (%s)" % (k, joint.get("name"))
        if set(joint) != set(_JOINT_KEYS):
            raise ValueError("%s: keys %s, expected %s" % (where, sorted(joint), list(_JOINT_KEYS)))
        if joint["type"] not in JOINT_TYPES:
            raise ValueError("%s: type %r is not one of %s" % (where, joint["type"], ", ".join(JOINT_TYPES)))
        for key in ("xyz", "rpy", "axis"):
            _vector("%s %s" % (where, key), joint[key], 3)
        if not math.sqrt(sum(v * v for v in joint["axis"])) > 0.0:
            raise ValueError("%s: the axis must not be zero" % where)
        for key in ("lower", "upper", "velocity", "effort"):
            _optional("%s %s" % (where, key), joint[key])
    for k, link in enumerate(links, 1):
        where = "link %d (%s)" % (k, link.get("name"))
        if set(link) != set(_LINK_KEYS):
            raise ValueError("%s: keys %s, expected %s" % (where, sorted(link), list(_LINK_KEYS)))
        _optional("%s mass" % where, link["mass"])
        if link["mass"] is None or link["mass"] < 0.0:
            raise ValueError("%s: mass %r must be a number >= 0" % (where, link["mass"]))
        _vector("%s com" % where, link["com"], 3)
        _vector("%s com_rpy" % where, link["com_rpy"], 3)
        _vector("%s inertia" % where, link["inertia"], 6)
    tool = table["tool"]
    if not isinstance(tool, dict) or set(tool) != {"name", "xyz", "rpy"}:
        raise ValueError("the chain table's tool must have name, xyz and rpy, got %r" % (tool,))
    _vector("the tool's xyz", tool["xyz"], 3)
    _vector("the tool's rpy", tool["rpy"], 3)
    return table


def dumps(table):
    """The table as canonical JSON text (sorted keys), the form that is hashed and shipped."""
    return json.dumps(check(table), sort_keys=True, indent=1, allow_nan=False) + "\n"


def loads(text):
    """The table of a JSON text (checked)."""
    return check(json.loads(text))


def load(path):
    """The table of a JSON file (checked)."""
    with open(path, encoding="utf-8") as f:
        return loads(f.read())


def content_hash(table):
    """12 hex digits of sha256 over the canonical JSON: two chains share it only if equal."""
    return hashlib.sha256(dumps(table).encode()).hexdigest()[:12]


def chain(table, g=9.81, friction=None, payload=0.0):
    """The table's SpatialChain with gravity g [m/s^2], viscous friction [N.m.s/rad or N.s/m] per joint
    (None: zero) and a payload [kg] at the tool point."""
    joints = [Joint(j["xyz"], j["rpy"], j["axis"], kind="prismatic" if j["type"] == "prismatic" else "revolute")
              for j in table["joints"]]
    links = [Link(l["mass"], l["com"], l["inertia"], com_rpy=l["com_rpy"]) for l in table["links"]]
    tool = table["tool"]
    return SpatialChain(joints, links, tool["xyz"], tool["rpy"], g=g, friction=friction, payload=payload)


def joint_names(table):
    return tuple(j["name"] for j in table["joints"])


def is_prismatic(table):
    """Per joint, whether it slides (m, m/s, N) rather than turns (rad, rad/s, N.m)."""
    return tuple(j["type"] == "prismatic" for j in table["joints"])


def effort_limits(table):
    """Per joint, its effort limit [N.m or N], None where the table gives none."""
    return tuple(j["effort"] for j in table["joints"])


def velocity_limits(table):
    """Per joint, its velocity limit [rad/s or m/s], None where the table gives none."""
    return tuple(j["velocity"] for j in table["joints"])


def position_limits(table):
    """Per joint, (lower, upper) [rad or m], None for an unlimited side."""
    return tuple((j["lower"], j["upper"]) for j in table["joints"])
