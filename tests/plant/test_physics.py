"""Tests of plant_fmu/physics.py (the 2-link arm) against independent derivations.

Every expected value here is derived from first principles (centre-of-mass
positions and velocities of two uniform bars and a symbolic Euler-Lagrange
derivation, in support.mechanics; finite differences; the kinematics
definitions of ../shared/thesis-notes.md); nothing is copied from the module
under test. The forward dynamics and the RK4 step are the references of
support.physics_reference, which the plant's fused loop matches bit for bit
(tests/plant/test_fast.py).
"""

import math

import numpy as np
import pytest

from plant_fmu import physics
from support.mechanics import PARAM_NAMES, el_forward, energy, euler_lagrange, kinetic_energy
from support.physics_reference import forward_dynamics, rk4_step, tcp_acceleration, tcp_velocity

NOMINAL = dict(m1=1.5, m2=2.0, l1=0.1, l2=0.2, g=9.81)
FMU_MAX_STEP = 1e-4   # the plant FMU's default max_step (modelDescription start value)


def random_params(rng, g=None, friction=False):
    """Random physical parameters (masses, lengths of either order, gravity)."""
    values = dict(m1=rng.uniform(0.3, 3.0), m2=rng.uniform(0.3, 3.0),
                  l1=rng.uniform(0.05, 0.5), l2=rng.uniform(0.05, 0.5),
                  g=rng.uniform(0.0, 20.0) if g is None else g)
    if friction:
        values.update(b1=rng.uniform(0.0, 0.5), b2=rng.uniform(0.0, 0.5))
    return values


def random_state(rng, wmax=5.0):
    return (rng.uniform(-math.pi, math.pi), rng.uniform(-math.pi, math.pi),
            rng.uniform(-wmax, wmax), rng.uniform(-wmax, wmax))


# --- mass matrix ----------------------------------------------------------------

def test_mass_matrix_symmetric_positive_definite_and_equals_kinetic_energy_hessian():
    rng = np.random.default_rng(1)
    for k in range(3000):
        par = NOMINAL if k < 1000 else random_params(rng)
        p = physics.ArmParams(**par)
        q1, q2 = rng.uniform(-2 * math.pi, 2 * math.pi, size=2)
        m11, m12, m22 = physics.mass_matrix(p, q2)
        M = np.array([[m11, m12], [m12, m22]])
        # Positive definite: both leading minors and both eigenvalues positive.
        assert m11 > 0.0 and m11 * m22 - m12 * m12 > 0.0
        assert np.all(np.linalg.eigvalsh(M) > 0.0)

        # The mass matrix is the Hessian of T(w) = w^T M w / 2: recover each entry
        # from the independent kinetic energy by polarization (T is exactly quadratic).
        def T(w1, w2):
            return kinetic_energy(par["m1"], par["m2"], par["l1"], par["l2"], q1, q2, w1, w2)

        t1, t2, t12 = T(1.0, 0.0), T(0.0, 1.0), T(1.0, 1.0)
        t1m2 = T(1.0, -1.0)
        expected = np.array([[2 * t1, t12 - t1 - t2], [(t12 - t1m2) / 2, 2 * t2]])
        # both off-diagonal estimates are the same quantity: M symmetric
        assert expected[0, 1] == pytest.approx(expected[1, 0], rel=1e-12, abs=1e-15)
        np.testing.assert_allclose(M, np.array([[expected[0, 0], expected[0, 1]],
                                                [expected[0, 1], expected[1, 1]]]),
                                   rtol=1e-12, atol=1e-14 * abs(expected).max())
        # and T(w) = w^T M w / 2 at a random rate
        w = rng.uniform(-5, 5, size=2)
        assert 0.5 * w @ M @ w == pytest.approx(T(*w), rel=1e-12)


def test_uniform_bar_inertias_use_the_formula_not_table_5_1():
    p = physics.ArmParams()
    assert p.I1 == pytest.approx(1.5 * 0.1 ** 2 / 12, rel=1e-15)
    assert p.I2 == pytest.approx(2.0 * 0.2 ** 2 / 12, rel=1e-15)
    q = p.replace(m2=1.0)
    assert q.m2 == 1.0 and q.I2 == pytest.approx(1.0 * 0.2 ** 2 / 12, rel=1e-15)
    assert (q.m1, q.l1, q.l2, q.g) == (p.m1, p.l1, p.l2, p.g)


# --- equations of motion --------------------------------------------------------

def test_equations_of_motion_equal_euler_lagrange():
    el = euler_lagrange()
    rng = np.random.default_rng(2)
    for k in range(500):
        par = NOMINAL if k < 100 else random_params(rng)
        p = physics.ArmParams(**par)
        q1, q2, w1, w2 = random_state(rng, wmax=10.0)
        a1, a2 = rng.uniform(-100, 100, size=2)
        m11, m12, m22 = physics.mass_matrix(p, q2)
        c1, c2 = physics.coriolis(p, q2, w1, w2)
        g1, g2 = physics.gravity(p, q1, q2)
        lhs = np.array([m11 * a1 + m12 * a2 + c1 + g1, m12 * a1 + m22 * a2 + c2 + g2])
        expected = np.array(el(q1, q2, w1, w2, a1, a2, *[par[n] for n in PARAM_NAMES]))
        scale = max(1.0, abs(m11 * a1), abs(m12 * a2), abs(c1), abs(g1))
        np.testing.assert_allclose(lhs, expected, rtol=0, atol=1e-9 * scale)
        # each term separately: gravity is EL at rest, C w the velocity part
        np.testing.assert_allclose(
            (g1, g2), el(q1, q2, 0.0, 0.0, 0.0, 0.0, *[par[n] for n in PARAM_NAMES]),
            rtol=0, atol=1e-12 * max(1.0, abs(g1)))
        par0 = [par[n] for n in ("m1", "m2", "l1", "l2")] + [0.0]
        np.testing.assert_allclose((c1, c2), el(q1, q2, w1, w2, 0.0, 0.0, *par0),
                                   rtol=0, atol=1e-12 * max(1.0, abs(c1), abs(c2)))


def test_forward_dynamics_solves_the_eom_with_friction_and_disturbance_signs():
    """EOM of the notes: M qdd + C w + diag(b) w + G + tau_d = tau."""
    el = euler_lagrange()
    rng = np.random.default_rng(3)
    for k in range(300):
        par = random_params(rng, friction=True)
        p = physics.ArmParams(**par)
        q1, q2, w1, w2 = random_state(rng)
        if abs(math.sin(q2)) < 0.05:   # stay off the (kinematic, not dynamic) singularity: M is
            q2 += 0.3                  # regular anyway, this just keeps conditioning benign
        tau = rng.uniform(-5, 5, size=2)
        tau_d = rng.uniform(-2, 2, size=2)
        qdd = forward_dynamics(p, q1, q2, w1, w2, tau[0], tau[1], tau_d[0], tau_d[1])
        pv = [par[n] for n in PARAM_NAMES]
        residual = (np.array(el(q1, q2, w1, w2, qdd[0], qdd[1], *pv))
                    + np.array([par["b1"] * w1, par["b2"] * w2]) + tau_d - tau)
        scale = max(1.0, np.abs(tau).max(), abs(par["g"] * (par["m1"] + par["m2"]) * par["l1"]))
        assert np.abs(residual).max() < 1e-9 * scale, residual
        np.testing.assert_allclose(qdd, el_forward(par, (q1, q2, w1, w2), tau, tau_d,
                                                   (par["b1"], par["b2"])),
                                   rtol=1e-8, atol=1e-9)


def test_friction_opposes_motion_and_disturbance_opposes_tau():
    p0 = physics.ArmParams(g=0.0)
    state = (0.3, 0.9, 2.0, -1.5)
    base = forward_dynamics(p0, *state, 0.0, 0.0)
    m11, m12, m22 = physics.mass_matrix(p0, state[1])
    M = np.array([[m11, m12], [m12, m22]])
    # friction: M (qdd_b - qdd_0) = -diag(b) w, a torque against each joint's rate
    pb = p0.replace(b1=0.4, b2=0.7)
    withb = forward_dynamics(pb, *state, 0.0, 0.0)
    np.testing.assert_allclose(M @ (np.array(withb) - base), [-0.4 * 2.0, -0.7 * -1.5],
                               rtol=1e-12, atol=1e-14)
    # tau_d sits on the left: tau_d = tau cancels tau exactly ...
    assert forward_dynamics(p0, *state, 0.8, -0.3, 0.8, -0.3) == pytest.approx(base, abs=1e-12)
    # ... and a positive tau_d alone acts like a negative tau
    np.testing.assert_allclose(forward_dynamics(p0, *state, 0.0, 0.0, 0.5, -0.5),
                               forward_dynamics(p0, *state, -0.5, 0.5), rtol=0, atol=1e-12)
    # tau accelerates along its own sign: M (qdd_tau - qdd_0) = tau
    with_tau = forward_dynamics(p0, *state, 0.5, -0.5)
    np.testing.assert_allclose(M @ (np.array(with_tau) - base), [0.5, -0.5], rtol=1e-12, atol=1e-14)


def test_gravity_pulls_the_arm_down():
    # arm horizontal along +x, at rest, no torque: both joints accelerate clockwise (negative)
    p = physics.ArmParams()
    qdd = forward_dynamics(p, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    qdd_ref = el_forward(NOMINAL, (0.0, 0.0, 0.0, 0.0))
    np.testing.assert_allclose(qdd, qdd_ref, rtol=1e-10)
    assert qdd[0] < 0.0
    # hanging straight down is an equilibrium
    assert forward_dynamics(p, -math.pi / 2, 0.0, 0.0, 0.0, 0.0, 0.0) == pytest.approx((0, 0), abs=1e-12)


def test_solve2_matches_numpy():
    rng = np.random.default_rng(4)
    for _ in range(200):
        a = rng.normal(size=(2, 2))
        A = a @ a.T + 0.1 * np.eye(2)
        r = rng.normal(size=2)
        np.testing.assert_allclose(physics.solve2(A[0, 0], A[0, 1], A[1, 1], *r),
                                   np.linalg.solve(A, r), rtol=1e-9, atol=1e-12)


# --- integration ------------------------------------------------------------------

@pytest.mark.parametrize("state", [(0.3, 0.5, 2.0, -3.0), (2.0, -1.2, 10.0, -25.0)])
def test_energy_conserved_without_gravity_friction_or_input(state):
    """g = 0, b = 0, tau = 0: the energy, computed independently, drifts < 1e-8 over 2 s."""
    par = dict(NOMINAL, g=0.0)
    p = physics.ArmParams(**par)
    e0 = energy(par, state)
    s, drift = state, 0.0
    for _ in range(20000):   # 2 s at h = 1e-4 with the FMU's default max_step
        s, failure = physics.integrate(p, s, 0.0, 0.0, 0.0, 0.0, 1e-4, FMU_MAX_STEP)
        assert failure is None
        drift = max(drift, abs(energy(par, s) - e0))
    print("relative energy drift over 2 s from %r: %.3g" % (state, drift / e0))
    assert drift / e0 < 1e-8
    # not vacuous: the arm actually moved (q2 changes, energy is exchanged between joints)
    assert abs(s[1] - state[1]) > 0.1


def test_power_balance_with_gravity_friction_torque_and_disturbance():
    """dE/dt = (tau - tau_d) . w - b w^2 along the integrated motion (E = T + V, independent)."""
    par = dict(NOMINAL, b1=0.05, b2=0.02)
    p = physics.ArmParams(**par)
    tau, tau_d = np.array([0.6, -0.2]), np.array([0.15, 0.25])
    h, n = 1e-4, 3000
    s = (0.3, 0.5, 0.0, 0.0)
    states = [s]
    for _ in range(n):
        s, failure = physics.integrate(p, s, tau[0], tau[1], tau_d[0], tau_d[1], h, FMU_MAX_STEP)
        assert failure is None
        states.append(s)
    w = np.array(states)[:, 2:]
    power = w @ (tau - tau_d) - (par["b1"] * w[:, 0] ** 2 + par["b2"] * w[:, 1] ** 2)
    # composite Simpson on the step grid (n even): error ~ h^4, far below the tolerance
    work = h / 3 * (power[0] + power[-1] + 4 * power[1:-1:2].sum() + 2 * power[2:-1:2].sum())
    de = energy(par, states[-1]) - energy(par, states[0])
    assert abs(de) > 1e-2                           # something happened
    assert de == pytest.approx(work, rel=1e-8, abs=1e-10)


def test_rk4_step_is_fourth_order():
    """Self-convergence: successive differences shrink by 2^4 when the step halves."""
    p = physics.ArmParams()
    s0 = (0.3, 0.5, 0.0, 0.0)
    T = 0.2

    def run(h):
        s = s0
        for _ in range(round(T / h)):
            s = rk4_step(p, s, 0.0, 0.0, 0.0, 0.0, h)
        return np.array(s)

    a, b, c = run(4e-3), run(2e-3), run(1e-3)
    ratio = np.abs(a - b).max() / np.abs(b - c).max()
    assert 13.0 < ratio < 19.0, ratio


def test_rk4_step_against_euler_lagrange_reference():
    """One RK4 step of 1e-4 s agrees with a tightly integrated EL trajectory (local error ~ h^5)."""
    from scipy.integrate import solve_ivp

    par = dict(NOMINAL, b1=0.03, b2=0.01)
    p = physics.ArmParams(**par)
    tau, tau_d = (0.4, -0.3), (0.1, 0.05)

    def rhs(t, y):
        return [y[2], y[3], *el_forward(par, y, tau, tau_d, (par["b1"], par["b2"]))]

    s = (0.3, 0.5, 1.0, -0.5)
    ref = solve_ivp(rhs, (0.0, 1e-2), s, method="DOP853", rtol=1e-13, atol=1e-13).y[:, -1]
    got, failure = physics.integrate(p, s, *tau, *tau_d, 1e-2, 1e-4)
    assert failure is None
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-11)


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
