"""The fast paths (plant_fmu/fast.py) give their references' results bit for bit.

The 2-link RK4 loop against support.physics_reference's rk4_step on its
forward_dynamics, through physics.integrate; the unrolled 3-link dynamics
against the n-link loop, on random states and on signed zeros, tiny and
special values (where an order change would show).
"""

import math
import random
from fractions import Fraction

import pytest

from plant_fmu import chain, fast, physics
from support.physics_reference import rk4_step

SPECIAL = (0.0, -0.0, 5e-324, -5e-324, 1e-300, -1.0, math.pi, 1e150)


def _bits(values):
    return [x.hex() if x == x else "nan" for x in values]


def _expected_substeps(h, max_step):
    # ceil(h / max_step) in exact decimal arithmetic (the step sizes are written in decimal)
    r = Fraction(repr(h)) / Fraction(repr(max_step))
    return max(1, math.ceil(r))


@pytest.mark.parametrize("h, max_step", [(1e-2, 1e-4), (3e-4, 1e-4), (1e-4, 1e-4), (1.5e-4, 1e-4),
                                         (5e-5, 1e-4), (0.07, 0.01), (1e-3, 3e-4)])
def test_integrate_takes_ceil_h_over_max_step_rk4_substeps(h, max_step):
    n = _expected_substeps(h, max_step)
    p = physics.ArmParams(b1=0.01)
    s0 = (0.3, 0.5, 1.0, -2.0)
    args = (0.3, -0.1, 0.05, 0.02)
    got, failure = physics.integrate(p, s0, *args, h, max_step)
    assert failure is None

    def substeps(k):
        s = s0
        for _ in range(k):
            s = rk4_step(p, s, *args, h / k)
        return s

    assert got == substeps(n)
    # the substep count matters at these step sizes (so the equality above discriminates)
    assert got != substeps(n + 1)
    if n > 1:
        assert got != substeps(n - 1)


def test_integrate_reports_a_non_finite_state_and_returns_the_last_finite_one():
    p = physics.ArmParams()
    s0 = (0.3, 0.5, 0.0, 0.0)
    state, failure = physics.integrate(p, s0, 1e300, 0.0, 0.0, 0.0, 1e-2, 1e-4)
    assert failure is not None
    index, bad = failure
    assert not all(math.isfinite(v) for v in bad)
    assert all(math.isfinite(v) for v in state)
    # the returned state is the one after `index` good substeps
    s = s0
    for _ in range(index):
        s = rk4_step(p, s, 1e300, 0.0, 0.0, 0.0, 1e-4)
    assert state == s
    assert rk4_step(p, s, 1e300, 0.0, 0.0, 0.0, 1e-4) == pytest.approx(bad, nan_ok=True)


def test_arm_rk4_is_rk4_step_bit_for_bit():
    """One substep of the fused loop against rk4_step: random and special states and inputs."""
    rnd = random.Random(21)
    finite = 0
    for trial in range(4000):
        p = physics.ArmParams(*(rnd.uniform(0.05, 3.0) for _ in range(4)), 9.81,
                              *(rnd.choice((0.0, rnd.uniform(0.0, 0.5))) for _ in range(2)))
        if trial < 1000:
            state = [rnd.choice(SPECIAL) for _ in range(4)]
            u = [rnd.choice(SPECIAL) for _ in range(4)]
        else:
            state = [rnd.uniform(-4, 4), rnd.uniform(-4, 4), rnd.uniform(-40, 40), rnd.uniform(-40, 40)]
            u = [rnd.uniform(-60, 60) for _ in range(4)]
        dt = rnd.choice((1e-4, 2.5e-4, 1e-3))
        outcome = _outcome(_fused_step, p, state, u, dt)
        assert outcome == _outcome(rk4_step, p, state, *u, dt), (state, u)
        finite += isinstance(outcome, list) and "nan" not in outcome
    assert finite > 3000   # mostly ordinary arithmetic, not only exceptions and NaN


def _fused_step(p, state, u, dt):
    """One fast.arm_rk4 substep: the new state, finite or not."""
    new, failure = fast.arm_rk4(p, state, u[0] - u[2], u[1] - u[3], dt, 1)
    return new if failure is None else failure[1]


def _outcome(f, *args):
    """The bits f returns, or the exception it raises (cos of an infinite angle, say)."""
    try:
        return _bits(f(*args))
    except (ArithmeticError, ValueError) as exc:
        return type(exc).__name__


def test_three_link_unrolled_dynamics_is_the_loop_bit_for_bit():
    """fast.chain3_qdd does chain_qdd's operations in chain_qdd's order: the same bits, on
    random states and on signed zeros, tiny and special values (where an order change would show)."""
    rnd = random.Random(12)
    for masses, lengths, friction in (((1.5, 1.0, 1.0), (0.1, 0.1, 0.1), None),
                                      ((2.25, 0.5, 1.5), (0.1, 0.3, 0.05), (0.01, 0.0, 0.2))):
        par = chain.ChainParams(masses, lengths, 9.81, friction)
        for trial in range(20000):
            if trial < 4000:
                q, w, u = ([rnd.choice(SPECIAL) for _ in range(3)] for _ in range(3))
            else:
                q = [rnd.uniform(-4, 4) for _ in range(3)]
                w = [rnd.uniform(-40, 40) for _ in range(3)]
                u = [rnd.uniform(-60, 60) for _ in range(3)]
            loop = fast.chain_qdd(par, q, w, u)
            unrolled = fast.chain3_qdd(par, q, w, u)
            assert _bits(unrolled) == _bits(loop), (q, w, u)
    assert fast.qdd_of(par) is fast.chain3_qdd
    assert fast.qdd_of(chain.ChainParams((1.0, 1.0), (0.1, 0.2))) is fast.chain_qdd
