"""KPIs against hand-computed values on signals whose answers are known in closed form."""

import numpy as np
import pytest

from harness.core import kpis


def test_thesis_integrals_on_known_signals():
    t = np.linspace(0.0, 2.0, 2001)
    ex, ey = 0.01 * np.ones_like(t), -0.03 * t  # |e_y| = 0.03 t
    assert kpis.int_avg_error(t, ex, ey) == pytest.approx(0.5 * (0.02 + 0.03 * 2.0), rel=1e-12)
    # max(0.01, 0.03 t): 0.01 up to t = 1/3, then 0.03 t
    exact = 0.01 / 3 + 0.015 * (4 - 1 / 9)
    assert kpis.int_einf(t, ex, ey) == pytest.approx(exact, rel=1e-5)
    u1, u2 = np.sin(np.pi * t), -2 * np.ones_like(t)
    assert kpis.max_uinf(u1, u2) == 2.0
    assert kpis.int_uinf(t, u1, u2) == pytest.approx(4.0, rel=1e-12)
    assert kpis.chattering(t, u1, u2) == pytest.approx(4.0 / 2.0, rel=1e-6)  # TV of sin(pi t) on [0,2] is 4


def test_settling_overshoot_and_errors_on_a_second_order_response():
    t = np.linspace(0.0, 3.0, 30001)
    zeta, wn = 0.5, 10.0
    wd = wn * np.sqrt(1 - zeta ** 2)
    step = 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / np.sqrt(1 - zeta ** 2) * np.sin(wd * t))
    x0, xf = 0.0, 0.2
    x = x0 + (xf - x0) * step
    y = np.full_like(t, 0.1)
    x_ref, y_ref = np.full_like(t, xf), np.full_like(t, 0.1)
    out = kpis.compute(t, x, y, x_ref, y_ref, np.zeros_like(t), np.zeros_like(t))
    assert out["overshoot_x"] == pytest.approx(100 * np.exp(-np.pi * zeta / np.sqrt(1 - zeta ** 2)), rel=1e-4)
    assert out["overshoot_y"] is None  # y starts on its target
    # |z| band: 2 % of |z_d| = 0.02 * hypot(0.2, 0.1); check against a brute-force scan
    r, rd = np.hypot(x, y), np.hypot(x_ref, y_ref)
    inside = np.abs(r - rd) <= 0.02 * rd
    first_for_good = next(i for i in range(len(t)) if inside[i:].all())
    assert out["settling_time"] == pytest.approx(t[first_for_good])
    assert out["final_error"] == pytest.approx(abs(x[-1] - xf))
    after = t >= t[first_for_good]
    assert out["rms_error"] == pytest.approx(np.sqrt(np.mean((x[after] - xf) ** 2)))


def test_never_settling_and_moving_references():
    t = np.linspace(0, 1, 101)
    x = 0.2 + 0.1 * np.sin(20 * t)
    out = kpis.compute(t, x, 0 * t + 0.1, 0.2 + 0 * t + 0.001 * t, 0.1 + 0 * t, 0 * t, 0 * t)
    assert out["overshoot_x"] is None  # the reference moves
    assert out["settling_time"] is None and out["rms_error"] is None


# --- values and signals that are missing, empty or not finite --------------------------------------

import math  # noqa: E402

FINITE = [(None, None), (0.0, 0.0), (-0.0, 0.0), (math.nan, None), (math.inf, None), (-math.inf, None),
          (np.float64(2.5), 2.5), (np.nan, None), (3, 3.0), ("1.0", None), (True, None), ([1.0], None)]


@pytest.mark.parametrize("value, expected", FINITE)
def test_finite(value, expected):
    got = kpis.finite(value)
    assert got == expected and (got is None or type(got) is float)
    if expected == 0.0:
        assert math.copysign(1.0, got) == 1.0  # -0.0 prints as "0", not "-0"


def _signals(n):
    t = np.linspace(0.0, 1.0, n)
    x = 0.2 + 0.05 * np.exp(-5 * t)
    return [t, x, 0.1 + 0 * t, 0.2 + 0 * t, 0.1 + 0 * t, np.cos(t), -np.sin(t)]


def test_no_sample_gives_no_kpi():
    assert kpis.compute(*[np.zeros(0)] * 7) == dict.fromkeys(kpis.NAMES)


def test_one_sample():
    out = kpis.compute(*_signals(1))
    assert out["int_avg_error"] == out["int_uinf"] == out["chattering"] == 0.0  # no duration
    assert out["final_error"] == pytest.approx(0.05) and out["max_uinf"] == 1.0


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("column", range(7))
def test_a_non_finite_tail_is_cut(bad, column):
    # a state that overflows at sample 60 of 101: the KPIs of the 60 samples before it
    sig = _signals(101)
    sig[column] = sig[column].copy()
    sig[column][60:] = bad
    out = kpis.compute(*sig)
    assert out == kpis.compute(*[s[:60] for s in _signals(101)])
    assert all(v is None or math.isfinite(v) for v in out.values())


def test_non_finite_from_start_gives_no_kpi():
    sig = _signals(11)
    sig[1] = sig[1] * np.nan
    assert kpis.compute(*sig) == dict.fromkeys(kpis.NAMES)


def test_overflow_is_none():
    sig = _signals(11)
    sig[5] = sig[5] * 1e308  # finite torques whose integral overflows (the trapezoid sums 1e308 + 1e308)
    out = kpis.compute(*sig)
    assert out["int_uinf"] is None and out["max_uinf"] == pytest.approx(1e308)


# --- the hardware KPIs: torque variation, high-frequency power, saturation, steady RMS ----------

def test_chattering_inf_of_a_square_wave_is_exact():
    # tau1 a +-3 N.m square wave switching every 10 samples, tau2 half of it: the largest step is tau1's 6 N.m
    t = np.arange(101) * 1e-3
    u1 = np.where((np.arange(101) // 10) % 2 == 0, 3.0, -3.0)
    u2 = 0.5 * u1
    steps = 10  # switches at samples 10, 20, ..., 100
    assert kpis.chattering_inf(t, u1, u2) == pytest.approx(steps * 6.0 / 0.1, rel=1e-12)
    assert kpis.chattering(t, u1, u2) == pytest.approx(steps * 9.0 / 0.1, rel=1e-12)


def test_held_rows_add_nothing_to_the_variation():
    # a controller at 10 h: the torque sampled every 10th row and held gives the variation of its samples
    t = np.arange(201) * 1e-4
    samples = np.sin(np.arange(21))
    held = np.repeat(samples, 10)[:201]
    assert kpis.chattering_inf(t, held) == pytest.approx(np.abs(np.diff(held)).sum() / 0.02, rel=1e-12)
    assert kpis.chattering_inf(t, held) == pytest.approx(np.abs(np.diff(samples[:21])).sum() / 0.02, rel=1e-12)


@pytest.mark.parametrize("hz, share", [(10.0, 0.0), (200.0, 1.0)])
def test_hf_share_of_pure_sines(hz, share):
    t = np.arange(10001) * 1e-4  # the base step, 1 s
    u = 5.0 + np.sin(2 * np.pi * hz * t)  # the mean does not count
    assert kpis.hf_share(t, u, 0.5 * u) == pytest.approx(share, abs=1e-5)


def test_hf_share_of_a_mix_and_of_a_constant():
    t = np.arange(10001) * 1e-4
    low, high = np.sin(2 * np.pi * 10 * t), 2 * np.sin(2 * np.pi * 200 * t)
    assert kpis.hf_share(t, low, high) == pytest.approx(4.0 / 5.0, abs=1e-4)  # power ratio 4 : 1
    assert kpis.hf_share(t, np.ones_like(t)) == 0.0


def test_saturated_time_from_a_flag_column():
    t = np.arange(11) * 0.1
    flag = np.array([0, 1, 1, 0, 0, 1, 0, 0, 1, 1, 1], dtype=np.int8)  # rows 1, 2, 5, 8, 9 hold over 0.1 s
    assert kpis.saturated_time(t, flag) == pytest.approx(0.5, rel=1e-12)
    assert kpis.saturated_time(t, None) is None


def test_saturated_time_holds_the_flag_between_read_rows():
    # the master reads Booleans at stored rows only (-1 elsewhere): the flag read holds until the next read
    t = np.arange(11) * 0.1
    flag = np.array([0, -1, 1, -1, -1, 0, -1, 1, -1, -1, 1], dtype=np.int8)
    assert kpis.saturated_time(t, flag) == pytest.approx(0.3 + 0.3, rel=1e-12)  # rows 2-4, 7-9


def test_rms_error_after_the_transient():
    t = np.arange(30001) * 1e-4  # 3 s
    x_ref, y_ref = 0.2 + 0 * t, 0.1 + 0 * t
    ex = np.where(t < 0.5, 0.05, 0.001 * np.sin(2 * np.pi * 7 * t))  # a 1 mm sine after 0.5 s
    ey = np.where(t < 1.0, 0.02, 0.0)
    z = np.zeros_like(t)
    reg = kpis.compute(t, x_ref + ex, y_ref + ey, x_ref, y_ref, z, problem="regulation")
    after = t >= 0.5
    assert reg["rms_error_after_transient"] == pytest.approx(np.sqrt(np.mean(ex[after] ** 2 + ey[after] ** 2)))
    trk = kpis.compute(t, x_ref + ex, y_ref + ey, x_ref, y_ref, z, problem="tracking")
    assert trk["rms_error_after_transient"] == pytest.approx(0.001 / np.sqrt(2), rel=1e-3)  # sine alone
    assert kpis.compute(t, x_ref + ex, y_ref + ey, x_ref, y_ref, z)["rms_error_after_transient"] is None


def test_a_point_reference_is_regulation():
    assert kpis.problem_of("point") == "regulation"
    assert kpis.problem_of("circle") == kpis.problem_of("thesis_tracking") == kpis.problem_of("csv") == "tracking"
    assert kpis.problem_of(None) is None


def test_compute_passes_the_saturated_column_and_cuts_it_with_the_rest():
    sig = _signals(101)
    flag = np.ones(101, dtype=np.int8)
    assert kpis.compute(*sig, saturated=flag)["saturated_time"] == pytest.approx(1.0)
    sig[1] = sig[1].copy()
    sig[1][51:] = math.nan  # measured up to t = 0.5 s
    assert kpis.compute(*sig, saturated=flag)["saturated_time"] == pytest.approx(0.5)
    assert kpis.compute(*sig)["saturated_time"] is None


def test_chattering_inf_after_the_transient_counts_only_the_window():
    t = np.linspace(0.0, 2.0, 2001)
    u = np.where(t < 0.5, 100.0 * np.sin(40 * t), 0.0) + np.where(t >= 1.0, np.floor(t * 100) % 2, 0.0)
    after = np.abs(np.diff(u))[t[1:] >= 1.0].sum() / 1.0
    assert kpis.chattering_inf(t, u, t_from=1.0) == pytest.approx(after, rel=1e-12)
    assert kpis.chattering_inf(t, u, t_from=0.0) == kpis.chattering_inf(t, u)
    assert kpis.chattering_inf(t, u, t_from=None) is None
    assert kpis.chattering_inf(t, u, t_from=5.0) is None   # the run ends inside the transient
    reg = kpis.compute(t, t * 0, t * 0, t * 0, t * 0, u, problem="tracking")
    assert reg["chattering_inf_after_transient"] == pytest.approx(after, rel=1e-12)
