"""Tests of the n-link planar chain, plant_fmu/chain.py: its dynamics (M, C w, G, the
forward dynamics and the RK4 integration) and kinematics (TCP, xi, J, Jdot w, zeta).

Expected values come from elsewhere than the chain code: the 2-link arm's
functions (n = 2, plant_fmu.physics), a symbolic Euler-Lagrange derivation from
the centres of mass (n = 3), finite differences of the TCP, an energy computed
from the centres of mass (support.mechanics), and numpy.linalg.solve.
"""

import math

import numpy as np
import pytest

from plant_fmu import chain, fast, physics
from support.mechanics import el_args, euler_lagrange3, total_energy
from support.physics_reference import (chain_coriolis, chain_friction, chain_gravity, chain_mass_matrix,
                                       forward_dynamics)

N3 = 3


def random_chain(rng, n, g=None, friction=False):
    return chain.ChainParams(
        masses=rng.uniform(0.3, 3.0, size=n), lengths=rng.uniform(0.05, 0.5, size=n),
        g=rng.uniform(0.0, 20.0) if g is None else g,
        friction=rng.uniform(0.0, 0.5, size=n) if friction else None)


def random_arm(rng):
    return physics.ArmParams(m1=rng.uniform(0.3, 3.0), m2=rng.uniform(0.3, 3.0),
                             l1=rng.uniform(0.05, 0.5), l2=rng.uniform(0.05, 0.5),
                             g=rng.uniform(0.0, 20.0), b1=rng.uniform(0.0, 0.5),
                             b2=rng.uniform(0.0, 0.5))


def close(a, b, tol, scale=1e-300):
    """Max abs deviation of a from b, relative to max(scale, max |b|); asserts it is < tol."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    dev = np.abs(a - b).max() / max(scale, np.abs(b).max())
    assert dev < tol, (dev, a, b)
    return dev


# --- (1) n = 2 equals the 2-link arm model -------------------------------------------

def test_two_link_chain_equals_the_arm_model():
    rng = np.random.default_rng(10)
    worst = {}

    def note(key, dev):
        worst[key] = max(worst.get(key, 0.0), dev)

    for k in range(2000):
        p = physics.ArmParams() if k == 0 else random_arm(rng)
        c = chain.ChainParams.from_arm(p)
        q = rng.uniform(-2 * math.pi, 2 * math.pi, size=2)
        w = rng.uniform(-10.0, 10.0, size=2)
        tau = rng.uniform(-5, 5, size=2)
        tau_d = rng.uniform(-2, 2, size=2)
        m11, m12, m22 = physics.mass_matrix(p, q[1])
        note("M", close(chain_mass_matrix(c, q), [[m11, m12], [m12, m22]], 1e-12))
        # C w vanishes with sin(theta2): measure it against its natural size |M| |w|^2
        note("Cw", close(chain_coriolis(c, q, w), physics.coriolis(p, q[1], *w), 1e-12,
                         scale=m11 * np.abs(w).max() ** 2))
        note("G", close(chain_gravity(c, q), physics.gravity(p, *q), 1e-12))
        note("b w", close(chain_friction(c, w), physics.friction(p, *w), 1e-15))
        z = chain.tcp(c, q)
        z0 = physics.tcp(p, *q)
        note("tcp", close([z.real, z.imag], [z0.real, z0.imag], 1e-12))
        xs = chain.xi(c, q)
        x0 = physics.xi(p, *q)
        note("xi", close([v.real for v in xs] + [v.imag for v in xs],
                         [v.real for v in x0] + [v.imag for v in x0], 1e-12))
        note("J", close(chain.jacobian(c, q), physics.jacobian(p, *q), 1e-12))
        note("Jdot w", close(chain.jdot_w(c, q, w), physics.jdot_w(p, *q, *w), 1e-12))
        qdd = chain.forward_dynamics(c, q, w, tau, tau_d)
        note("qdd", close(qdd, forward_dynamics(p, *q, *w, *tau, *tau_d), 1e-12))
    # the chain with no tau_d is the arm with zero disturbance
    p = physics.ArmParams(b1=0.2, b2=0.1)
    c = chain.ChainParams.from_arm(p)
    close(chain.forward_dynamics(c, (0.3, 0.9), (2.0, -1.5), (0.5, -0.5)),
          forward_dynamics(p, 0.3, 0.9, 2.0, -1.5, 0.5, -0.5), 1e-12)
    print("n = 2 max relative deviations:", {k: "%.1e" % v for k, v in worst.items()})


def test_two_link_chain_integrate_equals_integrate():
    rng = np.random.default_rng(11)
    worst = 0.0
    for k in range(20):
        p = physics.ArmParams(b1=0.1, b2=0.05) if k == 0 else random_arm(rng)
        c = chain.ChainParams.from_arm(p)
        state = tuple(np.concatenate([rng.uniform(-math.pi, math.pi, size=2),
                                      rng.uniform(-3, 3, size=2)]))
        s_arm = s_chain = state
        for step in range(10):   # several FMU steps, each of 10 substeps
            tau = rng.uniform(-1, 1, size=2)
            tau_d = rng.uniform(-0.5, 0.5, size=2)
            s_arm, f_arm = physics.integrate(p, s_arm, *tau, *tau_d, 1e-3, 1e-4)
            s_chain, f_chain = chain.integrate(c, s_chain, tau, tau_d, 1e-3, 1e-4)
            assert f_arm is None and f_chain is None
            worst = max(worst, close(s_chain, s_arm, 1e-12))
    # substep count: ceil(h / max_step), with h = n max_step exactly n substeps
    s1, _ = chain.integrate(c, state, (0.2, 0.1), None, 1e-3, 3e-4)
    s2, _ = physics.integrate(p, state, 0.2, 0.1, 0.0, 0.0, 1e-3, 3e-4)
    close(s1, s2, 1e-12)
    s4 = state
    for _ in range(4):
        s4, _ = chain.integrate(c, s4, (0.2, 0.1), None, 2.5e-4, 2.5e-4)
    s5, _ = chain.integrate(c, state, (0.2, 0.1), None, 1e-3, 2.5e-4)
    close(s5, s4, 1e-14)
    print("n = 2 integrate max relative deviation: %.1e" % worst)


def test_chain_integrate_reports_a_non_finite_state():
    c = chain.ChainParams((1.0, 1.0, 1.0), (0.2, 0.2, 0.2))
    state = (0.1, 0.2, 0.3, 0.0, 0.0, 0.0)
    out, failure = chain.integrate(c, state, (1e308, -1e308, 1e308), None, 1e-3, 1e-4)
    assert failure is not None
    index, bad = failure
    assert index == 0 and len(bad) == 6 and not all(math.isfinite(v) for v in bad)
    assert out == state


# --- (2) n = 3 equals the Euler-Lagrange derivation ------------------------------------

def test_three_link_eom_equals_euler_lagrange():
    fm, fc, fg = euler_lagrange3()
    rng = np.random.default_rng(12)
    worst = [0.0, 0.0, 0.0, 0.0]
    for k in range(300):
        par = random_chain(rng, N3, friction=True)
        q = rng.uniform(-2 * math.pi, 2 * math.pi, size=N3)
        w = rng.uniform(-10.0, 10.0, size=N3)
        args = el_args(par, q, w)
        M = np.array(chain_mass_matrix(par, q))
        Me = np.array(fm(*args), float)
        worst[0] = max(worst[0], close(M, Me, 1e-9))
        assert np.array_equal(M, M.T)
        assert np.all(np.linalg.eigvalsh(M) > 0.0)
        worst[1] = max(worst[1], close(chain_coriolis(par, q, w), fc(*args), 1e-9))
        worst[2] = max(worst[2], close(chain_gravity(par, q), fg(*args), 1e-9))
        # the whole EOM with friction and disturbance: M qdd + C w + b w + G + tau_d = tau
        tau = rng.uniform(-5, 5, size=N3)
        tau_d = rng.uniform(-2, 2, size=N3)
        qdd = np.array(chain.forward_dynamics(par, q, w, tau, tau_d))
        residual = (Me @ qdd + np.array(fc(*args)) + np.array(par.friction) * w
                    + np.array(fg(*args)) + tau_d - tau)
        scale = max(1.0, np.abs(tau).max(), np.abs(Me @ qdd).max())
        worst[3] = max(worst[3], np.abs(residual).max() / scale)
        assert np.abs(residual).max() < 1e-9 * scale
    print("n = 3 vs Euler-Lagrange, max relative deviation of M, C w, G, EOM residual:",
          ["%.1e" % v for v in worst])


def test_chain_coriolis_equals_the_christoffel_form():
    """C w from dJc/dt w equals sum_jk Gamma_ijk w_j w_k, with Gamma from dM/dq (finite differences)."""
    rng = np.random.default_rng(13)
    for n in (1, 2, 3, 4, 5):
        for _ in range(20):
            par = random_chain(rng, n)
            q = rng.uniform(-math.pi, math.pi, size=n)
            w = rng.uniform(-5.0, 5.0, size=n)
            eps = 1e-5
            dM = []   # dM/dq_k by a 4th-order central difference
            for k in range(n):
                def Mk(t):
                    qq = q.copy()
                    qq[k] += t
                    return np.array(chain_mass_matrix(par, qq))
                dM.append((8 * (Mk(eps) - Mk(-eps)) - (Mk(2 * eps) - Mk(-2 * eps))) / (12 * eps))
            dM = np.array(dM)   # dM[k, i, j] = dM_ij / dq_k
            # Gamma_ijk = (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) / 2
            gamma = 0.5 * (np.einsum("kij->ijk", dM) + np.einsum("jik->ijk", dM)
                           - np.einsum("ijk->ijk", dM))
            expected = np.einsum("ijk,j,k->i", gamma, w, w)
            close(chain_coriolis(par, q, w), expected, 1e-7,
                  scale=np.abs(chain_mass_matrix(par, q)).max() * np.abs(w).max() ** 2)


# --- (3) energy conservation -------------------------------------------------------------

ENERGY_H = 1e-3         # communication step of the energy run [s]
ENERGY_MAX_STEP = 2.5e-4  # RK4 substep: 4 substeps per step, 8000 substeps over 2 s


def test_three_link_energy_is_conserved_without_gravity_and_friction():
    rng = np.random.default_rng(14)
    par = chain.ChainParams(masses=(1.5, 2.0, 1.0), lengths=(0.1, 0.2, 0.15), g=0.0)
    state = (0.3, -0.8, 1.2, 3.0, -4.0, 5.0)
    e0 = total_energy(par, state)
    drift = 0.0
    zero = (0.0, 0.0, 0.0)
    for step in range(int(round(2.0 / ENERGY_H))):
        state, failure = chain.integrate(par, state, zero, zero, ENERGY_H, ENERGY_MAX_STEP)
        assert failure is None
        if step % 50 == 49:
            drift = max(drift, abs(total_energy(par, state) - e0) / e0)
    drift = max(drift, abs(total_energy(par, state) - e0) / e0)
    print("energy drift over 2 s (h %g, max_step %g): %.2e" % (ENERGY_H, ENERGY_MAX_STEP, drift))
    assert drift < 1e-10
    # the motion is not trivial: the joints moved a lot
    assert max(abs(v) for v in state[:3]) > 2.0
    del rng


def test_energy_test_detects_a_wrong_model(monkeypatch):
    """The same energy check fails with C w off by 0.1 % (the test can fail)."""
    par = chain.ChainParams(masses=(1.5, 2.0, 1.0), lengths=(0.1, 0.2, 0.15), g=0.0)
    state = (0.3, -0.8, 1.2, 3.0, -4.0, 5.0)
    e0 = total_energy(par, state)

    def wrong_qdd(p, q, w, u):
        m, cw, gv = chain.model_terms(p, q, w)
        return chain.solve_spd(m, [u[i] - 1.001 * cw[i] - gv[i] for i in range(p.n)])

    monkeypatch.setattr(fast, "chain_qdd", wrong_qdd)
    monkeypatch.setattr(fast, "chain3_qdd", wrong_qdd)   # three links take the unrolled path
    for _ in range(100):
        state, _ = chain.integrate(par, state, (0.0,) * 3, None, ENERGY_H, ENERGY_MAX_STEP)
    assert abs(total_energy(par, state) - e0) / e0 > 1e-6


# --- (4) kinematics by finite differences ------------------------------------------------

def test_xi_jacobian_and_jdot_w_by_finite_differences():
    rng = np.random.default_rng(15)
    for n in (1, 2, 3, 4, 6):
        for _ in range(30):
            par = random_chain(rng, n)
            q = rng.uniform(-math.pi, math.pi, size=n)
            w = rng.uniform(-5.0, 5.0, size=n)
            # TCP: the sum of the link vectors, by hand
            phi = np.cumsum(q)
            z = np.sum(np.array(par.lengths) * np.exp(1j * phi))
            zc = chain.tcp(par, q)
            assert abs(zc - z) < 1e-14
            eps = 1e-6
            xs = chain.xi(par, q)
            J = np.array(chain.jacobian(par, q))
            assert J.shape == (2, n)
            for k in range(n):
                dq = np.zeros(n)
                dq[k] = eps
                d = (chain.tcp(par, q + dq) - chain.tcp(par, q - dq)) / (2 * eps)
                assert abs(xs[k] - d) < 1e-8
                assert abs(J[0, k] - d.real) < 1e-8 and abs(J[1, k] - d.imag) < 1e-8
            # Jdot w: d/dt J(q + t w) w at t = 0
            Jp = np.array(chain.jacobian(par, q + eps * w))
            Jm = np.array(chain.jacobian(par, q - eps * w))
            jdw = (Jp - Jm) @ w / (2 * eps)
            scale = max(1.0, np.abs(jdw).max())
            assert np.abs(np.array(chain.jdot_w(par, q, w)) - jdw).max() < 1e-7 * scale
            # zeta = zddot - xi^T qdd along q(t) = q + w t + a t^2 / 2
            a = rng.uniform(-5, 5, size=n)
            zdd = (chain.tcp(par, q + eps * w + 0.5 * eps ** 2 * a)
                   - 2 * chain.tcp(par, q)
                   + chain.tcp(par, q - eps * w + 0.5 * eps ** 2 * a)) / eps ** 2
            zt = chain.zeta(par, q, w) + sum(x * ai for x, ai in zip(xs, a))
            assert abs(zt - zdd) < 1e-3 * max(1.0, abs(zdd))


def test_mass_matrix_is_the_kinetic_energy_hessian_and_gravity_the_potential_gradient():
    """For several n, independent of sympy: T(w) = w^T M w / 2 and G = dV/dq."""
    rng = np.random.default_rng(16)
    for n in (1, 2, 3, 4, 5, 7):
        for _ in range(20):
            par = random_chain(rng, n)
            q = rng.uniform(-math.pi, math.pi, size=n)
            M = np.array(chain_mass_matrix(par, q))
            gpar = par.replace(g=0.0)

            def T(w):
                return total_energy(gpar, tuple(q) + tuple(w))

            eye = np.eye(n)
            expected = np.empty((n, n))
            for i in range(n):
                for j in range(n):   # polarization: T is exactly quadratic in w
                    expected[i, j] = T(eye[i] + eye[j]) - T(eye[i] - eye[j])
            expected /= 2.0
            close(M, expected, 1e-12)
            eps = 1e-6

            def V(qq):
                return total_energy(par, tuple(qq) + (0.0,) * n)

            grad = np.array([(V(q + eps * eye[k]) - V(q - eps * eye[k])) / (2 * eps)
                             for k in range(n)])
            close(chain_gravity(par, q), grad, 1e-7, scale=par.g * sum(par.masses) * 0.5)


# --- (5) the n x n solve -------------------------------------------------------------------

def test_solve_spd_and_forward_dynamics_against_numpy():
    rng = np.random.default_rng(17)
    for n in range(1, 9):
        for _ in range(30):
            a = rng.normal(size=(n, n))
            spd = a @ a.T + 0.1 * np.eye(n)
            r = rng.normal(size=n)
            x = chain.solve_spd([list(row) for row in spd], list(r))
            close(x, np.linalg.solve(spd, r), 1e-9 * np.linalg.cond(spd))
    for n in (1, 2, 3, 5):
        for _ in range(50):
            par = random_chain(rng, n, friction=True)
            q = rng.uniform(-math.pi, math.pi, size=n)
            w = rng.uniform(-5.0, 5.0, size=n)
            tau = rng.uniform(-5, 5, size=n)
            tau_d = rng.uniform(-2, 2, size=n)
            M = np.array(chain_mass_matrix(par, q))
            rhs = (tau - tau_d - np.array(par.friction) * w
                   - np.array(chain_coriolis(par, q, w)) - np.array(chain_gravity(par, q)))
            qdd = chain.forward_dynamics(par, q, w, tau, tau_d)
            close(qdd, np.linalg.solve(M, rhs), 1e-12 * np.linalg.cond(M))
            # the fused solve equals the unfused pieces (model terms + solve_spd)
            close(qdd, chain.solve_spd(chain_mass_matrix(par, q), list(rhs)), 1e-13)


def test_chain_params_checks_lengths_and_derives_inertias():
    c = chain.ChainParams((1.0, 2.0, 3.0), (0.1, 0.2, 0.3), g=9.81)
    assert c.n == 3 and c.friction == (0.0, 0.0, 0.0)
    assert c.inertias == pytest.approx([1.0 * 0.01 / 12, 2.0 * 0.04 / 12, 3.0 * 0.09 / 12], rel=1e-15)
    d = c.replace(masses=(2.0, 2.0, 2.0))
    assert d.inertias[0] == pytest.approx(2.0 * 0.01 / 12, rel=1e-15) and d.lengths == c.lengths
    with pytest.raises(ValueError):
        chain.ChainParams((1.0, 2.0), (0.1,))
    with pytest.raises(ValueError):
        chain.ChainParams((1.0, 2.0), (0.1, 0.2), friction=(0.1,))
