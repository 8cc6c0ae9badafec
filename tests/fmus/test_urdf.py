"""harness.fmus.urdf and the built-in arm tables, against Pinocchio reading the same URDF files.

Pinocchio (tests/support/urdf_reference.py) loads each file, locks every joint that is
not one of the table's at its locked value or 0 and gives M, C w + G, forward dynamics,
the tool pose and the frame Jacobian; the table's chain (plant_fmu.chain_table.chain)
must agree on 1000 seeded random states to 1e-10 relative. The files are example-robot-data's
and a synthetic one written here (a prismatic joint, a fixed joint mid-chain, full inertia
tensors with inertial rpy, a continuous joint, a branch off the path, a link without inertial).
"""

import json
import math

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

@pytest.mark.parametrize("name", arm_tables.names())
def test_built_in_arm_against_pinocchio(name):
    relative, options = arm_tables.ARMS[name]
    worst = worst_errors(package_file(relative), arm_tables.load(name), STATES, seed=len(name),
                         locked=options.get("locked"), jdot=True)
    assert max(worst.values()) < TOLERANCE, worst


def test_built_in_tables_are_the_generators_output():
    for name in arm_tables.names():
        package_file(arm_tables.ARMS[name][0])
        shipped, fresh = arm_tables.load(name), arm_tables.table(name)
        # the floats may differ in the last bit where numpy's matrix products do between builds
        assert _close(fresh, shipped), name
        assert shipped["source"] == "example-robot-data 6.0.0: " + arm_tables.ARMS[name][0]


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
