"""harness.interop.system: a scenario as FMUs only, and the same loop as harness.core.run computes."""

import math
import os
import shutil

import numpy as np
import pytest

from harness.fmus import build
from harness.core import closed_loop, run
from harness.interop import system

SHORT = ["simulation.stop=0.2"]


def test_components_and_wiring_of_a_thesis_scenario(fmu_dir):
    s = system.from_scenario("thesis/tracking/disturbance/pid", SHORT)
    assert [c.name for c in s.components] == ["controller", "plant", "trajectory"]
    assert (s.start, s.stop, s.step, s.n_steps) == (0.0, 0.2, 1e-4, 2000)
    plant = s.component("plant").parameters
    assert plant["tau_d1"] == 0.5 and plant["tau_d2"] == -0.5 and plant["theta2_0"] == math.pi / 2
    assert s.component("trajectory").parameters == {"shape": "thesis_tracking"}
    wires = {(c.src, c.dst) for c in s.connections}
    assert ("trajectory.ax_ref", "controller.ax_ref") in wires
    assert ("plant.omega2", "controller.omega2") in wires and ("controller.tau1", "plant.tau1") in wires
    assert len(wires) == 6 + 4 + 2


def test_noise_goes_through_the_sensor_fmu(fmu_dir):
    s = system.from_scenario("thesis/regulation/noise/sfc", SHORT)
    assert [c.name for c in s.components][0] == "noise"
    noise = s.component("noise").parameters
    assert noise["seed"] == 20240501
    assert noise["std_theta1"] == noise["std_theta2"] == math.radians(0.0286)
    assert "std_omega1" not in noise
    wires = {(c.src, c.dst) for c in s.connections}
    assert ("plant.theta1", "noise.theta1") in wires and ("noise.theta1_meas", "controller.theta1") in wires
    assert ("plant.theta1", "controller.theta1") not in wires


@pytest.mark.parametrize("name, tol", [("thesis/regulation/ideal/cv_smc", 0.0),
                                       ("thesis/regulation/disturbance/pid", 0.0),
                                       ("thesis/tracking/uncertainty/sfc", 1e-12),
                                       ("thesis/tracking/initial/rv_smc", 1e-12)])
def test_gauss_seidel_run_equals_the_harness_run(fmu_dir, name, tol):
    # The same loop with the reference from the Trajectory FMU instead of numpy arrays:
    # identical for a set point; for tracking the round-off of cmath vs numpy (1e-17 m),
    # times gains up to 1.25e4.
    out = system.run(system.from_scenario(name, SHORT), "gauss-seidel")
    _, table = run.simulate(run.Prepared(name, SHORT))
    for var in ("x", "y", "theta1", "omega2", "tau1"):
        key = ("controller." if var == "tau1" else "plant.") + var
        assert np.max(np.abs(out[key] - table[var])) <= tol * max(1.0, np.abs(table[var]).max()), var
    assert np.ptp(table["x"]) > 1e-3  # the arm moved


@pytest.mark.parametrize("name, sets", [
    ("thesis/regulation/disturbance/cv_smc", ["plant.links=3", "disturbance.tau3=0.25", "controller.d_null=1.0"]),
    ("thesis/tracking/ideal/rv_smc", ["plant.links=3", "controller.d_null=20.0"])])
def test_a_3_link_system_is_wired_per_joint_and_equals_the_harness_run(fmu_dir, name, sets):
    s = system.from_scenario(name, SHORT + sets)
    wires = {(c.src, c.dst) for c in s.connections}
    assert {("plant.theta3", "controller.theta3"), ("plant.omega3", "controller.omega3"),
            ("controller.tau3", "plant.tau3")} <= wires and len(wires) == 6 + 6 + 3
    controller = "CvSmc3.fmu" if name.endswith("cv_smc") else "RvSmc3.fmu"
    assert [c.path.name for c in s.components[:2]] == [controller, "Manipulator3.fmu"]
    if "disturbance" in name:
        plant = s.component("plant").parameters
        assert (plant["tau_d1"], plant["tau_d2"], plant["tau_d3"]) == (0.5, -0.5, 0.25)
    out = system.run(s, "gauss-seidel")
    _, table = run.simulate(run.Prepared(name, SHORT + sets))
    for var in ("x", "y", "theta3", "omega3", "tau3"):
        key = ("controller." if var == "tau3" else "plant.") + var
        assert np.max(np.abs(out[key] - table[var])) <= 1e-12 * max(1.0, np.abs(table[var]).max()), var


def test_3_link_sensor_noise_is_refused_naming_the_fmu(fmu_dir):
    with pytest.raises(system.SystemError, match="for a 3-link arm: SensorNoise.fmu measures the 2-link"):
        system.from_scenario("thesis/regulation/noise/cv_smc", SHORT + ["plant.links=3"])


def test_jacobi_differs_by_the_one_sample_delay(fmu_dir):
    s = system.from_scenario("thesis/regulation/ideal/pid", SHORT)
    gs, jac = system.run(s, "gauss-seidel"), system.run(s, "jacobi")
    assert np.array_equal(gs["plant.x"][:2], jac["plant.x"][:2])
    assert 1e-6 < np.max(np.abs(gs["plant.x"] - jac["plant.x"])) < 1e-2


def test_a_non_constant_disturbance_is_refused(fmu_dir):
    with pytest.raises(system.SystemError, match="disturbance.type = 'sine' cannot be expressed with FMUs"):
        system.from_scenario("thesis/regulation/ideal/pid",
                             SHORT + ["disturbance.type=sine", "disturbance.frequency=2"])


def test_a_missing_or_stale_fmu_is_refused(fmu_dir, tmp_path):
    target = build.fmu_dir() / closed_loop.TRAJECTORY_FMU
    spare = tmp_path / "spare.fmu"
    shutil.copyfile(target, spare)
    try:
        target.unlink()
        with pytest.raises(system.SystemError, match="Trajectory.fmu is missing: run `python -m harness build`"):
            system.from_scenario("thesis/regulation/ideal/pid", SHORT)
        shutil.copyfile(build.fmu_dir() / "Pid.fmu", target)  # some other build under that name
        with pytest.raises(system.SystemError, match="Trajectory.fmu is stale"):
            system.from_scenario("thesis/regulation/ideal/pid", SHORT)
    finally:
        os.replace(spare, target)
    assert build.is_current(next(s for s in build.SPECS if s.identifier == "Trajectory"))


def test_a_csv_reference_becomes_a_table_file(fmu_dir, tmp_path):
    csv = tmp_path / "ref.csv"
    t = np.linspace(0, 0.3, 7)
    csv.write_text("t,x,y\n" + "".join("%r,%r,%r\n" % (a, 0.15 + 0.01 * a, 0.1) for a in t.tolist()))
    s = system.from_scenario("thesis/regulation/ideal/pid", SHORT + ["reference.type=csv",
                                                                     "reference.path=%s" % csv])
    assert s.component("trajectory").parameters == {"shape": "table", "table_file": str(csv.resolve())}
    out = system.run(s, "gauss-seidel")
    assert out["trajectory.x_ref"][-1] == pytest.approx(0.15 + 0.01 * 0.2, abs=1e-15)


def test_every_thesis_scenario_exports_as_fmus_only(fmu_dir, tmp_path):
    # The whole test matrix runs in a tool without our harness: every cell is a System of
    # FMUs, and its SSP archive validates against the SSP 1.0 schemas.
    from harness.interop import ssp
    from harness.core import thesis

    for name in thesis.names():
        s = system.from_scenario(name)
        comps = [c.name for c in s.components]
        assert comps == (["noise"] if "/noise/" in name else []) + ["controller", "plant", "trajectory"]
        out = ssp.export(s, tmp_path / "cell.ssp")
        assert ssp.validate(out) == [], name


def test_an_fmi3_system_that_does_not_start_at_0_is_refused(fmu_dir, fmu3_dir):
    with pytest.raises(system.SystemError, match="start = 0.5 with fmi = 3: the FMI 3.0 Trajectory FMU"):
        system.from_scenario("thesis/tracking/ideal/pid", ["simulation.fmi=3", "simulation.start=0.5",
                                                           "simulation.stop=0.6"])
    system.from_scenario("thesis/tracking/ideal/pid", ["simulation.start=0.5", "simulation.stop=0.6"])  # 2.0: fine


@pytest.mark.parametrize("name", ["spatial/tracking/ideal/cv_smc", "spatial/regulation/disturbance/rv_smc"])
def test_the_ur5_system_equals_the_harness_run(fmu_dir, name):
    # The UR5's loop with PoseTrajectory.fmu for the numpy pose reference (and a constant
    # disturbance as the start values of tau_d1..tau_d6): round-off of math vs numpy (1e-16 m)
    # in the pose, times the controller's gains in the torque (a few 1e-12 N.m).
    s = system.from_scenario(name, SHORT)
    assert s.components[-1].path.name == "PoseTrajectory.fmu"
    out = system.run(s, "gauss-seidel")
    _, table = run.simulate(run.Prepared(name, SHORT))
    for var in ("x", "y", "z", "qw", "qx", "qy", "qz", "theta1", "omega5"):
        assert np.max(np.abs(out["plant." + var] - table[var])) <= 1e-12, var
    for var in ("tau1", "tau6"):
        assert np.max(np.abs(out["controller." + var] - table[var])) <= 1e-10, var
    assert np.ptp(table["z"]) > 5e-4  # the tool moved (0.95 mm in 0.2 s, the ramp just begun)
