"""Multi-rate co-simulation (docs/models.md, "Multi-rate co-simulation"): each component at its own step.

A Trajectory FMU (a circle: x_ref(t) differs at every base step) feeds a SensorNoise FMU
with zero noise, which publishes at each of its steps the value it was given: its column
shows what the target saw and when. The expected sequences are written out by hand, as
rows of the source's column.
"""

import subprocess
import sys

import pytest

from harness.fmus import build, locations
from harness.cosim import diagram as dg, native
from harness.core import scenario as scn
from harness.cosim.diagram import Component, Connection, ConfigError, Diagram
from harness.cosim.master import Master

H = 1e-4
LOOPS = ("python", "native") if native.library(locations.native_dir()) is not None or native.compiler() is not None else ("python",)


@pytest.fixture(scope="module", autouse=True)
def built(fmu_dir):
    native.build(locations.native_dir(), out=lambda *_: None)


def _pair(fmu_dir, d_src, d_dst, ordering, loop, n=18, target_first=False):
    """(source column, target column) of trajectory (factor d_src) -> sensor (factor d_dst)."""
    src = Component("src", fmu_dir / "Trajectory.fmu", {"shape": "circle", "center_x": 0.0, "center_y": 0.0,
                                                        "radius": 1.0, "period": 0.01}, factor=d_src)
    dst = Component("dst", fmu_dir / "SensorNoise.fmu", {}, factor=d_dst)
    parts = [dst, src] if target_first else [src, dst]
    d = Diagram("pair", parts, [Connection("src.x_ref", "dst.theta1")], 0.0, n * H, H)
    with Master(d, ordering, loop, locations.native_dir()) as m:
        result = m.run()
    assert result.status == "ok", result.reason
    signals = result.signals()
    return signals["src.x_ref"], signals["dst.theta1_meas"]


@pytest.mark.parametrize("loop", LOOPS)
@pytest.mark.parametrize("factors, seen", [
    # source 2, target 3: transfers at multiples of lcm = 6 only; the target steps at 0, 3, 6, 9,
    # 12, 15 and reads the source at 0, 0, 6, 6, 12, 12; each reading lands 3 rows on.
    ((2, 3), [0, 0, 0, 0, 0, 0, 0, 0, 0, 6, 6, 6, 6, 6, 6, 12, 12, 12, 12]),
    # source 3, target 2: the target steps at 0, 2, ..., 16 and reads 0, 0, 0, 6, 6, 6, 12, 12, 12.
    ((3, 2), [0, 0, 0, 0, 0, 0, 0, 0, 6, 6, 6, 6, 6, 6, 12, 12, 12, 12, 12]),
    # harmonic: source 1, target 3 reads at its own steps 0, 3, 6, ...
    ((1, 3), [0, 0, 0, 0, 0, 0, 3, 3, 3, 6, 6, 6, 9, 9, 9, 12, 12, 12, 15]),
])
def test_jacobi_transfers_at_the_common_points_as_libcosim(fmu_dir, loop, factors, seen):
    source, target = _pair(fmu_dir, *factors, "jacobi", loop)
    d_src = factors[0]
    held = [(r // d_src) * d_src for r in range(19)]   # the source's own column: zero-order hold
    assert source.tolist() == [source[r] for r in held]
    assert len(set(source[::d_src].tolist())) == len(source[::d_src])   # distinct at each of its points
    assert target.tolist() == [source[r] for r in seen]


@pytest.mark.parametrize("loop", LOOPS)
def test_gauss_seidel_reads_the_latest_held_value(fmu_dir, loop):
    """Target listed first: at each of its steps it reads the source's row, the value the
    source last published (its steps at 0, 3, 6, ... read rows 0, 2, 6, 8, 12, 14)."""
    source, target = _pair(fmu_dir, 2, 3, "gauss-seidel", loop, target_first=True)
    seen = [0, 0, 0, 0, 0, 0, 2, 2, 2, 6, 6, 6, 8, 8, 8, 12, 12, 12, 14]
    assert target.tolist() == [source[r] for r in seen]


@pytest.mark.parametrize("ordering", ["gauss-seidel", "jacobi"])
def test_a_factor_that_does_not_divide_the_run_holds_to_the_end(fmu_dir, ordering):
    out = {loop: _pair(fmu_dir, 4, 3, ordering, loop, n=10) for loop in LOOPS}
    source, target = out[LOOPS[0]]
    assert len(source) == 11 and source[8:].tolist() == [source[8]] * 3
    for loop in LOOPS[1:]:
        assert all(a.tobytes() == b.tobytes() for a, b in zip(out[loop], out[LOOPS[0]]))


def test_a_component_factor_must_be_a_positive_integer(fmu_dir):
    bad = Component("dst", fmu_dir / "SensorNoise.fmu", {}, factor=0)
    with pytest.raises(ConfigError, match="factor must be an integer >= 1"):
        Diagram("d", [bad], [], 0.0, 1e-3, H).check()


@pytest.mark.parametrize("step, factor", [(1e-4, 1), (3e-4, 3), (1e-3, 10), (0.5, 5000), (1.0, 10000)])
def test_factor_of_a_step(step, factor):
    assert dg.factor("[controller] step", step, H, 1.0) == factor


@pytest.mark.parametrize("step, words", [
    (1.5e-4, "is not a whole multiple of the base step [simulation] step = 0.0001"),
    (1e-4 * (1 + 1e-7), "is not a whole multiple"),
    (0.0, "must be positive"), (-1e-3, "must be positive"), (1.5, "at most the run's 1.0 s"),
])
def test_a_step_that_is_not_a_multiple_is_refused(step, words):
    with pytest.raises(ConfigError, match="controller\\] step = .*" + words.replace("[", "\\[").replace(".", "\\.")):
        dg.factor("[controller] step", step, H, 1.0)


def test_the_scenario_key_sets_the_controllers_factor():
    raw, base = scn.load("thesis/regulation/ideal/pid")
    sc = scn.resolve(raw, base)
    assert scn.factor(sc, "controller") == 1 and "step" not in sc["controller"]
    sc = scn.resolve(scn.apply_sets(raw, ["controller.step=1e-3"]), base)
    assert scn.factor(sc, "controller") == 10
    for value, words in (("2.5e-4", "not a whole multiple"), ("0", "positive"), ("\"x\"", "positive"),
                         ("3.0", "at most")):
        with pytest.raises(scn.ScenarioError, match=words):
            scn.resolve(scn.apply_sets(raw, ["controller.step=" + value]), base)


def test_the_command_refuses_a_bad_step_in_one_line(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "harness", "run", "thesis/regulation/ideal/pid",
                           "--set", "controller.step=2.5e-4", "--out", str(tmp_path / "x")],
                          capture_output=True, text=True, cwd=build.ROOT)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "[controller] step = 0.00025" in lines[0] and "step = 0.0001" in lines[0]
