"""Chain arms in the study: `[plant] arm` and `[plant] urdf` through run, a scenario file and a
campaign; the problems relative to the home against the chain's own kinematics; the reach bound;
the joint limits; the hardware presets with the arm's effort limits; the arms matrix."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from harness.core import arms, arms_study, run, scenario as scn
from harness.fmus import arm_tables, build
from plant_fmu import chain_table, spatial

ROOT = Path(__file__).resolve().parents[2]


def _link(name, mass=1.0):
    return ('<link name="%s"><inertial><origin xyz="0 0 0.1" rpy="0 0 0"/><mass value="%r"/>'
            '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.005"/></inertial></link>' % (name, mass))


def _joint(name, parent, child, kind="revolute", axis="0 0 1", xyz="0 0 0.2", extra=""):
    limit = '<limit lower="-3" upper="3" velocity="3" effort="50"/>' if kind in ("revolute", "prismatic") else ""
    return ('<joint name="%s" type="%s"><parent link="%s"/><child link="%s"/><origin xyz="%s" rpy="0 0 0"/>'
            '<axis xyz="%s"/>%s%s</joint>' % (name, kind, parent, child, xyz, axis, limit, extra))


def urdf_text(joints, robot="three"):
    """A serial arm: base, then one link per joint, each 0.2 m along z of the last."""
    links = ["base"] + ["l%d" % i for i in range(1, len(joints) + 1)]
    body = [_link("base")] + [_link(l) for l in links[1:]]
    for i, (kind, axis, extra) in enumerate(joints):
        body.append(_joint("j%d" % (i + 1), links[i], links[i + 1], kind, axis, extra=extra))
    return '<?xml version="1.0"?><robot name="%s">%s</robot>' % (robot, "".join(body))


THREE = [("revolute", "0 0 1", ""), ("revolute", "0 1 0", ""), ("revolute", "0 1 0", "")]


def write_scenario(folder, plant, controller="cv_smc", reference=None, extra=""):
    folder.mkdir(parents=True, exist_ok=True)
    lines = ["[simulation]", "stop = 0.01", "step = 1e-3", "[plant]"]
    lines += ["%s = %s" % (k, json.dumps(v) if not isinstance(v, dict) else
                           "{%s}" % ", ".join("%s = %r" % kv for kv in v.items())) for k, v in plant.items()]
    lines += ["[controller]", 'type = "%s"' % controller, "[reference]"]
    ref = reference or {"type": "pose_move", "dx": 0.01}
    lines += ["%s = %s" % (k, json.dumps(v)) for k, v in ref.items()]
    path = folder / "scenario.toml"
    path.write_text("\n".join(lines) + "\n" + extra)
    return path


def harness(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "harness", *map(str, args)], cwd=cwd, capture_output=True,
                          text=True, timeout=600)


# --- resolving ----------------------------------------------------------------------------------

@pytest.mark.parametrize("name", arms_study.ARMS)
def test_a_built_in_arm_resolves_to_its_table_fmus_and_home(name, fmu_dir):
    sc, fmus, _, _ = run.resolve_scenario({"plant": {"arm": name}, "controller": {"type": "rv_smc"},
                                           "reference": {"type": "pose_move", "dz": 0.05}}, ".")
    arm = arms.describe(sc)
    table = arm_tables.load(name)
    assert arm.joints == len(table["joints"]) and sc["arm"]["name"] == name
    assert [sc["plant"]["theta%d_0" % k] for k in range(1, arm.joints + 1)] == list(arms.HOMES[name])
    assert fmus["plant"].is_file() and fmus["controller"].is_file()
    if name != "ur5":   # the UR5 keeps its own FMUs
        assert sc["plant"]["fmu"] == "%s/%s.fmu" % (build.arm_folder(table), table["name"])


def test_a_urdf_arm_builds_its_fmus_once_per_content_hash(tmp_path, fmu_dir):
    first = tmp_path / "a" / "three.urdf"
    first.parent.mkdir()
    first.write_text(urdf_text(THREE))
    sc = scn.resolve({"plant": {"urdf": "three.urdf"}, "controller": {"type": "cv_smc"},
                      "reference": {"type": "pose_move"}}, base_dir=first.parent)
    arm = arms.describe(sc)
    assert sc["plant"]["urdf"] == str(first.resolve()) and arm.name == build.arm_folder(arm.table).split("/")[1]
    # the same robot name with another joint locked: another table, another folder
    locked = scn.resolve({"plant": {"urdf": str(first), "locked": {"j3": 0.5}}, "controller": {"type": "cv_smc"},
                          "reference": {"type": "pose_move"}})
    assert arms.describe(locked).name != arm.name and arms.describe(locked).joints == 2


def test_build_urdf_and_a_scenario_build_one_file_into_one_folder(tmp_path, fmu_dir):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "three.urdf").write_text(urdf_text(THREE, robot="three_cli"))
    done = harness("build", "--urdf", "sub/three.urdf", cwd=tmp_path)   # a path relative to where it is typed
    assert done.returncode == 0, done.stderr
    arm = arms.describe({"plant": {"urdf": str(tmp_path / "sub" / "three.urdf")}})
    assert arm.table["source"] == str((tmp_path / "sub" / "three.urdf").resolve())
    for fmi in ("2.0", "3.0"):
        assert (build.fmu_dir(fmi) / arm.plant_fmu).is_file() and (build.fmu_dir(fmi) / arm.controller_fmus["cv_smc"]).is_file()
    assert arm.plant_fmu.split("/")[1] in done.stdout


def _refused(tmp_path, plant, controller="cv_smc", reference=None, extra=""):
    """The one-line error of `run` on a scenario file; the exit code checked."""
    path = write_scenario(tmp_path / "s", plant, controller, reference, extra)
    done = harness("run", path, "--out", tmp_path / "out")
    assert done.returncode == 2, done.stdout + done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), done.stderr
    return lines[0][len("error: "):]


REFUSALS = {
    "unknown arm": ({"arm": "ur7"}, r'^\[plant\] arm = "ur7" is not one of ur5, ur3, ur10, panda'),
    "arm and urdf": ({"arm": "ur10", "urdf": "x.urdf"}, r"^\[plant\] urdf: a built-in arm's table is fixed"),
    "tool without urdf": ({"tool": "l3"}, r"^\[plant\] tool is read with a URDF"),
    "links beside arm": ({"arm": "panda", "links": 3}, r"^\[plant\] links = 3: the Franka Emika Panda is chosen by"),
    "missing urdf": ({"urdf": "nowhere.urdf"}, r"^\[plant\] urdf = \".*nowhere.urdf\": cannot read it"),
    "bad locked": ({"urdf": "three.urdf", "locked": {"j1": "x"}}, r"^\[plant\] locked = .* must be a table"),
    "joint the arm lacks": ({"arm": "ur10", "theta7_0": 0.1}, r"^\[plant\] theta7_0: the UR10 has no joint 7"),
}


@pytest.mark.parametrize("case", REFUSALS)
def test_bad_keys_are_refused_in_one_line_through_run(tmp_path, case, fmu_dir):
    plant, pattern = REFUSALS[case]
    (tmp_path / "s").mkdir()
    (tmp_path / "s" / "three.urdf").write_text(urdf_text(THREE))
    import re
    assert re.match(pattern, _refused(tmp_path, plant)), case


URDF_REFUSALS = {
    "floating on the path": ([("revolute", "0 0 1", ""), ("floating", "0 0 1", "")], "j2"),
    "planar on the path": ([("revolute", "0 0 1", ""), ("planar", "0 0 1", "")], "j2"),
    "mimic on the path": ([("revolute", "0 0 1", ""), ("revolute", "0 1 0", '<mimic joint="j1"/>')], "j2"),
}


@pytest.mark.parametrize("case", URDF_REFUSALS)
def test_refused_urdf_constructs_name_their_joint_through_run(tmp_path, case, fmu_dir):
    joints, joint = URDF_REFUSALS[case]
    (tmp_path / "s").mkdir()
    (tmp_path / "s" / "bad.urdf").write_text(urdf_text(joints))
    message = _refused(tmp_path, {"urdf": "bad.urdf"})
    assert message.startswith('[plant] urdf = "') and joint in message and "bad.urdf" in message


def test_an_arm_of_fewer_than_six_joints_has_no_rv_smc_and_says_why(tmp_path, fmu_dir):
    (tmp_path / "s").mkdir()
    (tmp_path / "s" / "three.urdf").write_text(urdf_text(THREE))
    message = _refused(tmp_path, {"urdf": "three.urdf"}, controller="rv_smc")
    assert "has no" in message and "at least 6 joints" in message


def test_an_arm_without_devices_of_its_joint_count_refuses_a_sensor(tmp_path, fmu_dir):
    (tmp_path / "s").mkdir()
    (tmp_path / "s" / "three.urdf").write_text(urdf_text(THREE))
    message = _refused(tmp_path, {"urdf": "three.urdf"}, extra="[sensor]\ncounts = 4096\n")
    assert message.startswith("[sensor]: the arm of three.urdf has no encoder or actuator FMU of its 3 joints")


def test_a_reference_beyond_the_reach_bound_is_refused_before_the_run(tmp_path, fmu_dir):
    shoulder, radius = arms.reach(arm_tables.load("ur10"))
    message = _refused(tmp_path, {"arm": "ur10"}, reference={"type": "pose_move", "dx": 2.0 * radius})
    assert "beyond the UR10's reach of %.4g m" % radius in message and "unreachable" in message


def test_refusals_through_a_campaign_name_the_cell(tmp_path, fmu_dir):
    campaign = tmp_path / "c.toml"
    campaign.write_text('name = "c"\nmatrix = "arms"\nproblems = ["ur10-regulation"]\nvariants = ["ideal"]\n'
                        'controllers = ["cv_smc"]\nset = ["plant.arm=\\"ur7\\""]\n')
    done = harness("campaign", campaign, "--out", tmp_path / "out")
    assert done.returncode == 2 and '[plant] arm = "ur7" is not one of' in done.stderr, done.stderr


# --- the relative problems and the joint limits, in runs ----------------------------------------

def _short(name, stop=0.05):
    sc = arms_study.scenario(*name.split("/")[1:])
    sc["simulation"]["stop"] = stop
    return sc


@pytest.mark.parametrize("arm", arms_study.ARMS)
def test_the_targets_are_the_homes_tool_pose_moved_by_the_chains_own_kinematics(arm, tmp_path, fmu_dir):
    from scipy.spatial.transform import Rotation

    result = run.execute(run.prepare(_short("arms/%s-regulation/initial/cv_smc" % arm)), tmp_path / "r")
    chain = chain_table.chain(arm_tables.load(arm))
    p0, q0 = spatial.tcp_pose(chain, arms.HOMES[arm])          # the home, not the run's other start
    move = arms_study.MOVE
    table = result.series
    assert np.allclose([table[c + "_ref"][0] for c in "xyz"], np.add(p0, [move[k] for k in ("dx", "dy", "dz")]),
                       atol=1e-12)
    turn = Rotation.from_rotvec(np.radians([move[k] for k in ("rx", "ry", "rz")]))
    q = (turn * Rotation.from_quat(q0, scalar_first=True)).as_quat(scalar_first=True)
    got = np.array([table["q%s_ref" % c][0] for c in "wxyz"])
    assert min(np.abs(got - q).max(), np.abs(got + q).max()) < 1e-12
    # the run started elsewhere: its own start's tool pose is not the home's
    assert np.linalg.norm(np.array([table[c][0] for c in "xyz"]) - p0) > 1e-3
    report = json.loads((tmp_path / "r" / "kpis.json").read_text())
    assert report["arm"] == arm and "limit_time" in report["kpis"]
    assert list(table)[-1] == "beyond_limit"


def test_the_hardware_preset_gives_a_spatial_arm_its_own_effort_limits(tmp_path, fmu_dir):
    sc, _, infos, _ = run.resolve_scenario({"plant": {"arm": "ur10"}, "controller": {"type": "cv_smc"},
                                            "reference": {"type": "pose_move", "dz": 0.05},
                                            "hardware": {"preset": "lab"}}, ".")
    effort = [j["effort"] for j in arm_tables.load("ur10")["joints"]]
    assert [sc["actuator"]["tau_max%d" % k] for k in range(1, 7)] == effort
    assert [sc["controller"]["tau_max%d" % k] for k in range(1, 7)] == effort   # the controller's = the motor's
    assert "delay" not in sc["controller"] and sc["sensor"]["counts"] == 4096
    result = run.execute(run.prepare(dict(sc, simulation=dict(sc["simulation"], stop=0.02))), tmp_path / "h")
    assert result.status == "ok" and "tau_act6" in result.series and "theta6_meas" in result.series


# --- the arms matrix ----------------------------------------------------------------------------

def test_the_arms_matrix_names_every_cell_once_and_each_resolves(fmu_dir):
    names = arms_study.names()
    assert len(names) == len(set(names)) == 4 * 2 * 5 * 2
    for name in names:
        sc = scn.resolve(scn.load(name)[0])
        assert sc["name"] == name and sc["arm"]["name"] == name.split("/")[1].split("-")[0]
