"""harness.fmus.urdf and the built-in arm tables, against Pinocchio reading the same URDF files.

Pinocchio (tests/support/urdf_reference.py) loads each file, locks every joint that is
not one of the table's at its locked value or 0 and gives M, C w + G, forward dynamics,
the tool pose and the frame Jacobian; the table's chain (plant_fmu.chain_table.chain)
must agree on 1000 seeded random states to 1e-10 relative. The files are example-robot-data's
and a synthetic one written here (a prismatic joint, a fixed joint mid-chain, full inertia
tensors with inertial rpy, a continuous joint, a branch off the path, a link without inertial).
"""

import importlib.metadata
import json
import math

import numpy as np
import pytest

from harness.fmus import arm_tables, urdf
from plant_fmu import chain_table, ur5_model
from support.urdf_reference import worst_errors

TOLERANCE = 1e-10
STATES = 1000


def package_file(relative):
    try:
        return arm_tables.urdf_file(relative)
    except LookupError as e:
        pytest.skip(str(e))


# --- the built-in arms ---------------------------------------------------------------------------

SHIPPED_VERSION = "6.0.0"  # the example-robot-data the shipped tables were read from


def built_in_file(name):
    """The URDF a built-in arm's shipped table came from (skips unless that package version is installed)."""
    path = package_file(arm_tables.ARMS[name][0])
    installed = importlib.metadata.version(arm_tables.PACKAGE)
    if installed != SHIPPED_VERSION:
        pytest.skip("the shipped tables are example-robot-data %s's, %s is installed" % (SHIPPED_VERSION, installed))
    return path


@pytest.mark.parametrize("name", arm_tables.names())
def test_built_in_arm_against_pinocchio(name):
    relative, options = arm_tables.ARMS[name]
    worst = worst_errors(built_in_file(name), arm_tables.load(name), STATES, seed=len(name),
                         locked=options.get("locked"), jdot=True)
    assert max(worst.values()) < TOLERANCE, worst


def test_built_in_tables_are_the_generators_output():
    for name in arm_tables.names():
        built_in_file(name)
        shipped, fresh = arm_tables.load(name), arm_tables.table(name)
        # the floats may differ in the last bit where numpy's matrix products do between builds
        assert _close(fresh, shipped), name
        assert shipped["source"] == "example-robot-data %s: %s" % (SHIPPED_VERSION, arm_tables.ARMS[name][0])


def _close(a, b):
    if isinstance(a, float) and isinstance(b, float):
        return abs(a - b) <= 1e-13 * max(1.0, abs(b))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_close(a[k], b[k]) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_close(x, y) for x, y in zip(a, b))
    return a == b and type(a) is type(b)


def test_ur5_table_is_the_ur5_model():
    table = arm_tables.load("ur5")
    chain, model = chain_table.chain(table), ur5_model.UR5
    assert chain_table.joint_names(table) == ur5_model.JOINT_NAMES
    assert [l["name"] for l in table["links"]] == list(ur5_model.LINK_NAMES)
    for mine, theirs in zip(chain.joints, model.joints):
        assert (mine.origin_xyz, mine.origin_rpy, mine.axis, mine.kind) == \
            (theirs.origin_xyz, theirs.origin_rpy, theirs.axis, theirs.kind)
    for mine, theirs in zip(chain.links, model.links):
        assert (mine.mass, mine.com, mine.inertia, mine.com_rpy) == (theirs.mass, theirs.com, theirs.inertia, theirs.com_rpy)
    assert (table["tool"]["name"], chain.tool_xyz, chain.tool_rpy) == (ur5_model.TOOL_LINK, model.tool_xyz, model.tool_rpy)
    assert chain_table.effort_limits(table) == ur5_model.EFFORT_LIMITS
    assert chain_table.velocity_limits(table) == ur5_model.VELOCITY_LIMITS
    assert table["base"] == "world" and table["name"] == "Ur5"


def test_panda_table_ends_at_the_hands_tcp_with_the_fingers_merged():
    table = arm_tables.load("panda")
    assert table["tool"]["name"] == "panda_hand_tcp" and len(table["joints"]) == 7
    # link 7 carries link8 (0 kg), the hand (0.73 kg) and both fingers (0.015 kg each): the file's masses
    assert table["links"][-1]["mass"] == pytest.approx(0.735522 + 0.73 + 2 * 0.015, rel=1e-12)


# --- more of example-robot-data's serial arms ---------------------------------------------------

OTHERS = {
    "z1": ("robots/z1_description/urdf/z1.urdf", {}),
    "xarm7": ("robots/xarm_description/urdf/xarm7.urdf", {}),
    "so101": ("robots/so_arm_description/urdf/so101.urdf", {}),
    "ur5_gripper": ("robots/ur_description/urdf/ur5_gripper.urdf", {"tool": "ee_link"}),
    "double_pendulum_continuous": ("robots/double_pendulum_description/urdf/double_pendulum_continuous.urdf", {}),
    # one arm of a two-armed robot: the head, the other arm and the grippers' fingers hang off the path
    "baxter_right": ("robots/baxter_description/urdf/baxter.urdf", {"tool": "right_gripper"}),
    "panda_fingers_half_open": ("robots/panda_description/urdf/panda.urdf",
                                {"tool": "panda_hand_tcp",
                                 "locked": {"panda_finger_joint1": 0.02, "panda_finger_joint2": 0.03}}),
    "z1_gripper_locked": ("robots/z1_description/urdf/z1.urdf", {"locked": {"jointGripper": -0.7}}),
}


@pytest.mark.parametrize("name", OTHERS)
def test_other_arm_against_pinocchio(name):
    relative, options = OTHERS[name]
    path = package_file(relative)
    table = urdf.read(path, **options)
    worst = worst_errors(path, table, STATES, seed=7, locked=options.get("locked"))
    assert max(worst.values()) < TOLERANCE, worst


# --- a synthetic URDF: every construct the reader merges or keeps -------------------------------

def _inertial(mass, xyz, rpy, inertia):
    return ('<inertial><origin xyz="%s" rpy="%s"/><mass value="%r"/>' % (" ".join(map(repr, xyz)),
                                                                        " ".join(map(repr, rpy)), mass)
            + '<inertia ixx="%r" ixy="%r" ixz="%r" iyy="%r" iyz="%r" izz="%r"/></inertial>' % tuple(inertia))


def _link(name, inertial=None):
    # a visual whose mesh does not exist: the reader must not need meshes
    visual = ('<visual><geometry><mesh filename="package://nowhere/meshes/%s.stl"/></geometry></visual>' % name)
    return '<link name="%s">%s%s</link>' % (name, visual, inertial or "")


def _joint(name, kind, parent, child, xyz=(0, 0, 0), rpy=(0, 0, 0), axis=None, limit=None, extra=""):
    out = '<joint name="%s" type="%s"><parent link="%s"/><child link="%s"/>' % (name, kind, parent, child)
    out += '<origin xyz="%s" rpy="%s"/>' % (" ".join(map(repr, xyz)), " ".join(map(repr, rpy)))
    if axis is not None:
        out += '<axis xyz="%s"/>' % " ".join(map(repr, axis))
    if limit is not None:
        out += '<limit lower="%r" upper="%r" velocity="%r" effort="%r"/>' % limit
    return out + extra + "</joint>"


# full inertia tensors (positive definite), each with its own inertial rpy
_I1 = (0.05, 0.004, -0.003, 0.06, 0.002, 0.04)
_I2 = (0.02, -0.001, 0.0015, 0.025, -0.002, 0.018)
_I3 = (0.01, 0.0007, 0.0004, 0.012, -0.0009, 0.008)

SYNTHETIC = "".join([
    '<?xml version="1.0"?><robot name="synthetic arm-2">',
    _link("base", _inertial(5.0, (0, 0, 0.05), (0, 0, 0), _I1)),
    _link("l1", _inertial(2.0, (0.01, 0.02, 0.15), (0.3, -0.2, 0.5), _I1)),
    _link("l1b", _inertial(0.7, (0.05, -0.01, 0.02), (-0.4, 0.6, 0.1), _I2)),
    _link("l2", _inertial(1.2, (0.0, 0.03, 0.1), (0.2, 0.1, -0.7), _I2)),
    _link("side", _inertial(0.4, (0.02, 0.0, 0.05), (0.9, 0.0, 0.3), _I3)),
    _link("l3", _inertial(0.9, (0.04, 0.0, 0.03), (-0.3, 0.8, 0.2), _I3)),
    _link("l3_sensor"),
    _link("l4", _inertial(0.5, (0.0, 0.01, 0.06), (0.1, 0.2, 0.3), _I3)),
    _link("tcp"),
    _joint("j1", "revolute", "base", "l1", (0.01, 0.02, 0.3), (0.1, -0.2, 0.3), (0.3, -0.5, 0.8), (-2.0, 2.0, 3.0, 80.0)),
    _joint("mid", "fixed", "l1", "l1b", (0.02, 0.0, 0.25), (0.4, 0.5, -0.6)),
    _joint("j2", "prismatic", "l1b", "l2", (0.0, 0.05, 0.1), (0.0, 0.3, 0.0), (0.0, 0.6, 0.8), (-0.2, 0.3, 0.5, 200.0)),
    _joint("side_joint", "revolute", "l2", "side", (0.05, 0.0, 0.05), (0.2, 0.0, 0.0), (0, 1, 0), (-1.0, 1.0, 2.0, 10.0)),
    _joint("j3", "continuous", "l2", "l3", (0.0, 0.0, 0.2), (-0.5, 0.1, 0.2), (1, 0, 0)),
    _joint("sensor_joint", "fixed", "l3", "l3_sensor", (0.01, 0.0, 0.02), (0.0, 0.0, 1.0)),
    _joint("j4", "revolute", "l3", "l4", (0.1, 0.0, 0.05), (0.0, -0.4, 0.3), (0.0, 0.0, 1.0), (-3.0, 3.0, 4.0, 20.0)),
    _joint("tcp_joint", "fixed", "l4", "tcp", (0.0, 0.0, 0.12), (0.3, 0.2, 0.1)),
    "</robot>",
])


@pytest.fixture
def synthetic(tmp_path):
    path = tmp_path / "synthetic.urdf"
    path.write_text(SYNTHETIC)
    return path


SYNTHETIC_CASES = {
    "tcp": dict(tool="tcp"),
    "branch_and_continuous_locked": dict(tool="tcp", locked={"side_joint": 0.3, "j3": 0.7}),
    "prismatic_locked": dict(tool="tcp", locked={"j2": 0.05}),
    # a tool mid-chain: j4 and l4 are then a branch off the path, held at 0
    "tool_mid_chain": dict(tool="l3_sensor"),
    "tool_mid_chain_j4_locked": dict(tool="l3_sensor", locked={"j4": -1.1}),
}


@pytest.mark.parametrize("case", SYNTHETIC_CASES)
def test_synthetic_urdf_against_pinocchio(synthetic, case):
    options = SYNTHETIC_CASES[case]
    table = urdf.read(synthetic, **options)
    worst = worst_errors(synthetic, table, STATES, seed=11, locked=options.get("locked"), jdot=True)
    assert max(worst.values()) < TOLERANCE, worst


def test_synthetic_table_keeps_the_files_kinds_limits_and_names(synthetic):
    table = urdf.read(synthetic, tool="tcp")
    assert [(j["name"], j["type"]) for j in table["joints"]] == [
        ("j1", "revolute"), ("j2", "prismatic"), ("j3", "continuous"), ("j4", "revolute")]
    j1, j2, j3, _ = table["joints"]
    assert (j1["lower"], j1["upper"], j1["velocity"], j1["effort"]) == (-2.0, 2.0, 3.0, 80.0)
    assert (j2["lower"], j2["upper"], j2["velocity"], j2["effort"]) == (-0.2, 0.3, 0.5, 200.0)
    # a continuous joint has no position limits; this one gives no velocity or effort either
    assert (j3["lower"], j3["upper"], j3["velocity"], j3["effort"]) == (None, None, None, None)
    # an origin composed with nothing keeps the file's numbers; mid's is composed into j2's
    assert (j1["xyz"], j1["rpy"]) == ([0.01, 0.02, 0.3], [0.1, -0.2, 0.3])
    assert table["links"][0]["name"] == "l1" and table["links"][0]["mass"] == pytest.approx(2.7, rel=1e-15)
    assert table["tool"]["name"] == "tcp" and table["base"] == "base"
    assert table["name"] == "Synthetic_arm_2" and table["source"] == str(synthetic)
    assert chain_table.is_prismatic(table) == (False, True, False, False)
    assert urdf.read(str(synthetic), tool="tcp", name="Other")["name"] == "Other"
    json.dumps(chain_table.check(table), allow_nan=False)


@pytest.mark.parametrize("robot, expected", [("ur10", "Ur10"), ("panda", "Panda"), ("z1_description", "Z1_description"),
                                             ("UF_ROBOT", "UF_ROBOT"), ("kinova-gen3 arm", "Kinova_gen3_arm"),
                                             ("3dof", "Arm_3dof"), ("", "Arm"), ("_x_", "X")])
def test_the_name_rule(robot, expected):
    assert urdf.identifier(robot) == expected


# --- refusals: one line naming the file and the joint or link -------------------------------------

def _chain_urdf(*joints, links=("base", "a", "b", "c")):
    massive = _inertial(1.0, (0.0, 0.0, 0.1), (0.0, 0.0, 0.0), _I2)
    return '<robot name="r">%s%s</robot>' % ("".join(_link(l, massive) for l in links), "".join(joints))


_J1 = _joint("j1", "revolute", "base", "a", axis=(0, 0, 1), limit=(-1.0, 1.0, 1.0, 1.0))
_J3 = _joint("j3", "revolute", "b", "c", (0, 0, 0.2), axis=(0, 1, 0), limit=(-1.0, 1.0, 1.0, 1.0))

REFUSALS = {
    "mimic_on_the_path": (_chain_urdf(_J1, _joint("j2", "revolute", "a", "b", (0, 0, 0.3), axis=(0, 1, 0),
                                                  limit=(-1.0, 1.0, 1.0, 1.0), extra='<mimic joint="j1"/>'), _J3),
                          {}, "'j2'"),
    "floating_on_the_path": (_chain_urdf(_J1, _joint("j2", "floating", "a", "b"), _J3), {}, "'j2'"),
    "planar_on_the_path": (_chain_urdf(_J1, _joint("j2", "planar", "a", "b", axis=(0, 0, 1)), _J3), {}, "'j2'"),
    "unknown_locked_joint": (_chain_urdf(_J1, _joint("j2", "fixed", "a", "b"), _J3), {"locked": {"j9": 0.0}}, "'j9'"),
    "unknown_tool": (_chain_urdf(_J1, _joint("j2", "fixed", "a", "b"), _J3), {"tool": "nowhere"}, "'nowhere'"),
    "unknown_base": (_chain_urdf(_J1, _joint("j2", "fixed", "a", "b"), _J3), {"base": "nowhere"}, "'nowhere'"),
    "tool_not_below_the_base": (_chain_urdf(_J1, _joint("j2", "fixed", "a", "b"), _J3), {"base": "b", "tool": "a"},
                                "'a'"),
    "several_leaves": (_chain_urdf(_J1, _joint("j2", "revolute", "a", "b", axis=(0, 1, 0)),
                                   _joint("j3", "revolute", "a", "c", axis=(1, 0, 0))), {}, "b, c"),
    # the last link has no inertial: j3 moves nothing, M is singular
    "singular_mass_matrix": ('<robot name="r">%s%s%s%s</robot>' % (
        _link("base"), _link("a", _inertial(1.0, (0.1, 0.0, 0.1), (0, 0, 0), _I2)), _link("b"),
        _J1 + _joint("j3", "revolute", "a", "b", (0, 0, 0.2), axis=(0, 1, 0), limit=(-1.0, 1.0, 1.0, 1.0))),
        {}, "'j3'"),
}


@pytest.mark.parametrize("case", REFUSALS)
def test_refusals_name_the_file_and_the_joint_or_link(tmp_path, case):
    text, options, named = REFUSALS[case]
    path = tmp_path / ("%s.urdf" % case)
    path.write_text(text)
    with pytest.raises(urdf.UrdfError) as caught:
        urdf.read(path, **options)
    message = str(caught.value)
    assert "\n" not in message and message.startswith(str(path) + ": ") and named in message, message
    assert isinstance(caught.value, ValueError)


def test_several_leaves_lists_the_candidate_tools(synthetic):
    with pytest.raises(urdf.UrdfError, match="side, l4, tcp|l4, tcp, side"):
        urdf.read(synthetic)


def test_rpy_of_a_composed_rotation_round_trips_also_at_gimbal_lock():
    # the rpy a composed origin is written with gives back its rotation, also at pitch = +-pi/2
    rng = np.random.default_rng(3)
    cases = [tuple(rng.uniform(-math.pi, math.pi, 3)) for _ in range(200)]
    cases += [(0.4, math.pi / 2, -1.1), (-2.0, -math.pi / 2, 0.3), (0.0, math.pi / 2, 0.0)]
    for rpy in cases:
        rot = urdf._rpy_matrix(rpy)
        back = urdf._rpy_of(rot)
        assert abs(back[1]) <= math.pi / 2
        assert abs(urdf._rpy_matrix(back) - rot).max() < 1e-12, rpy


def test_default_tool_is_the_last_moving_link_with_fixed_frames_merged():
    table = urdf.read(package_file("robots/ur_description/urdf/ur5_robot.urdf"))
    # ee_link and tool0 hang from wrist_3_link by fixed joints: one leaf, wrist_3_link itself
    assert table["tool"] == {"name": "wrist_3_link", "xyz": [0.0, 0.0, 0.0], "rpy": [0.0, 0.0, 0.0]}
    assert table["joints"] == arm_tables.load("ur5")["joints"]
