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


def tables():
    """The tables whose arm FMUs the shared fixtures build: the UR5's and the 7-joint arm's."""
    return (ur5(), seven())


def build_arms(versions):
    """Build the arm FMUs of tables() for the FMI versions ("2.0", "3.0") where not current."""
    from harness.fmus import build

    for table in tables():
        build.build_arm(table, versions=versions, out=lambda *_: None)


def arm_names():
    """The arm FMUs of tables() as names relative to a version's FMU folder, without .fmu
    ("arms/<Name>-<hash>/<Identifier>"): what the FMU tests take as an identifier."""
    from harness.fmus import build

    return [spec.name[:-len(".fmu")] for table in tables() for spec in build.arm_specs(table)]


def arm_classes():
    """{name (as arm_names): the FMU's class, in-process, as its stub makes it from the table}."""
    from controller_fmus import arm_smc
    from harness.fmus import build
    from plant_fmu import arm

    factories = {"plant_fmu.arm": arm.plant_class, "shipped_quat_smc": arm_smc.quat_smc_class,
                 "shipped_rv_smc": arm_smc.rv_smc_class}
    out = {}
    for table in tables():
        for spec in build.arm_specs(table):
            make = factories[spec.module if spec.module == "plant_fmu.arm" else spec.factory]
            out[spec.name[:-len(".fmu")]] = make(table, spec.identifier)
    return out


def arm_plants():
    """The arm plant FMUs of tables(), named as arm_names."""
    from harness.fmus import build

    return ["%s/%s" % (build.arm_folder(table), table["name"]) for table in tables()]
