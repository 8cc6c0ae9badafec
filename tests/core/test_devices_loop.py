"""[sensor] and [actuator] in a run: the encoder and the actuator FMUs in the loop, their refusals,
their columns, and identities that leave the run as it was (docs/scenarios.md, "[sensor]", "[actuator]")."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from harness.core import arms, run

SHORT = ["simulation.stop=0.05", "controller.step=1e-3"]
DEVICES = ["sensor.counts=4096", "sensor.rate=difference", "sensor.cutoff=200.0", "sensor.delay=1",
           "actuator.tau_a=1e-3", "actuator.tau_max=5.0", "actuator.slew=0.0"]
LINKS3 = ["plant.links=3", "controller.d_null=1.0"]


def cli(*args):
    return subprocess.run([sys.executable, "-m", "harness", *map(str, args)], capture_output=True, text=True)


def sets(*assignments):
    return [a for assignment in assignments for a in ("--set", assignment)]


@pytest.mark.parametrize("assignment, message", [
    ("sensor.resolution=3", "[sensor] resolution: Encoder.fmu has no parameter 'resolution'"),
    ("actuator.gain=3", "[actuator] gain: Actuator.fmu has no parameter 'gain'"),
    ("sensor.counts=-1", "[sensor] counts = -1 must be an integer in [0, "),
    ("sensor.cutoff=-1.0", "[sensor] cutoff = -1.0 must be a finite number >= 0.0"),
    ("actuator.tau_a=-1e-3", "[actuator] tau_a = -0.001 must be a finite number >= 0.0"),
    ("actuator.slew=-1.0", "[actuator] slew = -1.0 must be a finite number >= 0.0"),
    ("actuator.tau_max=-5.0", "[actuator] tau_max = -5.0 must be a finite number >= 0.0"),
    ("actuator.bits=1", "[actuator] bits = 1 must be 0 (no quantiser) or at least 2"),
    ("sensor.delay=-1", "[sensor] delay = -1 must be an integer in [0, "),
    ("sensor.delay=1.5", "[sensor] delay = 1.5 must be an integer"),
    ("actuator.delay=-2", "[actuator] delay = -2 must be an integer in [0, "),
    ("sensor.cutoff=600.0", "[sensor] cutoff = 600.0 must be at most half the sampling rate, "
                            "1 / (2 step) = 500.0 Hz"),
    ("sensor.rate=average", '[sensor] rate = "average" is not exact or difference'),
    ("sensor.step=1.5e-4", "[sensor] step = 0.00015 is not a whole multiple of the base step"),
    ("actuator.step=0", "[actuator] step = 0 must be positive"),
    ("sensor.fmu=Nope.fmu", "FMU file 'Nope.fmu' not found"),
    ("sensor.fmu=Encoder3.fmu", "[plant] links = 2, but [sensor] fmu = Encoder3.fmu is an encoder of 3 joints"),
    ("actuator.fmu=Actuator3.fmu", "[plant] links = 2, but [actuator] fmu = Actuator3.fmu is an actuator of 3"),
])
def test_each_refusal_is_one_line_exit_2(fmu_dir, tmp_path, assignment, message):
    proc = cli("run", "thesis/regulation/ideal/cv_smc", "--out", tmp_path / "r", *sets(*SHORT, *DEVICES, assignment))
    assert proc.returncode == 2, proc.stderr
    assert message in proc.stderr
    assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


def test_bits_need_a_torque_limit_and_a_cutoff_a_difference(fmu_dir, tmp_path):
    for extra, message in ((["actuator.tau_max=0.0", "actuator.bits=8"], "[actuator] bits = 8 needs tau_max > 0"),
                           (["sensor.rate=exact"], "[sensor] cutoff = 200.0 must be 0 unless rate")):
        proc = cli("run", "thesis/regulation/ideal/cv_smc", "--out", tmp_path / "r", *sets(*SHORT, *DEVICES, *extra))
        assert proc.returncode == 2 and message in proc.stderr, proc.stderr


def _read(out):
    with open(out / "timeseries.csv") as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1, ndmin=2)
    return {name: data[:, j] for j, name in enumerate(header)}, header


@pytest.mark.parametrize("scenario, links, extra", [("thesis/regulation/ideal/cv_smc", 2, []),
                                                    ("thesis/tracking/ideal/cv_smc", 3, LINKS3)])
def test_a_run_with_both_devices_quantises_and_saturates(fmu_dir, tmp_path, scenario, links, extra):
    out = tmp_path / "r"
    # the controller without a limit of its own (it takes the motor's otherwise), so the actuator clips
    proc = cli("run", scenario, "--out", out, *sets(*SHORT, *extra, *DEVICES, "controller.tau_max=0.0"))
    assert proc.returncode == 0, proc.stderr
    table, header = _read(out)
    plain = arms.planar(links).base_columns()
    assert header[:len(plain)] == list(plain)
    assert header[-len(arms.device_columns(links)):] == list(arms.device_columns(links))
    q = 2 * math.pi / 4096
    for i in range(1, links + 1):
        steps = table["theta%d_meas" % i] / q
        assert np.allclose(steps, np.round(steps), rtol=0, atol=1e-6)   # on the staircase of 2 pi / counts
        assert np.all(np.abs(table["tau_act%d" % i]) <= 5.0)
    assert set(np.unique(table["saturated"])) <= {0, 1} and table["saturated"].max() == 1
    kpis = json.loads((out / "kpis.json").read_text())
    assert kpis["status"] == "ok" and kpis["kpis"]["saturated_time"] > 0
    written = (out / "scenario.toml").read_text()
    assert 'fmu = "%s"' % ("Encoder.fmu" if links == 2 else "Encoder3.fmu") in written
    again = tmp_path / "again"
    assert cli("run", out / "scenario.toml", "--out", again).returncode == 0
    assert (again / "timeseries.csv").read_bytes() == (out / "timeseries.csv").read_bytes()


@pytest.mark.parametrize("extra", [[], ["simulation.fmi=3"], ["noise.theta1=1e-3"], LINKS3])
def test_identity_devices_leave_the_run_bit_for_bit(fmu_dir, fmu3_dir, extra):
    base = SHORT + extra
    plain = run.simulate(run.Prepared("thesis/regulation/ideal/cv_smc", base))[1]
    identity = ["sensor.counts=0", "sensor.rate=exact", "sensor.delay=0", "actuator.tau_max=0.0",
                "actuator.bits=0", "actuator.slew=0.0", "actuator.tau_a=0.0", "actuator.delay=0"]
    devices = run.simulate(run.Prepared("thesis/regulation/ideal/cv_smc", base + identity))[1]
    assert all(np.array_equal(plain[name], devices[name]) for name in plain)
    links = 3 if LINKS3 == extra else 2
    for i in range(1, links + 1):
        assert np.array_equal(devices["tau_act%d" % i], plain["tau%d" % i])
    assert not devices["saturated"].any()


def test_without_devices_the_table_has_no_device_columns(fmu_dir):
    table = run.simulate(run.Prepared("thesis/regulation/ideal/cv_smc", SHORT))[1]
    assert not set(arms.device_columns(2)) & set(table)
    only = run.simulate(run.Prepared("thesis/regulation/ideal/cv_smc", SHORT + ["sensor.counts=0"]))[1]
    assert list(only)[-4:] == list(arms.device_columns(2, ("sensor",)))


def test_both_forms_run_the_same_loop_with_devices(fmu_dir):
    from harness.interop import system

    both = SHORT + ["sensor.counts=4096", "sensor.rate=difference", "sensor.delay=1", "actuator.tau_max=5.0",
                    "actuator.tau_a=1e-3"]
    table = run.simulate(run.Prepared("thesis/regulation/ideal/cv_smc", both))[1]
    signals = system.run(system.from_scenario("thesis/regulation/ideal/cv_smc", both), "gauss-seidel")
    for name in ("x", "y", "theta1_meas", "tau_act2"):
        source = "plant.x" if name == "x" else "plant.y" if name == "y" else (
            "sensor." + name if name.endswith("_meas") else "actuator.tau2")
        assert np.array_equal(signals[source], table[name]), name
