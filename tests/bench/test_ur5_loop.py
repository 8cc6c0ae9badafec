"""harness.bench.ur5_loop: the UR5's closed loop (`python -m harness bench --ur5-loop`) timed.

Structure only: the machine is shared, so no timing is asserted beyond being positive and finite
and the derived figures following from the measured one.
"""

import math

import pytest

from harness.bench import ur5_loop
from harness.bench.timing import BLOCK
from harness.core import ur5_study


def test_bench_ur5_times_each_case(fmu_dir, fmu3_dir):
    lines = []
    cases = (("cv_smc", 2), ("rv_smc", 3))
    res = ur5_loop.bench_ur5_loop(rounds=1, steps=2 * BLOCK, out=lines.append, cases=cases)
    assert set(res) == set(cases) and set(ur5_loop.CASES) == {(c, f) for c in ur5_study.CONTROLLERS for f in (2, 3)}
    for (c, fmi), row in res.items():
        assert math.isfinite(row["us"]) and row["us"] > 0 and row["blocks"] == 1
        assert row["steps_per_s"] == pytest.approx(1e6 / row["us"])
        assert row["realtime"] == pytest.approx(row["steps_per_s"] * ur5_study.STEP)
        assert any(line.split()[:2] == [c, str(fmi)] for line in lines)
    assert "UR5's closed loop" in lines[0]
