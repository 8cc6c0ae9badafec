"""The UR5 arm as a SpatialChain: the URDF's kinematic and inertial constants, written in.

Source: the PyPI package example-robot-data, version 6.0.0, file
share/example-robot-data/robots/ur_description/urdf/ur5_robot.urdf (read once;
tests/plant/test_ur5_model.py re-reads it and checks every constant). The
base frame is the URDF's world frame, which its fixed world_joint puts at
base_link with an identity transform; base_link's own inertia is fixed to the
world and takes no part. The tool frame is the fixed joint ee_fixed_joint's child,
ee_link. Every link's inertial origin has rpy = 0 there, and every joint's
damping and friction are 0 (the FMU's b1..b6 add viscous friction).
"""

from .spatial import Joint, Link, SpatialChain

__all__ = ["JOINT_NAMES", "JOINTS", "LINKS", "TOOL_XYZ", "TOOL_RPY", "EFFORT_LIMITS", "UR5", "ur5"]

HALF_PI = 1.57079632679  # the URDF's literal, not math.pi / 2

JOINT_NAMES = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
               "wrist_1_joint", "wrist_2_joint", "wrist_3_joint")
# joint origin xyz [m] and rpy [rad] in the parent link's frame, axis in the joint's frame
JOINTS = (
    Joint((0.0, 0.0, 0.089159), (0.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
    Joint((0.0, 0.13585, 0.0), (0.0, HALF_PI, 0.0), (0.0, 1.0, 0.0)),
    Joint((0.0, -0.1197, 0.425), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0)),
    Joint((0.0, 0.0, 0.39225), (0.0, HALF_PI, 0.0), (0.0, 1.0, 0.0)),
    Joint((0.0, 0.093, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
    Joint((0.0, 0.0, 0.09465), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0)),
)
LINK_NAMES = ("shoulder_link", "upper_arm_link", "forearm_link", "wrist_1_link", "wrist_2_link", "wrist_3_link")
# mass [kg], centre of mass [m] in the link's frame, inertia (ixx, ixy, ixz, iyy, iyz, izz) [kg.m^2]
LINKS = (
    Link(3.7, (0.0, 0.0, 0.0), (0.010267495893, 0.0, 0.0, 0.010267495893, 0.0, 0.00666)),
    Link(8.393, (0.0, 0.0, 0.28), (0.22689067591, 0.0, 0.0, 0.22689067591, 0.0, 0.0151074)),
    Link(2.275, (0.0, 0.0, 0.25), (0.049443313556, 0.0, 0.0, 0.049443313556, 0.0, 0.004095)),
    Link(1.219, (0.0, 0.0, 0.0), (0.111172755531, 0.0, 0.0, 0.111172755531, 0.0, 0.21942)),
    Link(1.219, (0.0, 0.0, 0.0), (0.111172755531, 0.0, 0.0, 0.111172755531, 0.0, 0.21942)),
    Link(0.1879, (0.0, 0.0, 0.0), (0.0171364731454, 0.0, 0.0, 0.0171364731454, 0.0, 0.033822)),
)
TOOL_LINK = "ee_link"
TOOL_XYZ = (0.0, 0.0823, 0.0)       # ee_fixed_joint's origin in wrist_3_link's frame [m]
TOOL_RPY = (0.0, 0.0, HALF_PI)      # [rad]
EFFORT_LIMITS = (150.0, 150.0, 150.0, 28.0, 28.0, 28.0)  # N.m, the joints' limit effort
VELOCITY_LIMITS = (3.15, 3.15, 3.15, 3.2, 3.2, 3.2)      # rad/s, the joints' limit velocity


def ur5(g=9.81, friction=None, payload=0.0):
    """The UR5 chain with gravity g [m/s^2], viscous friction b1..b6 [N.m.s/rad], payload [kg] at the tool point."""
    return SpatialChain(JOINTS, LINKS, TOOL_XYZ, TOOL_RPY, g=g, friction=friction, payload=payload)


UR5 = ur5()
