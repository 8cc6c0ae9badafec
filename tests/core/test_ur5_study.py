"""The UR5 study's matrix: its cells, and its references reachable by the arm (a numeric inverse
kinematics on the plant's own model, plant_fmu.spatial), near the wrist singularity without crossing it."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from harness.core import pose_signals, scenario as scn, ur5_study
from plant_fmu import spatial as chain
from controller_fmus.laws import RHO_MIN
from plant_fmu.ur5_model import ur5

ARM = ur5()


def _pose(q):
    p, quat = chain.tcp_pose(ARM, tuple(q))
    return np.array(p), Rotation.from_quat(quat, scalar_first=True)


def _ik(p, rot, q):
    """Newton on the pose error with the geometric Jacobian, from q: the joint angles, or None."""
    q = np.array(q, float)
    for _ in range(30):
        p_q, r_q = _pose(q)
        err = np.r_[p - p_q, (rot * r_q.inv()).as_rotvec()]
        if np.linalg.norm(err) < 1e-11:
            return q
        q = q + np.linalg.solve(np.array(chain.jacobian(ARM, tuple(q))), err)
    return None


def test_the_matrix_has_20_cells_that_differ_as_the_variants_say():
    names = ur5_study.names()
    assert len(names) == 20 == len(set(names))
    ideal = ur5_study.scenario("regulation", "ideal", "cv_smc")
    assert ideal["plant"]["model"] == "ur5" and ideal["reference"]["type"] == "pose"
    assert ur5_study.scenario("regulation", "uncertainty", "rv_smc")["plant"]["payload"] == 2.0
    dist = ur5_study.scenario("tracking", "disturbance", "cv_smc")["disturbance"]
    limits = (150.0, 150.0, 150.0, 28.0, 28.0, 28.0)
    assert [abs(dist["tau%d" % i]) / limits[i - 1] for i in range(1, 7)] == pytest.approx([0.1] * 6)
    noise = ur5_study.scenario("tracking", "noise", "rv_smc")["noise"]
    assert sorted(k for k in noise if k != "seed") == ["theta%d_deg" % i for i in range(1, 7)]
    other = ur5_study.scenario("tracking", "initial", "cv_smc")["plant"]
    assert [other["theta%d_0" % i] for i in range(1, 7)] == list(ur5_study.OTHER_START["tracking"])
    assert scn.load("spatial/tracking/initial/cv_smc")[0] == ur5_study.scenario("tracking", "initial", "cv_smc")
    with pytest.raises(scn.ScenarioError, match="controller in {cv_smc, rv_smc}"):
        scn.load("spatial/tracking/ideal/pid")


def test_the_set_point_is_0_3_m_and_90_degrees_away_and_reachable_off_singularities():
    p0, r0 = _pose(ur5_study.START["regulation"])
    t = ur5_study.TARGET
    p, rot = np.array([t["x"], t["y"], t["z"]]), Rotation.from_quat([t[k] for k in ("qw", "qx", "qy", "qz")],
                                                                    scalar_first=True)
    assert np.linalg.norm(p - p0) == pytest.approx(0.3, abs=0.005)
    assert math.degrees((rot * r0.inv()).magnitude()) == pytest.approx(90.0, abs=1e-6)
    q = ur5_study.START["regulation"]
    for s in np.linspace(0.1, 1.0, 10):   # along the straight line and the shorter rotation
        q = _ik(p0 + s * (p - p0), Rotation.from_rotvec(s * (rot * r0.inv()).as_rotvec()) * r0, q)
        assert q is not None
        assert abs(math.sin(q[4])) > 0.5 and abs(math.sin(q[2])) > 0.5   # wrist and elbow far from singular
    for start in (ur5_study.START["regulation"], ur5_study.OTHER_START["regulation"]):
        assert abs(math.sin(start[4])) > 0.5 and abs(math.sin(start[2])) > 0.5


def test_the_circle_starts_at_the_start_pose_and_passes_near_the_wrist_singularity_without_crossing_it():
    t = np.linspace(0.0, ur5_study.RAMP + ur5_study.PERIOD, 241)
    ref = pose_signals.reference(ur5_study.reference("tracking"), t)
    rot = Rotation.from_quat(ref.q[0], scalar_first=True)
    p0, r0 = _pose(ur5_study.START["tracking"])
    assert np.linalg.norm(ref.p[0] - p0) < 1e-4 and math.degrees((rot * r0.inv()).magnitude()) < 0.01
    q, sin5, rho = ur5_study.START["tracking"], [], []
    for p in ref.p:
        q = _ik(p, rot, q)
        assert q is not None
        sin5.append(math.sin(q[4]))
        s = np.linalg.svd(np.array(chain.jacobian(ARM, tuple(q))), compute_uv=False)
        rho.append(s[-1] / s[0])
    sin5 = np.array(sin5)
    assert (sin5 < 0).all()                                  # theta5 keeps its sign: no crossing
    assert np.abs(sin5).min() == pytest.approx(ur5_study.TRACKING_MIN_SIN5, abs=2e-3)
    assert RHO_MIN < min(rho) < 1.5 * RHO_MIN                # near the controllers' guard, not past it
