"""The PoseTrajectory FMU through FMI (2.0 and 3.0) against the harness's numpy/scipy pose references."""

import numpy as np
import pytest

from support.fmu3_slave import Slave3
from support.fmu_slave import Slave
from controller_fmus import pose_references
from harness.core import pose_signals

NAMES = [name for name, _, _ in pose_references.SPATIAL_SIGNALS]
H = 1e-2
N = 250
T = H * np.arange(N + 1)
Q = (0.6473, -0.1577, -0.0114, 0.7456)     # not quite unit: both sides normalize it
SPECS = {
    "pose": dict(type="pose", x=0.5, y=-0.2, z=0.31, qw=Q[0], qx=Q[1], qy=Q[2], qz=Q[3]),
    "pose_circle": dict(type="pose_circle", center_x=0.2825, center_y=0.2051, center_z=0.2411, radius=0.1,
                        period=1.7, ramp=0.8, phase=0.4, qw=Q[0], qx=Q[1], qy=Q[2], qz=Q[3]),
}


def _slave(fmi, dirs, shape, params, **kwargs):
    cls = Slave if fmi == 2 else Slave3
    return cls(dirs[fmi], "PoseTrajectory", strings={"shape": shape}, params=params, **kwargs)


def _run(fmi, dirs, spec, n=N):
    params = {k: v for k, v in spec.items() if k != "type"}
    s = _slave(fmi, dirs, spec["type"], params)
    try:
        rows = [s.get(*NAMES)]
        for k in range(n):
            s.step(k * H, H)
            rows.append(s.get(*NAMES))
        return np.array(rows), s.errors()
    finally:
        s.close()


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("shape", list(SPECS))
def test_outputs_equal_the_harness_pose_reference(fmi, shape, dirs):
    got, errors = _run(fmi, dirs, SPECS[shape])
    assert errors == []
    cols = pose_signals.reference(SPECS[shape], T).columns()
    want = np.column_stack([cols[n] for n in NAMES])
    assert np.max(np.abs(got - want)) < 1e-14   # round-off: t + h vs (k + 1) h, math vs numpy
    if shape == "pose_circle":
        assert np.ptp(got[:, 0:3], axis=0).max() > 0.05   # it moves


def test_rates_are_the_derivatives_of_the_pose(dirs):
    """Central differences of the FMU's own position and velocity give its velocity and acceleration,
    across the end of the ramp too (the quintic smoothstep: continuous to the acceleration)."""
    got, _ = _run(2, dirs, SPECS["pose_circle"])
    p, v, a = got[:, 0:3], got[:, 3:6], got[:, 6:9]
    dv = (p[2:] - p[:-2]) / (2 * H)
    da = (v[2:] - v[:-2]) / (2 * H)
    # O(h^2) truncation: |p'''| h^2 / 6 with |p'''| <= r w^3 (1 + ...) ~ 5 m/s3 here
    assert np.max(np.abs(dv - v[1:-1])) < 1e-3 and np.max(np.abs(da - a[1:-1])) < 1e-2
    assert np.max(np.abs(a)) > 0.5   # the comparison can tell


def test_start_time_is_the_first_sample(fmu_dir):
    spec = SPECS["pose_circle"]
    params = {k: v for k, v in spec.items() if k != "type"}
    s = Slave(fmu_dir, "PoseTrajectory", strings={"shape": "pose_circle"}, params=params, start_time=0.6)
    try:
        for t in (0.6, 0.85):
            want = pose_signals.reference(spec, np.array([t])).columns()
            assert np.max(np.abs(np.array(s.get(*NAMES)) - [want[n][0] for n in NAMES])) < 1e-15
            s.step(t, 0.25)
    finally:
        s.close()


@pytest.mark.parametrize("shape, params, phrase", [
    ("pose", dict(qw=0.0, qx=0.0, qy=0.0, qz=0.0), "qw, qx, qy, qz = 0.0, 0.0, 0.0, 0.0 is no rotation"),
    ("pose_circle", dict(radius=-0.1), "radius = -0.1 m must not be negative"),
    ("pose_circle", dict(period=0.0), "period = 0.0 s must be positive"),
    ("pose_circle", dict(ramp=-1.0), "ramp = -1.0 s must not be negative"),
])
def test_bad_parameters_fail_initialization_in_one_line(fmu_dir, shape, params, phrase):
    s = Slave(fmu_dir, "PoseTrajectory", strings={"shape": shape}, params=params, initialize=False)
    try:
        with pytest.raises(Exception):
            s.fmu.exitInitializationMode()
            s.step(0.0, H)
        assert any(phrase in m and "\n" not in m for m in s.errors()), s.errors()
    finally:
        s.close()


def test_pointwise_shapes_equal_the_harness_arrays():
    """The plain-Python shapes themselves, on a fine grid across the ramp's end."""
    t = np.linspace(0.0, 3.0, 3001)
    for spec in SPECS.values():
        q = np.array(Q) / np.linalg.norm(Q)
        if spec["type"] == "pose":
            fn = pose_references.pose((spec["x"], spec["y"], spec["z"]), tuple(q))
        else:
            fn = pose_references.pose_circle((spec["center_x"], spec["center_y"], spec["center_z"]), spec["radius"],
                                             tuple(q), spec["period"], spec["ramp"], spec["phase"])
        cols = pose_signals.reference(spec, t).columns()
        got = np.array([fn(x) for x in t])
        assert np.max(np.abs(got - np.column_stack([cols[n] for n in NAMES]))) < 1e-14
