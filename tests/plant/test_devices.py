"""plant_fmu.devices, the encoder's and actuator's models, against closed forms.

The quantisation staircase, the difference estimator on a ramp (exact) and on a sine (phase lag
h/2, amplitude sinc(w h / 2)), the low-pass and lag step responses 1 - exp(-t / T) at the
samples, the slew ramp, saturation, the torque quantiser's levels, the delay line, and the
refusal of every bad parameter by name.
"""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from plant_fmu import devices
from plant_fmu.actuator import Actuator
from plant_fmu.encoder import Encoder

TWO_PI = 2 * math.pi
H2 = 2.0 ** -10   # a binary step, s: sums of it and its multiples are exact


# --- the encoder --------------------------------------------------------------------------

@pytest.mark.parametrize("counts", [4, 360, 4096])
def test_angles_read_the_edge_at_or_below_them(counts):
    q = TWO_PI / counts
    for k in range(-2 * counts, 2 * counts, max(1, counts // 50)):
        for frac in (0.01, 0.5, 0.99):
            assert devices.quantise_angle((k + frac) * q, counts) == q * k
    assert devices.quantise_angle(-1e-12, counts) == -q   # floor, not round: a hair below 0 reads one count down


def test_zero_counts_is_the_exact_angle():
    for theta in (0.0, -1.234, 5e-9, 100.0):
        assert devices.quantise_angle(theta, 0) == theta


@given(st.floats(-50.0, 50.0), st.integers(1, 1 << 20))
def test_a_reading_is_within_one_count_below_the_angle(theta, counts):
    q = TWO_PI / counts
    got = devices.quantise_angle(theta, counts)
    slack = 4e-16 * max(1.0, abs(theta))
    assert got - slack <= theta < got + q + slack
    assert got / q == pytest.approx(round(got / q), abs=1e-6)   # a whole number of counts


def test_difference_of_a_ramp_is_its_slope_exactly():
    a = 3.0
    angles = [a * k * H2 for k in range(200)]
    previous, filtered, dt = (angles[0],), (0.0,), None
    rates = []
    for theta in angles:
        q, r = devices.encoder_sample((theta,), (0.0,), previous, filtered, dt, 0, "difference", 1.0)
        previous, filtered, dt = q, r, H2
        rates.append(r[0])
    assert rates[0] == 0.0                  # no earlier sample
    assert rates[1:] == [a] * 199


def test_difference_of_a_ramp_over_counts_averages_to_its_slope():
    counts, h = 1000, 1e-3
    q = TWO_PI / counts
    a = 2.5 * q / h                           # two and a half counts per sample
    angles = [devices.quantise_angle(a * k * h + 0.5 * q, counts) for k in range(401)]
    rates = [devices.difference_rate(x, p, h) for x, p in zip(angles[1:], angles[:-1])]
    assert set(round(r * h / q) for r in rates) == {2, 3}        # whole counts per sample
    assert sum(rates) / len(rates) == pytest.approx(a, rel=1e-12)


def test_difference_of_a_sine_lags_half_a_step_with_sinc_amplitude():
    amp, w, h = 0.7, TWO_PI * 25.0, 1e-3
    x = w * h / 2
    gain = amp * w * math.sin(x) / x        # the amplitude: A w sinc(w h / 2)
    for k in range(1, 200):
        t = k * h
        got = devices.difference_rate(amp * math.sin(w * t), amp * math.sin(w * (t - h)), h)
        assert got == pytest.approx(gain * math.cos(w * (t - h / 2)), abs=1e-10 * amp * w)
    assert gain / (amp * w) == pytest.approx(1 - x * x / 6, rel=1e-4)   # below 1: the known first-order error


def test_lowpass_step_response_is_exact_at_the_samples():
    cutoff, h = 20.0, 1e-3
    alpha = devices.lowpass_alpha(cutoff, h)
    assert alpha == pytest.approx(1 - math.exp(-TWO_PI * cutoff * h), rel=1e-15)
    y = 0.0
    for k in range(1, 500):
        y = devices.lowpass(y, 1.0, alpha)
        assert y == pytest.approx(1 - math.exp(-TWO_PI * cutoff * k * h), rel=1e-14)
    assert devices.lowpass_alpha(0.0, h) == 1.0 and devices.lowpass(0.3, 2.0, 1.0) == 2.0


def test_the_lowpass_filters_the_difference_estimate_only():
    q, r = devices.encoder_sample((0.5, 1.0), (4.0, -2.0), (0.0, 0.0), (0.0, 0.0), 0.1, 0, "exact", 0.25)
    assert (q, r) == ((0.5, 1.0), (4.0, -2.0))
    q, r = devices.encoder_sample((0.5, 1.0), (4.0, -2.0), (0.0, 0.0), (1.0, 0.0), 0.1, 0, "difference", 0.25)
    assert q == (0.5, 1.0) and r == pytest.approx((1.0 + 0.25 * (5.0 - 1.0), 0.25 * 10.0), rel=1e-15)


def test_nyquist():
    assert devices.nyquist_refusal(500.0, 1e-3) is None
    why = devices.nyquist_refusal(500.5, 1e-3)
    assert "cutoff = 500.5 Hz" in why and "h_s = 0.001 s" in why and "500.0 Hz" in why


ENCODER_OK = dict(counts=0, rate="difference", cutoff=0.0, delay=0)


def _refusal(cls, **values):
    """What an instance of the device FMU class refuses with `values` set (its bounds, then its rules)."""
    slave = cls(instance_name="device")
    for name, value in values.items():
        setattr(slave, name, value)
    return slave.validate()


@pytest.mark.parametrize("name, value", [("counts", -1), ("cutoff", -0.5), ("delay", -2), ("rate", "smooth")])
def test_bad_encoder_parameters_are_refused_by_name(name, value):
    why = _refusal(Encoder, **dict(ENCODER_OK, **{name: value}))
    assert why.startswith("%s = %r" % (name, value)), why
    assert _refusal(Encoder, **ENCODER_OK) is None


def test_a_cutoff_needs_the_difference_estimate():
    why = devices.cutoff_refusal(10.0, "exact")
    assert why.startswith("cutoff = 10.0 Hz") and "rate = 'exact'" in why
    assert devices.cutoff_refusal(10.0, "difference") is None
    assert _refusal(Encoder, counts=0, rate="exact", cutoff=10.0, delay=0) == why


# --- the actuator -------------------------------------------------------------------------

def test_saturation_clips_and_says_so():
    assert devices.saturate(3.0, 2.0) == (2.0, True)
    assert devices.saturate(-3.0, 2.0) == (-2.0, True)
    assert devices.saturate(2.0, 2.0) == (2.0, False)      # at the limit is not clipped
    assert devices.saturate(-1.5, 2.0) == (-1.5, False)
    assert devices.saturate(1e9, 0.0) == (1e9, False)       # tau_max 0: no limit
    assert devices.actuator_command((0.5, -7.0), 2.0, 0) == ((0.5, -2.0), True)
    assert devices.actuator_command((0.5, -1.0), 2.0, 0) == ((0.5, -1.0), False)


@pytest.mark.parametrize("bits", [2, 3, 8])
def test_the_quantiser_has_2_to_the_bits_minus_1_levels_ending_at_tau_max(bits):
    tau_max = 3.0
    lsb = tau_max / (2 ** (bits - 1) - 1)
    sweep = [-tau_max + 2 * tau_max * i / 20000 for i in range(20001)]
    got = [devices.quantise_torque(u, bits, tau_max) for u in sweep]
    levels = sorted(set(got))
    assert len(levels) == 2 ** bits - 1
    assert levels[0] == -tau_max and levels[-1] == tau_max and 0.0 in levels
    assert levels == pytest.approx([lsb * n for n in range(-(2 ** (bits - 1) - 1), 2 ** (bits - 1))], rel=1e-15)
    assert all(abs(g - u) <= lsb / 2 * (1 + 1e-12) for g, u in zip(got, sweep))   # the nearest level
    assert devices.quantise_torque(1.234, 0, tau_max) == 1.234


def test_quantising_after_saturation_keeps_the_limit_a_level():
    refs, clipped = devices.actuator_command((5.0, 0.9, -0.4), 3.0, 2)
    assert refs == (3.0, 0.0, 0.0) and clipped
    refs, _ = devices.actuator_command((1.6, -1.6), 3.0, 2)
    assert refs == (3.0, -3.0)


def test_lag_step_response_is_exact_at_the_samples():
    tau_a, h = 5e-3, 1e-3
    y, worst = 0.0, 0.0
    for k in range(1, 200):
        y = devices.lag(y, 1.0, tau_a, h)
        want = 1 - math.exp(-k * h / tau_a)
        worst = max(worst, abs(y - want) / want)
    assert worst <= 1e-15
    assert devices.lag(0.3, 2.0, 0.0, h) == 2.0          # tau_a 0: no lag


def test_slew_ramp_has_slope_exactly_slew():
    slew = 1000.0
    y, path = 0.0, []
    for _ in range(50):
        y = devices.slew_limit(y, 10.0, slew, H2)
        path.append(y)
    step = slew * H2
    k_end = math.ceil(10.0 / step)
    assert path[:k_end - 1] == [step * (k + 1) for k in range(k_end - 1)]
    assert path[k_end - 1:] == [10.0] * (50 - k_end + 1)
    assert devices.slew_limit(0.0, -1e6, slew, H2) == -step
    assert devices.slew_limit(0.0, 1e6, 0.0, H2) == 1e6    # slew 0: no limit


def test_the_slew_limit_bounds_the_lagged_output():
    tau_a, slew, h = 2e-3, 50.0, 1e-3
    ys = [(0.0, 0.0)]
    for _ in range(100):
        ys.append(devices.actuator_step(ys[-1], (1.0, -0.01), tau_a, slew, h))
    for (a1, b1), (a2, b2) in zip(ys, ys[1:]):
        assert abs(a2 - a1) <= slew * h * (1 + 1e-15)
    # joint 1 rides the slew limit, joint 2 (a small step) the lag
    assert ys[5][0] == pytest.approx(5 * slew * h, rel=1e-14)
    assert ys[5][1] == pytest.approx(-0.01 * (1 - math.exp(-5 * h / tau_a)), rel=1e-14)


ACTUATOR_OK = dict(bits=0, tau_max=0.0, slew=0.0, tau_a=0.0, delay=0)


@pytest.mark.parametrize("name, value", [("tau_max", -1.0), ("bits", 1), ("bits", -3), ("slew", -0.1),
                                         ("tau_a", -1e-3), ("delay", -1)])
def test_bad_actuator_parameters_are_refused_by_name(name, value):
    params = dict(ACTUATOR_OK, tau_max=1.0)
    params[name] = value
    why = _refusal(Actuator, **params)
    assert why.startswith("%s = %r" % (name, value)), why
    assert _refusal(Actuator, **ACTUATOR_OK) is None


def test_bits_need_a_range():
    why = devices.bits_refusal(8, 0.0)
    assert why.startswith("bits = 8") and "tau_max > 0" in why
    assert devices.bits_refusal(8, 1.0) is None
    assert _refusal(Actuator, bits=8, tau_max=0.0) == why


# --- the delay line -----------------------------------------------------------------------

@pytest.mark.parametrize("delay", [0, 1, 3])
def test_the_delay_line_delays_by_whole_samples(delay):
    line = devices.delay_line("first", delay)
    outs = []
    for k in range(8):
        line, out = devices.delay_push(line, k)
        outs.append(out)
    assert outs == ["first"] * delay + list(range(8 - delay))
    assert len(line) == delay + 1
