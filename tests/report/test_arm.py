"""The arm drawn (harness.report.arm): joint positions against the textbook kinematics and a real
3-link run, the snapshot figure, the GIF's frames, and `run --animate` from a user's folder."""

import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from harness.core import run
from harness.report import arm

L2, L3 = (0.1, 0.2), (0.1, 0.1, 0.1)   # the plants' default link lengths [m]


def cli(cwd, *args):
    return subprocess.run([sys.executable, "-m", "harness", *map(str, args)], cwd=cwd, capture_output=True,
                          text=True, timeout=300, check=False)


def synthetic(lengths, stop=1.0, step=1e-3):
    """A table of a made-up motion [rad, s], x, y from the textbook sums and a fixed reference [m]."""
    t = np.arange(0.0, stop + step / 2, step)
    table = {"time": t}
    phi = np.zeros_like(t)
    x, y = np.zeros_like(t), np.zeros_like(t)
    for i, li in enumerate(lengths, 1):
        table[f"theta{i}"] = 0.3 * i + np.sin((i + 1) * t)
        phi = phi + table[f"theta{i}"]
        x, y = x + li * np.cos(phi), y + li * np.sin(phi)
    table.update(x=x, y=y, x_ref=np.full_like(t, x[-1]), y_ref=np.full_like(t, y[-1]))
    return table


@pytest.fixture(scope="module")
def run3(fmu_dir):
    """A real 50 ms 3-link tracking run's full-rate table."""
    prepared = run.Prepared("thesis/tracking/ideal/cv_smc", ["plant.links=3", "controller.d_null=1.0",
                                                             "simulation.stop=0.05"])
    result, table = run.simulate(prepared)
    assert result.status == "ok" and arm.plant_lengths(prepared.scenario["plant"]) == list(L3)
    return table


def gif_frames(path):
    """(frame count, frame duration [ms], size [px]) of a GIF, read back with PIL."""
    with Image.open(path) as im:
        assert im.format == "GIF"
        return im.n_frames, im.info.get("duration"), im.size


def test_two_links_are_the_textbook_kinematics():
    q1, q2 = np.linspace(-3, 3, 50), np.linspace(2, -1, 50)
    z = arm.joint_positions([q1, q2], L2)
    assert z.shape == (3, 50) and np.all(z[0] == 0)
    np.testing.assert_allclose(z[1], L2[0] * np.cos(q1) + 1j * L2[0] * np.sin(q1), atol=1e-15)
    np.testing.assert_allclose(z[2].real, L2[0] * np.cos(q1) + L2[1] * np.cos(q1 + q2), atol=1e-15)
    np.testing.assert_allclose(z[2].imag, L2[0] * np.sin(q1) + L2[1] * np.sin(q1 + q2), atol=1e-15)


def test_angles_are_relative_and_scalars_give_one_row():
    # stretched along +y after a quarter turn of joint 1; then joint 3 folds the last link back
    z = arm.joint_positions([np.pi / 2, 0.0, np.pi], L3)
    np.testing.assert_allclose(z[:, 0], [0, 0.1j, 0.2j, 0.1j], atol=1e-15)
    for wrong in (np.zeros((2, 4)), np.zeros((3, 4))):   # angles of 2 joints for 3 links, and 3 for 2
        with pytest.raises(ValueError, match="joint angles but"):
            arm.joint_positions(wrong, L3 if len(wrong) == 2 else L2)


def test_the_tcp_is_the_plants_x_y_in_a_real_3_link_run(run3):
    z = arm.joint_positions([run3[f"theta{i}"] for i in (1, 2, 3)], L3)
    assert z.shape == (4, len(run3["time"])) and np.ptp(run3["theta3"]) > 1e-3   # the arm moved
    np.testing.assert_allclose(z[-1].real, run3["x"], atol=1e-14)
    np.testing.assert_allclose(z[-1].imag, run3["y"], atol=1e-14)
    assert arm.joint_count(run3) == 3


@pytest.mark.parametrize("lengths", [L2, L3], ids=["2 links", "3 links"])
def test_snapshots_write_a_png(tmp_path, lengths):
    table = synthetic(lengths)
    out = arm.fig_snapshots(tmp_path / "snap.png", [("cv_smc", table), ("another", table)], lengths,
                            title="arm")
    with Image.open(out) as im:
        assert im.format == "PNG" and im.size[0] > im.size[1]   # two panels side by side
    arm.fig_snapshots(tmp_path / "at.png", [("rv_smc", table)], lengths, instants=[0.0, 0.37, 1.0])
    assert (tmp_path / "at.png").stat().st_size > 0


def test_snapshots_of_a_real_3_link_run(tmp_path, run3):
    assert arm.fig_snapshots(tmp_path / "r3.png", [("cv_smc", run3)], L3).is_file()


def test_animation_frames_follow_fps_and_duration(tmp_path, monkeypatch):
    table = synthetic(L3)   # 1 s
    assert arm.animate(tmp_path / "a.gif", table, L3, fps=10) == 11   # real time: 0, 0.1, ..., 1 s
    assert gif_frames(tmp_path / "a.gif") == (11, 100, (400, 400))
    assert arm.animate(tmp_path / "b.gif", table, L3, fps=10, duration=2.0) == 20   # slowed down
    assert gif_frames(tmp_path / "b.gif")[0] == 20
    monkeypatch.setattr(arm, "MAX_FRAMES", 7)
    assert arm.animate(tmp_path / "c.gif", table, L3, fps=10) == 7   # capped: the run plays faster
    assert gif_frames(tmp_path / "c.gif")[0] == 7


def test_animation_of_a_real_run_and_refusals(tmp_path, run3):
    assert arm.animate(tmp_path / "r3.gif", run3, L3, fps=100) == 6   # 50 ms at 100 frames/s
    assert gif_frames(tmp_path / "r3.gif")[0] == 6
    no_angles = {k: v for k, v in run3.items() if not k.startswith("theta")}
    with pytest.raises(ValueError, match="no joint angle columns"):
        arm.animate(tmp_path / "x.gif", no_angles, L3)
    with pytest.raises(ValueError, match="3 joints but 2 link lengths"):
        arm.animate(tmp_path / "x.gif", run3, L2)
    assert not (tmp_path / "x.gif").exists()


def test_run_animate_writes_a_gif_relative_to_the_current_folder(fmu_dir, tmp_path):
    res = cli(tmp_path, "run", "thesis/tracking/ideal/cv_smc", "--set", "plant.links=3", "--set",
              "controller.d_null=1.0", "--set", "simulation.stop=0.2", "--out", "r", "--animate", "anim/arm.gif")
    assert res.returncode == 0, res.stderr
    gif = tmp_path / "anim" / "arm.gif"
    assert str(gif) in res.stdout
    assert gif_frames(gif)[0] == 6   # 0.2 s at 25 frames/s


def test_run_animate_refuses_another_suffix_in_one_line(fmu_dir, tmp_path):
    res = cli(tmp_path, "run", "thesis/regulation/ideal/pid", "--out", "r", "--animate", "out.png")
    assert res.returncode == 2
    assert res.stderr.strip().count("\n") == 0 and res.stderr.startswith("error: --animate out.png")
    assert "Traceback" not in res.stderr + res.stdout
    assert not (tmp_path / "r").exists() and not (tmp_path / "out.png").exists()   # refused before running


def test_a_failed_run_still_animates_what_ran(fmu_dir, tmp_path):
    res = cli(tmp_path, "run", "thesis/regulation/ideal/pid", "--out", "r", "--set", "controller.Kp1=1e200",
              "--set", "simulation.stop=0.05", "--animate", "failed.gif")
    assert res.returncode == 1 and "FAILED" in res.stderr
    assert gif_frames(tmp_path / "failed.gif")[0] >= 1
