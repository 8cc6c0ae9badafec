"""The UR5's closed loop through its FMUs (Ur5.fmu with QuatSmc.fmu or RvSmc6.fmu), short runs of
the study's ideal cells: the issue's targets, the time series' columns, the pose KPIs against an
independent computation, both FMI versions bit for bit, and the refusals of what the loop cannot do."""

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from harness.core import closed_loop, run, ur5_study
from plant_fmu import spatial as chain
from plant_fmu.ur5_model import ur5

CONTROLLERS = ur5_study.CONTROLLERS


@pytest.fixture(scope="module", autouse=True)
def both_versions_built(fmu_dir, fmu3_dir):
    """fmus/ and fmus/fmi3/ built and current."""


@pytest.fixture(scope="module")
def regulation(tmp_path_factory):
    """{controller: (kpis.json, table)} of spatial/regulation/ideal/<controller>, 2 s."""
    out = {}
    for c in CONTROLLERS:
        result = run.execute(run.Prepared("spatial/regulation/ideal/%s" % c), tmp_path_factory.mktemp(c))
        out[c] = (result.report, result.series)
    return out


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_regulation_reaches_the_set_point_within_1_mm_and_half_a_degree(regulation, controller):
    report, _ = regulation[controller]
    assert report["status"] == "ok", report.get("reason")
    k = report["kpis"]
    assert k["final_error"] < 1e-3 and k["final_angle"] < 0.5, (k["final_error"], k["final_angle"])
    assert k["max_error"] == pytest.approx(0.3017, abs=1e-3) and k["max_angle"] == pytest.approx(90.0, abs=0.01)


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_tracking_rms_errors_after_the_transient_are_under_2_mm_and_1_degree(controller, tmp_path):
    prepared = run.Prepared("spatial/tracking/ideal/%s" % controller, ["simulation.stop=2.5"])
    report = run.execute(prepared, tmp_path).report
    assert report["status"] == "ok", report.get("reason")
    k = report["kpis"]
    assert k["rms_error_after_transient"] < 2e-3 and k["rms_angle_after_transient"] < 1.0, k


def test_the_time_series_has_the_pose_its_reference_and_the_joint_origins(regulation):
    _, table = regulation["cv_smc"]
    for name in (["theta%d" % i for i in range(1, 7)] + ["omega%d" % i for i in range(1, 7)]
                 + ["tau%d" % i for i in range(1, 7)] + list("xyz") + ["qw", "qx", "qy", "qz"]
                 + ["x_ref", "y_ref", "z_ref", "qw_ref", "qx_ref", "qy_ref", "qz_ref"]
                 + ["joint%d_%s" % (i, c) for i in range(1, 7) for c in "xyz"]):
        assert name in table and np.isfinite(table[name]).all(), name
    # the plant's pose outputs are its model's forward kinematics of its joint outputs
    arm, k = ur5(), len(table["time"]) // 2
    q = tuple(float(table["theta%d" % i][k]) for i in range(1, 7))
    p, quat = chain.tcp_pose(arm, q)
    assert [table[c][k] for c in "xyz"] == pytest.approx(p, abs=1e-12)
    origins = chain.frames(arm, q)
    assert [table["joint6_%s" % c][k] for c in "xyz"] == pytest.approx(origins[5][0], abs=1e-12)


def test_the_pose_kpis_follow_from_the_time_series(regulation):
    report, table = regulation["rv_smc"]
    t = table["time"]
    ep = np.linalg.norm(np.column_stack([table[c] - table[c + "_ref"] for c in "xyz"]), axis=1)
    rot = Rotation.from_quat(np.column_stack([table["q" + c] for c in "wxyz"]), scalar_first=True)
    ref = Rotation.from_quat(np.column_stack([table["q%s_ref" % c] for c in "wxyz"]), scalar_first=True)
    angle = np.degrees((ref.inv() * rot).magnitude())
    k = report["kpis"]
    assert k["final_error"] == pytest.approx(ep[-1], abs=1e-15)
    assert k["max_angle"] == pytest.approx(angle.max(), rel=1e-9)
    after = t >= 0.5 - 1e-12
    assert k["rms_angle_after_transient"] == pytest.approx(np.sqrt(np.mean(angle[after] ** 2)), rel=1e-9)
    settled = np.flatnonzero((ep > 6e-3) | (angle > 1.8))   # 2 % of the move, 0.30 m and 90 degrees
    assert k["settling_time"] == pytest.approx(t[settled[-1] + 1], abs=1e-12)
    assert k["max_uinf"] == pytest.approx(max(np.abs(table["tau%d" % i]).max() for i in range(1, 7)))


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_fmi_3_runs_equal_fmi_2_runs_bit_for_bit(controller):
    pair = {}
    for fmi in (2, 3):
        prepared = run.Prepared("spatial/regulation/disturbance/%s" % controller,
                                ["simulation.stop=0.05", "simulation.fmi=%d" % fmi])
        pair[fmi] = run.simulate(prepared)[0]
    assert pair[2].status == pair[3].status == "ok"
    assert pair[2].columns == pair[3].columns and pair[2].record.tobytes() == pair[3].record.tobytes()


def test_a_run_writes_kpis_json_with_the_pose_kpis(regulation):
    report, _ = regulation["cv_smc"]
    from harness.core import pose_kpis
    assert list(report["kpis"]) == list(pose_kpis.NAMES) + ["limit_time", "limit_joint"]   # the limits' after
    json.dumps(report["kpis"], allow_nan=False)


def test_the_loop_with_signal_fmus_takes_the_pose_trajectory_fmu():
    prepared = run.Prepared("spatial/regulation/ideal/cv_smc", ["simulation.stop=0.01"])
    trajectory = prepared.diagram("fmus").components[-1]
    assert trajectory.path.name == closed_loop.POSE_TRAJECTORY_FMU
    assert trajectory.parameters == dict(shape="pose", x=0.626, y=0.309, z=0.513, qw=1.0, qx=0.0, qy=0.0, qz=0.0)


def test_the_loop_with_signal_fmus_refuses_noise_in_one_line():
    prepared = run.Prepared("spatial/regulation/noise/cv_smc", ["simulation.stop=0.01"])
    with pytest.raises(closed_loop.LoopError, match="^\\[noise\\] cannot be expressed with FMUs for a 6-link arm"):
        prepared.diagram("fmus")
