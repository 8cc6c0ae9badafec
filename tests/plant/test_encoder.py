"""The Encoder FMUs through FMI (both versions): the staircase, the difference estimate and its
low-pass against closed forms, the delay in whole samples, sampled-data holding, refusals, FMU state."""

import math

import pytest

from support.device_slave import make, replay, step_refused

H2 = 2.0 ** -10     # a binary step, s: k h is exact
ANGLES, RATES = ("theta1", "theta2"), ("omega1", "omega2")
MEAS = tuple(n + "_meas" for n in ANGLES + RATES)


def _run(s, inputs, h=H2):
    """The outputs after initialization with inputs[0], then after doStep k ((k - 1) h, h) with inputs[k] set."""
    rows = [s.get(*MEAS)]
    for k in range(1, len(inputs)):
        s.set(**inputs[k])
        s.step((k - 1) * h, h)
        rows.append(s.get(*MEAS))
    assert s.errors() == []
    return rows


def _inputs(n, theta, omega=lambda k: (0.0, 0.0)):
    return [dict(zip(ANGLES + RATES, theta(k) + omega(k))) for k in range(n)]


def test_angles_follow_the_staircase(version, dirs):
    counts = 360
    q = 2 * math.pi / counts
    inputs = _inputs(40, lambda k: ((k + 0.5) * q, -(k + 0.25) * q), lambda k: (1.5 * k, -2.0))
    s = make(version, dirs, "Encoder", params=inputs[0], ints=dict(counts=counts))
    try:
        rows = _run(s, inputs)
    finally:
        s.close()
    assert rows[0] == [0.0, -q, 0.0, -2.0]
    for k in range(1, 40):
        assert rows[k] == [q * k, q * -(k + 1), 1.5 * k, -2.0], k    # exact rates pass through


def test_difference_estimate_of_a_ramp_is_its_slope(version, dirs):
    a1, a2 = 3.0, -0.75
    inputs = _inputs(60, lambda k: (0.25 + a1 * k * H2, a2 * k * H2), lambda k: (99.0, 99.0))
    s = make(version, dirs, "Encoder", strings=dict(rate="difference"), params=inputs[0])
    try:
        rows = _run(s, inputs)
    finally:
        s.close()
    assert rows[0][2:] == [0.0, 0.0] and rows[1][2:] == [0.0, 0.0]   # no earlier sample yet
    assert all(r[2:] == [a1, a2] for r in rows[2:])


def test_lowpass_step_response_of_the_estimate(version, dirs):
    a, cutoff = 2.0, 40.0
    inputs = _inputs(200, lambda k: (a * k * H2, 0.0))
    s = make(version, dirs, "Encoder", strings=dict(rate="difference"), params=dict(cutoff=cutoff, **inputs[0]))
    try:
        rows = _run(s, inputs)
    finally:
        s.close()
    # the raw estimate is a from the second doStep on: a unit step of the filter, one sample later
    assert rows[1][2] == 0.0
    for k in range(2, 200):
        assert rows[k][2] == pytest.approx(a * (1 - math.exp(-2 * math.pi * cutoff * (k - 1) * H2)), rel=1e-13)


@pytest.mark.parametrize("delay", [1, 3])
def test_outputs_are_delay_samples_old(version, dirs, delay):
    inputs = _inputs(20, lambda k: (0.1 * k, -0.2 * k), lambda k: (1.0 + k, -k))
    s = make(version, dirs, "Encoder", params=inputs[0], ints=dict(delay=delay))
    try:
        rows = _run(s, inputs)
    finally:
        s.close()
    undelayed = [[i["theta1"], i["theta2"], i["omega1"], i["omega2"]] for i in inputs]
    assert rows[:delay + 1] == [undelayed[0]] * (delay + 1)    # before enough samples: the first
    assert rows[delay + 1:] == undelayed[1:20 - delay]


def test_outputs_hold_between_samples(version, dirs):
    s = make(version, dirs, "Encoder")
    try:
        s.set(theta1=0.5, omega2=2.0)
        assert s.get(*MEAS) == [0.0] * 4
        s.step(0.0, H2)
        assert s.get(*MEAS) == [0.5, 0.0, 0.0, 2.0]
    finally:
        s.close()


def test_a_cutoff_above_half_the_sampling_rate_is_refused_at_the_step(version, dirs):
    s = make(version, dirs, "Encoder", strings=dict(rate="difference"), params=dict(cutoff=600.0))
    try:
        assert step_refused(s, 0.0, 1e-3)
        assert any("cutoff = 600.0 Hz" in m and "h_s = 0.001 s" in m and "500.0 Hz" in m for m in s.errors())
    finally:
        s.close()
    s = make(version, dirs, "Encoder", strings=dict(rate="difference"), params=dict(cutoff=600.0))
    try:
        s.step(0.0, 1e-4)        # 5 kHz sampling: fine
        assert s.errors() == []
    finally:
        s.close()


@pytest.mark.parametrize("params, ints, strings, named", [
    ({}, dict(counts=-1), {}, "counts = -1"),
    ({}, dict(delay=-2), {}, "delay = -2"),
    (dict(cutoff=-1.0), {}, dict(rate="difference"), "cutoff = -1.0"),
    (dict(cutoff=10.0), {}, {}, "cutoff = 10.0 Hz filters the difference estimate"),
])
def test_bad_parameters_are_refused_by_name(version, dirs, params, ints, strings, named):
    s = make(version, dirs, "Encoder", strings=strings, params=params, ints=ints)
    try:
        assert any(named in m for m in s.errors()), s.errors()
        assert step_refused(s, 0.0, 1e-3)
    finally:
        s.close()


def test_encoder3_measures_three_joints(version, dirs):
    counts = 1024
    q = 2 * math.pi / counts
    s = make(version, dirs, "Encoder3", params=dict(theta3=5.5 * q, omega3=-4.0), ints=dict(counts=counts))
    try:
        assert s.get("theta3_meas", "omega3_meas") == [5 * q, -4.0]
        s.set(theta1=-0.5 * q, theta3=7.2 * q)
        s.step(0.0, H2)
        assert s.get("theta1_meas", "theta2_meas", "theta3_meas") == [-q, 0.0, 7 * q]
    finally:
        s.close()


def test_state_replays_ring_buffer_and_filter(version, dirs):
    inputs = _inputs(60, lambda k: (math.sin(0.3 * k), math.cos(0.2 * k)))
    s = make(version, dirs, "Encoder", strings=dict(rate="difference"), params=dict(cutoff=100.0, **inputs[0]),
             ints=dict(counts=2000, delay=2))
    try:
        _run(s, inputs[:30])

        def rest():
            rows = []
            for k in range(30, 60):
                s.set(**inputs[k])
                s.step((k - 1) * H2, H2)
                rows.append(s.get(*MEAS))
            return rows

        first, again = replay(s, rest)
        assert s.errors() == []
    finally:
        s.close()
    assert again == first and len({tuple(r) for r in first}) > 20


@pytest.mark.parametrize("ident", ["Encoder", "Encoder3"])
def test_model_description_minima_and_choices(version, dirs, ident):
    from harness.cosim.model_info import parameters

    p = parameters(dirs[version] / (ident + ".fmu"))
    assert (p["counts"].type, p["counts"].minimum, p["delay"].minimum) == ("Integer", 0, 0)
    assert (p["cutoff"].minimum, p["rate"].choices, p["rate"].start) == (0.0, ("exact", "difference"), "exact")
