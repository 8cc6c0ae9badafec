"""harness.bench's thread-state probe (`python -m harness bench --engines`) and 3-link figure (`--links`) run.

Structure only: the machine is shared, so no timing is asserted beyond being positive and finite.
"""

import math
import shutil

import pytest

from harness import bench


def test_thread_state_probe_measures_both_kinds_of_thread(fmu_dir):
    if shutil.which("gcc") is None:
        pytest.skip("the probe compiles a C helper: no gcc on this machine")
    lines = []
    result = bench.thread_state_probe(n=2000, repeats=1, out=lines.append)
    assert set(result) == {"with", "without"}
    assert all(math.isfinite(v) and v > 0 for v in result.values())
    assert lines and "from a new thread without one" in lines[0]


def test_bench_links_times_both_arms_per_controller(fmu_dir):
    lines = []
    res = bench.bench_links(rounds=2, steps=2 * bench.BLOCK, out=lines.append)
    assert (res["rounds"], res["steps"], res["block"]) == (2, 2 * bench.BLOCK, bench.BLOCK)
    assert set(res["loop"]) == set(bench.LINK_CONTROLLERS) == {"cv_smc", "rv_smc"}
    assert set(res["alone"]) == {"plant", "cv_smc", "rv_smc"}
    rows = list(res["loop"].values()) + list(res["alone"].values())
    for row in rows:
        for key in ("us_per_step", "steps_per_s", "blocks", "samples"):
            assert set(row[key]) == {2, 3}, key
        for links in (2, 3):
            us = row["us_per_step"][links]
            assert math.isfinite(us) and us > 0
            assert row["steps_per_s"][links] == pytest.approx(1e6 / us)
            assert row["blocks"][links] == len(row["samples"][links])
        assert row["ratio"] == pytest.approx(row["us_per_step"][3] / row["us_per_step"][2])
    # Each run's first block (start-up) is dropped: 2000 steps give one block a run, two rounds two.
    assert all(r["blocks"] == {2: 2, 3: 2} for r in res["loop"].values())
    assert all(r["blocks"] == {2: 4, 3: 4} for r in res["alone"].values())
    assert res["alone"]["plant"]["fmu"] == {2: "Manipulator.fmu", 3: "Manipulator3.fmu"}
    assert res["alone"]["cv_smc"]["fmu"] == {2: "CvSmc.fmu", 3: "CvSmc3.fmu"}
    assert res["alone"]["rv_smc"]["fmu"] == {2: "RvSmc.fmu", 3: "RvSmc3.fmu"}
    text = "\n".join(lines)
    assert "3-link arm vs 2-link" in lines[0] and "steps/s" in lines[1]
    for c in ("cv_smc", "rv_smc"):
        table_row = next(line for line in lines if line.split()[:1] == [c])
        assert format(res["loop"][c]["ratio"], ".2f") in table_row
    assert "Manipulator / Manipulator3" in text and "RvSmc / RvSmc3" in text
    assert sum("plant doStep" in line for line in lines) == 2
    with pytest.raises(ValueError, match="at least"):
        bench.bench_links(rounds=1, steps=bench.BLOCK)


def test_bench_steps_times_both_loops_and_both_floors(fmu_dir, monkeypatch):
    from harness.core import native

    monkeypatch.setattr(bench, "_whole_run", lambda: (1.0, 70.0, 75000))   # the subprocess run is not the point
    lines = []
    res = bench.bench_steps(rounds=1, steps=3 * bench.BLOCK, out=lines.append)
    built = native.library() is not None
    assert set(res["loops_us_per_step"]) == ({"native", "python"} if built else {"python"})
    assert res["harness_us_per_step"] == res["loops_us_per_step"]["native" if built else "python"]
    assert set(res["floors_us_per_step"]) == set(bench.FLOORS)
    values = list(res["loops_us_per_step"].values()) + list(res["floors_us_per_step"].values())
    if built:
        values.append(res["c_floor_us_per_step"])
        assert any("C floor" in line and "python loop / native loop" in line for line in lines)
        assert any(line.strip().startswith("floor, C (native_loop.c arm_floor)") for line in lines)
    assert all(math.isfinite(v) and v > 0 for v in values)
    assert res["blocks"] == 2   # 3000 steps: the progress callback at 1000, 2000, 3000


def test_the_c_floor_makes_the_masters_calls_on_its_layout(fmu_dir):
    from harness.core import native, run

    if native.library() is None:
        pytest.skip("the native loop is not built here")
    prepared = run.Prepared(bench.SCENARIO, ["simulation.stop=0.3"])
    with prepared.master() as master:
        blocks = master.native_floor(0.0, 1e-4, prepared.n, 1000, 10)
        x = master.instances["plant"].get_reals(["x"])[0]
    assert len(blocks) == 3 and all(b > 0 for b in blocks)
    _, table = run.simulate(prepared)
    assert x == pytest.approx(table["x"][-1], abs=1e-12)   # the floor drove the same loop to the same place


def test_bench_fmi_times_both_versions_per_loop(fmu_dir, fmu3_dir):
    from harness.core import native

    lines = []
    res = bench.bench_fmi(rounds=2, steps=2 * bench.BLOCK, out=lines.append)
    assert set(res) == ({"native", "python"} if native.library() is not None else {"python"})
    for loop, row in res.items():
        assert all(math.isfinite(row[f]) and row[f] > 0 for f in (2, 3))
        assert row["ratio"] == pytest.approx(row[3] / row[2]) and row["blocks"] == 2
        assert any(line.split()[:1] == [loop] and format(row["ratio"], ".3f") in line for line in lines)
    assert "FMI 3.0 vs FMI 2.0" in lines[0]
