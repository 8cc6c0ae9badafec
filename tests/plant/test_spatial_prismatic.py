"""Prismatic joints in the spatial chain (plant_fmu/spatial_chain.py, spatial_dynamics.py, spatial.py).

The chains here mix prismatic and revolute joints, with random origins, axes, inertial
origins and full inertia tensors. Expected values come from Pinocchio, which reads the
same numbers written as a URDF (M, C w + G, forward dynamics, the tool pose, the frame
Jacobian, Jdot w), from finite differences (J, Jdot w), and from energy conservation
with g = 0 under RK4.
"""

import math

import numpy as np
import pytest

from plant_fmu import quaternion as qt
from plant_fmu import spatial
from support.urdf_reference import worst_errors

KINDS = {"PRPRR": "prismatic revolute prismatic revolute revolute",
         "RPRRP": "revolute prismatic revolute revolute prismatic",
         "PPP": "prismatic prismatic prismatic"}


def _rotation(rpy):
    return np.array(qt.to_matrix(qt.from_rpy(*rpy)))


def random_arm(kinds, seed):
    """(chain, urdf text, table-like dict for support.urdf_reference) of random numbers."""
    rng = np.random.default_rng(seed)
    joints, links, xml = [], [], ['<robot name="random">', '<link name="l0"/>']
    rows = []
    for k, kind in enumerate(kinds.split(), 1):
        xyz, rpy = rng.uniform(-0.3, 0.3, 3), rng.uniform(-math.pi, math.pi, 3)
        axis = rng.uniform(-1.0, 1.0, 3)
        mass, com, com_rpy = rng.uniform(0.5, 3.0), rng.uniform(-0.1, 0.1, 3), rng.uniform(-math.pi, math.pi, 3)
        # a full tensor: principal moments meeting the triangle inequality, turned by a random rotation
        principal = rng.uniform(0.01, 0.05, 3)
        turn = _rotation(rng.uniform(-math.pi, math.pi, 3))
        i = turn @ np.diag(principal) @ turn.T
        inertia = (i[0, 0], i[0, 1], i[0, 2], i[1, 1], i[1, 2], i[2, 2])
        joints.append(spatial.Joint(xyz, rpy, axis, kind=kind))
        links.append(spatial.Link(mass, com, inertia, com_rpy=com_rpy))
        f = lambda v: " ".join(repr(float(x)) for x in v)
        xml.append('<link name="l%d"><inertial><origin xyz="%s" rpy="%s"/><mass value="%r"/>'
                   '<inertia ixx="%r" ixy="%r" ixz="%r" iyy="%r" iyz="%r" izz="%r"/></inertial></link>'
                   % ((k, f(com), f(com_rpy), float(mass)) + tuple(float(v) for v in inertia)))
        xml.append('<joint name="j%d" type="%s"><parent link="l%d"/><child link="l%d"/><origin xyz="%s" rpy="%s"/>'
                   '<axis xyz="%s"/><limit lower="-1" upper="1" velocity="1" effort="100"/></joint>'
                   % (k, kind, k - 1, k, f(xyz), f(rpy), f(axis)))
        lower, upper = (-0.5, 0.5) if kind == "prismatic" else (None, None)
        rows.append({"name": "j%d" % k, "type": kind, "lower": lower, "upper": upper, "effort": 50.0})
    tool_xyz, tool_rpy = rng.uniform(-0.2, 0.2, 3), rng.uniform(-math.pi, math.pi, 3)
    n = len(joints)
    xml.append('<link name="tool"/><joint name="tool_joint" type="fixed"><parent link="l%d"/><child link="tool"/>'
               '<origin xyz="%s" rpy="%s"/></joint></robot>' % (n, f(tool_xyz), f(tool_rpy)))
    chain = spatial.SpatialChain(joints, links, tool_xyz, tool_rpy)
    return chain, "".join(xml), {"joints": rows, "tool": {"name": "tool"}}


@pytest.mark.parametrize("kinds", KINDS)
def test_prismatic_chains_against_pinocchio_on_1000_random_states(tmp_path, kinds):
    chain, text, table = random_arm(KINDS[kinds], seed=len(kinds) + 3)
    path = tmp_path / "random.urdf"
    path.write_text(text)
    worst = worst_errors(path, table, 1000, seed=5, chain=chain, jdot=True)
    assert max(worst.values()) < 1e-10, worst


def test_the_kinds_are_flagged_once():
    chain, _, _ = random_arm(KINDS["PRPRR"], seed=1)
    assert chain.prismatic == (True, False, True, False, False) and chain.any_prismatic
    revolute = chain.replace(joints=[spatial.Joint(j.origin_xyz, j.origin_rpy, j.axis) for j in chain.joints])
    assert revolute.prismatic == (False,) * 5 and not revolute.any_prismatic


def test_a_slide_moves_the_frame_along_its_axis_without_turning_it():
    chain, _, _ = random_arm(KINDS["PRPRR"], seed=2)
    q = np.array([0.2, 0.4, -0.1, 0.3, -0.6])
    quats, mats, origins, axes = spatial.kinematics(chain, q)
    moved = list(q)
    moved[0] += 0.25
    quats2, _, origins2, _ = spatial.kinematics(chain, moved)
    # joint 1 slides: link 1's orientation is unchanged, its origin moved by 0.25 along its axis
    assert quats2[0] == quats[0]
    np.testing.assert_allclose(np.subtract(origins2[0], origins[0]), 0.25 * np.asarray(axes[0]), atol=1e-15)


def test_jacobian_and_jdot_w_against_finite_differences():
    chain, _, _ = random_arm(KINDS["RPRRP"], seed=3)
    rng = np.random.default_rng(4)
    h = 1e-6
    for _ in range(20):
        q, w = rng.uniform(-1.0, 1.0, 5), rng.uniform(-1.0, 1.0, 5)
        p_plus, q_plus = spatial.tcp_pose(chain, q + h * w)
        p_minus, q_minus = spatial.tcp_pose(chain, q - h * w)
        v = (np.asarray(p_plus) - np.asarray(p_minus)) / (2 * h)
        omega = np.asarray(qt.log(qt.mul(q_plus, qt.conj(q_minus)))) / (2 * h)
        twist = np.asarray(spatial.jacobian(chain, q)) @ w
        np.testing.assert_allclose(twist, np.concatenate([v, omega]), rtol=0, atol=1e-7 * np.abs(twist).max())
        jdot = (np.asarray(spatial.jacobian(chain, q + h * w)) - np.asarray(spatial.jacobian(chain, q - h * w))) / (2 * h)
        expected = jdot @ w
        np.testing.assert_allclose(spatial.jdot_w(chain, q, w), expected, rtol=0, atol=1e-7 * np.abs(expected).max())


def test_energy_is_conserved_with_no_gravity():
    chain, _, _ = random_arm(KINDS["PRPRR"], seed=6)
    chain = chain.replace(g=0.0)
    state = (0.1, -0.4, 0.05, 0.7, -0.2, 0.4, 1.1, -0.3, 0.9, -1.2)
    q0, w0 = state[:5], state[5:]
    e0 = spatial.energy(chain, q0, w0)
    zero = (0.0,) * 5
    for _ in range(100):  # 1 s in 10 ms steps of 1 ms RK4 substeps
        state, failure = spatial.integrate(chain, state, zero, None, 0.01, 0.001)
        assert failure is None
    drift = abs(spatial.energy(chain, state[:5], state[5:]) - e0) / e0
    # the slides moved: the test is not of a chain at rest
    assert abs(state[0] - q0[0]) > 0.05 and drift < 1e-9, (drift, state)
