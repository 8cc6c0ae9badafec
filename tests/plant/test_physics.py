"""Tests of plant_fmu/physics.py (the 2-link arm) against independent derivations: the mass matrix,
the equations of motion and the integration. The kinematics: test_kinematics.py.

Every expected value here is derived from first principles (centre-of-mass
positions and velocities of two uniform bars and a symbolic Euler-Lagrange
derivation, in support.mechanics); nothing is copied from the module
under test. The forward dynamics and the RK4 step are the references of
support.physics_reference, which the plant's fused loop matches bit for bit
(tests/plant/test_fast.py).
"""

import math

import numpy as np
import pytest

from plant_fmu import physics
from support.arm_samples import NOMINAL, random_params, random_state
from support.mechanics import PARAM_NAMES, el_forward, energy, euler_lagrange, kinetic_energy
from support.physics_reference import forward_dynamics, rk4_step

FMU_MAX_STEP = 1e-4   # the plant FMU's default max_step (modelDescription start value)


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
    """docs/models.md, The 2-link arm: EOM, M qdd + C w + diag(b) w + G + tau_d = tau."""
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
