"""The spatial arm drawn in 3-D (harness.report.arm3d): its polyline and tool frame against the physics
module's kinematics, the snapshot figure's artists, the GIF's frames and cap, and `run --animate`'s
dispatch of a spatial table."""

from types import SimpleNamespace

import numpy as np
import pytest
from PIL import Image

from harness import cli
from harness.core import arms
from harness.report import arm, arm3d
from plant_fmu import quaternion, spatial
from plant_fmu.ur5_model import UR5
from support import rotations, ur5_table


@pytest.fixture(scope="module")
def table():
    return ur5_table.table(stop=2.0)


@pytest.fixture
def figures(monkeypatch):
    """Per saved figure: its 3-D axes' snapshot polylines, arrows (quiver collections) and texts."""
    saved = []
    real = arm3d.save

    def spy(fig, path):
        saved.append([{"snapshots": [ln for ln in ax.lines if ln.get_gid() == arm3d.SNAPSHOT_GID],
                       "arrows": [c.get_gid() for c in ax.collections], "texts": [t.get_text() for t in ax.texts],
                       "box": (ax.get_xlim(), ax.get_ylim(), ax.get_zlim())} for ax in fig.axes])
        real(fig, path)

    monkeypatch.setattr(arm3d, "save", spy)
    return saved


def gif_frames(path):
    with Image.open(path) as im:
        assert im.format == "GIF"
        return im.n_frames, im.size


def test_the_polyline_is_the_base_the_joint_origins_and_the_tool_point(table):
    ok, t, pts = arm3d.polyline(table)
    assert ok.all() and pts.shape == (len(t), 8, 3) and arm3d.joint_count(table) == 6
    for row in (0, 137, len(t) - 1):
        q = tuple(table["theta%d" % i][row] for i in range(1, 7))
        frames = spatial.frames(UR5, q)
        expected = [(0.0, 0.0, 0.0)] + [origin for origin, _ in frames[:6]] + [frames[-1][0]]
        np.testing.assert_allclose(pts[row], expected, atol=1e-12)


def test_the_tool_axes_are_the_quaternions_rotation(table):
    rot = arm3d.rotation(*(table[c] for c in ("qw", "qx", "qy", "qz")))
    for row in (0, 250, 500):
        q = tuple(table[c][row] for c in ("qw", "qx", "qy", "qz"))
        np.testing.assert_allclose(rot[row], quaternion.to_matrix(q), atol=1e-12)
        # column k is the tool's k-th axis: q rotating the unit vector e_k
        np.testing.assert_allclose(rot[row][:, 2], rotations.rotate(q, (0.0, 0.0, 1.0)), atol=1e-12)
    # a quaternion not quite unit (a table rounded to 17 digits, say) is normalised first
    np.testing.assert_allclose(arm3d.rotation(*(2 * table[c] for c in ("qw", "qx", "qy", "qz"))), rot, atol=1e-12)


def test_snapshots_draw_five_arms_with_their_tool_frames(tmp_path, table, figures):
    out = arm3d.fig_snapshots(tmp_path / "s.png", [("cv_smc", table), ("rv_smc", table)], title="t")
    assert out.stat().st_size > 20_000
    with Image.open(out) as im:
        assert im.size[0] > im.size[1]   # two panels side by side
    (panels,) = figures
    assert len(panels) == 2
    for p in panels:
        assert len(p["snapshots"]) == arm.SNAPSHOTS
        assert p["arrows"].count(arm3d.TOOL_AXIS_GID) == 3 * arm.SNAPSHOTS   # three tool axes per snapshot
        assert p["arrows"].count(arm3d.REFERENCE_AXIS_GID) == 3   # and the reference frame at the last
        assert [s for s in p["texts"]] == [" %.3g s" % v for v in np.linspace(0, 2, arm.SNAPSHOTS)]
        spans = [hi - lo for lo, hi in p["box"]]
        assert max(spans) - min(spans) < 1e-12   # equal scaling
    # the last snapshot is the darkest: the run's colour itself
    first, last = (np.mean(p.get_color()) for p in (panels[0]["snapshots"][0], panels[0]["snapshots"][-1]))
    assert last < first


def test_snapshots_at_given_times_and_of_a_diverged_run(tmp_path, table, figures):
    diverged = {k: v.copy() for k, v in table.items()}
    for k in ("x", "joint3_z"):
        diverged[k][300:] = np.inf if k == "x" else np.nan
    arm3d.fig_snapshots(tmp_path / "d.png", [("rv_smc", diverged)], instants=[0.0, 0.5, 1.9])
    (panel,) = figures[0]
    assert len(panel["snapshots"]) == 3
    assert panel["texts"][-1] == " %.3g s" % diverged["time"][299]   # the last finite row
    assert (tmp_path / "d.png").stat().st_size > 0


def test_a_table_without_a_spatial_arm_is_refused(tmp_path, table):
    planar = {k: table[k] for k in ("time", "theta1", "theta2", "x", "y", "x_ref", "y_ref")}
    assert arm3d.missing_columns(planar) and arm3d.joint_count(planar) == 0 and not arm3d.missing_columns(table)
    with pytest.raises(ValueError, match="no joint origins"):
        arm3d.fig_snapshots(tmp_path / "x.png", [("cv_smc", planar)])
    empty = {k: v[:0] for k, v in table.items()}
    with pytest.raises(ValueError, match="nothing to animate"):
        arm3d.animate(tmp_path / "x.gif", empty)
    assert not list(tmp_path.iterdir())


def test_animation_frames_follow_fps_and_the_cap(tmp_path, table, monkeypatch):
    assert arm3d.animate(tmp_path / "a.gif", table, fps=5) == 11   # 2 s at 5 frames/s: 0, 0.2, ..., 2 s
    assert gif_frames(tmp_path / "a.gif") == (11, (400, 400))
    monkeypatch.setattr(arm, "MAX_FRAMES", 4)
    assert arm3d.animate(tmp_path / "b.gif", table, fps=25) == 4   # capped: the run plays faster
    assert gif_frames(tmp_path / "b.gif")[0] == 4


def test_run_animate_draws_a_spatial_table_in_3d(tmp_path, table, capsys):
    short = {k: v[:101] for k, v in table.items()}   # 0.4 s
    scenario = {"plant": {"model": "ur5"}}   # no link lengths: the 3-D path
    prepared = SimpleNamespace(scenario=scenario, arm=arms.describe(scenario))
    gif = tmp_path / "ur5.gif"
    cli._write_animation(gif, short, prepared, "ur5/tracking")
    assert gif_frames(gif)[0] == 11   # 0.4 s at 25 frames/s
    assert "animation: 11 frames -> %s" % gif in capsys.readouterr().out
    with pytest.raises(cli.UsageError, match="--animate .*nothing to animate"):
        cli._write_animation(tmp_path / "e.gif", {k: v[:0] for k, v in table.items()}, prepared, "x")
