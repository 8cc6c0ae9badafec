"""The implicit switching value (implicit.solve_disk, the RV clip law) and the FMUs' discretization option.

docs/models.md, "Implicit sliding modes". Residuals are relative to |st| + l_max |u|, the size
of the terms of x = st - A u (x itself can be far smaller than st, and carry st's round-off).
"""

import math
import random

import numpy as np
import pytest

from controller_fmus import implicit, laws
from harness.core import run as run_mod
from support.fmu_slave import Slave

TOL = 1e-13


def spd(rng, cond):
    """A random SPD 2 x 2 (a11, a12, a22) with the given condition number, and l_max."""
    th = rng.uniform(0.0, math.pi)
    l1 = 10.0 ** rng.uniform(-3, 3)
    l2 = l1 / cond
    c, s = math.cos(th), math.sin(th)
    return (c * c * l1 + s * s * l2, c * s * (l1 - l2), s * s * l1 + c * c * l2), l1


def check_inclusion(a, lmax, st):
    u1, u2, mu = implicit.solve_disk(*a, *st)
    a11, a12, a22 = a
    x1, x2 = st[0] - (a11 * u1 + a12 * u2), st[1] - (a12 * u1 + a22 * u2)
    scale = math.hypot(*st) + lmax * math.hypot(u1, u2)
    if mu == 0.0:                               # on the surface: x = 0, |u| <= 1
        assert math.hypot(x1, x2) <= TOL * scale
        assert math.hypot(u1, u2) <= 1.0 + TOL
    else:                                       # saturated: |u| = 1, x = |x| u, |x| = mu
        assert abs(math.hypot(u1, u2) - 1.0) <= TOL
        assert math.hypot(x1 - mu * u1, x2 - mu * u2) <= TOL * scale
        assert abs(math.hypot(x1, x2) - mu) <= TOL * scale
    return u1, u2, mu


@pytest.mark.parametrize("seed", range(5))
def test_the_inclusion_holds_for_random_spd_matrices(seed):
    rng = random.Random(seed)
    for _ in range(2000):
        a, lmax = spd(rng, 10.0 ** rng.uniform(0, 6))
        r, ph = 10.0 ** rng.uniform(-4, 4) * lmax, rng.uniform(0.0, 2.0 * math.pi)
        check_inclusion(a, lmax, (r * math.cos(ph), r * math.sin(ph)))


@pytest.mark.parametrize("cond", [1.0, 10.0, 1e3, 1e6])
def test_the_case_split_at_the_unit_circle(cond):
    rng = random.Random(int(cond))
    for _ in range(200):
        a, lmax = spd(rng, cond)
        ph = rng.uniform(0.0, 2.0 * math.pi)
        v = (math.cos(ph), math.sin(ph))          # |A^-1 st| = 1 exactly for st = A v
        st = (a[0] * v[0] + a[1] * v[1], a[1] * v[0] + a[2] * v[1])
        for f, on_surface in ((1.0 - 1e-9, True), (1.0 + 1e-9, False)):
            u1, u2, mu = check_inclusion(a, lmax, (f * st[0], f * st[1]))
            assert (mu == 0.0) == on_surface
            assert math.hypot(u1 - v[0], u2 - v[1]) <= 1e-6      # continuous across the split


def test_far_from_the_surface_u_tends_to_the_unit_vector():
    rng = random.Random(7)
    a, lmax = spd(rng, 1e3)
    for r, tol in ((1e2, 1e-1), (1e4, 1e-3), (1e6, 1e-5)):
        st = (r * lmax * 0.6, -r * lmax * 0.8)
        u1, u2, _ = implicit.solve_disk(*a, *st)
        assert math.hypot(u1 - 0.6, u2 + 0.8) <= tol


def test_the_rv_clip_law_closed_form():
    # docs/models.md, "Implicit sliding modes": v = clip(st / (h k), -1, 1): st - h k v = 0 when |st| <= h k
    hk = 25.0 * 1e-3
    for st in (-1.0, -hk, -0.3 * hk, 0.0, 0.7 * hk, hk, 2.0 * hk):
        v = laws.sgn(st, hk)
        assert v == max(-1.0, min(1.0, st / hk))
        if abs(st) <= hk:
            assert abs(st - hk * v) <= 1e-17


def test_delay_line():
    assert implicit.delay_push((), (1.0, 0.0)) == ()
    assert implicit.delay_push(((1.0, 0.0), (2.0, 0.0)), (3.0, 0.0)) == ((2.0, 0.0), (3.0, 0.0))


REGULAR = dict(theta1=0.4, theta2=1.1, omega1=0.3, omega2=-0.2, x_ref=0.12, y_ref=0.15,
               vx_ref=0.05, vy_ref=-0.02, ax_ref=0.1, ay_ref=0.0)


def run(fmu_dir, ident, strings, steps=50, h=1e-3):
    """The outputs of a few doSteps on slowly moving inputs (an open loop: bit-for-bit comparisons)."""
    s = Slave(fmu_dir, ident, strings, {}, REGULAR)
    outs = []
    for i in range(steps):
        s.set(**dict(REGULAR, theta1=0.4 + 1e-3 * i, omega2=-0.2 + 2e-3 * i))
        s.step(i * h, h)
        outs.append(s.get("tau1", "tau2"))
    s.close()
    return outs


@pytest.mark.parametrize("ident", ["CvSmc", "RvSmc"])
def test_explicit_is_the_default_bit_for_bit(fmu_dir, ident):
    assert run(fmu_dir, ident, {}) == run(fmu_dir, ident, {"discretization": "explicit"})


@pytest.mark.parametrize("ident", ["CvSmc", "RvSmc"])
def test_implicit_differs_and_is_finite(fmu_dir, ident):
    imp = run(fmu_dir, ident, {"discretization": "implicit"})
    assert imp != run(fmu_dir, ident, {})
    assert all(math.isfinite(v) for row in imp for v in row)


# An encoder one controller sample late at 1 kHz, otherwise exact; the implicit CV-SMC, regulation, 1 s.
DELAYED = ["simulation.stop=1.0", "controller.step=1e-3", "controller.discretization=implicit", "controller.eps=0.0",
           "sensor.delay=1", "sensor.rate=exact", "sensor.counts=0"]


def _delayed_loop(delay):
    """(RMS |e| [m], max |sigma|, torque TV per second [N.m/s] over t >= 0.8 s; sigma at each sample from 0.5 s)."""
    table = run_mod.simulate(run_mod.Prepared("thesis/regulation/ideal/cv_smc",
                                              DELAYED + ["controller.delay=%d" % delay]))[1]
    t = table["time"]
    e = np.hypot(table["x"] - table["x_ref"], table["y"] - table["y_ref"])
    late = t >= 0.8
    tv = np.abs(np.diff(table["tau1"][late])).sum() / (t[late][-1] - t[late][0])
    sigma = np.hypot(table["sigma_re"], table["sigma_im"])
    per_sample = table["sigma_re"][t >= 0.5][::10]   # stored every 0.1 ms: one row per controller sample
    return math.sqrt(np.mean(e[late] ** 2)), sigma[late].max(), tv, per_sample


def test_the_prediction_over_the_sent_torques_converges_where_the_plain_law_oscillates(fmu_dir):
    # docs/models.md, "Implicit sliding modes", "Delay": without the prediction, on the surface
    # sigma_k+1 = sigma_k - sigma_k-1, poles z^2 - z + 1 = 0 on the unit circle: period 6 samples.
    e1, s1, tv1, _ = _delayed_loop(1)
    e0, s0, tv0, sig0 = _delayed_loop(0)
    assert s1 < 1e-8 and e1 < 1e-6 and tv1 < 1.0          # on the surface, at rest: no chattering
    assert s0 > 1e-2 and e0 > 1e-4 and tv0 > 1e4          # a sustained oscillation of sigma and the torque
    assert e0 > 1e3 * e1 and tv0 > 1e4 * tv1
    spectrum = np.abs(np.fft.rfft(sig0 - sig0.mean()))
    period = len(sig0) / int(np.argmax(spectrum))
    assert abs(period - 6.0) < 0.3


# --- the surface's nominal model, the delay prediction and the step within the bound -------------

from controller_fmus import laws_chain  # noqa: E402
from plant_fmu import chain, physics  # noqa: E402

P2 = physics.ArmParams()
P3 = chain.ChainParams(chain.THREE_LINK_MASSES, chain.THREE_LINK_LENGTHS, 9.81)


def _random_state(rng, n):
    q = tuple(rng.uniform(-math.pi, math.pi) for _ in range(n - 1)) + (rng.uniform(0.3, 2.8),)
    return q, tuple(rng.gauss(0.0, 2.0) for _ in range(n)), tuple(rng.gauss(0.0, 3.0) for _ in range(n))


def _along(q, w, qdd, dt):
    """The state at dt along a motion of constant joint acceleration qdd."""
    return (tuple(a + b * dt + 0.5 * c * dt * dt for a, b, c in zip(q, w, qdd)),
            tuple(b + c * dt for b, c in zip(w, qdd)))


def _reference(ref, dt):
    (x, y), (vx, vy), (ax, ay) = ref
    return (x + vx * dt + 0.5 * ax * dt * dt, y + vy * dt + 0.5 * ay * dt * dt), (vx + ax * dt, vy + ay * dt), (ax, ay)


def _check_surface(sigma_of, surface, qdd_of, rng, n):
    """sigma' = D + R tau: D + R tau against the central difference of sigma along the nominal motion."""
    for _ in range(200):
        q, w, tau = _random_state(rng, n)
        r, phi = rng.uniform(0.13, 0.27), rng.uniform(-math.pi, math.pi)   # inside the 2-link arm's annulus
        ref = ((r * math.cos(phi), r * math.sin(phi)), (rng.gauss(0, 0.3), rng.gauss(0, 0.3)),
               (rng.gauss(0, 1.0), rng.gauss(0, 1.0)))
        drift, rows = surface(q, w, ref)
        model = [d + sum(r * t for r, t in zip(row, tau)) for d, row in zip(drift, rows)]
        qdd = qdd_of(q, w, tau)
        dt = 1e-6
        ahead, back = sigma_of(*_along(q, w, qdd, dt), _reference(ref, dt)), sigma_of(*_along(q, w, qdd, -dt),
                                                                                    _reference(ref, -dt))
        scale = 1.0 + sum(abs(v) for v in model)
        for m, a, b in zip(model, ahead, back):
            assert abs(m - (a - b) / (2 * dt)) <= 1e-6 * scale


LAM = 0.05


def _cartesian_sigma_2(q, w, ref):
    (x_d, y_d), (vx, vy), _ = ref
    x, y = physics.tcp_xy(P2, *q)
    (j11, j12), (j21, j22) = physics.jacobian(P2, *q)
    return (x - x_d) + LAM * (j11 * w[0] + j12 * w[1] - vx), (y - y_d) + LAM * (j21 * w[0] + j22 * w[1] - vy)


def _qdd_2(q, w, tau):
    m11, m12, m22, n1, n2 = physics.model_terms(P2, q[0], q[1], w[0], w[1])
    return physics.solve2(m11, m12, m22, tau[0] - n1, tau[1] - n2)


def test_the_cartesian_surface_model_is_sigmas_derivative():
    _check_surface(_cartesian_sigma_2, lambda q, w, ref: implicit.cartesian_surface(P2, LAM, *q, *w, *ref[1], *ref[2]),
                   _qdd_2, random.Random(1), 2)


def test_the_joint_surface_model_is_sigmas_derivative():
    def sigma(q, w, ref):
        (x_d, y_d), (vx, vy), (ax, ay) = ref
        q1d, q2d, qd1, qd2, _, _, _ = laws.joint_reference(P2, x_d, y_d, vx, vy, ax, ay)
        return (q[0] - q1d) + LAM * (w[0] - qd1), (q[1] - q2d) + LAM * (w[1] - qd2)

    def surface(q, w, ref):
        return implicit.joint_surface(P2, LAM, *q, *w, *ref[0], *ref[1], *ref[2])

    rng = random.Random(2)
    _check_surface(sigma, surface, _qdd_2, rng, 2)


def test_the_chain_surface_model_is_sigmas_derivative():
    def sigma(q, w, ref):
        (x_d, y_d), (vx, vy), _ = ref
        z = chain.tcp(P3, q)
        zdot = sum((x * wk for x, wk in zip(chain.xi(P3, q), w)), 0j)
        return (z.real - x_d) + LAM * (zdot.real - vx), (z.imag - y_d) + LAM * (zdot.imag - vy)

    def surface(q, w, ref):
        return laws_chain.chain_surface(P3, LAM, q, w, complex(*ref[1]), complex(*ref[2]))

    _check_surface(sigma, surface, lambda q, w, tau: chain.forward_dynamics(P3, q, w, tau), random.Random(3), 3)


def test_the_delay_prediction_sums_the_drift_and_the_torques_sent():
    rng = np.random.default_rng(4)
    for n in (2, 3):
        for d in (1, 2, 5):
            drift, rows = rng.normal(size=2), rng.normal(size=(2, n))
            sent = rng.normal(size=(d, n))
            h = 1e-3
            want = d * h * drift + h * rows @ sent.sum(axis=0)
            got = implicit.delay_ahead(h, tuple(drift), tuple(map(tuple, rows)), tuple(map(tuple, sent)))
            assert np.allclose(got, want, rtol=1e-13, atol=1e-16)
    assert implicit.delay_ahead(1e-3, (1.0, 2.0), ((1.0, 0.0), (0.0, 1.0)), ()) == (0.0, 0.0)


TMAX = 5.0


def _steps_2(rng, count):
    """(s, B, tau_clip) of the 2-link CV-SMC's implicit step (thesis regulation gains, h = 1 ms) at random
    states and references, those whose torque leaves the box |tau_i| <= TMAX (where clipping acts)."""
    out = []
    while len(out) < count:
        q, w, _ = _random_state(rng, 2)
        r, phi = rng.uniform(0.12, 0.28), rng.uniform(-math.pi, math.pi)
        tau1, tau2, _, _, (s, b) = implicit.cv_smc_implicit(P2, 0.05, 750.0, rng.random() < 0.5, 1e-3,
                                                              ((rng.gauss(0, 5), rng.gauss(0, 5)),), *q, *w,
                                                              r * complex(math.cos(phi), math.sin(phi)),
                                                              complex(rng.gauss(0, 0.3), rng.gauss(0, 0.3)), 0j,
                                                              True)
        if max(abs(tau1), abs(tau2)) > TMAX:
            out.append((s, b, tuple(min(max(v, -TMAX), TMAX) for v in (tau1, tau2))))
    return out


def _grid_check(cases, points):
    """The bounded step against a grid of the box: its distance to the surface is at most the grid's
    best and within the grid's resolution of it, and never more than the clipped torque's."""
    steps = (2 * TMAX) / (points - 1)
    n = len(cases[0][2])
    axes = np.linspace(-TMAX, TMAX, points)
    grid = np.stack(np.meshgrid(*[axes] * n, indexing="ij"), -1).reshape(-1, n)
    found = []
    for s, b, clipped in cases:
        tau = np.array(implicit.box_step(s, b, TMAX, clipped))
        s, b = np.array(s), np.array(b)
        assert np.all(np.abs(tau) <= TMAX)
        best = np.sqrt(((s[:, None] + b @ grid.T) ** 2).sum(axis=0)).min()
        dist = np.linalg.norm(s + b @ tau)
        scale = np.linalg.norm(s) + np.linalg.norm(b, 2) * TMAX
        assert dist <= best + 1e-12 * scale                                   # no grid point is nearer
        assert best <= dist + np.linalg.norm(b, 2) * steps / 2 * math.sqrt(n) + 1e-12 * scale   # resolution
        assert dist <= np.linalg.norm(s + b @ np.array(clipped)) + 1e-12 * scale            # never worse
        found.append((tau, s, b, clipped))
    return found


def test_the_bounded_step_is_the_best_torque_of_the_box_for_two_joints():
    cases = _steps_2(random.Random(5), 10000)
    chunk = 50
    for i in range(0, len(cases), chunk):
        _grid_check(cases[i:i + chunk], 201)


def test_the_bounded_step_for_three_joints_is_the_minimiser_nearest_the_clipped_torque():
    rng = random.Random(6)
    cases = []
    while len(cases) < 300:
        q, w, _ = _random_state(rng, 3)
        r, phi = rng.uniform(0.1, 0.5), rng.uniform(-math.pi, math.pi)
        tau, _, _, (s, b) = laws_chain.cv_smc_chain_implicit(P3, 0.05, 750.0, 0.0, 1e-3, (), q, w,
                                                             r * complex(math.cos(phi), math.sin(phi)),
                                                             complex(rng.gauss(0, 0.3), rng.gauss(0, 0.3)), 0j, True)
        if max(map(abs, tau)) > TMAX:
            cases.append((s, b, tuple(min(max(v, -TMAX), TMAX) for v in tau)))
    for tau, s, b, clipped in _grid_check(cases, 41):
        # every minimiser is tau + t v, v spanning B's null space (numpy's SVD), inside the box: none nearer
        v = np.linalg.svd(b)[2][-1]
        t = np.linspace(-4 * TMAX, 4 * TMAX, 16001)
        segment = tau[None, :] + t[:, None] * v[None, :]
        inside = segment[np.all(np.abs(segment) <= TMAX, axis=1)]
        nearest = np.linalg.norm(inside - np.array(clipped), axis=1).min()
        assert np.linalg.norm(tau - np.array(clipped)) <= nearest + 1e-9


# --- the prediction over the torques applied, in a loop where the limit binds ----------------------

def test_with_the_limit_binding_and_the_encoder_late_the_applied_torque_prediction_holds_the_surface(fmu_dir):
    # docs/models.md, "Implicit sliding modes", "Delay": a 2^17-count encoder one sample late, a 5 N.m
    # limit that binds while sliding; the monolithic loop with each prediction, and the FMUs' run.
    from support import delayed_loop

    applied = delayed_loop.late(delayed_loop.run("applied", stop=3.0, counts=2 ** 17))
    switching = delayed_loop.late(delayed_loop.run("switching", stop=3.0, counts=2 ** 17))
    assert applied[0] < 0.5e-3 and switching[0] > 5e-3 and switching[0] > 30 * applied[0]
    sets = ["simulation.stop=3.0", "controller.step=1e-3", "controller.discretization=implicit", "controller.eps=0.0",
            "controller.delay=1", "sensor.delay=1", "sensor.rate=difference", "sensor.counts=131072",
            "actuator.tau_max=5.0"]
    table = run_mod.simulate(run_mod.Prepared("thesis/regulation/ideal/cv_smc", sets))[1]
    late = table["time"] >= 1.0
    fmu_rms = math.sqrt(np.mean((table["x"] - table["x_ref"])[late] ** 2 + (table["y"] - table["y_ref"])[late] ** 2))
    assert fmu_rms < 0.5e-3 and switching[0] > 30 * fmu_rms
    assert np.abs(table["tau_act1"]).max() == 5.0          # the limit binds
