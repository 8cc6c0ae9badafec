"""The spatial runs' time-series figures (harness.report.pose_figures): the errors against the known
distance and angle of a synthetic reference, the pose figure's log axes, the six torques."""

import numpy as np
import pytest

from harness.core.series import RunData
from harness.report import pose_figures
from support import ur5_table


@pytest.fixture(scope="module")
def table():
    return ur5_table.table(stop=2.0)


def _run(controller, table, status="ok", envelope=None):
    return RunData("tracking/ideal/" + controller, {"problem": "tracking", "variant": "ideal",
                                                    "controller": controller},
                   {"status": status, "reason": "" if status == "ok" else "diverged", "kpis": {}},
                   timeseries=table, envelope=envelope, scenario={"plant": {"model": "ur5"}})


def _envelope(table):
    """Window statistics of a table's six torques and of ||u||_inf, windows of 10 rows."""
    idx = np.arange(0, len(table["time"]), 10)
    env = {"time": table["time"][idx]}
    uinf = np.max([np.abs(table["tau%d" % j]) for j in range(1, 7)], axis=0)
    for name, a in [("tau%d" % j, table["tau%d" % j]) for j in range(1, 7)] + [("uinf", uinf)]:
        env[name + "_min"] = np.minimum.reduceat(a, idx)
        env[name + "_max"] = np.maximum.reduceat(a, idx)
        env[name + "_mean"] = np.add.reduceat(a, idx) / np.diff(np.append(idx, len(a)))
    return env


def test_the_errors_drawn_are_the_references_distance_and_angle(tmp_path, table, monkeypatch):
    """The error panels show |p - p_d| [mm] and the angle [deg] the synthetic reference was built with."""
    drawn_errors = []
    real = pose_figures.save

    def spy(fig, path):
        drawn_errors.append([fig.axes[k].lines[0].get_ydata() for k in (3, 4)])
        real(fig, path)

    monkeypatch.setattr(pose_figures, "save", spy)
    flipped = dict(table, **{c: -table[c] for c in ("qw", "qx", "qy", "qz")})   # the same rotations
    for ts in (table, flipped):
        pose_figures.fig_pose([_run("cv_smc", ts)], "t", tmp_path / "p.png")
    t = table["time"]
    for position, angle in drawn_errors:
        np.testing.assert_allclose(position, 1e3 * (0.02 * np.exp(-2 * t) + 1e-4), rtol=1e-9)
        np.testing.assert_allclose(angle, 5 * np.exp(-2 * t) + 0.01, rtol=1e-9)


def test_the_pose_figure_has_log_error_axes(tmp_path, table, drawn, png_ok):
    failed = {k: v.copy() for k, v in table.items()}
    failed["x"][300:] = np.nan
    runs = [_run("cv_smc", table, envelope=_envelope(table)), _run("rv_smc", failed, "failed")]
    out = pose_figures.fig_pose(runs, "tracking, ideal", tmp_path / "pose.png")
    png_ok(out)
    (fig,) = drawn
    assert fig["yscales"] == ["linear"] * 3 + ["log"] * 3   # x, y, z; position, orientation error, effort
    assert any("FAILED" in t for t in fig["texts"])   # the failed run is drawn and named
    no_pose = {k: v for k, v in table.items() if not k.startswith("q")}
    assert pose_figures.fig_pose([_run("cv_smc", no_pose)], "t", tmp_path / "none.png") is None
    assert not (tmp_path / "none.png").exists()


def test_the_torques_from_the_envelope_or_the_stored_samples(tmp_path, table, drawn, png_ok):
    runs = [_run("cv_smc", table, envelope=_envelope(table)), _run("rv_smc", table)]   # the second: samples
    png_ok(pose_figures.fig_torques(runs, "tracking, ideal", tmp_path / "tau.png"))
    assert drawn[0]["yscales"] == ["symlog"] * 6
    no_tau = {k: v for k, v in table.items() if not k.startswith("tau")}
    assert pose_figures.fig_torques([_run("cv_smc", no_tau)], "t", tmp_path / "none.png") is None


def test_the_effort_covers_all_six_joints(tmp_path, table, monkeypatch):
    """||u||_inf from the envelope where it has the six torques, else from the stored samples of all six
    (an envelope of the first three joints would miss the wrists)."""
    peaks = []
    real = pose_figures.save

    def spy(fig, path):
        peaks.append(np.nanmax(fig.axes[5].lines[0].get_ydata()))
        real(fig, path)

    monkeypatch.setattr(pose_figures, "save", spy)
    full = _envelope(table)
    three = {k: v for k, v in full.items() if not k.startswith(("tau4", "tau5", "tau6", "uinf"))}
    uinf3 = np.max([np.abs(table["tau%d" % j]) for j in (1, 2, 3)], axis=0)
    three.update(uinf_mean=uinf3[::10], uinf_max=uinf3[::10])
    for env in (full, three):
        pose_figures.fig_pose([_run("cv_smc", table, envelope=env)], "t", tmp_path / "p.png")
    peak6 = np.max(np.abs([table["tau%d" % j] for j in range(1, 7)]))
    assert peaks[0] == pytest.approx(np.max(full["uinf_mean"])) and peaks[1] == pytest.approx(peak6)
    assert peak6 > 1.5 * np.max(uinf3)   # the wrist torques matter here
