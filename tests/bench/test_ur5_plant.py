"""harness.bench.ur5_plant: the UR5 plant's bench and its step-accuracy study run, on short versions.

The bench's timings: structure only (the machine is shared). The accuracy study: the errors
must fall with max_step as RK4's do (the full table is docs/performance.md's).
"""

import math

import pytest

from harness.bench.timing import BLOCK
from harness.bench.ur5_plant import MOTIONS, bench_ur5, step_accuracy


def test_bench_ur5_times_the_do_step_and_the_physics_calls(fmu_dir):
    lines = []
    res = bench_ur5(rounds=2, steps=BLOCK, out=lines.append)
    assert (res["rounds"], res["steps"]) == (2, BLOCK)
    assert set(res["physics"]) == {"mass_matrix", "bias", "forward_dynamics"}
    for row in [res["do_step"]] + list(res["physics"].values()):
        assert math.isfinite(row["median_us"]) and row["median_us"] > 0
        assert row["per_s"] == pytest.approx(1e6 / row["median_us"])
        assert len(row["samples"]) == 2
    assert "Ur5.fmu" in lines[0] and any("doStep" in line for line in lines)
    with pytest.raises(ValueError, match="at least"):
        bench_ur5(rounds=1, steps=BLOCK - 1)


def test_step_accuracy_errors_fall_with_the_step(fmu_dir):
    lines = []
    res = step_accuracy(max_steps=(1e-3, 5e-3), reference=2.5e-4, h=5e-3, stop=0.05, out=lines.append)
    assert set(res) == set(MOTIONS)
    for motion in MOTIONS:
        (j1, p1), (j5, p5) = res[motion][1e-3], res[motion][5e-3]
        assert 0 < j1 < j5 and 0 < p1 < p5
        assert p5 < 1e-4     # a 5 ms RK4 step over 50 ms of motion stays well under a tenth of a millimetre
    assert len(lines) == 2 + 2 * len(MOTIONS)
    with pytest.raises(ValueError, match="must lie in"):
        step_accuracy(max_steps=(1e-2,), h=5e-3)


def test_the_command_line_runs_the_ur5_bench_alone(fmu_dir, capsys):
    from harness import cli

    assert cli.main(["bench", "--ur5", "--rounds", "1"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("UR5 plant (fmus/Ur5.fmu") and "forward_dynamics" in out
    assert "3-link" not in out and "max_step against" not in out
