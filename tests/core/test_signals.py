"""Injected signals: references and their derivatives, disturbances, sensor noise."""

import math

import numpy as np
import pytest

from harness.core import signals

T = np.linspace(0.0, 7.5, 75001)


def central(f, t, dt=1e-5):
    return (f(t + dt) - f(t - dt)) / (2 * dt)


@pytest.mark.parametrize("make", [
    lambda t: signals.thesis_tracking(t),
    lambda t: signals.circle(t, 0.05, 0.1, 0.08, 2.0, 0.3),
])
def test_reference_derivatives_match_finite_differences(make):
    t = np.linspace(0.1, 7.4, 500)
    ref = make(t)
    for pos, vel, acc in (("x", "vx", "ax"), ("y", "vy", "ay")):
        fd_v = central(lambda s: getattr(make(s), pos), t)
        fd_a = central(lambda s: getattr(make(s), vel), t)
        assert np.max(np.abs(fd_v - getattr(ref, vel))) < 1e-8
        assert np.max(np.abs(fd_a - getattr(ref, acc))) < 1e-7


def test_thesis_tracking_stand_in_follows_its_formula():
    ref = signals.thesis_tracking(T)
    r = np.hypot(ref.x, ref.y)
    k = int(np.argmax(r))
    assert T[k] == pytest.approx(4.7, abs=1e-4) and r[k] == pytest.approx(0.29, abs=1e-12)
    assert r.min() == pytest.approx(0.15, abs=1e-3)
    phi0 = math.atan2(ref.y[0], ref.x[0])
    assert phi0 == pytest.approx(math.atan2(0.2, 0.1), abs=1e-12)
    signals.check_reachable(ref, (0.1, 0.2), T)  # inside the 0.1 .. 0.3 m annulus


def test_unreachable_reference_is_refused_with_time_and_radius():
    ref = signals.point(T[:10], 0.31, 0.0)
    with pytest.raises(signals.SignalError, match=r"\|p\| = 0.31 m at t = 0 s"):
        signals.check_reachable(ref, (0.1, 0.2), T[:10])
    with pytest.raises(signals.SignalError, match="annulus"):
        signals.check_reachable(signals.point(T[:10], 0.05, 0.0), (0.1, 0.2), T[:10])


def test_the_reach_of_a_chain_is_its_annulus():
    assert signals.reach((0.1, 0.2)) == pytest.approx((0.1, 0.3), abs=1e-15)
    assert signals.reach((0.1, 0.1, 0.1)) == pytest.approx((0.0, 0.3), abs=1e-15)  # reaches its base
    assert signals.reach((0.1, 0.5, 0.1)) == pytest.approx((0.3, 0.7), abs=1e-15)
    # brute force: the TCP radii of a grid of poses span the annulus
    q = np.linspace(-np.pi, np.pi, 61)
    q2, q3 = np.meshgrid(q, q)
    for lengths in ((0.1, 0.1, 0.1), (0.1, 0.5, 0.1)):
        r = np.abs(lengths[0] + lengths[1] * np.exp(1j * q2) + lengths[2] * np.exp(1j * (q2 + q3)))
        lo, hi = signals.reach(lengths)
        assert r.min() >= lo - 1e-12 and r.max() <= hi + 1e-12
        assert r.min() == pytest.approx(lo, abs=2e-3) and r.max() == pytest.approx(hi, abs=1e-12)
    with pytest.raises(signals.SignalError, match=r"l1 = 0.1 m, l2 = 0.1 m, l3 = 0.1 m\): \|p\| = 0.31 m"):
        signals.check_reachable(signals.point(T[:10], 0.31, 0.0), (0.1, 0.1, 0.1), T[:10])
    signals.check_reachable(signals.point(T[:10], 0.0, 0.0), (0.1, 0.1, 0.1), T[:10])  # the base itself


def test_disturbances_of_three_joints_extend_those_of_two():
    t = np.linspace(0.0, 1.0, 1001)
    for spec in ({"type": "none"}, {"type": "constant", "tau1": 0.5, "tau2": -0.5, "tau3": 0.25},
                 {"type": "step", "tau1": 2.0, "tau3": 1.0, "time": 0.5},
                 {"type": "sine", "tau2": 1.0, "tau3": 0.5, "frequency": 2.0},
                 {"type": "white", "std1": 0.2, "std2": 0.1, "std3": 0.3, "seed": 7}):
        two = signals.disturbance({k: v for k, v in spec.items() if not k.endswith("3")}, t, 0)
        three = signals.disturbance(spec, t, 0, links=3)
        assert len(two) == 2 and len(three) == 3
        # joints 1 and 2 see the same samples whether or not the arm has a third
        assert all(np.array_equal(a, b) for a, b in zip(two, three)), spec
        value = spec.get("tau3", 0.0)
        if spec["type"] == "constant":
            assert (three[2] == value).all()
        if spec["type"] == "white":
            assert three[2].std() == pytest.approx(0.3, rel=0.1)
            assert abs(np.corrcoef(three[0], three[2])[0, 1]) < 0.1


def test_csv_table_spline_is_c2_and_exact_on_a_cubic(tmp_path):
    tt = np.linspace(0.0, 1.0, 21)
    path = tmp_path / "ref.csv"
    rows = ["%r,%r,%r" % (a, b, c) for a, b, c in zip(tt.tolist(), (0.1 + tt ** 3).tolist(), (0.2 - tt ** 2).tolist())]
    path.write_text("t,x,y\n" + "\n".join(rows) + "\n")
    t = np.linspace(0.0, 1.0, 1001)
    ref = signals.table(t, path)
    # a not-a-knot cubic spline reproduces a cubic exactly, with its derivatives
    assert np.allclose(ref.x, 0.1 + t ** 3, atol=1e-12)
    assert np.allclose(ref.vx, 3 * t ** 2, atol=1e-10)
    assert np.allclose(ref.ax, 6 * t, atol=1e-8)
    assert np.allclose(ref.ay, -2.0, atol=1e-8)


def test_disturbances():
    t = np.linspace(0.0, 1.0, 1001)
    d1, d2 = signals.disturbance({"type": "constant", "tau1": 0.5, "tau2": -0.5}, t, 0)
    assert (d1 == 0.5).all() and (d2 == -0.5).all()
    d1, _ = signals.disturbance({"type": "step", "tau1": 2.0, "time": 0.5}, t, 0)
    assert (d1[t < 0.5 - 1e-9] == 0).all() and (d1[t >= 0.5] == 2.0).all()
    d1, d2 = signals.disturbance({"type": "sine", "tau1": 1.0, "tau2": 0.5, "frequency": 2.0}, t, 0)
    assert np.allclose(d1, np.sin(4 * np.pi * t)) and np.allclose(d2, 0.5 * np.sin(4 * np.pi * t))
    w = {"type": "white", "std1": 0.2, "std2": 0.0, "seed": 7}
    a1, a2 = signals.disturbance(w, np.linspace(0, 1, 200001), 0)
    assert a1.std() == pytest.approx(0.2, rel=0.01) and abs(a1.mean()) < 0.002 and (a2 == 0).all()
    b1, _ = signals.disturbance(w, np.linspace(0, 1, 200001), 0)
    assert (a1 == b1).all()
    with pytest.raises(signals.SignalError, match="unknown key"):
        signals.disturbance({"type": "constant", "amplitude": 1}, t, 0)
    with pytest.raises(signals.SignalError, match="is not one of"):
        signals.disturbance({"type": "ramp"}, t, 0)


def test_sensor_noise_units_seeds_and_streams():
    t = np.zeros(400000)
    deg = signals.sensor_noise({"seed": 3, "theta1_deg": 0.0286}, t, 0)
    rad = signals.sensor_noise({"seed": 3, "theta1": math.radians(0.0286)}, t, 0)
    assert set(deg) == {"theta1"}
    assert np.array_equal(deg["theta1"], rad["theta1"])
    assert deg["theta1"].std() == pytest.approx(math.radians(0.0286), rel=0.01)
    both = signals.sensor_noise({"seed": 3, "theta1_deg": 0.0286, "theta2_deg": 0.0286}, t, 0)
    assert np.array_equal(both["theta1"], deg["theta1"])       # adding a channel changes no other
    assert not np.array_equal(both["theta1"], both["theta2"])  # channels are independent
    other = signals.sensor_noise({"seed": 4, "theta1_deg": 0.0286}, t, 0)
    assert not np.array_equal(other["theta1"], deg["theta1"])
    with pytest.raises(signals.SignalError, match="not both"):
        signals.sensor_noise({"theta1": 0.1, "theta1_deg": 1.0}, t, 0)
    with pytest.raises(signals.SignalError, match="unknown key"):
        signals.sensor_noise({"x": 0.1}, t, 0)
