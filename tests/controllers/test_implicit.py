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
