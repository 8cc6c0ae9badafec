"""The arm FMUs of a chain table (plant_fmu.arm, controller_fmus.arm_smc; harness.fmus.build.build_arm),
through fmpy, both FMI versions.

Built from the UR5's table (tests/support/chain_tables.py, from plant_fmu.ur5_model's constants), the
plant and both controllers close the loop bit for bit as Ur5, QuatSmc and RvSmc6 do (the independent
path: the UR5's own FMUs). A 7-joint arm (the UR5 with a shoulder roll joint) regulates to a pose near
its start with both controllers; the RV-SMC's self-motion decays under its null-space damping and, with
d_null = 0, does not (the null space from an SVD of the plant's Jacobian, not the law's pseudo-inverse).
Two tables of one name build into two folders; a non-finite input or state gives the errors Ur5 gives;
FMU state save and restore reproduce a run; fmpy's validation and the project's accept the FMUs; an arm
of fewer than 6 joints gets no RV-SMC, with the reason.
"""

import copy
import json
import math
import zipfile

import numpy as np
import pytest

from controller_fmus import arm_smc, pose_references
from harness.fmus import build
from plant_fmu import arm, chain_table, spatial
from plant_fmu import quaternion as qt
from support import chain_tables
from support import spatial_loop as sl
from support.arm_loop import REF, Loop, open_fmu, variables

H = 1e-3
Q7 = (0.3, 0.0) + sl.POSE[1:]      # the 7-joint arm: the UR5's test pose, the shoulder roll at 0


@pytest.fixture(scope="session")
def arms(dirs):
    """{"ur5": folder name, "seven": folder name} of the two tables' FMUs, built for both versions."""
    out = {}
    for key, table in (("ur5", chain_tables.ur5()), ("seven", chain_tables.seven())):
        build.build_arm(table, out=lambda *_: None)
        out[key] = build.arm_folder(table)
    return out


def _path(dirs, version, folder, name):
    return dirs[version] / folder / (name + ".fmu")


def _near(chain, q, shift=(0.03, -0.03, 0.03), turn=(0.1, -0.1, 0.1)):
    """A pose near the tool's at q, held: the 19 reference values."""
    p, tool = spatial.tcp_pose(chain, q)
    return pose_references.hold(qt.add(p, shift), qt.mul(qt.exp(turn), tool))(0.0)


# --- the UR5's table: bit for bit the UR5's FMUs ------------------------------------------------------

@pytest.mark.parametrize("controller, generic", [("QuatSmc", "Ur5TableQuatSmc"), ("RvSmc6", "Ur5TableRvSmc")])
def test_the_ur5_tables_fmus_close_the_loop_as_the_ur5s_bit_for_bit(dirs, arms, version, controller, generic):
    reference = _near(spatial.SpatialChain(*_ur5_parts()), sl.POSE)
    plant_params = dict(b1=0.2, b4=0.05, payload=0.5)     # friction and payload through the table's chain too
    runs = []
    for plant, ctrl in (("Ur5", controller), ("Ur5Table", generic)):
        folder = dirs[version] if plant == "Ur5" else dirs[version] / arms["ur5"]
        loop = Loop(version, folder / (plant + ".fmu"), folder / (ctrl + ".fmu"), sl.POSE, reference,
                    w0=(0.1, -0.2, 0.1, 0.0, 0.2, -0.1), plant_params=plant_params)
        try:
            runs.append((loop.plant_out, loop.ctrl_out, loop.run(150, H)))
            assert loop.messages() == []
        finally:
            loop.close()
    (plant_a, ctrl_a, rows_a), (plant_b, ctrl_b, rows_b) = runs
    assert plant_a == plant_b and ctrl_a == ctrl_b
    assert rows_a == rows_b         # every output of both, every step: == on floats is bit for bit here
    assert rows_a[-1][plant_a.index("x")] != rows_a[0][plant_a.index("x")]   # the loop moved the arm


def _ur5_parts():
    from plant_fmu import ur5_model

    return ur5_model.JOINTS, ur5_model.LINKS, ur5_model.TOOL_XYZ, ur5_model.TOOL_RPY


def test_the_ur5_tables_plant_declares_the_ur5s_variables(dirs, arms, version):
    a = open_fmu(version, dirs[version] / "Ur5.fmu")
    b = open_fmu(version, _path(dirs, version, arms["ur5"], "Ur5Table"))
    try:
        assert [(v.name, v.causality, v.unit if hasattr(v, "unit") else None) for v in a.md.modelVariables] == \
               [(v.name, v.causality, v.unit if hasattr(v, "unit") else None) for v in b.md.modelVariables]
        assert a.md.defaultExperiment.stepSize == b.md.defaultExperiment.stepSize
        names = {v.name: v.description for v in b.md.modelVariables}
        assert "shoulder_pan_joint" in names["theta1"] and "wrist_3_joint" in names["tau6"]
    finally:
        a.close()
        b.close()


# --- a 7-joint arm ------------------------------------------------------------------------------------

@pytest.mark.parametrize("controller", ["QuatSmc", "RvSmc"])
def test_a_7_joint_arm_regulates_to_a_pose_near_its_start(dirs, arms, controller):
    chain = chain_table.chain(chain_tables.seven())
    folder = dirs[2] / arms["seven"]
    loop = Loop(2, folder / "Arm7.fmu", folder / ("Arm7" + controller + ".fmu"), Q7, _near(chain, Q7))
    try:
        rows = loop.run(800, H)
        assert loop.messages() == []
    finally:
        loop.close()
    out = dict(zip(loop.plant_out + loop.ctrl_out, rows[-1]))
    # the errors from the plant's own outputs and the reference, not the controller's diagnostics
    q = tuple(out["theta%d" % i] for i in range(1, 8))
    p_d, q_d = _near(chain, Q7)[:3], _near(chain, Q7)[9:13]
    p, tool = (out["x"], out["y"], out["z"]), (out["qw"], out["qx"], out["qy"], out["qz"])
    assert spatial.tcp_pose(chain, q)[0] == pytest.approx(p, abs=1e-12)
    assert qt.norm(qt.sub(p, p_d)) < 1e-4 and sl.angle_between(tool, q_d) < 2e-3
    if controller == "RvSmc":
        # settled: the task and the self-motion both at rest
        assert max(abs(out["omega%d" % i]) for i in range(1, 8)) < 5e-3


def _null_direction(chain, q):
    """A unit joint-rate vector that moves the 7-joint arm without moving its tool (SVD of J)."""
    _, _, vt = np.linalg.svd(np.array(spatial.jacobian(chain, q)))
    return tuple(float(v) for v in vt[-1])


@pytest.mark.parametrize("d_null, decays", [(arm_smc.D_NULL, True), (0.0, False)])
def test_the_rv_smcs_null_space_damping_stops_the_self_motion(dirs, arms, d_null, decays):
    chain = chain_table.chain(chain_tables.seven())
    w0 = tuple(0.5 * v for v in _null_direction(chain, Q7))       # 0.5 rad/s of pure self-motion
    p, tool = spatial.tcp_pose(chain, Q7)
    reference = pose_references.hold(p, tool)(0.0)                  # hold the start pose
    folder = dirs[2] / arms["seven"]
    loop = Loop(2, folder / "Arm7.fmu", folder / "Arm7RvSmc.fmu", Q7, reference, w0=w0, gains=dict(d_null=d_null))
    try:
        rows = loop.run(500, H)
        assert loop.messages() == []
    finally:
        loop.close()
    out = dict(zip(loop.plant_out + loop.ctrl_out, rows[-1]))
    speed = math.sqrt(sum(out["omega%d" % i] ** 2 for i in range(1, 8)))
    if decays:
        # e^(-d_null t) over 0.5 s: 0.5 e^-5 = 3.4e-3 rad/s, with margin for the sampling
        assert speed < 1e-2
    else:
        assert speed > 0.2
    # the tool held its pose either way (the damping acts in the null space only)
    assert out["e_p"] < 2e-3


# --- building -----------------------------------------------------------------------------------------

def test_two_tables_of_one_name_build_into_two_folders(dirs, arms, tmp_path):
    a = chain_tables.seven()
    b = copy.deepcopy(a)
    b["joints"][1]["effort"] = 80.0
    folders = {build.arm_folder(a), build.arm_folder(b)}
    assert len(folders) == 2 and all(f.startswith("arms/Arm7-") for f in folders)
    assert build.arm_folder(a) == "arms/Arm7-" + chain_table.content_hash(a)
    lines = []
    paths = build.build_arm(b, versions=("2.0",), out=lines.append)
    assert [p.name for p in paths] == ["Arm7.fmu", "Arm7QuatSmc.fmu", "Arm7RvSmc.fmu"]
    assert {p.parent for p in paths} == {dirs[2] / build.arm_folder(b)}
    for path in paths:                          # each ships its own table
        with zipfile.ZipFile(path) as z:
            shipped = [n for n in z.namelist() if n.endswith("/" + build.ARM_TABLE)]
            assert len(shipped) == 1 and json.loads(z.read(shipped[0])) == b
    assert (dirs[2] / build.arm_folder(a) / "Arm7.fmu").is_file()    # a's FMUs stay
    lines.clear()
    build.build_arm(b, versions=("2.0",), out=lines.append)
    assert all(line.startswith("up to date") for line in lines)
    # the relative name works under both versions' folders
    assert all((dirs[v] / arms["seven"] / "Arm7.fmu").is_file() for v in (2, 3))


def test_the_tau_max_defaults_are_the_tables_effort_limits(dirs, arms):
    md = open_fmu(2, _path(dirs, 2, arms["seven"], "Arm7RvSmc"))
    try:
        starts = {v.name: v.start for v in md.md.modelVariables}
        assert [float(starts["tau_max%d" % i]) for i in range(1, 8)] == \
               [e for e in chain_table.effort_limits(chain_tables.seven())]
        assert float(starts["d_null"]) == arm_smc.D_NULL
    finally:
        md.close()
    table = chain_tables.seven(effort=None)        # no effort limit given: 0 = no limit
    cls = arm_smc.quat_smc_class(table, "NoLimit")
    assert cls.LIMITS[1] == 0.0 and "no limit" in cls.LIMIT_TEXTS[1]


def test_an_arm_of_fewer_than_6_joints_has_no_rv_smc():
    table = chain_tables.ur5("Arm5")
    del table["joints"][5], table["links"][5]
    assert [s.identifier for s in build.arm_specs(table)] == ["Arm5", "Arm5QuatSmc"]
    assert build.rv_smc_skipped(table) == arm_smc.RV_SMC_TOO_FEW
    with pytest.raises(ValueError, match="at least 6 joints"):
        arm_smc.rv_smc_class(table, "Arm5RvSmc")
    assert build.rv_smc_skipped(chain_tables.seven()) is None


def test_a_prismatic_joints_variables_have_its_units():
    table = chain_tables.ur5("Slide")
    table["joints"][0]["type"] = "prismatic"
    physical, initial, inputs, outputs, _ = arm.variables(table)
    units = {name: unit for name, unit, *_ in physical + initial + inputs + outputs}
    assert (units["theta1"], units["omega1"], units["tau1"], units["tau_d1"], units["b1"]) == \
           ("m", "m/s", "N", "N", "N.s/m")
    assert (units["theta2"], units["omega2"], units["tau2"], units["b2"]) == ("rad", "rad/s", "N.m", "N.m.s/rad")
    inputs, torques, _ = arm_smc.quat_smc_class(table, "SlideQuatSmc").INPUTS, \
        arm_smc.quat_smc_class(table, "SlideQuatSmc").TORQUES, None
    assert dict((n, u) for n, u, _ in inputs)["theta1"] == "m" and torques[0][1] == "N"


# --- errors, FMU state, validation ----------------------------------------------------------------------

def _errors_after(version, path, params=None, inputs=None, steps=3):
    s = open_fmu(version, path, params=params, inputs=inputs)
    try:
        for k in range(steps):
            try:
                s.step(k * H, H)
            except Exception:
                break
        return s.errors()
    finally:
        try:
            s.close()
        except Exception:
            pass


@pytest.mark.parametrize("what", ["input", "state"])
def test_a_non_finite_input_or_state_gives_the_ur5s_error(dirs, arms, version, what):
    values = dict(inputs=dict(tau2=math.inf)) if what == "input" else dict(params=dict(omega3_0=1e308, theta2_0=1.0))
    mine = _errors_after(version, _path(dirs, version, arms["ur5"], "Ur5Table"), **values)
    theirs = _errors_after(version, dirs[version] / "Ur5.fmu", **values)
    assert mine and [m.replace("Ur5Table", "Ur5") for m in mine] == theirs
    assert "finite" in mine[0]


@pytest.mark.parametrize("omega4", [math.nan, 1e300])
@pytest.mark.parametrize("controller, generic", [("QuatSmc", "Ur5TableQuatSmc"), ("RvSmc6", "Ur5TableRvSmc")])
def test_a_non_finite_measurement_or_result_gives_the_ur5_controllers_error(dirs, arms, version, controller,
                                                                              generic, omega4):
    inputs = {**dict(zip(REF, _near(spatial.SpatialChain(*_ur5_parts()), sl.POSE))),
              **{"theta%d" % i: v for i, v in enumerate(sl.POSE, 1)}, "omega4": omega4}
    mine = _errors_after(version, _path(dirs, version, arms["ur5"], generic), inputs=inputs)
    theirs = _errors_after(version, dirs[version] / (controller + ".fmu"), inputs=inputs)
    assert mine and [m.replace(generic, controller) for m in mine] == theirs
    assert "finite" in mine[0] or "overflowing" in mine[0]


@pytest.mark.parametrize("name", ["Arm7", "Arm7QuatSmc", "Arm7RvSmc"])
def test_an_fmu_state_restored_replays_the_run(dirs, arms, version, name):
    path = _path(dirs, version, arms["seven"], name)
    inputs = {**dict(zip(REF, _near(chain_table.chain(chain_tables.seven()), Q7))),
              **{"theta%d" % i: v for i, v in enumerate(Q7, 1)}, **{"omega%d" % i: 0.1 for i in range(1, 8)},
              **{"tau%d" % i: 0.5 for i in range(1, 8)}}
    s = open_fmu(version, path, params={"theta%d_0" % i: v for i, v in enumerate(Q7, 1)} if name == "Arm7" else None,
                 inputs={k: v for k, v in inputs.items() if k in variables_of(path, version, "input")})
    get = (s.fmu.getFMUstate, s.fmu.setFMUstate) if version == 2 else (s.fmu.getFMUState, s.fmu.setFMUState)
    outputs = variables(s, "output")
    try:
        for k in range(3):
            s.step(k * H, H)
        saved = get[0]()
        first = [s.get(*outputs) for k in range(3, 8) if s.step(k * H, H) is None]
        get[1](saved)
        again = [s.get(*outputs) for k in range(3, 8) if s.step(k * H, H) is None]
        assert first == again and s.errors() == []
    finally:
        s.close()


def variables_of(path, version, causality):
    from fmpy import read_model_description

    return {v.name for v in read_model_description(str(path)).modelVariables if v.causality == causality}


def test_fmpy_and_the_projects_validation_accept_the_arm_fmus(dirs, arms):
    from fmpy.validation import validate_fmu

    for version in (2, 3):
        for key in ("ur5", "seven"):
            for path in sorted((dirs[version] / arms[key]).glob("*.fmu")):
                assert validate_fmu(str(path)) == [], path


def test_validate_includes_the_arm_fmus(dirs, arms, tmp_path):
    import shutil

    from harness.interop.validate import validate_all

    for version in (2, 3):
        target = tmp_path / ("fmi3" if version == 3 else "") / arms["seven"]
        shutil.copytree(dirs[version] / arms["seven"], target)
    lines = []
    assert validate_all(tmp_path, out=lines.append) == 0
    ok = [line.split()[1] for line in lines if line.startswith("ok")]
    assert ok == ["%s/Arm7%s.fmu" % (arms["seven"], c) for c in ("", "QuatSmc", "RvSmc")] + \
           ["fmi3/%s/Arm7%s.fmu" % (arms["seven"], c) for c in ("", "QuatSmc", "RvSmc")]
