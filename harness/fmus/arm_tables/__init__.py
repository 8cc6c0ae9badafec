"""The built-in arms' chain tables: JSON files read from example-robot-data's URDFs (docs/arms.md,
"Reading a URDF"). `python -m harness.fmus.arm_tables` rewrites them from the installed package;
`load(name)` reads one as shipped."""

import importlib.metadata
import pathlib

from plant_fmu import chain_table

from .. import urdf

__all__ = ["ARMS", "PACKAGE", "names", "path", "load", "urdf_file", "table", "write"]

PACKAGE = "example-robot-data"
_SHARE = "share/example-robot-data/"

# name: (the URDF in the package, urdf.read's tool and locked). The URs' tool is ee_link, as
# plant_fmu/ur5_model.py's; the Panda's is panda_hand_tcp, the frame between the fingertips the
# file itself defines (0.1034 m beyond the hand's flange), its fingers locked closed (0 m).
ARMS = {
    "ur3": ("robots/ur_description/urdf/ur3_robot.urdf", {"tool": "ee_link"}),
    "ur5": ("robots/ur_description/urdf/ur5_robot.urdf", {"tool": "ee_link"}),
    "ur10": ("robots/ur_description/urdf/ur10_robot.urdf", {"tool": "ee_link"}),
    "panda": ("robots/panda_description/urdf/panda.urdf",
              {"tool": "panda_hand_tcp", "locked": {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}}),
}


def names():
    return tuple(ARMS)


def path(name):
    """The shipped table file of a built-in arm."""
    if name not in ARMS:
        raise ValueError("no built-in arm %r; the built-in arms are %s" % (name, ", ".join(ARMS)))
    return pathlib.Path(__file__).with_name(name + ".json")


def load(name):
    """The shipped chain table of a built-in arm (checked)."""
    return chain_table.load(path(name))


def urdf_file(relative):
    """The path of a file of the installed example-robot-data; LookupError when it is not installed or has
    no such file."""
    try:
        dist = importlib.metadata.distribution(PACKAGE)
    except importlib.metadata.PackageNotFoundError:
        raise LookupError("%s is not installed (pip install -e '.[test]')" % PACKAGE) from None
    for f in dist.files or ():
        if str(f).endswith(_SHARE + relative):
            return pathlib.Path(dist.locate_file(f))
    raise LookupError("%s %s has no %s" % (PACKAGE, dist.version, relative))


def table(name):
    """A built-in arm's table read afresh from the installed example-robot-data."""
    relative, options = ARMS[name]
    read = urdf.read(urdf_file(relative), **options)
    read["source"] = "%s %s: %s" % (PACKAGE, importlib.metadata.version(PACKAGE), relative)
    return read


def write():
    """Rewrite every built-in arm's table file; the paths written."""
    out = []
    for name in ARMS:
        target = path(name)
        target.write_text(chain_table.dumps(table(name)), encoding="utf-8")
        out.append(target)
    return out
