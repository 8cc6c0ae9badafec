"""Time scaling of a controller's gains ([controller] time_scale) and gains files."""

import subprocess
import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import pytest

from harness.core import gains, run
from harness.cosim import model_info

CONTROLLERS = ("CvSmc", "RvSmc", "Sfc", "Pid")


def _seconds_exponent(fmu, variable):
    """The power of s in a variable's unit, from the model description's UnitDefinitions."""
    with zipfile.ZipFile(fmu) as z:
        root = ElementTree.fromstring(z.read("modelDescription.xml"))
    units = {u.get("name"): int((u.find("BaseUnit").get("s")) or 0) for u in root.iter("Unit")}
    for v in root.iter("ScalarVariable"):
        if v.get("name") == variable:
            return units[v.find("Real").get("unit")]
    raise KeyError(variable)


@pytest.mark.parametrize("name", CONTROLLERS)
def test_time_exponents_follow_from_the_units(fmu_dir, name):
    """A gain's time exponent is minus the power of s in its unit: an independent check of each
    declaration (lam [s] -1; Kd, K11 [1/s] 1; Kp, K12 [rad/(m.s2)] 2; Ki [1/s3] 3; the CV-SMC's
    k [N = kg.m/s2] 2; the RV-SMC's k [m/s] 1)."""
    fmu = fmu_dir / ("%s.fmu" % name)
    declared = model_info.parameters(fmu)
    exps = gains.time_exponents(declared)
    assert exps, name
    for gain, n in exps.items():
        assert n == -_seconds_exponent(fmu, gain), (name, gain)
    # what is not scaled: the boundary layer (a length) and the torque limit
    for other in ("eps", "tau_max", "m1", "l1", "g"):
        if other in declared:
            assert other not in exps, (name, other)


def _settling(name, a, sets=()):
    r = run.Prepared(name, ["controller.time_scale=%r" % a] + list(sets))
    report = run.execute(r, Path(__import__("tempfile").mkdtemp())).report
    assert report["status"] == "ok"
    return report["kpis"]["settling_time"], r.scenario["controller"]


@pytest.mark.parametrize("controller", ["pid", "sfc"])
def test_exact_model_scaling_halves_the_settling_time(fmu_dir, controller):
    """Feedback linearisation with an exact model: every closed-loop pole times a, so the
    settling time at a = 2 is half the one at a = 1 (to 1 %, the sampling at h = 0.1 ms aside)."""
    t1, c1 = _settling("thesis/regulation/ideal/%s" % controller, 1.0)
    t2, c2 = _settling("thesis/regulation/ideal/%s" % controller, 2.0)
    assert t2 / t1 == pytest.approx(0.5, rel=0.01)
    exps = gains.time_exponents(model_info.parameters(fmu_dir / c1["fmu"]))
    for g, n in exps.items():
        assert c2[g] == c1["base_gains"][g] * 2.0 ** n
        assert c2["base_gains"][g] == c1[g]


def test_scenario_records_time_scale_and_reruns_bit_for_bit(fmu_dir, tmp_path):
    base = ["simulation.stop=0.05"]
    p = run.Prepared("thesis/regulation/ideal/cv_smc", base + ["controller.time_scale=0.5"])
    run.execute(p, tmp_path / "a")
    written = (tmp_path / "a" / "scenario.toml").read_text()
    assert "time_scale = 0.5" in written and "[controller.base_gains]" in written
    ctrl = p.scenario["controller"]
    assert ctrl["lam"] == 0.05 / 0.5 and ctrl["k"] == 750.0 * 0.25 and ctrl["eps"] == 0.0
    again = run.Prepared(tmp_path / "a" / "scenario.toml")
    run.execute(again, tmp_path / "b")
    for f in ("scenario.toml", "timeseries.csv", "kpis.json"):
        assert (tmp_path / "a" / f).read_bytes() == (tmp_path / "b" / f).read_bytes(), f
    # a scaled gain edited by hand disagrees with base_gains x time_scale^n: refused
    (tmp_path / "c.toml").write_text(written.replace("k = 187.5", "k = 200.0"))
    with pytest.raises(run.RunError, match=r"\[controller\] k = 200.0 disagrees with base_gains.k"):
        run.Prepared(tmp_path / "c.toml")
    # the same scenario without time_scale is unchanged: no base_gains recorded
    plain = run.Prepared("thesis/regulation/ideal/cv_smc", base)
    assert "base_gains" not in plain.scenario["controller"]


@pytest.mark.parametrize("value", ["0", "-1.0", "nan", "inf", '"fast"', "true", "[2.0]", "1e308"])
def test_bad_time_scale_is_one_line_exit_2(fmu_dir, tmp_path, value):
    res = subprocess.run([sys.executable, "-m", "harness", "run", "thesis/regulation/ideal/sfc", "--out",
                          str(tmp_path / "o"), "--set", "controller.time_scale=%s" % value],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 2, res.stderr
    assert res.stderr.count("\n") == 1 and "time_scale" in res.stderr and "Traceback" not in res.stderr
    assert not (tmp_path / "o" / "timeseries.csv").exists()


def test_time_scale_on_the_plant_is_unknown(fmu_dir):
    with pytest.raises(run.RunError, match=r"\[plant\] time_scale: Manipulator.fmu has no parameter"):
        run.Prepared("thesis/regulation/ideal/pid", ["plant.time_scale=2.0"])


def test_gains_file_reading(tmp_path):
    (tmp_path / "g.toml").write_text('[regulation.pid]\nKp1 = 1.0\ntime_scale = 0.5\nstatus = "ok"\n')
    data = gains.read(tmp_path / "g.toml")
    assert gains.gains_of(data["regulation"]["pid"]) == {"Kp1": 1.0}
    (tmp_path / "bad.toml").write_text("regulation = 3\n")
    with pytest.raises(gains.GainsError, match="one table per controller"):
        gains.read(tmp_path / "bad.toml")
    with pytest.raises(gains.GainsError, match="cannot read"):
        gains.read(tmp_path / "none.toml")
