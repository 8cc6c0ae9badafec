"""harness.bench.steps: the per-step figures (`python -m harness bench`) run.

Structure only: the machine is shared, so no timing is asserted beyond being positive and finite.
"""

import math

from harness.fmus import locations
from harness.bench import steps
from harness.bench.floors import FLOORS
from harness.bench.timing import BLOCK


def test_bench_steps_times_both_loops_and_both_floors(fmu_dir, monkeypatch):
    from harness.cosim import native

    monkeypatch.setattr(steps, "_whole_run", lambda: (1.0, 70.0, 75000))   # the subprocess run is not the point
    lines = []
    res = steps.bench_steps(rounds=1, steps=3 * BLOCK, out=lines.append)
    built = native.library(locations.native_dir()) is not None
    assert set(res["loops_us_per_step"]) == ({"native", "python"} if built else {"python"})
    assert res["harness_us_per_step"] == res["loops_us_per_step"]["native" if built else "python"]
    assert set(res["floors_us_per_step"]) == set(FLOORS)
    values = list(res["loops_us_per_step"].values()) + list(res["floors_us_per_step"].values())
    if built:
        values.append(res["c_floor_us_per_step"])
        assert any("C floor" in line and "python loop / native loop" in line for line in lines)
        assert any(line.strip().startswith("floor, C (native_loop.c arm_floor)") for line in lines)
    assert all(math.isfinite(v) and v > 0 for v in values)
    assert res["blocks"] == 2   # 3000 steps: the progress callback at 1000, 2000, 3000
    assert math.isfinite(res["rated_us_per_step"]) and res["rated_us_per_step"] > 0
    assert any("controller at 1e-3 s" in line and "/ controller at 1e-4 s = " in line for line in lines)
