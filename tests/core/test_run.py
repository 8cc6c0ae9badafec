"""`python -m harness run`: outputs, determinism, reproduction, and every error path."""

import json
import subprocess
import sys

import numpy as np
import pytest

from harness.core import arms
from harness.core import run
from harness.core import scenario as scn

SHORT = ["--set", "simulation.stop=0.02"]


def cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "harness", *map(str, args)], capture_output=True,
                          text=True, cwd=cwd)


def read_csv(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
    return header, np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


def test_run_writes_the_three_files(fmu_dir, tmp_path):
    out = tmp_path / "r"
    proc = cli("run", "thesis/regulation/ideal/cv_smc", "--out", out, *SHORT)
    assert proc.returncode == 0, proc.stderr
    header, data = read_csv(out / "timeseries.csv")
    assert header[:11] == ["time", "theta1", "theta2", "omega1", "omega2", "x", "y", "x_ref", "y_ref",
                           "tau1", "tau2"]
    assert {"sigma_re", "sigma_im", "singular"} <= set(header)
    assert data.shape[0] == 201 and data[0, 0] == 0.0 and data[-1, 0] == pytest.approx(0.02)
    report = json.loads((out / "kpis.json").read_text())
    assert report["status"] == "ok"
    assert set(report["kpis"]) >= {"int_avg_error", "int_einf", "max_uinf", "int_uinf", "settling_time",
                                   "overshoot_x", "overshoot_y", "final_error", "rms_error", "chattering",
                                   "chattering_inf", "hf_share", "saturated_time", "rms_error_after_transient",
                                   "chattering_inf_after_transient"}
    assert report["kpis"]["saturated_time"] is None  # no actuator, no saturated column
    assert report["kpis"]["rms_error_after_transient"] is None  # the 0.02 s run ends in the transient
    assert (out / "scenario.toml").read_text().count("[controller]") == 1


def test_kpis_come_from_every_sample_whatever_the_decimation(fmu_dir, tmp_path):
    full, dec = tmp_path / "full", tmp_path / "dec"
    assert cli("run", "thesis/regulation/ideal/pid", "--out", full, *SHORT).returncode == 0
    assert cli("run", "thesis/regulation/ideal/pid", "--out", dec, *SHORT,
               "--set", "simulation.decimation=7").returncode == 0
    assert json.loads((full / "kpis.json").read_text())["kpis"] == json.loads((dec / "kpis.json").read_text())["kpis"]
    _, data = read_csv(dec / "timeseries.csv")
    assert data.shape[0] == 30  # rows 0, 7, ..., 196 and the last (200)
    assert data[-1, 0] == pytest.approx(0.02)


def test_noisy_run_is_deterministic_and_reproducible(fmu_dir, tmp_path):
    a, b, c = tmp_path / "a", tmp_path / "b", tmp_path / "c"
    for out in (a, b):
        assert cli("run", "thesis/regulation/noise/cv_smc", "--out", out, *SHORT).returncode == 0
    assert cli("run", a / "scenario.toml", "--out", c).returncode == 0
    for name in ("timeseries.csv", "kpis.json", "scenario.toml"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
        assert (a / name).read_bytes() == (c / name).read_bytes(), name
    # the noise really reaches the controller: the ideal run differs
    ideal = tmp_path / "ideal"
    assert cli("run", "thesis/regulation/ideal/cv_smc", "--out", ideal, *SHORT).returncode == 0
    assert (ideal / "timeseries.csv").read_bytes() != (a / "timeseries.csv").read_bytes()


def test_set_overrides_reach_the_fmus(fmu_dir, tmp_path):
    out = tmp_path / "r"
    assert cli("run", "thesis/regulation/ideal/sfc", "--out", out, *SHORT, "--set", "plant.m1=2.25",
               "--set", "controller.K11=200").returncode == 0
    text = (out / "scenario.toml").read_text()
    assert "m1 = 2.25" in text and "K11 = 200" in text


def test_reference_csv_is_splined_and_copied(fmu_dir, tmp_path):
    t = np.linspace(0.0, 0.05, 11)
    table = tmp_path / "ref.csv"
    table.write_text("t,x,y\n" + "".join("%r,%r,%r\n" % (ti, 0.1 + 0.2 * ti, 0.2 - 0.1 * ti ** 2) for ti in t.tolist()))
    out = tmp_path / "r"
    proc = cli("run", "thesis/regulation/ideal/pid", "--out", out, *SHORT, "--reference-csv", table)
    assert proc.returncode == 0, proc.stderr
    header, data = read_csv(out / "timeseries.csv")
    tt = data[:, 0]
    assert np.allclose(data[:, header.index("x_ref")], 0.1 + 0.2 * tt, atol=1e-12)
    assert np.allclose(data[:, header.index("y_ref")], 0.2 - 0.1 * tt ** 2, atol=1e-12)
    assert (out / "reference.csv").read_text() == table.read_text()
    again = tmp_path / "again"
    assert cli("run", out / "scenario.toml", "--out", again).returncode == 0
    assert (again / "timeseries.csv").read_bytes() == (out / "timeseries.csv").read_bytes()


@pytest.mark.parametrize("args, message", [
    (["thesis/regulation/ideal/nope"], "unknown built-in scenario"),
    (["no/such/file.toml"], "cannot read scenario"),
    (["thesis/regulation/ideal/pid", "--set", "simulation.step=0"], "step = 0 must be positive"),
    (["thesis/regulation/ideal/pid", "--set", "simulation.step=-1e-4"], "must be positive"),
    (["thesis/regulation/ideal/pid", "--set", "simulation.stop=0"], "must be after start"),
    (["thesis/regulation/ideal/pid", "--set", "plant.mass=3"], "has no parameter 'mass'"),
    (["thesis/regulation/ideal/pid", "--set", "controller.lam=1"], "has no parameter 'lam'"),
    (["thesis/regulation/ideal/pid", "--set", "simulation.speed=2"], "has no key 'speed'"),
    (["thesis/regulation/ideal/pid", "--set", "bogus"], "expected section.key=value"),
    (["thesis/regulation/ideal/pid", "--set", "plant.fmu=Missing.fmu"], "FMU file 'Missing.fmu' not found"),
    (["thesis/regulation/ideal/pid", "--set", "reference.x=0.5"], "leaves the reachable annulus"),
    (["thesis/regulation/ideal/pid", "--set", "controller.type=lqr"], "is not one of"),
])
def test_bad_input_is_one_line_exit_2(fmu_dir, tmp_path, args, message):
    proc = cli("run", *args, "--out", tmp_path / "r")
    assert proc.returncode == 2, proc.stderr
    assert message in proc.stderr
    assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


def test_toml_syntax_error(fmu_dir, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[simulation\nstop = 1\n")
    proc = cli("run", bad, "--out", tmp_path / "r")
    assert proc.returncode == 2 and "not valid TOML" in proc.stderr and "Traceback" not in proc.stderr


@pytest.mark.parametrize("content, message", [
    ("t,x,y\n0,0.1,0.2\n0.01,0.1,0.2\n0.005,0.1,0.2\n0.03,0.1,0.2\n", "not strictly increasing"),
    ("t,x,y\n0,0.1,0.2\n0.01,abc,0.2\n", "not numeric"),
    ("t,x,y\n0,0.1,0.2\n0.005,0.1,0.2\n0.008,0.1,0.2\n0.01,0.1,0.2\n", "covers [0, 0.01] s"),
    ("time,x,y\n0,0.1,0.2\n0.01,0.1,0.2\n", "header must be 't,x,y'"),
])
def test_bad_reference_tables(fmu_dir, tmp_path, content, message):
    table = tmp_path / "ref.csv"
    table.write_text(content)
    proc = cli("run", "thesis/regulation/ideal/pid", "--out", tmp_path / "r", *SHORT, "--reference-csv", table)
    assert proc.returncode == 2 and message in proc.stderr, proc.stderr
    assert "Traceback" not in proc.stderr
    proc = cli("run", "thesis/regulation/ideal/pid", "--out", tmp_path / "r", *SHORT,
               "--reference-csv", tmp_path / "missing.csv")
    assert proc.returncode == 2 and "cannot read reference table" in proc.stderr


def test_fmu_failure_mid_run_keeps_partial_results(fmu_dir, tmp_path):
    """The equivalent-control CV-SMC from the study's start runs through the stretched-arm
    singularity; a huge gain on a tiny plant makes the plant's state overflow. Either way the
    run fails at a time, keeps its time series so far and says why (exit 1)."""
    out = tmp_path / "r"
    proc = cli("run", "thesis/regulation/ideal/pid", "--out", out, "--set", "controller.Kp1=1e200",
               "--set", "simulation.stop=0.05")
    assert proc.returncode == 1, proc.stderr
    report = json.loads((out / "kpis.json").read_text())
    assert report["status"] == "failed" and report["failed_at"] is not None
    assert "non-finite" in report["reason"] or "not finite" in report["reason"]
    _, data = read_csv(out / "timeseries.csv")
    assert 0 < data.shape[0] < 501
    assert np.isfinite(data).all()
    assert data[-1, 0] <= report["failed_at"] + 1e-12


def test_run_api_reports_status_without_raising(fmu_dir, tmp_path):
    prepared = run.Prepared("thesis/regulation/ideal/pid", ["simulation.stop=0.01", "controller.Kp1=1e200"])
    report = run.execute(prepared, tmp_path / "r").report
    assert report["status"] == "failed"


def test_equivalent_cv_smc_through_the_singularity_is_a_failed_run(fmu_dir, tmp_path):
    """docs/models.md, The CV-SMC: The equivalent control; from the study's start pose the equivalent-control CV-SMC drives theta2
    through the stretched-arm singularity within about 11 ms. The guarded law stays finite,
    but it is not the law there: the run is reported failed, with the guard's own message."""
    out = tmp_path / "eq"
    proc = cli("run", "thesis/regulation/ideal/cv_smc", "--out", out, "--set", "controller.law=equivalent",
               "--set", "simulation.stop=0.05")
    assert proc.returncode == 1
    report = json.loads((out / "kpis.json").read_text())
    assert report["status"] == "failed"
    assert 0.008 < report["failed_at"] < 0.013
    assert "near-singular Jacobian" in report["reason"]
    header, data = read_csv(out / "timeseries.csv")
    assert data.shape[0] == 501 and np.isfinite(data).all()  # the whole series is kept
    k = header.index("singular")
    assert data[int(round(report["failed_at"] / 1e-4)), k] == 1
    kept = tmp_path / "warn"
    assert cli("run", "thesis/regulation/ideal/cv_smc", "--out", kept, "--set", "controller.law=equivalent",
               "--set", "simulation.stop=0.05", "--set", "simulation.on_singular=warn").returncode == 0


# --- the 3-link arm ([plant] links = 3) ------------------------------------------------------

L3 = ["--set", "plant.links=3"]


@pytest.mark.parametrize("args, message", [
    (["thesis/regulation/ideal/cv_smc", "--set", "plant.links=4"],
     "[plant] links = 4 must be 2 or 3 (the number of links of the planar arm)"),
    (["thesis/regulation/ideal/cv_smc", "--set", 'plant.links="3"'], '[plant] links = "3" must be 2 or 3'),
    (["thesis/regulation/ideal/cv_smc", "--set", "plant.links=3.0"], "[plant] links = 3.0 must be 2 or 3"),
    (["thesis/regulation/ideal/cv_smc", "--set", "plant.theta3_0=0.1"],
     "[plant] theta3_0: a 2-link arm has no joint 3 (set [plant] links = 3 for the 3-link arm)"),
    (["thesis/regulation/ideal/cv_smc", "--set", "plant.m3=1.0"], "[plant] m3: a 2-link arm has no joint 3"),
    (["thesis/regulation/ideal/cv_smc", "--set", "disturbance.type=constant", "--set", "disturbance.tau3=1"],
     "[disturbance] tau3: a 2-link arm has no joint 3"),
    (["thesis/regulation/ideal/cv_smc", "--set", "noise.theta3_deg=0.03"], "[noise] theta3_deg: a 2-link arm"),
    (["thesis/regulation/ideal/cv_smc", *L3, "--set", "plant.theta4_0=0.1"],
     "[plant] theta4_0: a 3-link arm has no joint 4 (joints: 1 to 3)"),
    (["thesis/regulation/ideal/pid", *L3], "[controller] type = \"pid\" has no 3-link FMU: it controls joint "
                                           "angles from a unique inverse kinematics"),
    (["thesis/regulation/ideal/sfc", *L3], "[controller] type = \"sfc\" has no 3-link FMU"),
    (["thesis/regulation/ideal/cv_smc", *L3, "--set", "plant.fmu=Manipulator.fmu"],
     "[plant] links = 3, but [plant] fmu = Manipulator.fmu is a 2-link plant (inputs tau1, tau2)"),
    (["thesis/regulation/ideal/cv_smc", "--set", "plant.fmu=Manipulator3.fmu"],
     "[plant] links = 2, but [plant] fmu = Manipulator3.fmu is a 3-link plant (inputs tau1, tau2, tau3)"),
    (["thesis/regulation/ideal/cv_smc", *L3, "--set", "controller.fmu=CvSmc.fmu"],
     "[plant] links = 3, but [controller] fmu = CvSmc.fmu is a controller of 2 joints (outputs tau1, tau2)"),
    (["thesis/regulation/ideal/cv_smc", *L3, "--set", "reference.x=0.31", "--set", "reference.y=0"],
     "leaves the reachable annulus 0 m <= |p| <= 0.3 m (plant l1 = 0.1 m, l2 = 0.1 m, l3 = 0.1 m)"),
    (["thesis/regulation/ideal/cv_smc", *L3, "--set", "controller.d_null=-1"],
     "[controller] d_null = -1 must be a finite number >= 0.0 (CvSmc3.fmu: Real, min = 0.0)"),
])
def test_bad_3_link_input_is_one_line_exit_2(fmu_dir, tmp_path, args, message):
    proc = cli("run", *args, "--out", tmp_path / "r")
    assert proc.returncode == 2, proc.stderr
    assert message in proc.stderr
    assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "r").exists()


def test_a_3_link_run_wires_every_joint_and_reproduces(fmu_dir, tmp_path):
    out, again = tmp_path / "r", tmp_path / "again"
    proc = cli("run", "thesis/regulation/disturbance/rv_smc", *L3, "--set", "disturbance.tau3=0.25",
               "--set", "noise.theta3_deg=0.0286", "--set", "noise.theta1_deg=0.0286",
               "--set", "controller.d_null=20.0", "--set", "simulation.stop=0.05", "--out", out)
    assert proc.returncode == 0, proc.stderr
    header, data = read_csv(out / "timeseries.csv")
    col = {name: data[:, i] for i, name in enumerate(header)}
    assert header[:15] == ["time", "theta1", "theta2", "theta3", "omega1", "omega2", "omega3", "x", "y",
                           "x_ref", "y_ref", "tau1", "tau2", "tau3", "sigma1"]
    assert {"sigma2", "null_speed", "singular", "tau_d1", "tau_d2", "tau_d3"} <= set(header)
    assert (col["tau_d1"] == 0.5).all() and (col["tau_d2"] == -0.5).all() and (col["tau_d3"] == 0.25).all()
    # the thesis's start carries over as (theta1, theta2, 0): the 2-link arm's TCP
    z0 = 0.1 * np.exp(1j * col["theta1"][0]) + 0.1 * (np.exp(1j * (col["theta1"][0] + col["theta2"][0]))
                                                        + np.exp(1j * (col["theta1"][0] + col["theta2"][0]
                                                                       + col["theta3"][0])))
    assert col["theta3"][0] == 0.0 and (z0.real, z0.imag) == pytest.approx((col["x"][0], col["y"][0]), abs=1e-15)
    assert (col["null_speed"] >= 0).all() and np.ptp(col["tau3"]) > 0
    sc = (out / "scenario.toml").read_text()
    assert "links = 3" in sc and 'fmu = "Manipulator3.fmu"' in sc and 'fmu = "RvSmc3.fmu"' in sc
    assert cli("run", out / "scenario.toml", "--out", again).returncode == 0
    assert (again / "timeseries.csv").read_bytes() == (out / "timeseries.csv").read_bytes()
    report = json.loads((out / "kpis.json").read_text())
    # effort over the three torques (the thesis's infinity norm)
    assert report["kpis"]["max_uinf"] == pytest.approx(np.abs(data[:, 11:14]).max(), rel=1e-12)


@pytest.mark.parametrize("controller, d_null", [("cv_smc", 1.0), ("rv_smc", 20.0)])
def test_each_3_link_controller_regulates_and_tracks_the_thesis_problems(fmu_dir, controller, d_null):
    """The 3-link arm (docs/study.md, "The 3-link arm"): |e(1 s)| < 2 mm from the thesis's regulation start; RMS after settling < 5 mm on the
    stand-in (the thesis's gains; 2-link figures with them: CV-SMC 0.5 mm, RV-SMC 3.9 mm)."""
    sets = ["plant.links=3", "controller.d_null=%r" % d_null]
    reg = run.Prepared("thesis/regulation/ideal/%s" % controller, sets)
    _, table = run.simulate(reg)
    final = float(np.hypot(table["x"][-1] - table["x_ref"][-1], table["y"][-1] - table["y_ref"][-1]))
    trk = run.Prepared("thesis/tracking/ideal/%s" % controller, sets)
    result, table = run.simulate(trk)
    k = run.compute_kpis(table, trk.arm)
    print("3-link %s (d_null %g): |e(1 s)| = %.3g mm regulating; tracking RMS %.3g mm after %.3g s, "
          "theta3 in [%.3g, %.3g] rad, max null_speed after settling %.3g rad/s"
          % (controller, d_null, 1e3 * final, 1e3 * k["rms_error"], k["settling_time"], table["theta3"].min(),
             table["theta3"].max(), table["null_speed"][table["time"] >= k["settling_time"]].max()))
    assert result.status == "ok"
    assert final < 2e-3
    assert k["settling_time"] is not None and k["rms_error"] < 5e-3


def test_compute_kpis_takes_the_problem_from_the_reference_type_and_saturation_from_its_column():
    t = np.arange(15001) * 1e-4  # 1.5 s
    e = np.where(t < 0.5, 0.1, np.where(t < 1.0, 0.01, 0.001))
    table = {"time": t, "x": 0.2 + e, "y": 0.1 + 0 * t, "x_ref": 0.2 + 0 * t, "y_ref": 0.1 + 0 * t,
             "tau1": np.sin(t), "tau2": np.cos(t)}
    assert run.compute_kpis(table, arms.planar(2), "circle")["rms_error_after_transient"] == pytest.approx(0.001)
    regulation = run.compute_kpis(table, arms.planar(2), "point")["rms_error_after_transient"]
    after = t >= 0.5
    assert regulation == pytest.approx(np.sqrt(np.mean(e[after] ** 2)))
    assert run.compute_kpis(table, arms.planar(2), "point")["saturated_time"] is None
    table["saturated"] = (t >= 1.0).astype(np.int8)
    assert run.compute_kpis(table, arms.planar(2), "point")["saturated_time"] == pytest.approx(0.5)


def test_with_an_actuator_the_torque_kpis_are_of_the_applied_torque_and_the_command_variation_beside():
    rng = np.random.default_rng(3)
    t = np.arange(2001) * 1e-4
    table = {"time": t, "x": 0.2 + 0 * t, "y": 0.1 + 0 * t, "x_ref": 0.2 + 0 * t, "y_ref": 0.1 + 0 * t,
             "tau1": 40.0 * rng.standard_normal(len(t)), "tau2": 30.0 * rng.standard_normal(len(t))}
    alone = run.compute_kpis(dict(table), arms.planar(2), "point")
    assert "chattering_command" not in alone                 # no actuator: the KPIs of old
    table.update(tau_act1=np.clip(table["tau1"], -5, 5), tau_act2=np.clip(table["tau2"], -5, 5),
                 saturated=np.ones(len(t), dtype=np.int8))
    felt = run.compute_kpis(table, arms.planar(2), "point")
    # by hand: the applied torques' peak, and both total variations per second
    assert felt["max_uinf"] == max(np.abs(table["tau_act1"]).max(), np.abs(table["tau_act2"]).max()) == 5.0
    tv = lambda *us: sum(sum(abs(float(u[k + 1] - u[k])) for k in range(len(u) - 1)) for u in us) / 0.2
    assert felt["chattering"] == pytest.approx(tv(table["tau_act1"], table["tau_act2"]), rel=1e-12)
    assert felt["chattering_command"] == pytest.approx(tv(table["tau1"], table["tau2"]), rel=1e-12)
    assert alone["chattering"] == felt["chattering_command"]
    assert felt["chattering_inf"] < alone["chattering_inf"] and felt["int_uinf"] < alone["int_uinf"]


@pytest.mark.parametrize("controller", ["cv_smc", "rv_smc", "sfc", "pid"])
def test_the_controller_takes_its_motors_torque_limit(fmu_dir, controller):
    raw, base = scn.load("thesis/tracking/ideal/%s" % controller)
    preset = scn.apply_sets(raw, ["hardware.preset=lab"])
    assert run.resolve_scenario(preset, base)[0]["controller"]["tau_max"] == 5.0        # the motor's
    assert run.resolve_scenario(scn.apply_sets(preset, ["controller.tau_max=3"]), base)[0]["controller"]["tau_max"] == 3.0
    assert run.resolve_scenario(scn.apply_sets(preset, ["controller.tau_max=0"]), base)[0]["controller"]["tau_max"] == 0.0
    assert run.resolve_scenario(raw, base)[0]["controller"]["tau_max"] == 0.0          # no actuator: the FMU's
    mine = scn.apply_sets(raw, ["actuator.tau_max=0"])                                       # a motor without a limit
    assert run.resolve_scenario(mine, base)[0]["controller"]["tau_max"] == 0.0
    with pytest.raises(run.RunError, match=r"\[controller\] tau_max = 6 N.m is above \[actuator\] tau_max = 5"):
        run.resolve_scenario(scn.apply_sets(preset, ["controller.tau_max=6"]), base)


def test_a_controller_limit_above_the_motors_is_one_line_exit_2(fmu_dir, tmp_path):
    proc = cli("run", "thesis/regulation/ideal/pid", "--set", "hardware.preset=industrial",
               "--set", "controller.tau_max=10", "--out", tmp_path / "r")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and "is above [actuator] tau_max = 5" in proc.stderr

