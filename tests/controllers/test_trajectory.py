"""The Trajectory FMU through FMI against the harness's own (numpy, scipy) references."""

import math

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from support.fmu_slave import Slave
from harness.core import signals
from controller_fmus import references

REF = ("x_ref", "y_ref", "vx_ref", "vy_ref", "ax_ref", "ay_ref")
H = 1e-2
N = 300


def _trajectory(fmu_dir, shape, t0=0.0, **params):
    strings = {"shape": shape}
    if "table_file" in params:
        strings["table_file"] = params.pop("table_file")
    s = Slave(fmu_dir, "Trajectory", strings=strings, params=params, initialize=False)
    return s


def _run(fmu_dir, shape, n=N, **params):
    """Outputs after initialization and after each of n steps of H, with any error messages."""
    s = _trajectory(fmu_dir, shape, **params)
    try:
        s.fmu.exitInitializationMode()
        rows = [s.get(*REF)]
        for k in range(n):
            s.step(k * H, H)
            rows.append(s.get(*REF))
        return np.array(rows), s.errors()
    finally:
        s.close()


def _harness(spec, t):
    ref = signals.reference(spec, t)
    return np.column_stack([ref.x, ref.y, ref.vx, ref.vy, ref.ax, ref.ay])


T = H * np.arange(N + 1)


def test_thesis_tracking_equals_the_harness_reference(fmu_dir):
    got, errors = _run(fmu_dir, "thesis_tracking")
    assert errors == []
    assert np.max(np.abs(got - _harness({"type": "thesis_tracking"}, T))) < 1e-14  # round-off: t + h vs (k + 1) h


def test_circle_equals_the_harness_reference(fmu_dir):
    spec = dict(center_x=0.12, center_y=0.05, radius=0.04, period=1.3, phase=0.7)
    got, errors = _run(fmu_dir, "circle", **spec)
    assert errors == []
    assert np.max(np.abs(got - _harness(dict(spec, type="circle"), T))) < 1e-14  # round-off: t + h vs (k + 1) h


def test_point_is_constant_with_zero_derivatives(fmu_dir):
    got, _ = _run(fmu_dir, "point", n=3, x=0.13, y=-0.07)
    assert (got == [0.13, -0.07, 0, 0, 0, 0]).all()


def test_table_file_is_scipy_not_a_knot_spline(fmu_dir, tmp_path):
    rng = np.random.default_rng(3)
    tt = np.concatenate([[0.0], np.cumsum(rng.uniform(0.05, 0.4, 20))])
    x, y = 0.15 + 0.02 * rng.standard_normal(tt.size), 0.1 + 0.02 * rng.standard_normal(tt.size)
    path = tmp_path / "ref.csv"
    path.write_text("t,x,y\n" + "".join("%r,%r,%r\n" % row for row in zip(tt.tolist(), x.tolist(), y.tolist())))
    n = int(tt[-1] / H)
    got, errors = _run(fmu_dir, "table", n=n, table_file=str(path))
    assert errors == []
    t = H * np.arange(n + 1)
    sx, sy = CubicSpline(tt, x), CubicSpline(tt, y)
    want = np.column_stack([sx(t), sy(t), sx(t, 1), sy(t, 1), sx(t, 2), sy(t, 2)])
    err = np.abs(got - want).max(axis=0)
    assert err[:2].max() < 1e-14 and err[2:4].max() < 1e-12 and err[4:].max() < 1e-10
    # and the harness's csv reference reads the same table the same way
    assert np.max(np.abs(got - _harness({"type": "csv", "path": str(path)}, t))) < 1e-10


def test_shipped_table_samples_the_thesis_trajectory(fmu_dir):
    t, x, y = references.read_table(references.__file__.replace("references.py", "reference_table.csv"))
    assert t == [round(0.1 * k, 10) for k in range(76)]
    truth = _harness({"type": "thesis_tracking"}, np.array(t))
    assert np.array_equal(np.column_stack([x, y]), truth[:, :2])
    got, errors = _run(fmu_dir, "table", n=750)   # empty table_file: the shipped table
    assert errors == []
    exact = _harness({"type": "thesis_tracking"}, H * np.arange(751))
    assert np.abs(got[:, :2] - exact[:, :2]).max() < 2e-5   # a 0.1 s spline of a 7.5 s period


def test_time_outside_the_table_is_a_clear_error(fmu_dir, tmp_path):
    path = tmp_path / "short.csv"
    path.write_text("t,x,y\n0,0.1,0.1\n0.01,0.11,0.1\n0.02,0.12,0.1\n0.03,0.13,0.1\n")
    s = _trajectory(fmu_dir, "table", table_file=str(path))
    try:
        s.fmu.exitInitializationMode()
        s.step(0.0, 0.02)
        with pytest.raises(Exception):
            s.step(0.02, 0.02)
        (message,) = s.errors()
        assert "t = 0.04 s is outside the reference table" in message and "[0, 0.03]" in message
        assert s.get("x_ref")[0] == pytest.approx(0.12)   # the last good sample is kept
    finally:
        s.close()


@pytest.mark.parametrize("content, phrase", [
    ("t,x\n0,1\n", "header must be 't,x,y'"),
    ("t,x,y\n0,0.1,0.1\n0.1,0.1,nan\n0.2,0,0\n0.3,0,0\n", "line 3: need 3 finite numbers"),
    ("t,x,y\n0,0.1,0.1\n0,0.1,0.1\n0.2,0,0\n0.3,0,0\n", "line 3: time is not strictly increasing"),
    ("t,x,y\n0,0.1,0.1\n0.1,0.1,0.1\n", "needs at least 4 rows, got 2"),
])
def test_bad_table_fails_initialization_naming_the_problem(fmu_dir, tmp_path, content, phrase):
    path = tmp_path / "bad.csv"
    path.write_text(content)
    s = _trajectory(fmu_dir, "table", table_file=str(path))
    try:
        with pytest.raises(Exception):
            s.fmu.exitInitializationMode()
            s.step(0.0, H)
        assert any(phrase in m and str(path) in m for m in s.errors()), s.errors()
    finally:
        s.close()


def test_missing_table_file_names_it(fmu_dir, tmp_path):
    s = _trajectory(fmu_dir, "table", table_file=str(tmp_path / "nowhere.csv"))
    try:
        with pytest.raises(Exception):
            s.fmu.exitInitializationMode()
            s.step(0.0, H)
        assert any("cannot read reference table" in m and "nowhere.csv" in m for m in s.errors())
    finally:
        s.close()


def test_start_time_is_the_first_sample(fmu_dir):
    s = Slave(fmu_dir, "Trajectory", start_time=2.0)
    try:
        assert s.get(*REF) == list(references.thesis_tracking(2.0))
        s.step(2.0, 0.25)
        assert s.get(*REF) == list(references.thesis_tracking(2.25))
    finally:
        s.close()


def test_references_table_matches_scipy_directly():
    rng = np.random.default_rng(11)
    for n in (4, 5, 9, 60):
        t = np.cumsum(rng.uniform(0.01, 0.5, n))
        x = rng.standard_normal(n)
        table = references.Table(t, x, x[::-1])
        s = CubicSpline(t, x)
        q = np.linspace(t[0], t[-1], 401)
        got = np.array([table(v) for v in q])
        assert np.abs(got[:, 0] - s(q)).max() < 1e-13
        assert np.abs(got[:, 2] - s(q, 1)).max() < 1e-11 * max(1, np.abs(s(q, 1)).max())
        assert np.abs(got[:, 4] - s(q, 2)).max() < 1e-9 * max(1, np.abs(s(q, 2)).max())
    assert math.isfinite(table(t[-1])[0])


def test_outputs_follow_the_parameters_during_initialization(fmu_dir):
    s = _trajectory(fmu_dir, "circle", center_x=0.1, center_y=0.0, radius=0.05, period=2.0)
    try:
        assert s.get("x_ref", "y_ref", "vy_ref") == pytest.approx([0.15, 0.0, 0.05 * math.pi], abs=1e-15)
        s.fmu.setString([s.vr["shape"]], ["point"])
        s.set(x=0.2, y=0.05)
        assert s.get(*REF) == [0.2, 0.05, 0.0, 0.0, 0.0, 0.0]
        s.fmu.exitInitializationMode()
        assert s.get(*REF) == [0.2, 0.05, 0.0, 0.0, 0.0, 0.0]
    finally:
        s.close()
