"""`[simulation] fmi = 3`: the harness runs the FMI 3.0 FMUs (fmus/fmi3/) through the same master.

The FMI 3.0 FMUs run the same Python model code on the same inputs, so every run equals the
FMI 2.0 run bit for bit (the issue's bound is 1e-12 m): every thesis cell in both orderings,
with both stepping loops, the 3-link arm, and the failure paths, whose reasons differ only in
the name of the FMI function (fmi3DoStep for fmi2DoStep). The scenario checks read the FMI
3.0 model descriptions as they read the 2.0 ones.
"""

import subprocess
import sys

import pytest

from harness.fmus import build
from harness.cosim import model_info
from harness.core import arms
from harness.core import run, scenario as scn, thesis


@pytest.fixture(scope="module", autouse=True)
def both_versions_built(fmu_dir, fmu3_dir):
    """fmus/ and fmus/fmi3/ built and current."""


def _pair(name, sets=()):
    """{fmi: (Result, table)} of one scenario run on the FMI 2.0 and on the FMI 3.0 FMUs."""
    out = {}
    for fmi in (2, 3):
        prepared = run.Prepared(name, list(sets) + ["simulation.fmi=%d" % fmi])
        assert prepared.plant_fmu.parent == scn.project_fmus(fmi).resolve()
        out[fmi] = run.simulate(prepared)
    return out


def assert_same(pair):
    (a, ta), (b, tb) = pair[2], pair[3]
    assert a.columns == b.columns and a.bool_columns == b.bool_columns
    assert a.record.shape == b.record.shape and a.record.tobytes() == b.record.tobytes()
    assert a.bool_record.tobytes() == b.bool_record.tobytes()
    assert (a.status, a.failed_at) == (b.status, b.failed_at)
    assert a.reason.replace("fmi2", "fmi3") == b.reason
    assert run.compute_kpis(ta, arms.planar(2)) == run.compute_kpis(tb, arms.planar(2))


CELLS = [(name, ordering) for name in thesis.names() for ordering in ("gauss-seidel", "jacobi")]


@pytest.mark.parametrize("name, ordering", CELLS, ids=["%s:%s" % c for c in CELLS])
def test_every_thesis_cell_on_fmi3_equals_fmi2_bit_for_bit(fmu_dir, name, ordering):
    assert_same(_pair(name, ["simulation.stop=0.25", "simulation.ordering=%s" % ordering]))


@pytest.mark.parametrize("sets", [
    ["simulation.loop=python", "simulation.stop=0.25"],
    ["plant.links=3", "controller.d_null=1.0", "simulation.stop=0.25"],
    ["plant.links=3", "controller.d_null=1.0", "simulation.stop=0.25", "simulation.loop=python"],
], ids=["python loop", "3-link", "3-link, python loop"])
def test_other_runs_on_fmi3_equal_fmi2(fmu_dir, sets):
    assert_same(_pair("thesis/tracking/noise/cv_smc", sets))


@pytest.mark.parametrize("name, sets", [
    ("thesis/regulation/ideal/pid", ["controller.Kp1=-3e3", "simulation.stop=0.3"]),
    ("thesis/regulation/ideal/pid", ["controller.Kp1=-1e4", "simulation.stop=0.3", "simulation.loop=python"]),
    ("thesis/regulation/ideal/cv_smc", ["controller.law=equivalent", "simulation.stop=0.05"]),
], ids=["plant error", "controller error, python loop", "guard"])
def test_failures_on_fmi3_are_those_on_fmi2(fmu_dir, name, sets):
    pair = _pair(name, sets)
    assert_same(pair)
    result = pair[3][0]
    if "Kp1" in sets[0]:
        assert result.status == "failed" and "fmi3DoStep returned discard" in result.reason


def test_the_fmi3_model_descriptions_declare_the_fmi2_parameters(fmu_dir):
    for spec in build.available_specs():
        two = model_info.parameters(build.fmu_dir("2.0") / (spec.identifier + ".fmu"))
        three = model_info.parameters(build.fmu_dir("3.0") / (spec.identifier + ".fmu"))
        assert list(two) == list(three), spec.identifier
        for name, p in two.items():
            q = three[name]
            assert (p.type, p.start, p.minimum, p.maximum, p.choices, p.time_exponent, p.variability) == \
                (q.type, q.start, q.minimum, q.maximum, q.choices, q.time_exponent, q.variability), (spec, name)


def test_a_run_on_fmi3_writes_a_scenario_that_runs_again(fmu_dir, tmp_path):
    out = tmp_path / "r"
    cmd = [sys.executable, "-m", "harness", "run", "thesis/regulation/ideal/rv_smc", "--set", "simulation.fmi=3",
           "--set", "simulation.stop=0.02"]
    proc = subprocess.run(cmd + ["--out", str(out)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    sc = (out / "scenario.toml").read_text()
    assert "fmi = 3" in sc and 'fmu = "RvSmc.fmu"' in sc  # a project FMU by name: fmus/fmi3/ for fmi = 3
    again = subprocess.run([sys.executable, "-m", "harness", "run", str(out / "scenario.toml"), "--out",
                            str(tmp_path / "again")], capture_output=True, text=True)
    assert again.returncode == 0, again.stderr
    assert (tmp_path / "again" / "timeseries.csv").read_bytes() == (out / "timeseries.csv").read_bytes()


@pytest.mark.parametrize("value, message", [
    ("4", "[simulation] fmi = 4 must be 2 or 3 (the FMI version of the project's FMUs)"),
    ('"3"', '[simulation] fmi = "3" must be 2 or 3'),
])
def test_a_bad_fmi_version_is_one_line(fmu_dir, tmp_path, value, message):
    proc = subprocess.run([sys.executable, "-m", "harness", "run", "thesis/regulation/ideal/pid", "--set",
                           "simulation.fmi=%s" % value, "--out", str(tmp_path / "r")], capture_output=True, text=True)
    assert proc.returncode == 2 and message in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
