"""The Actuator FMUs through FMI (both versions): the lag's step response, the slew ramp, saturation
and its flag, the quantiser's levels, the delay in whole steps, refusals, FMU state."""

import math

import pytest

from support.device_slave import boolean, make, replay, step_refused

H = 1e-3
H2 = 2.0 ** -10     # a binary step, s: sums of slew h are exact
TAUS = ("tau1", "tau2")


def _run(s, commands, h=H):
    """The torques and `saturated` after initialization, then after doStep k ((k - 1) h, h) with
    commands[k] set (commands[0] in initialization)."""
    rows = [(s.get(*TAUS), boolean(s, "saturated"))]
    for k in range(1, len(commands)):
        s.set(**dict(zip(("tau_cmd1", "tau_cmd2"), commands[k])))
        s.step((k - 1) * h, h)
        rows.append((s.get(*TAUS), boolean(s, "saturated")))
    assert s.errors() == []
    return rows


def test_lag_step_response_is_exact_at_the_samples(version, dirs):
    tau_a = 5e-3
    s = make(version, dirs, "Actuator", params=dict(tau_a=tau_a))
    try:
        rows = _run(s, [(0.0, 0.0)] + [(1.0, -2.0)] * 300)
    finally:
        s.close()
    assert rows[0] == ([0.0, 0.0], False)
    worst = 0.0
    for k in range(1, 301):
        want = 1 - math.exp(-k * H / tau_a)
        (y1, y2), _ = rows[k]
        worst = max(worst, abs(y1 - want) / want, abs(y2 + 2 * want) / (2 * want))
    assert worst <= 1e-15


def test_slew_ramp_has_slope_exactly_slew(version, dirs):
    slew = 1000.0
    s = make(version, dirs, "Actuator", params=dict(slew=slew))
    try:
        rows = _run(s, [(0.0, 0.0)] + [(20.0, -0.5)] * 30, h=H2)
    finally:
        s.close()
    step = slew * H2
    ramp = [y for (y, _), _ in rows]
    k_end = math.ceil(20.0 / step)
    assert ramp == [step * k for k in range(k_end)] + [20.0] * (31 - k_end)
    assert [y for (_, y), _ in rows][1:] == [-0.5] * 30        # a step within slew h: taken at once


def test_saturation_clips_and_flags_it(version, dirs):
    s = make(version, dirs, "Actuator", params=dict(tau_max=2.0, tau_cmd1=3.0))
    try:
        rows = _run(s, [(3.0, 0.0), (1.0, -1.5), (1.0, -2.5), (2.0, -2.0)])
    finally:
        s.close()
    assert rows == [([2.0, 0.0], True), ([1.0, -1.5], False), ([1.0, -2.0], True), ([2.0, -2.0], False)]


def test_quantised_commands_take_the_levels(version, dirs):
    s = make(version, dirs, "Actuator", params=dict(tau_max=3.0), ints=dict(bits=3))
    try:
        sweep = [(-3.0 + 0.05 * i, 3.0 - 0.05 * i) for i in range(121)]
        rows = _run(s, [(0.0, 0.0)] + sweep)
    finally:
        s.close()
    got = {y for (pair, _) in rows for y in pair}
    assert got == {-3.0, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0}      # 2^3 - 1 levels, step 3 / 3
    for (u1, _), ((y1, _), _) in zip(sweep, rows[1:]):
        assert abs(y1 - u1) <= 0.5 + 1e-12


@pytest.mark.parametrize("delay", [1, 4])
def test_commands_are_delayed_by_whole_steps(version, dirs, delay):
    commands = [(0.5 * k, -float(k)) for k in range(20)]
    s = make(version, dirs, "Actuator", ints=dict(delay=delay))
    try:
        rows = _run(s, commands)
    finally:
        s.close()
    torques = [y for y, _ in rows]
    assert torques[:delay + 1] == [[0.0, 0.0]] * (delay + 1)     # before enough steps: the first command
    assert torques[delay + 1:] == [list(c) for c in commands[1:20 - delay]]


@pytest.mark.parametrize("params, ints, named", [
    (dict(tau_max=-1.0), {}, "tau_max = -1.0"),
    (dict(tau_max=1.0), dict(bits=1), "bits = 1"),
    ({}, dict(bits=8), "bits = 8 quantises over plus/minus tau_max"),
    (dict(slew=-5.0), {}, "slew = -5.0"),
    (dict(tau_a=-1e-3), {}, "tau_a = -0.001"),
    ({}, dict(delay=-1), "delay = -1"),
])
def test_bad_parameters_are_refused_by_name(version, dirs, params, ints, named):
    s = make(version, dirs, "Actuator", params=params, ints=ints)
    try:
        assert any(named in m for m in s.errors()), s.errors()
        assert step_refused(s, 0.0, H)
    finally:
        s.close()


def test_actuator3_drives_three_joints(version, dirs):
    s = make(version, dirs, "Actuator3", params=dict(tau_max=1.0, tau_cmd3=-4.0))
    try:
        assert s.get("tau1", "tau2", "tau3") == [0.0, 0.0, -1.0] and boolean(s, "saturated")
        s.set(tau_cmd1=0.25, tau_cmd3=0.5)
        s.step(0.0, H)
        assert s.get("tau1", "tau2", "tau3") == [0.25, 0.0, 0.5] and not boolean(s, "saturated")
    finally:
        s.close()


def test_state_replays_delay_line_and_torques(version, dirs):
    commands = [(5 * math.sin(0.3 * k), 3 * math.cos(0.2 * k)) for k in range(60)]
    s = make(version, dirs, "Actuator", params=dict(tau_max=4.0, slew=2000.0, tau_a=3e-3),
             ints=dict(bits=10, delay=3))
    try:
        _run(s, commands[:30])

        def rest():
            out = []
            for k in range(30, 60):
                s.set(tau_cmd1=commands[k][0], tau_cmd2=commands[k][1])
                s.step((k - 1) * H, H)
                out.append((s.get(*TAUS), boolean(s, "saturated")))
            return out

        first, again = replay(s, rest)
        assert s.errors() == []
    finally:
        s.close()
    assert again == first and any(sat for _, sat in first) and not all(sat for _, sat in first)


@pytest.mark.parametrize("ident", ["Actuator", "Actuator3"])
def test_model_description_minima(version, dirs, ident):
    from harness.cosim.model_info import parameters

    p = parameters(dirs[version] / (ident + ".fmu"))
    assert {n: p[n].minimum for n in ("tau_max", "bits", "slew", "tau_a", "delay")} == dict(
        tau_max=0.0, bits=0, slew=0.0, tau_a=0.0, delay=0)
    assert p["bits"].type == "Integer" and all(p[n].start == 0 for n in p)
