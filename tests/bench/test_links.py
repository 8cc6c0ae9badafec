"""harness.bench.links: the 3-link figure (`python -m harness bench --links`) runs.

Structure only: the machine is shared, so no timing is asserted beyond being positive and finite.
"""

import math

import pytest

from harness.bench.links import LINK_CONTROLLERS, bench_links
from harness.bench.timing import BLOCK


def test_bench_links_times_both_arms_per_controller(fmu_dir):
    lines = []
    res = bench_links(rounds=2, steps=2 * BLOCK, out=lines.append)
    assert (res["rounds"], res["steps"], res["block"]) == (2, 2 * BLOCK, BLOCK)
    assert set(res["loop"]) == set(LINK_CONTROLLERS) == {"cv_smc", "rv_smc"}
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
        bench_links(rounds=1, steps=BLOCK)
