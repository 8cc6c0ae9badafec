"""plant_fmu/ur5_model.py's constants against the URDF they were read from (re-read here with
xml.etree), and the chain of fixed joints from the URDF's root to the base and the tool."""

import xml.etree.ElementTree as ET

import pytest

from plant_fmu import ur5_model
from support.ur5_reference import urdf_path, urdf_version


def floats(text):
    return tuple(float(v) for v in text.split())


@pytest.fixture(scope="module")
def urdf():
    return ET.parse(urdf_path()).getroot()


def joint(urdf, name):
    (j,) = [j for j in urdf.findall("joint") if j.get("name") == name]
    return j


def link(urdf, name):
    (li,) = [li for li in urdf.findall("link") if li.get("name") == name]
    return li


def test_the_source_is_the_documented_package_version():
    assert urdf_version() == "6.0.0"
    assert "example-robot-data, version 6.0.0" in ur5_model.__doc__


def test_joints_are_the_urdfs_chain_of_revolute_joints(urdf):
    parent = "base_link"
    for name, model_joint, child in zip(ur5_model.JOINT_NAMES, ur5_model.JOINTS, ur5_model.LINK_NAMES):
        j = joint(urdf, name)
        assert j.get("type") == "revolute"
        assert (j.find("parent").get("link"), j.find("child").get("link")) == (parent, child)
        assert model_joint.origin_xyz == floats(j.find("origin").get("xyz"))
        assert model_joint.origin_rpy == floats(j.find("origin").get("rpy"))
        assert model_joint.axis == floats(j.find("axis").get("xyz"))
        dynamics = j.find("dynamics")
        assert float(dynamics.get("damping")) == 0.0 and float(dynamics.get("friction")) == 0.0
        parent = child
    efforts = tuple(float(joint(urdf, n).find("limit").get("effort")) for n in ur5_model.JOINT_NAMES)
    velocities = tuple(float(joint(urdf, n).find("limit").get("velocity")) for n in ur5_model.JOINT_NAMES)
    assert ur5_model.EFFORT_LIMITS == efforts == (150.0, 150.0, 150.0, 28.0, 28.0, 28.0)
    assert ur5_model.VELOCITY_LIMITS == velocities


def test_links_have_the_urdfs_inertial_values(urdf):
    for name, model_link in zip(ur5_model.LINK_NAMES, ur5_model.LINKS):
        inertial = link(urdf, name).find("inertial")
        assert model_link.mass == float(inertial.find("mass").get("value"))
        assert model_link.com == floats(inertial.find("origin").get("xyz"))
        assert model_link.com_rpy == floats(inertial.find("origin").get("rpy"))
        i = inertial.find("inertia")
        assert model_link.inertia == tuple(float(i.get(k)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"))


def test_base_and_tool_frames(urdf):
    # the root is world; world_joint fixes base_link to it with the identity
    world = joint(urdf, "world_joint")
    assert (world.get("type"), world.find("parent").get("link"), world.find("child").get("link")) == (
        "fixed", "world", "base_link")
    assert floats(world.find("origin").get("xyz")) == (0.0, 0.0, 0.0)
    assert floats(world.find("origin").get("rpy")) == (0.0, 0.0, 0.0)
    children = {j.find("child").get("link") for j in urdf.findall("joint")}
    assert [li.get("name") for li in urdf.findall("link") if li.get("name") not in children] == ["world"]
    tool = joint(urdf, "ee_fixed_joint")
    assert (tool.get("type"), tool.find("parent").get("link"), tool.find("child").get("link")) == (
        "fixed", "wrist_3_link", ur5_model.TOOL_LINK)
    assert ur5_model.TOOL_XYZ == floats(tool.find("origin").get("xyz"))
    assert ur5_model.TOOL_RPY == floats(tool.find("origin").get("rpy"))
    # the tool link carries no mass (else it would belong to link 6's inertia)
    assert float(link(urdf, ur5_model.TOOL_LINK).find("inertial/mass").get("value")) == 0.0


def test_the_chain_is_built_from_the_constants():
    chain = ur5_model.ur5(g=1.5, friction=(0.1,) * 6, payload=0.5)
    assert (chain.n, chain.g, chain.friction, chain.payload) == (6, 1.5, (0.1,) * 6, 0.5)
    assert chain.joints == ur5_model.JOINTS and chain.links == ur5_model.LINKS
    assert (ur5_model.UR5.g, ur5_model.UR5.payload) == (9.81, 0.0)
