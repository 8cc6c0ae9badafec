"""harness.cosim.native: the C stepping loop changes nothing but speed.

Both loops run in this one session, each scenario once per loop, and everything the master
returns is compared bit for bit: the record (every time series), the Boolean record, the time
axis, status, reason, failure time and the FMUs' log messages; then the KPIs of the run's
table. Covered: every thesis cell in both orderings (0.25 s: two progress blocks and a part,
noise and disturbances included), whole-length tracking with noise, a CSV reference, the
3-link arm, stored decimation with Booleans, and each failure path (an FMU error mid-run, a
non-finite state caught between blocks, a controller's guard flagged by a Boolean after a log
message). The Python loop stays a first-class path: these tests run it on every cell.
"""

import math
import subprocess
import sys

import numpy as np
import pytest

from harness.fmus import build, locations
from harness.cosim import native
from harness.core import arms
from harness.core import run, thesis

pytestmark = pytest.mark.skipif(native.library(locations.native_dir()) is None and native.compiler() is None,
                                reason="no C compiler: the native loop cannot be built here")

SHIPPED_TABLE = build.ROOT / "controller_fmus" / "reference_table.csv"


@pytest.fixture(scope="module", autouse=True)
def built(fmu_dir):
    assert native.build(locations.native_dir(), out=lambda *_: None) is not None, "the native loop did not build"


def _both(name, sets=()):
    """{loop: (Result, table)} of one scenario run by each loop."""
    out = {}
    for loop in ("python", "native"):
        prepared = run.Prepared(name, list(sets) + ["simulation.loop=%s" % loop])
        out[loop] = run.simulate(prepared)
        assert out[loop][0].loop == loop
    return out


def assert_identical(pair):
    (a, ta), (b, tb) = pair["python"], pair["native"]
    assert a.columns == b.columns and a.bool_columns == b.bool_columns
    assert a.record.shape == b.record.shape and a.record.tobytes() == b.record.tobytes()
    assert a.bool_record.tobytes() == b.bool_record.tobytes()
    assert a.time.tobytes() == b.time.tobytes()
    assert (a.status, a.reason, a.failed_at) == (b.status, b.reason, b.failed_at)
    assert a.messages == b.messages
    assert list(ta) == list(tb) and all(ta[k].tobytes() == tb[k].tobytes() for k in ta)
    ka, kb = run.compute_kpis(ta, arms.planar(2)), run.compute_kpis(tb, arms.planar(2))
    assert ka == kb or all((x == y) or (x != x and y != y) for x, y in zip(ka.values(), kb.values()))


CELLS = [(name, ordering) for name in thesis.names() for ordering in ("gauss-seidel", "jacobi")]


@pytest.mark.parametrize("name, ordering", CELLS, ids=["%s:%s" % c for c in CELLS])
def test_every_thesis_cell_is_bit_identical(name, ordering):
    pair = _both(name, ["simulation.stop=0.25", "simulation.ordering=%s" % ordering])
    assert_identical(pair)
    assert pair["native"][0].status == "ok" or "equivalent" in name


def test_a_whole_tracking_run_with_noise_is_bit_identical():
    pair = _both("thesis/tracking/noise/rv_smc")
    assert_identical(pair)
    assert len(pair["native"][0].time) == 75001


@pytest.mark.parametrize("sets", [
    ["reference.type=csv", "reference.path=%s" % SHIPPED_TABLE, "simulation.stop=1.5"],
    ["plant.links=3", "controller.d_null=1.0", "disturbance.type=white", "disturbance.std3=0.1",
     "noise.theta3_deg=0.03", "simulation.stop=0.35"],
    ["simulation.decimation=7", "noise.theta1_deg=0.5", "simulation.stop=0.2"],
], ids=["csv reference", "3-link, noise, white disturbance", "decimation 7"])
def test_other_scenarios_are_bit_identical(sets):
    assert_identical(_both("thesis/tracking/ideal/cv_smc", sets))


@pytest.mark.parametrize("ordering", ["gauss-seidel", "jacobi"])
def test_a_controller_at_factor_10_is_bit_identical(ordering):
    pair = _both("thesis/tracking/noise/cv_smc", ["controller.step=1e-3", "simulation.stop=0.25",
                                                  "simulation.ordering=%s" % ordering, "simulation.decimation=7"])
    assert_identical(pair)
    result = pair["native"][0]
    tau = result.record[:, result.columns.index("controller.tau1")]
    assert (tau == tau[np.arange(len(tau)) // 10 * 10]).all() and len(set(tau[::10])) > 20


@pytest.mark.parametrize("ordering", ["gauss-seidel", "jacobi"])
@pytest.mark.parametrize("plant, controller", [(2, 3), (3, 2)])
def test_a_non_harmonic_pair_is_bit_identical(ordering, plant, controller):
    """The plant every 2 (3) base steps, the controller every 3 (2), noise on the wires; not
    a whole number of either's steps (0.2501 s): the last rows hold."""
    from harness.core import closed_loop
    from harness.cosim.master import Master

    out = {}
    for loop in ("python", "native"):
        prepared = run.Prepared("thesis/regulation/noise/rv_smc", ["simulation.stop=0.2501"])
        d = closed_loop.diagram(prepared)
        d.component("plant").factor, d.component("controller").factor = plant, controller
        with Master(d, ordering, loop, locations.native_dir()) as m:
            out[loop] = m.run()
        assert out[loop].status == "ok" and out[loop].loop == loop
    a, b = out["python"], out["native"]
    assert a.columns == b.columns and a.record.tobytes() == b.record.tobytes()
    assert a.bool_record.tobytes() == b.bool_record.tobytes() and a.messages == b.messages
    theta = a.record[:, a.columns.index("plant.theta1")]
    assert len(theta) == 2502 and (theta == theta[np.arange(len(theta)) // plant * plant]).all()


@pytest.mark.parametrize("name, sets, reason", [
    # the plant's state turns non-finite: its doStep fails (an FMU error, partial rows kept)
    ("thesis/regulation/ideal/pid", ["controller.Kp1=1e200", "simulation.stop=0.05"],
     "plant: fmi2dostep returned discard"),
    ("thesis/regulation/ideal/pid", ["controller.Kp1=1e200", "simulation.stop=0.05",
                                     "simulation.ordering=jacobi"], "plant: fmi2dostep returned discard"),
    # the equivalent-control CV-SMC guards the stretched arm: a warning, then singular = true
    ("thesis/regulation/ideal/cv_smc", ["controller.law=equivalent", "simulation.stop=0.05",
                                        "simulation.decimation=10"], None),
    # positive feedback diverges: the plant fails at t = 0.1574 s, past the first block ...
    ("thesis/regulation/ideal/pid", ["controller.Kp1=-3e3", "simulation.stop=0.3"],
     "plant: fmi2dostep returned discard at t = 0.1574 s"),
    ("thesis/regulation/ideal/pid", ["controller.Kp1=-3e3", "simulation.stop=0.3", "simulation.ordering=jacobi"],
     "plant: fmi2dostep returned discard"),
    # ... or the controller's law overflows first (a component that publishes into its own row)
    ("thesis/regulation/ideal/pid", ["controller.Kp1=-1e4", "simulation.stop=0.3"],
     "controller: fmi2dostep returned discard at t = 0.0637 s"),
], ids=["plant error at t = 0", "plant error at t = 0, jacobi", "guard after a log message",
        "plant error mid-run", "plant error mid-run, jacobi", "controller error mid-run"])
def test_failure_paths_are_bit_identical(name, sets, reason):
    pair = _both(name, sets)
    assert_identical(pair)
    result, table = pair["native"]
    if reason:
        assert result.status == "failed" and reason in result.reason.lower()
    if "equivalent" in " ".join(sets):
        assert (table["singular"] == 1).any() and result.messages["controller"]


def test_a_non_finite_output_is_caught_between_blocks_as_in_python(monkeypatch):
    """A value that turns non-finite without an FMU error is found by the check every 1000 steps."""
    from harness.cosim import python_loop

    monkeypatch.setattr(python_loop, "CHECK_EVERY", 100)
    assert_identical(_both("thesis/regulation/ideal/pid", ["controller.Kp1=-1e6", "simulation.stop=0.3"]))


def test_native_asked_for_and_not_built_is_one_line(monkeypatch, tmp_path):
    monkeypatch.setattr(native, "library_path", lambda folder: tmp_path / "armloop-missing.so")
    with pytest.raises(run.RunError, match=r"native loop is asked for \(\[simulation\] loop = \"native\"\) but "
                                           r"not built"):
        run.Prepared("thesis/regulation/ideal/pid", ["simulation.loop=native"])
    assert native.choose("auto", locations.native_dir()) == "python"     # auto: the Python loop, silently
    monkeypatch.setenv(native.ENV, "native")
    with pytest.raises(native.NativeError, match="ARMCOSIM_LOOP=native"):
        native.choose("auto", locations.native_dir())
    monkeypatch.setenv(native.ENV, "fast")
    with pytest.raises(native.NativeError, match="ARMCOSIM_LOOP = 'fast' is not one of auto, native, python"):
        native.choose("auto", locations.native_dir())


def test_the_environment_variable_sets_the_loop_for_the_whole_process(fmu_dir, tmp_path):
    for loop in ("python", "native"):
        proc = subprocess.run([sys.executable, "-m", "harness", "run", "thesis/regulation/ideal/cv_smc",
                               "--set", "simulation.stop=0.01", "--out", str(tmp_path / loop)],
                              capture_output=True, text=True, env=dict(__import__("os").environ,
                                                                       ARMCOSIM_LOOP=loop))
        assert proc.returncode == 0, proc.stderr
        assert "(%s loop)" % loop in proc.stdout
    assert (tmp_path / "python" / "timeseries.csv").read_bytes() == (tmp_path / "native" / "timeseries.csv").read_bytes()


def test_without_a_compiler_or_with_a_failing_one_the_build_says_so(monkeypatch, tmp_path):
    monkeypatch.setattr(native, "library_path", lambda folder: tmp_path / "armloop-x.so")
    lines = []
    monkeypatch.setattr(native, "compiler", lambda: None)
    assert native.build(locations.native_dir(), out=lines.append) is None
    assert lines[-1].startswith("skipped     native loop: no C compiler")
    monkeypatch.setattr(native, "compiler", lambda: "/bin/false")
    assert native.build(locations.native_dir(), out=lines.append) is None
    assert "false failed" in lines[-1] and "the Python loop runs" in lines[-1]
    assert not list(tmp_path.iterdir())


def test_the_library_is_named_after_its_source():
    path = native.library_path(locations.native_dir())
    assert path.parent == build.ROOT / "build" / "native" and path.name.startswith("armloop-")   # a checkout's
    assert native.library(locations.native_dir()) is not None and math.isfinite(path.stat().st_size)
