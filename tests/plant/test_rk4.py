"""The RK4 substepping every plant shares (plant_fmu/rk4.py): the substep count, classical RK4's
fourth order on a model with a closed form, and the report of a substep that is not finite."""

import math

from plant_fmu import chain, fast, rk4


def test_the_substep_count_is_ceil_h_over_max_step_at_least_one():
    assert rk4.substep_count(1e-3, 1e-4) == 10
    assert rk4.substep_count(1e-3 * (1 + 1e-15), 1e-4) == 10   # one ulp above n max_step: still n
    assert rk4.substep_count(1.05e-3, 1e-4) == 11
    assert rk4.substep_count(1e-5, 1e-4) == 1


def _oscillator(p, q, w, u):
    """qdd = u - q: the unit harmonic oscillator, forced."""
    return [u[i] - q[i] for i in range(len(q))]


def test_fourth_order_on_the_harmonic_oscillator():
    errors = []
    for max_step in (0.1, 0.05):
        state, failure = rk4.integrate(_oscillator, None, 1, (1.0, 0.0), (0.0,), None, 1.0, max_step)
        assert failure is None
        errors.append(abs(state[0] - math.cos(1.0)) + abs(state[1] + math.sin(1.0)))
    assert 12.0 < errors[0] / errors[1] < 20.0     # halving the substep: 2^4 = 16 times smaller


def test_the_disturbance_is_subtracted():
    with_d = rk4.integrate(_oscillator, None, 1, (0.0, 0.0), (1.0,), (0.25,), 0.1, 0.01)
    net = rk4.integrate(_oscillator, None, 1, (0.0, 0.0), (0.75,), None, 0.1, 0.01)
    assert with_d == net


def test_a_non_finite_substep_returns_the_last_finite_state():
    def blows_up(p, q, w, u):
        return [math.inf if q[0] > 1.05 else 1.0]

    state, failure = rk4.integrate(blows_up, None, 1, (1.0, 10.0), (0.0,), None, 0.1, 0.01)
    substep, bad = failure
    assert all(math.isfinite(v) for v in state) and not all(math.isfinite(v) for v in bad)
    assert 0 <= substep < 10


def test_the_chain_integrates_with_it():
    p = chain.ChainParams(chain.THREE_LINK_MASSES, chain.THREE_LINK_LENGTHS)
    state = (0.3, -0.2, 0.1, 0.0, 0.0, 0.0)
    assert chain.integrate(p, state, (0.1, 0.0, 0.0), None, 1e-3, 1e-4) == rk4.integrate(
        fast.qdd_of(p), p, 3, state, (0.1, 0.0, 0.0), None, 1e-3, 1e-4)
