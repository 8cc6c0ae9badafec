"""Tests of the spatial chain, plant_fmu/spatial.py (and spatial_chain, spatial_dynamics).

Expected values come from elsewhere than the chain's code: Pinocchio on the same
URDF (M, C w + G, forward dynamics, the tool pose, the frame Jacobian, the
energies), finite differences (the Jacobian of the tool pose, Jdot w), numpy's
solve, energy conservation under RK4 (drift of order h^4), and the 2-link
planar arm of plant_fmu/physics.py written as a spatial chain.
"""

import math

import numpy as np
import pytest

from plant_fmu import physics, spatial
from plant_fmu import quaternion as qt
from plant_fmu import ur5_model
from support.ur5_reference import pinocchio_model


def rel(a, b):
    """|a - b| / max(|b|, tiny) in the max norm (a matrix's norm for matrices)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return np.abs(a - b).max() / max(np.abs(b).max(), 1e-300)


def random_state(rng):
    return rng.uniform(-math.pi, math.pi, 6), rng.uniform(-3.0, 3.0, 6)


def test_ur5_against_pinocchio_on_1000_random_states():
    pin, model, data, fid = pinocchio_model()
    rng = np.random.default_rng(20)
    chain = ur5_model.UR5
    worst = dict(M=0.0, bias=0.0, fd=0.0, p=0.0, R=0.0, J=0.0, G=0.0)
    for _ in range(1000):
        q, w = random_state(rng)
        tau = rng.uniform(-50.0, 50.0, 6)
        m_ref = pin.crba(model, data, q)
        m_ref = np.triu(m_ref) + np.triu(m_ref, 1).T
        worst["M"] = max(worst["M"], rel(spatial.mass_matrix(chain, q), m_ref))
        worst["bias"] = max(worst["bias"], rel(spatial.bias(chain, q, w), pin.rnea(model, data, q, w, np.zeros(6))))
        worst["G"] = max(worst["G"], rel(spatial.gravity(chain, q), pin.computeGeneralizedGravity(model, data, q)))
        worst["fd"] = max(worst["fd"], rel(spatial.forward_dynamics(chain, q, w, tau), pin.aba(model, data, q, w, tau)))
        pin.framesForwardKinematics(model, data, q)
        p, quat = spatial.tcp_pose(chain, q)
        worst["p"] = max(worst["p"], rel(p, data.oMf[fid].translation))
        worst["R"] = max(worst["R"], rel(qt.to_matrix(quat), data.oMf[fid].rotation))
        jac = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
        worst["J"] = max(worst["J"], rel(spatial.jacobian(chain, q), jac))
    assert max(worst.values()) < 1e-10, worst


def test_payload_gravity_and_disturbance_against_pinocchio():
    payload, g = 2.5, 3.7
    pin, model, data, fid = pinocchio_model(payload, ur5_model.TOOL_XYZ)
    model.gravity.linear = np.array([0.0, 0.0, -g])
    chain = ur5_model.ur5(g=g, payload=payload)
    rng = np.random.default_rng(21)
    for _ in range(100):
        q, w = random_state(rng)
        tau, tau_d = rng.uniform(-50.0, 50.0, 6), rng.uniform(-5.0, 5.0, 6)
        m_ref = pin.crba(model, data, q)
        m_ref = np.triu(m_ref) + np.triu(m_ref, 1).T
        assert rel(spatial.mass_matrix(chain, q), m_ref) < 1e-10
        assert rel(spatial.bias(chain, q, w), pin.rnea(model, data, q, w, np.zeros(6))) < 1e-10
        assert rel(spatial.forward_dynamics(chain, q, w, tau, tau_d), pin.aba(model, data, q, w, tau - tau_d)) < 1e-10
        e_ref = pin.computeKineticEnergy(model, data, q, w) + pin.computePotentialEnergy(model, data, q)
        # Pinocchio's potential counts base_link's mass too (fixed at z = 0: no contribution)
        assert spatial.energy(chain, q, w) == pytest.approx(e_ref, rel=1e-10, abs=1e-10)


def test_friction_and_inverse_dynamics_round_trip():
    rng = np.random.default_rng(22)
    b = rng.uniform(0.0, 2.0, 6)
    chain = ur5_model.ur5(friction=b)
    plain = ur5_model.UR5
    for _ in range(50):
        q, w = random_state(rng)
        qdd = rng.uniform(-10.0, 10.0, 6)
        tau = spatial.inverse_dynamics(chain, q, w, qdd)
        np.testing.assert_allclose(spatial.forward_dynamics(chain, q, w, tau), qdd, rtol=0, atol=1e-9)
        # friction is diag(b) w on the left of the EOM: the frictionless chain needs tau - b w
        rhs = np.asarray(tau) - b * w - np.asarray(spatial.bias(plain, q, w))
        np.testing.assert_allclose(np.linalg.solve(spatial.mass_matrix(plain, q), rhs), qdd, atol=1e-9)
        np.testing.assert_allclose(spatial.solve(spatial.mass_matrix(plain, q), rhs), qdd, atol=1e-9)


def test_jacobian_and_jdot_w_against_finite_differences():
    rng = np.random.default_rng(23)
    chain = ur5_model.UR5
    h = 1e-6
    for _ in range(20):
        q, w = random_state(rng)
        # the Jacobian times w is the time derivative of the pose along q + t w
        p_plus, q_plus = spatial.tcp_pose(chain, q + h * w)
        p_minus, q_minus = spatial.tcp_pose(chain, q - h * w)
        v = (np.asarray(p_plus) - np.asarray(p_minus)) / (2 * h)
        omega = np.asarray(qt.log(qt.mul(q_plus, qt.conj(q_minus)))) / (2 * h)  # base-frame rotation
        twist = np.asarray(spatial.jacobian(chain, q)) @ w
        np.testing.assert_allclose(twist, np.concatenate([v, omega]), rtol=0, atol=1e-7 * np.abs(twist).max())
        # Jdot w = d/dt (J(q + t w)) w at t = 0
        jdot = (np.asarray(spatial.jacobian(chain, q + h * w)) - np.asarray(spatial.jacobian(chain, q - h * w))) / (2 * h)
        expected = jdot @ w
        np.testing.assert_allclose(spatial.jdot_w(chain, q, w), expected, rtol=0,
                                   atol=1e-7 * np.abs(expected).max())


def test_frames_end_at_the_tool_and_follow_the_joints():
    q = np.array([0.3, -1.1, 0.7, 0.2, -0.5, 1.3])
    frames = spatial.frames(ur5_model.UR5, q)
    assert len(frames) == 7
    assert frames[-1] == spatial.tcp_pose(ur5_model.UR5, q)
    # joint 1's origin is its fixed offset; joint 2's frame turns by theta_2 about its own y
    np.testing.assert_allclose(frames[0][0], (0.0, 0.0, 0.089159), atol=1e-15)
    for quat in (f[1] for f in frames):
        assert qt.norm(quat) == pytest.approx(1.0, abs=1e-14)


def kinetic_energy_drift(h, stop=0.5):
    """Max |E(t) - E(0)| over a free motion of the UR5 with g = 0, no friction, RK4 substeps h."""
    chain = ur5_model.ur5(g=0.0)
    state = (0.2, -1.0, 1.2, -0.4, 0.9, 0.1) + (1.5, -1.0, 2.0, 3.0, -2.5, 4.0)
    e0 = spatial.energy(chain, state[:6], state[6:])
    drift = 0.0
    zero = (0.0,) * 6
    for _ in range(round(stop / 0.01)):
        state, failure = spatial.integrate(chain, state, zero, None, 0.01, h)
        assert failure is None
        drift = max(drift, abs(spatial.energy(chain, state[:6], state[6:]) - e0))
    return drift, e0


def test_energy_is_conserved_with_rk4_drift_of_order_four():
    coarse, e0 = kinetic_energy_drift(1e-2)  # substeps of the 10 ms steps: 1 and 2
    fine, _ = kinetic_energy_drift(5e-3)
    order = math.log2(coarse / fine)
    assert 3.7 < order < 4.3, (coarse, fine, order)
    assert fine < 1e-6 * e0


def planar_as_spatial(p):
    """The 2-link planar arm of physics.ArmParams p as a spatial chain.

    The planar arm moves in its x-y plane with gravity along -y; the spatial chain has gravity
    along -z, so its plane is the base's x-z plane: planar x -> base x, planar y -> base z. A turn
    theta about -y carries +x towards +z (Rot(-y, theta) x = cos theta x + sin theta z), so both
    joints' axes are (0, -1, 0); link 1 runs along its frame's x to joint 2 at (l1, 0, 0), the
    tool at (l2, 0, 0) of link 2. Uniform bars: COM at l/2, I = m l^2 / 12 about the axis
    (the inertias about the other axes do not act in planar motion).
    """
    def bar(m, length):
        i = m * length * length / 12.0
        return spatial.Link(m, (length / 2.0, 0.0, 0.0), (1e-3 * i, 0.0, 0.0, i, 0.0, i))

    joints = (spatial.Joint((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, -1.0, 0.0)),
              spatial.Joint((p.l1, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, -1.0, 0.0)))
    return spatial.SpatialChain(joints, (bar(p.m1, p.l1), bar(p.m2, p.l2)), (p.l2, 0.0, 0.0), (0.0, 0.0, 0.0),
                                g=p.g, friction=(p.b1, p.b2))


def test_planar_two_link_arm_as_a_spatial_chain_equals_physics():
    rng = np.random.default_rng(24)
    for k in range(300):
        p = physics.ArmParams() if k == 0 else physics.ArmParams(
            *rng.uniform(0.3, 3.0, 2), *rng.uniform(0.05, 0.5, 2), rng.uniform(0.0, 20.0), *rng.uniform(0.0, 0.5, 2))
        chain = planar_as_spatial(p)
        q, w = rng.uniform(-2 * math.pi, 2 * math.pi, 2), rng.uniform(-10.0, 10.0, 2)
        tau, tau_d = rng.uniform(-5.0, 5.0, 2), rng.uniform(-2.0, 2.0, 2)
        m11, m12, m22 = physics.mass_matrix(p, q[1])
        m_ref = ((m11, m12), (m12, m22))
        assert rel(spatial.mass_matrix(chain, q), m_ref) < 1e-12
        cw, gv = physics.coriolis(p, q[1], *w), physics.gravity(p, *q)
        n_ref = np.add(cw, gv)
        assert np.abs(np.subtract(spatial.bias(chain, q, w), n_ref)).max() < 1e-12 * max(1.0, np.abs(n_ref).max())
        rhs = tau - tau_d - n_ref - np.array([p.b1, p.b2]) * w
        qdd_ref = physics.solve2(m11, m12, m22, *rhs)
        assert rel(spatial.forward_dynamics(chain, q, w, tau, tau_d), qdd_ref) < 1e-12
        x, y = physics.tcp_xy(p, *q)
        np.testing.assert_allclose(spatial.tcp_pose(chain, q)[0], (x, 0.0, y), rtol=0, atol=1e-15)


def test_integrate_reports_a_non_finite_state_and_holds_the_last_finite_one():
    chain = ur5_model.UR5
    state = (0.1,) * 6 + (0.0,) * 6
    out, failure = spatial.integrate(chain, state, (0.0,) * 6, (0.0, 0.0, math.nan, 0.0, 0.0, 0.0), 1e-3, 1e-4)
    assert out == state and failure[0] == 0
    assert not any(math.isfinite(v) for v in failure[1][6:])
    # an overflow to inf raises in math.cos, as in the planar chain: the plant's step reports it
    with pytest.raises((ArithmeticError, ValueError)):
        spatial.integrate(chain, state, (1e308,) * 6, None, 1e-3, 1e-4)
    # a good step matches RK4 substeps of h / n: one call of 2 steps equals two calls of 1
    torque = (10.0, -20.0, 5.0, 1.0, -1.0, 0.5)
    two, _ = spatial.integrate(chain, state, torque, None, 2e-4, 1e-4)
    one, _ = spatial.integrate(chain, state, torque, None, 1e-4, 1e-4)
    one, _ = spatial.integrate(chain, one, torque, None, 1e-4, 1e-4)
    assert two == one


def test_bad_chain_descriptions_are_refused():
    j = spatial.Joint((0, 0, 0), (0, 0, 0), (0, 0, 1))
    link = spatial.Link(1.0, (0, 0, 0), (1, 0, 0, 1, 0, 1))
    with pytest.raises(ValueError, match="axis"):
        spatial.Joint((0, 0, 0), (0, 0, 0), (0, 0, 0))
    with pytest.raises(ValueError, match="joints, links"):
        spatial.SpatialChain((j, j), (link,), (0, 0, 0), (0, 0, 0))
    with pytest.raises(ValueError, match="inertia"):
        spatial.Link(1.0, (0, 0, 0), (1, 0, 0))
