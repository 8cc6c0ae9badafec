"""Pose references: rates against finite differences, unit quaternions, the phase ramp's smoothness,
the orientation error against scipy's rotation angle, refusals."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from harness.core import pose_signals, ur5_study
from harness.core.signals import SignalError

H = 1e-4


def _grid(stop=4.0):
    return np.arange(0.0, stop + H / 2, H)


def _central(y, h=H):
    """Central differences of rows y over a uniform grid (interior samples)."""
    return (y[2:] - y[:-2]) / (2.0 * h)


def test_circle_velocity_and_acceleration_are_the_derivatives_of_its_position():
    t = _grid()
    ref = pose_signals.reference(ur5_study.reference("tracking"), t)
    np.testing.assert_allclose(_central(ref.p), ref.v[1:-1], atol=2e-6)
    np.testing.assert_allclose(_central(ref.v), ref.a[1:-1], atol=2e-5)
    assert np.abs(ref.v).max() > 0.2 and np.abs(ref.a).max() > 0.5   # the derivatives are not trivially zero


def test_circle_stays_on_its_circle_in_the_tool_plane_and_the_orientation_is_unit_and_still():
    t = _grid()
    spec = ur5_study.reference("tracking")
    ref = pose_signals.reference(spec, t)
    center = np.array([spec["center_x"], spec["center_y"], spec["center_z"]])
    q = np.array([spec[k] for k in ("qw", "qx", "qy", "qz")])
    axis = Rotation.from_quat(q / np.linalg.norm(q), scalar_first=True).as_matrix()[:, 0]
    r = ref.p - center
    np.testing.assert_allclose(np.linalg.norm(r, axis=1), ur5_study.RADIUS, rtol=1e-12)
    np.testing.assert_allclose(r @ axis, 0.0, atol=1e-15)       # the tool axis is normal to the circle's plane
    np.testing.assert_allclose(np.linalg.norm(ref.q, axis=1), 1.0, rtol=1e-14)
    np.testing.assert_allclose(_central(ref.q), 0.0, atol=1e-12)
    assert not ref.w.any() and not ref.aw.any()


def test_the_phase_speed_ramps_in_with_continuous_velocity_and_acceleration():
    t = _grid(3.0)
    phi, dphi, ddphi = pose_signals.ramp_phase(t, period=2.0, ramp=1.0)
    w = 2 * math.pi / 2.0
    assert dphi[0] == 0.0 and ddphi[0] == 0.0
    np.testing.assert_allclose(dphi[t >= 1.0], w, rtol=1e-12)
    np.testing.assert_allclose(ddphi[t >= 1.0], 0.0, atol=1e-9)
    np.testing.assert_allclose(_central(phi), dphi[1:-1], atol=1e-7)
    np.testing.assert_allclose(_central(dphi), ddphi[1:-1], atol=1e-6)
    # no jump in the acceleration anywhere, the ramp's end included: its steps are bounded by the
    # jerk, w max b'' / ramp^2 = w 10 / sqrt(3) per second, times the step
    assert np.abs(np.diff(ddphi)).max() <= w * 10 / math.sqrt(3) * H * (1 + 1e-6)
    # the exact phase after the ramp: w (t - ramp / 2)
    np.testing.assert_allclose(phi[-1], w * (3.0 - 0.5), rtol=1e-12)


def test_a_set_point_is_constant_with_zero_rates():
    t = _grid(0.01)
    ref = pose_signals.reference(ur5_study.reference("regulation"), t)
    cols = ref.columns()
    assert [c for c in cols] == [name for name, _, _ in __import__(
        "controller_fmus.pose_references", fromlist=["SPATIAL_SIGNALS"]).SPATIAL_SIGNALS]
    assert (cols["x_ref"] == ur5_study.TARGET["x"]).all() and (cols["qw_ref"] == 1.0).all()
    for name in ("vx_ref", "az_ref", "wy_ref", "awz_ref"):
        assert not cols[name].any()


def test_orientation_error_is_the_rotation_angle_and_blind_to_the_quaternion_sign():
    rng = np.random.default_rng(3)
    a, b = Rotation.random(200, random_state=rng), Rotation.random(200, random_state=rng)
    qa, qb = a.as_quat(scalar_first=True), b.as_quat(scalar_first=True)
    angle = pose_signals.orientation_error(qa, qb)
    np.testing.assert_allclose(angle, (b.inv() * a).magnitude(), atol=1e-12)
    np.testing.assert_allclose(pose_signals.orientation_error(-qa, qb), angle, atol=1e-12)
    small = Rotation.from_rotvec([[1e-7, 0, 0]]) * a[:1]
    assert pose_signals.orientation_error(small.as_quat(scalar_first=True), qa[:1])[0] == pytest.approx(1e-7, rel=1e-6)


def test_refusals_name_the_problem():
    t = _grid(0.01)
    with pytest.raises(SignalError, match="norm 0"):
        pose_signals.reference(dict(ur5_study.reference("regulation"), qw=0.0), t)
    with pytest.raises(SignalError, match="planar reference"):
        pose_signals.reference({"type": "point", "x": 0.1, "y": 0.2}, t)
    with pytest.raises(SignalError, match="missing: z"):
        pose_signals.reference({"type": "pose", "x": 0.1, "y": 0.2, "qw": 1, "qx": 0, "qy": 0, "qz": 0}, t)


# --- problems relative to the start ---------------------------------------------------------

def _random_start(rng):
    q = rng.normal(size=4)
    return tuple(rng.normal(size=3)), tuple(q / np.linalg.norm(q))


def test_a_move_from_the_start_is_the_start_moved_and_turned_in_the_base_frame():
    rng = np.random.default_rng(7)
    for _ in range(50):
        p0, q0 = _random_start(rng)
        d, r = rng.normal(size=3) * 0.2, rng.normal(size=3) * 40.0
        spec = dict({"type": "pose_move"}, **dict(zip(("dx", "dy", "dz"), d)), **dict(zip(("rx", "ry", "rz"), r)))
        out = pose_signals.absolute(spec, lambda: (p0, q0))
        assert out["type"] == "pose"
        assert np.allclose([out[k] for k in "xyz"], np.add(p0, d), atol=1e-15)
        q = np.array([out[k] for k in ("qw", "qx", "qy", "qz")])
        # the turn that takes the start's orientation to the target's, in the base frame, is r
        turn = Rotation.from_quat(q, scalar_first=True) * Rotation.from_quat(q0, scalar_first=True).inv()
        assert np.allclose(turn.as_rotvec(degrees=True), r, atol=1e-9)
        assert np.dot(q, q0) >= 0.0    # on the start's side: the controllers turn the shorter way


def test_a_circle_from_the_start_begins_at_the_start_in_the_start_tool_plane():
    rng = np.random.default_rng(8)
    t = np.linspace(0.0, 3.0, 301)
    for _ in range(20):
        p0, q0 = _random_start(rng)
        spec = {"type": "pose_circle_start", "radius": 0.05, "period": 2.0, "ramp": 1.0,
                "phase": float(rng.uniform(-3, 3))}
        out = pose_signals.absolute(spec, lambda: (p0, q0))
        ref = pose_signals.reference(out, t)
        assert np.allclose(ref.p[0], p0, atol=1e-15)
        assert np.allclose(ref.q, q0, atol=1e-15)
        normal = Rotation.from_quat(q0, scalar_first=True).as_matrix()[:, 0]   # the tool's x
        assert np.allclose((ref.p - ref.p[0]) @ normal, 0.0, atol=1e-15)   # the plane normal to the tool's x
        assert np.allclose(np.linalg.norm(ref.p - [out[k] for k in ("center_x", "center_y", "center_z")], axis=1),
                           0.05, atol=1e-15)


def test_absolute_tables_stay_and_the_start_is_not_asked_for():
    def start():
        raise AssertionError("an absolute reference needs no start")

    spec = {"type": "pose", "x": 0.5, "y": 0.0, "z": 0.3, "qw": 1.0, "qx": 0.0, "qy": 0.0, "qz": 0.0}
    assert pose_signals.absolute(spec, start) is spec


def test_a_relative_table_with_a_bad_key_is_refused_in_one_line():
    with pytest.raises(SignalError, match=r"^\[reference\] unknown key\(s\) for type = \"pose_move\": x "):
        pose_signals.absolute({"type": "pose_move", "x": 1.0}, lambda: ((0, 0, 0), (1, 0, 0, 0)))
    with pytest.raises(SignalError, match=r"radius"):
        pose_signals.absolute({"type": "pose_circle_start", "period": 1.0}, lambda: ((0, 0, 0), (1, 0, 0, 0)))


def test_the_reach_check_refuses_the_first_point_beyond_the_sphere():
    t = np.linspace(0.0, 1.0, 11)
    ref = pose_signals.pose(t, (0.0, 0.0, 0.95), (1.0, 0.0, 0.0, 0.0))
    pose_signals.check_reach(ref, (0.0, 0.0, 0.1), 0.86, "the arm", t)    # 0.85 m: within
    with pytest.raises(SignalError, match=r"0\.85 m from the shoulder, beyond the arm's reach of 0\.84 m"):
        pose_signals.check_reach(ref, (0.0, 0.0, 0.1), 0.84, "the arm", t)
