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
