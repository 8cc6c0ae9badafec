"""Chain tables for the arm FMUs' tests: the UR5's, written from plant_fmu.ur5_model's constants
(the Ur5 FMU's own source of numbers, so the arm FMUs built from it must step as Ur5 does), and a
7-joint arm: the UR5 with a revolute joint inserted between the shoulder-pan and shoulder-lift
joints (a roll about the shoulder link's x axis), which makes it redundant for the tool's pose."""

import copy

from plant_fmu import chain_table, ur5_model


def ur5(name="Ur5Table"):
    """The UR5 of ur5_model as a chain table (format 1)."""
    joints = [{"name": jn, "type": "revolute", "xyz": list(j.origin_xyz), "rpy": list(j.origin_rpy),
               "axis": list(j.axis), "lower": -6.283185307179586, "upper": 6.283185307179586,
               "velocity": v, "effort": e}
              for jn, j, v, e in zip(ur5_model.JOINT_NAMES, ur5_model.JOINTS, ur5_model.VELOCITY_LIMITS,
                                     ur5_model.EFFORT_LIMITS)]
    links = [{"name": ln, "mass": l.mass, "com": list(l.com), "com_rpy": [0.0, 0.0, 0.0],
              "inertia": list(l.inertia)} for ln, l in zip(ur5_model.LINK_NAMES, ur5_model.LINKS)]
    return chain_table.check({
        "format": chain_table.FORMAT, "name": name, "source": "plant_fmu/ur5_model.py", "base": "base_link",
        "joints": joints, "links": links,
        "tool": {"name": ur5_model.TOOL_LINK, "xyz": list(ur5_model.TOOL_XYZ), "rpy": list(ur5_model.TOOL_RPY)}})


def seven(name="Arm7", effort=60.0):
    """A 7-joint arm: ur5() with a shoulder roll joint (effort limit `effort` [N.m], None: none) and a
    light link (0.8 kg) after the shoulder pan."""
    table = copy.deepcopy(ur5(name))
    table["source"] = "tests/support/chain_tables.py (the UR5 with a shoulder roll joint)"
    table["joints"].insert(1, {"name": "shoulder_roll_joint", "type": "revolute", "xyz": [0.0, 0.0, 0.0],
                               "rpy": [0.0, 0.0, 0.0], "axis": [1.0, 0.0, 0.0], "lower": -3.14, "upper": 3.14,
                               "velocity": 3.15, "effort": effort})
    table["links"].insert(1, {"name": "shoulder_roll_link", "mass": 0.8, "com": [0.0, 0.02, 0.0],
                              "com_rpy": [0.0, 0.0, 0.0], "inertia": [1e-3, 0.0, 0.0, 1e-3, 0.0, 1e-3]})
    return chain_table.check(table)
