"""The n-joint sliding-mode laws (controller_fmus.laws_chain) as plain functions, against
docs/models.md ("The n-joint CV-SMC", "The n-joint RV-SMC", "Pseudo-inverse and null space").

n = 2: they are the 2-link laws (laws.cv_smc simplified, laws.rv_smc_cartesian)
on many random states and references away from singularity. n = 3: the pseudo-inverse
and null-space projector identities, the RV-SMC's sliding dynamics with an exact model
(sigmadot = -k sgn(sigma), through chain.forward_dynamics), the CV-SMC's gamma
against an independent complex evaluation and a finite-difference gradient of |sigma|,
the null-space damping's invisibility at the TCP, and the guard.
"""

import cmath
import math
import random

import pytest

from controller_fmus import laws, laws_chain as lc
from plant_fmu import chain, physics

N_SAMPLES = 400
ARM = physics.ArmParams()                                   # the thesis's 2-link arm
ARM2 = chain.ChainParams.from_arm(ARM)
CHAIN3 = chain.ChainParams((1.5, 1.0, 1.0), (0.1, 0.1, 0.1))   # the 3-link plant's defaults


def _state(rnd, n, bent=0.3):
    """Random q, w with every relative angle q_2..q_n at least `bent` rad from 0 and pi."""
    q = [rnd.uniform(-math.pi, math.pi)]
    for _ in range(n - 1):
        q.append(rnd.choice((-1.0, 1.0)) * rnd.uniform(bent, math.pi - bent))
    return tuple(q), tuple(rnd.uniform(-5.0, 5.0) for _ in range(n))


def _reference(rnd):
    return tuple(rnd.uniform(-0.25, 0.25) for _ in range(2)) + tuple(rnd.uniform(-2.0, 2.0) for _ in range(4))


def _close(a, b, tol=1e-12):
    """|a - b| <= tol relative to max(1, |a|) (torques reach a few hundred N.m)."""
    return abs(a - b) <= tol * max(1.0, abs(a))


# --- n = 2: the 2-link laws --------------------------------------------------------------

@pytest.mark.parametrize("d_null", [0.0, 2.0])
def test_n2_laws_equal_the_two_link_laws(d_null):
    rnd = random.Random(12)
    worst_cv = worst_rv = 0.0
    for _ in range(N_SAMPLES):
        q, w = _state(rnd, 2)
        lam, eps = rnd.uniform(0.02, 0.1), rnd.choice((0.0, 0.0, 0.01))
        x, y, vx, vy, ax, ay = _reference(rnd)
        z_d, zd_d, zdd_d = complex(x, y), complex(vx, vy), complex(ax, ay)
        k = rnd.uniform(100.0, 1000.0)
        t1, t2, sigma, flags = laws.cv_smc(ARM, lam, k, eps, False, q[0], q[1], w[0], w[1], z_d, zd_d, zdd_d)
        tau, sigma3, flags3 = lc.cv_smc_chain(ARM2, lam, k, eps, d_null, q, w, z_d, zd_d)
        assert flags3 == flags
        assert abs(sigma3 - sigma) <= 1e-12
        assert _close(t1, tau[0]) and _close(t2, tau[1]), (t1, t2, tau)
        worst_cv = max(worst_cv, abs(t1 - tau[0]), abs(t2 - tau[1]))
        k = rnd.uniform(5.0, 100.0)
        a1, a2, s1, s2, flags = laws.rv_smc_cartesian(ARM, lam, k, eps, q[0], q[1], w[0], w[1],
                                                      x, y, vx, vy, ax, ay)
        tau, r1, r2, flags3 = lc.rv_smc_chain(ARM2, lam, k, eps, d_null, q, w, x, y, vx, vy, ax, ay)
        assert flags3 == flags == 0
        assert abs(r1 - s1) <= 1e-12 and abs(r2 - s2) <= 1e-12
        assert _close(a1, tau[0]) and _close(a2, tau[1]), (a1, a2, tau)
        worst_rv = max(worst_rv, max(abs(a1 - tau[0]), abs(a2 - tau[1])) / max(1.0, abs(a1), abs(a2)))
    print("n = 2, d_null = %g: max |tau - tau_2link| CV-SMC %.3g N.m, RV-SMC %.3g (relative to max(1, |tau|))"
          % (d_null, worst_cv, worst_rv))


def test_n2_pseudo_inverse_is_the_inverse_and_the_projector_vanishes():
    rnd = random.Random(3)
    for _ in range(N_SAMPLES):
        q, _ = _state(rnd, 2)
        jr, ji = chain.jacobian(ARM2, q)
        jp, guarded = lc.pseudo_inverse(jr, ji)
        k11, k12, k21, k22, g2 = laws.jacobian_inverse(jr[0], jr[1], ji[0], ji[1])
        assert guarded == g2 == False  # noqa: E712
        for got, want in zip((jp[0][0], jp[0][1], jp[1][0], jp[1][1]), (k11, k12, k21, k22)):
            assert _close(want, got), (want, got)
        for row in lc.null_projector(jp, jr, ji):
            assert all(abs(v) < 1e-12 for v in row)


def test_chain_reach_is_the_arms_for_n2_and_a_disc_for_three_equal_links():
    assert lc.chain_reach(ARM2) == pytest.approx(physics.reach(ARM), abs=1e-15)
    assert lc.chain_reach(CHAIN3) == pytest.approx((0.0, 0.3), abs=1e-15)
    for x, y in ((0.5, 0.1), (0.02, -0.01), (0.1, 0.1), (0.25, 0.0)):
        assert lc.chain_reach_flag(ARM2, x, y) == laws.reach_flag(ARM, x, y)
    assert lc.chain_reach_flag(CHAIN3, 0.31, 0.0) == laws.GUARD_REACH
    assert lc.chain_reach_flag(CHAIN3, 0.0, 0.0) == 0


# --- n = 3 ------------------------------------------------------------------------------

def _matmul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(len(b))) for j in range(len(b[0]))] for i in range(len(a))]


def test_n3_pseudo_inverse_and_projector_identities():
    rnd = random.Random(5)
    worst = 0.0
    for _ in range(N_SAMPLES):
        q, _ = _state(rnd, 3)
        jr, ji = chain.jacobian(CHAIN3, q)
        jp, guarded = lc.pseudo_inverse(jr, ji)
        if guarded:
            continue
        J = [list(jr), list(ji)]
        P = [list(r) for r in jp]
        Nm = [list(r) for r in lc.null_projector(jp, jr, ji)]
        for (i, j), v in _entries(_matmul(J, P)):          # J J+ = I
            worst = max(worst, abs(v - (i == j)))
        for _, v in _entries(_matmul(Nm, P)):               # N J+ = 0
            worst = max(worst, abs(v))
        for _, v in _entries(_matmul(J, Nm)):               # J N = 0
            worst = max(worst, abs(v))
        for (i, j), v in _entries(_matmul(Nm, Nm)):         # N^2 = N, N = N^T
            worst = max(worst, abs(v - Nm[i][j]), abs(Nm[i][j] - Nm[j][i]))
    print("n = 3: max deviation of J J+ = I, N J+ = 0, J N = 0, N^2 = N: %.3g" % worst)
    assert worst < 1e-12


def _entries(m):
    return [((i, j), v) for i, row in enumerate(m) for j, v in enumerate(row)]


@pytest.mark.parametrize("eps, d_null", [(0.0, 0.0), (0.0, 15.0), (0.01, 5.0)])
def test_n3_rv_smc_with_an_exact_model_slides_at_minus_k_sgn_sigma(eps, d_null):
    rnd = random.Random(7)
    lam, k = 0.05, 25.0
    worst = 0.0
    for _ in range(N_SAMPLES):
        q, w = _state(rnd, 3)
        x, y, vx, vy, ax, ay = _reference(rnd)
        tau, s1, s2, flags = lc.rv_smc_chain(CHAIN3, lam, k, eps, d_null, q, w, x, y, vx, vy, ax, ay)
        if flags:
            continue
        qdd = chain.forward_dynamics(CHAIN3, q, w, tau)   # the plant = the nominal model
        jr, ji = chain.jacobian(CHAIN3, q)
        jwx, jwy = chain.jdot_w(CHAIN3, q, w)
        evx = sum(a * b for a, b in zip(jr, w)) - vx
        evy = sum(a * b for a, b in zip(ji, w)) - vy
        # sigmadot = (pdot - pdot_d) + lam (J qdd + Jdot w - pdd_d)
        sd1 = evx + lam * (sum(a * b for a, b in zip(jr, qdd)) + jwx - ax)
        sd2 = evy + lam * (sum(a * b for a, b in zip(ji, qdd)) + jwy - ay)
        res = max(abs(sd1 + k * laws.sgn(s1, eps)), abs(sd2 + k * laws.sgn(s2, eps)))
        worst = max(worst, res)
    print("n = 3 RV-SMC, eps = %g, d_null = %g: max |sigmadot + k sgn(sigma)| = %.3g m/s" % (eps, d_null, worst))
    assert worst < 1e-9


def _xi_independent(lengths, q):
    """xi_k = j sum_{i>=k} l_i e^{j phi_i} (docs/models.md, The n-link chain: Kinematics, the n-link xi), written out again."""
    phis = [sum(q[:i + 1]) for i in range(len(q))]
    return [1j * sum(lengths[i] * cmath.exp(1j * phis[i]) for i in range(k, len(q))) for k in range(len(q))]


def test_n3_cv_smc_gamma_is_re_conj_sigma_xi_over_abs_sigma():
    rnd = random.Random(9)
    lam, k = 0.05, 750.0
    for _ in range(N_SAMPLES):
        q, w = _state(rnd, 3)
        x, y, vx, vy, _, _ = _reference(rnd)
        z_d, zd_d = complex(x, y), complex(vx, vy)
        tau, sigma, flags = lc.cv_smc_chain(CHAIN3, lam, k, 0.0, 0.0, q, w, z_d, zd_d)
        xi = _xi_independent(CHAIN3.lengths, q)
        z = sum(CHAIN3.lengths[i] * cmath.exp(1j * sum(q[:i + 1])) for i in range(3))
        s = (z - z_d) + lam * (sum(a * b for a, b in zip(xi, w)) - zd_d)
        assert abs(s - sigma) < 1e-14
        gamma = [(s.conjugate() * c).real / abs(s) for c in xi]
        assert tau == pytest.approx([-k * g for g in gamma], rel=1e-12, abs=1e-12)
        assert flags == (laws.GUARD_REACH if abs(z_d) > 0.3 else 0)   # simplified law: reach flag only


def test_n3_cv_smc_gamma_is_the_gradient_of_abs_sigma_at_rest():
    """At w = 0, d|sigma|/dq_k = Re(conj(sigma) xi_k) / |sigma| = gamma_k (central differences)."""
    rnd = random.Random(11)
    k, hq = 1.0, 1e-6
    zero = (0.0, 0.0, 0.0)
    for _ in range(50):
        q, _ = _state(rnd, 3)
        z_d = complex(rnd.uniform(-0.2, 0.2), rnd.uniform(-0.2, 0.2))
        tau, _, _ = lc.cv_smc_chain(CHAIN3, 0.05, k, 0.0, 0.0, q, zero, z_d, 0j)
        for j in range(3):
            up = tuple(v + (hq if i == j else 0.0) for i, v in enumerate(q))
            dn = tuple(v - (hq if i == j else 0.0) for i, v in enumerate(q))
            grad = (abs(lc.cv_smc_chain(CHAIN3, 0.05, k, 0.0, 0.0, up, zero, z_d, 0j)[1])
                    - abs(lc.cv_smc_chain(CHAIN3, 0.05, k, 0.0, 0.0, dn, zero, z_d, 0j)[1])) / (2 * hq)
            assert -tau[j] == pytest.approx(grad, abs=1e-8)


def test_n3_null_space_damping_is_invisible_at_the_tcp():
    """tau(d_null) - tau(0) = -d_null N w (CV-SMC), and J N w = 0: no TCP velocity in it."""
    rnd = random.Random(13)
    d_null = 3.0
    for _ in range(N_SAMPLES):
        q, w = _state(rnd, 3)
        x, y, vx, vy, ax, ay = _reference(rnd)
        t0, _, _ = lc.cv_smc_chain(CHAIN3, 0.05, 750.0, 0.0, 0.0, q, w, complex(x, y), complex(vx, vy))
        t1, _, flags = lc.cv_smc_chain(CHAIN3, 0.05, 750.0, 0.0, d_null, q, w, complex(x, y), complex(vx, vy))
        if flags:
            continue
        jr, ji = chain.jacobian(CHAIN3, q)
        jp, _ = lc.pseudo_inverse(jr, ji)
        nw = lc.null_motion(jp, jr, ji, w)
        Nm = lc.null_projector(jp, jr, ji)
        assert nw == pytest.approx([sum(a * b for a, b in zip(row, w)) for row in Nm], abs=1e-12)
        assert [b - a for a, b in zip(t0, t1)] == pytest.approx([-d_null * v for v in nw], abs=1e-10)
        assert abs(sum(a * b for a, b in zip(jr, nw))) < 1e-12
        assert abs(sum(a * b for a, b in zip(ji, nw))) < 1e-12
        # RV-SMC: the damping changes qdd_cmd only in the null space, so the TCP's sliding is untouched
        ta, *_ = lc.rv_smc_chain(CHAIN3, 0.05, 25.0, 0.0, 0.0, q, w, x, y, vx, vy, ax, ay)
        tb, *_ = lc.rv_smc_chain(CHAIN3, 0.05, 25.0, 0.0, d_null, q, w, x, y, vx, vy, ax, ay)
        qa = chain.forward_dynamics(CHAIN3, q, w, ta)
        qb = chain.forward_dynamics(CHAIN3, q, w, tb)
        dq = [b - a for a, b in zip(qa, qb)]
        assert dq == pytest.approx([-d_null * v for v in nw], abs=1e-8)


# --- guard ------------------------------------------------------------------------------


def test_null_speed_is_the_norm_of_the_rates_projection_on_the_jacobians_null_space():
    # independent: the null space of J from numpy's SVD, J by central differences of the TCP
    np = pytest.importorskip("numpy")
    rnd = random.Random(5)
    for _ in range(20):
        q = [rnd.uniform(-2.5, 2.5) for _ in range(3)]
        w = [rnd.uniform(-3, 3) for _ in range(3)]
        h = 1e-6
        jac = np.zeros((2, 3))
        for k in range(3):
            up, dn = list(q), list(q)
            up[k] += h
            dn[k] -= h
            dz = chain.tcp(CHAIN3, up) - chain.tcp(CHAIN3, dn)
            jac[:, k] = (dz.real / (2 * h), dz.imag / (2 * h))
        _, sv, vt = np.linalg.svd(jac)
        if sv[1] / sv[0] < 0.05:
            continue
        null = vt[2]                          # the unit vector J maps to zero
        want = abs(float(null @ np.array(w)))
        assert lc.null_speed(CHAIN3, q, w) == pytest.approx(want, rel=1e-7, abs=1e-9)
    # self-motion only: all of w; a TCP motion only (w = J+ v): none
    q = (0.4, 1.1, -0.7)
    xi = chain.xi(CHAIN3, q)
    jp, _ = lc.pseudo_inverse([x.real for x in xi], [x.imag for x in xi])
    w_tcp = [a * 0.3 + b * -0.2 for a, b in jp]
    assert lc.null_speed(CHAIN3, q, w_tcp) < 1e-14
    assert lc.null_speed(ARM2, (0.4, 1.1), (2.0, -3.0)) < 1e-13  # two joints: no self-motion


@pytest.mark.parametrize("q", [(0.3, 0.0, 0.0), (0.3, 1e-4, -2e-4), (1.0, 0.0, math.pi), (-0.5, math.pi, 0.0)])
def test_near_singular_jacobian_is_guarded_finite_and_flagged(q):
    w = (0.4, -0.3, 0.2)
    jr, ji = chain.jacobian(CHAIN3, q)
    jp, guarded = lc.pseudo_inverse(jr, ji)
    assert guarded and all(math.isfinite(v) for row in jp for v in row)
    tau, s1, s2, flags = lc.rv_smc_chain(CHAIN3, 0.05, 25.0, 0.0, 5.0, q, w, 0.1, 0.15, 0.0, 0.0, 0.0, 0.0)
    assert flags == laws.GUARD_JACOBIAN
    assert all(math.isfinite(v) for v in tau + (s1, s2))
    tau, sigma, flags = lc.cv_smc_chain(CHAIN3, 0.05, 750.0, 0.0, 2.0, q, w, complex(0.1, 0.15), 0j)
    assert flags == laws.GUARD_JACOBIAN and all(math.isfinite(v) for v in tau)
    tau, sigma, flags = lc.cv_smc_chain(CHAIN3, 0.05, 750.0, 0.0, 0.0, q, w, complex(0.1, 0.15), 0j)
    assert flags == 0 and all(math.isfinite(v) for v in tau)   # d_null = 0 inverts nothing


def test_guard_joins_the_exact_pseudo_inverse_at_the_threshold():
    """1/cond(J) = RHO_MIN: the damped J+ equals the exact one there (no jump in the law)."""
    values = []
    for i in range(400):
        q = (0.3, 0.2 - 0.0005 * i, 0.0)
        jr, ji = chain.jacobian(CHAIN3, q)
        values.append(lc.pseudo_inverse(jr, ji))
    flags = [g for _, g in values]
    assert not flags[0] and flags[-1]
    s = flags.index(True)
    jump = max(abs(a - b) for ra, rb in zip(values[s - 1][0], values[s][0]) for a, b in zip(ra, rb))
    step = max(abs(a - b) for ra, rb in zip(values[s - 2][0], values[s - 1][0]) for a, b in zip(ra, rb))
    assert jump < 3 * step


def test_unreachable_reference_raises_the_reach_flag():
    q, w = (0.4, 1.0, -0.5), (0.0, 0.0, 0.0)
    _, _, flags = lc.cv_smc_chain(CHAIN3, 0.05, 750.0, 0.0, 0.0, q, w, complex(0.4, 0.1), 0j)
    assert flags == laws.GUARD_REACH
