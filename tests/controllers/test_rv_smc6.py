"""The RvSmc6 FMU's guard and its closed loop on the UR5 model (the FMU's interface, outputs,
FMU state and bad parameters are tested beside QuatSmc's, in test_quat_smc.py).

The wrist singularity (theta5 = 0: joints 4 and 6 aligned) is guarded, finite and flagged,
in the law and through the FMU; in a monolithic loop (tests/support/spatial_loop.py) a start
350 degrees from the target turns 10 degrees, and the regulation and tracking targets of
docs/models.md hold.
"""

import math

import pytest

from controller_fmus import laws, laws_spatial, pose_references
from plant_fmu import quaternion as qt
from plant_fmu import spatial, ur5_model
from support import spatial_loop as sl
from support.fmu_slave import Slave

MEASURED = tuple("theta%d" % i for i in range(1, 7)) + tuple("omega%d" % i for i in range(1, 7))
REF = tuple(name for name, _, _ in pose_references.SPATIAL_SIGNALS)
WRIST_SINGULAR = (0.3, -1.2, 1.4, -1.7, 0.0, 0.4)


def _reference_near(q, shift=(0.02, -0.01, 0.03)):
    p, tool = spatial.tcp_pose(ur5_model.UR5, q)
    return qt.add(p, shift) + (0.1, 0.0, -0.1) + (0.0,) * 3 + qt.mul(qt.exp((0.1, 0.0, 0.05)), tool) + (0.0,) * 6


def test_the_wrist_singularity_is_guarded_finite_and_flagged():
    w = (0.1, -0.2, 0.1, 0.3, 0.2, -0.1)
    tau, _, _, flags = laws_spatial.rv_smc6(ur5_model.UR5, sl.RV_GAINS, WRIST_SINGULAR, w,
                                            pose_references.PoseReference.of(_reference_near(WRIST_SINGULAR)), None)
    assert flags == laws.GUARD_JACOBIAN and all(math.isfinite(v) for v in tau)
    _, _, _, flags = laws_spatial.rv_smc6(ur5_model.UR5, sl.RV_GAINS, sl.POSE, w,
                                          pose_references.PoseReference.of(_reference_near(sl.POSE)), None)
    assert flags == 0


def test_the_fmu_flags_the_singularity_once(fmu_dir):
    values = dict(zip(MEASURED + REF, WRIST_SINGULAR + (0.0,) * 6 + _reference_near(WRIST_SINGULAR)))
    s = Slave(fmu_dir, "RvSmc6", None, None, values)
    try:
        for k in range(3):
            s.step(k * sl.H)
            assert s.singular()
        assert all(math.isfinite(v) for v in s.get(*("tau%d" % i for i in range(1, 7))))
        assert len([m for m in s.warnings() if "singular is true" in m and "theta5 = 0.0 rad" in m]) == 1
        assert s.errors() == []
    finally:
        s.close()


def test_a_start_350_degrees_from_the_target_turns_10_degrees():
    p, tool = spatial.tcp_pose(ur5_model.UR5, sl.POSE)
    target = qt.mul(qt.from_axis_angle((0.0, 0.6, 0.8), math.radians(-350.0)), tool)
    rows, _ = sl.run(laws_spatial.rv_smc6, sl.RV_GAINS, pose_references.hold(p, target), 0.4, h=1e-3)
    turned = max(sl.angle_between(r[3], tool) for r in rows)
    assert math.degrees(turned) < 11.0
    assert math.degrees(rows[-1][2]) < 1.0


@pytest.mark.parametrize("h", (1e-3, 1e-4))     # the UR5 campaign's controller step, and the thesis's
def test_regulation_and_tracking_targets(h):
    # docs/models.md, "The 6-joint RV-SMC": regulation within 1 mm and 0.5 deg; tracking RMS < 2 mm, < 1 deg
    final_p, final_o, rms_p, rms_o, guarded = sl.short_targets(laws_spatial.rv_smc6, sl.RV_GAINS, h)
    assert final_p < 1e-3 and final_o < 0.5
    assert rms_p < 2e-3 and rms_o < 1.0
    assert not guarded


def test_the_reference_quaternions_sign_changes_nothing_in_the_loop():
    p, tool = spatial.tcp_pose(ur5_model.UR5, sl.POSE)
    target = qt.mul(qt.exp((0.1, -0.2, 0.15)), tool)
    runs = [sl.run(laws_spatial.rv_smc6, sl.RV_GAINS, pose_references.hold(qt.add(p, (0.01, 0.0, 0.0)), q_d), 0.05)[0]
            for q_d in (target, tuple(-c for c in target))]
    assert [r[4] for r in runs[0]] == [r[4] for r in runs[1]]
    assert runs[0][0][5] == -runs[1][0][5]          # s follows the sign of eta
