"""The UR5's URDF of the example-robot-data package and its Pinocchio model, for the spatial tests.

Pinocchio (the `pin` package) and example-robot-data are test-only; a test that needs them
skips, saying which is missing, when they are not installed.
"""

import importlib.metadata

import pytest

URDF_IN_PACKAGE = "share/example-robot-data/robots/ur_description/urdf/ur5_robot.urdf"


def urdf_path():
    """The path of ur5_robot.urdf in the installed example-robot-data (skips the test without it)."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        pytest.skip("example-robot-data is not installed (pip install -e '.[test]')")
    for f in dist.files or ():
        if str(f).endswith(URDF_IN_PACKAGE):
            return str(dist.locate_file(f))
    pytest.skip("example-robot-data %s has no %s" % (dist.version, URDF_IN_PACKAGE))


def urdf_version():
    """The installed example-robot-data's version."""
    return importlib.metadata.version("example-robot-data")


def pinocchio_model(payload=0.0, tool_xyz=None):
    """(pinocchio, model, data, ee_link frame id) from the URDF; payload [kg] as a point mass at
    tool_xyz [m] in wrist_3_link's frame (appended to the last joint's inertia)."""
    pin = pytest.importorskip("pinocchio")
    import numpy as np

    model = pin.buildModelFromUrdf(urdf_path())
    if payload:
        point = pin.Inertia(payload, np.array(tool_xyz, float), np.zeros((3, 3)))
        model.inertias[model.njoints - 1] = model.inertias[model.njoints - 1] + point
    return pin, model, model.createData(), model.getFrameId("ee_link")


def chain_from_urdf(root, tool_link="ee_link"):
    """A SpatialChain read from a URDF's element tree (xml.etree root), an independent reading for
    the tests: the revolute joints from the root's child to tool_link's parent, the tool link's
    fixed joint as the tool frame."""
    from plant_fmu import spatial

    def floats(element, key, default="0 0 0"):
        return tuple(float(v) for v in (element.get(key) if element is not None and element.get(key) else
                                        default).split())

    joints = {j.find("child").get("link"): j for j in root.findall("joint")}
    links = {li.get("name"): li for li in root.findall("link")}
    chain_joints, chain_links = [], []
    name = joints[tool_link].find("parent").get("link")
    tool = joints[tool_link].find("origin")
    while joints[name].get("type") == "revolute":
        j = joints[name]
        chain_joints.append(spatial.Joint(floats(j.find("origin"), "xyz"), floats(j.find("origin"), "rpy"),
                                          floats(j.find("axis"), "xyz", "1 0 0")))
        inertial = links[name].find("inertial")
        i = inertial.find("inertia")
        chain_links.append(spatial.Link(float(inertial.find("mass").get("value")), floats(inertial.find("origin"), "xyz"),
                                        tuple(float(i.get(k)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")),
                                        floats(inertial.find("origin"), "rpy")))
        name = j.find("parent").get("link")
    return spatial.SpatialChain(chain_joints[::-1], chain_links[::-1], floats(tool, "xyz"), floats(tool, "rpy"))
