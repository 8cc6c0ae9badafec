"""Tests of plant_fmu/physics.py's kinematics (the 2-link arm) against independent derivations: the TCP,
its velocity and acceleration, the Jacobian and its rate, the reach and the inverse kinematics.

Every expected value here comes from the kinematics definitions of
docs/models.md, The 2-link arm: TCP (z = l1 e^{j q1} + l2 e^{j (q1 + q2)}), finite
differences along an analytic joint trajectory, and the Euler-Lagrange
inverse dynamics of support.mechanics; nothing is copied from the module
under test.
"""

import math

import numpy as np
import pytest

from plant_fmu import physics
from support.arm_samples import NOMINAL, random_params, random_state
from support.mechanics import PARAM_NAMES, euler_lagrange
from support.physics_reference import forward_dynamics, tcp_acceleration, tcp_velocity


# --- kinematics -----------------------------------------------------------------

# A smooth analytic joint trajectory (sums of sines) and its exact derivatives.
_A = ((0.4, 0.0, 0.0), (0.9, 1.3, 0.0), (0.3, 2.9, 0.4))        # theta1: c + sum a sin(f t + ph)
_B = ((1.1, 0.0, 0.0), (0.7, 1.7, 1.0), (0.2, 3.1, math.pi / 2))


def _traj(t, order):
    out = []
    for terms in (_A, _B):
        c = terms[0][0] if order == 0 else 0.0
        for a, f, ph in terms[1:]:
            # d^k/dt^k sin(f t + ph) = f^k sin(f t + ph + k pi/2)
            c += a * f ** order * math.sin(f * t + ph + order * math.pi / 2)
        out.append(c)
    return tuple(out)


def _z(l1, l2, q1, q2):
    """TCP from the definition z = l1 e^{j q1} + l2 e^{j (q1 + q2)}."""
    return l1 * complex(math.cos(q1), math.sin(q1)) + l2 * complex(math.cos(q1 + q2), math.sin(q1 + q2))


TIMES = np.linspace(0.0, 6.0, 61)


def test_tcp_matches_definition():
    rng = np.random.default_rng(5)
    for _ in range(500):
        par = random_params(rng)
        p = physics.ArmParams(**par)
        q1, q2 = rng.uniform(-4, 4, size=2)
        z = _z(par["l1"], par["l2"], q1, q2)
        assert abs(physics.tcp(p, q1, q2) - z) < 1e-15
        assert physics.tcp_xy(p, q1, q2) == pytest.approx((z.real, z.imag), abs=1e-15)


def test_tcp_velocity_is_the_time_derivative_of_z():
    # Central difference with step d: error <= d^2/6 max|z'''| + eps |z| / d.
    # |q'| <= 3.9 rad/s, |q''| <= 7.8, |q'''| <= 18 here, so |z'''| <= 0.3 (3.9^3 + 3*3.9*7.8 + 18) ~ 50:
    # with d = 1e-5 the bound is ~1e-9 + 3e-12; tolerance 1e-8.
    p = physics.ArmParams()
    d = 1e-5
    for t in TIMES:
        q, w = _traj(t, 0), _traj(t, 1)
        fd = (physics.tcp(p, *_traj(t + d, 0)) - physics.tcp(p, *_traj(t - d, 0))) / (2 * d)
        zdot = tcp_velocity(p, *q, *w)
        assert abs(zdot - fd) < 1e-8, (t, zdot, fd)


def test_tcp_acceleration_with_forward_dynamics_is_the_second_derivative_of_z():
    """Drive the analytic q(t) with the EL inverse-dynamics torque; zddot from
    tcp_acceleration(qdd = forward_dynamics(...)) must equal d^2 z / dt^2."""
    el = euler_lagrange()
    par = dict(NOMINAL, b1=0.02, b2=0.01)
    p = physics.ArmParams(**par)
    tau_d = (0.1, -0.2)
    pv = [par[n] for n in PARAM_NAMES]
    for t in TIMES:
        q, w, a = _traj(t, 0), _traj(t, 1), _traj(t, 2)
        Q = el(*q, *w, *a, *pv)
        tau = (Q[0] + par["b1"] * w[0] + tau_d[0], Q[1] + par["b2"] * w[1] + tau_d[1])
        qdd = forward_dynamics(p, *q, *w, *tau, *tau_d)
        assert qdd == pytest.approx(a, rel=1e-9, abs=1e-9)
        zddot = tcp_acceleration(p, *q, *w, *qdd)
        # (a) central difference of the (already verified) analytic zdot, d = 1e-5:
        #     error <= d^2/6 |z''''| (~0.3 * 4^4 * 4 ~ 300) + eps/d ~ 5e-9
        d = 1e-5
        fd1 = (tcp_velocity(p, *_traj(t + d, 0), *_traj(t + d, 1))
               - tcp_velocity(p, *_traj(t - d, 0), *_traj(t - d, 1))) / (2 * d)
        assert abs(zddot - fd1) < 5e-8, (t, zddot, fd1)
        # (b) second central difference of z alone, d = 1e-4:
        #     error <= d^2/12 |z''''| + 4 eps |z| / d^2 ~ 2.5e-7 + 1.3e-8
        d = 1e-4
        fd2 = (_z(0.1, 0.2, *_traj(t + d, 0)) - 2 * _z(0.1, 0.2, *q) + _z(0.1, 0.2, *_traj(t - d, 0))) / d ** 2
        assert abs(zddot - fd2) < 2e-6, (t, zddot, fd2)


def test_jacobian_equals_xi_and_finite_differences():
    rng = np.random.default_rng(6)
    d = 1e-6   # error <= d^2/6 * 0.3 + 2 eps * 0.3 / d ~ 1e-10
    for k in range(300):
        par = NOMINAL if k < 100 else random_params(rng)
        p = physics.ArmParams(**par)
        q1, q2, w1, w2 = random_state(rng)
        (j11, j12), (j21, j22) = physics.jacobian(p, q1, q2)
        x1, x2 = physics.xi(p, q1, q2)
        assert (j11, j12, j21, j22) == pytest.approx((x1.real, x2.real, x1.imag, x2.imag), abs=1e-15)
        z = lambda a, b: _z(par["l1"], par["l2"], a, b)
        dz1 = (z(q1 + d, q2) - z(q1 - d, q2)) / (2 * d)
        dz2 = (z(q1, q2 + d) - z(q1, q2 - d)) / (2 * d)
        assert abs(x1 - dz1) < 1e-9 and abs(x2 - dz2) < 1e-9
        assert j11 * j22 - j12 * j21 == pytest.approx(par["l1"] * par["l2"] * math.sin(q2), abs=1e-14)
        assert abs(tcp_velocity(p, q1, q2, w1, w2) - (x1 * w1 + x2 * w2)) < 1e-14


def test_jdot_w_equals_zeta_and_finite_differences():
    rng = np.random.default_rng(7)
    d = 1e-6
    for k in range(300):
        par = NOMINAL if k < 100 else random_params(rng)
        p = physics.ArmParams(**par)
        q1, q2, w1, w2 = random_state(rng)
        jw = physics.jdot_w(p, q1, q2, w1, w2)
        zt = physics.zeta(p, q1, q2, w1, w2)
        assert jw == (zt.real, zt.imag)
        # d/dt J(q + w t) at t = 0, times w
        Jp = np.array(physics.jacobian(p, q1 + w1 * d, q2 + w2 * d))
        Jm = np.array(physics.jacobian(p, q1 - w1 * d, q2 - w2 * d))
        fd = (Jp - Jm) / (2 * d) @ np.array([w1, w2])
        np.testing.assert_allclose(jw, fd, rtol=0, atol=1e-8)
        # and zeta is z'' along a constant-rate motion (qdd = 0), from the definition
        dd = 1e-4
        z = lambda s: _z(par["l1"], par["l2"], q1 + w1 * s, q2 + w2 * s)
        fd2 = (z(dd) - 2 * z(0.0) + z(-dd)) / dd ** 2
        assert abs(zt - fd2) < 1e-5 * max(1.0, abs(zt))


def test_inverse_kinematics_inside_the_annulus():
    rng = np.random.default_rng(8)
    for k in range(3000):
        par = NOMINAL if k < 1000 else random_params(rng)
        p = physics.ArmParams(**par)
        l1, l2 = par["l1"], par["l2"]
        rmin, rmax = abs(l1 - l2), l1 + l2
        assert physics.reach(p) == pytest.approx((rmin, rmax), abs=1e-15)
        r = rng.uniform(rmin, rmax)
        if r <= rmin or r >= rmax:
            continue
        phi = rng.uniform(-math.pi, math.pi)
        x, y = r * math.cos(phi), r * math.sin(phi)
        t1, t2, clamped = physics.inverse_kinematics(p, x, y)
        assert not clamped
        assert 0.0 <= t2 <= math.pi
        z = _z(l1, l2, t1, t2)
        assert abs(z - complex(x, y)) < 1e-12, (par, x, y, t1, t2)


@pytest.mark.parametrize("l1, l2", [(0.1, 0.2), (0.3, 0.1), (0.15, 0.15)])
def test_inverse_kinematics_outside_the_annulus_clamps(l1, l2):
    p = physics.ArmParams(l1=l1, l2=l2)
    rmin, rmax = abs(l1 - l2), l1 + l2
    rng = np.random.default_rng(9)
    radii = [rmax * 1.0001, rmax * 1.5, 10.0, rmax + 1e-9]
    if rmin > 0:
        radii += [rmin * 0.9999, rmin * 0.5, 1e-6]
    for r in radii:
        phi = rng.uniform(-math.pi, math.pi)
        x, y = r * math.cos(phi), r * math.sin(phi)
        t1, t2, clamped = physics.inverse_kinematics(p, x, y)
        assert clamped, r
        assert math.isfinite(t1) and math.isfinite(t2)
        assert t2 >= 0.0
        # the nearest reachable point: stretched or folded, pointing at the target
        target_r = rmax if r > rmax else rmin
        z = _z(l1, l2, t1, t2)
        assert abs(z - target_r * complex(math.cos(phi), math.sin(phi))) < 1e-9
    # the origin, outside the annulus when l1 != l2: clamped, finite
    if rmin > 0:
        t1, t2, clamped = physics.inverse_kinematics(p, 0.0, 0.0)
        assert clamped and math.isfinite(t1) and math.isfinite(t2)
