"""harness.bench.fmi_versions: FMI 3.0 against FMI 2.0 (`python -m harness bench --fmi`) runs.

Structure only: the machine is shared, so no timing is asserted beyond being positive and finite.
"""

import math

import pytest

from harness.fmus import locations
from harness.bench import fmi_versions
from harness.bench.timing import BLOCK


def test_bench_fmi_times_both_versions_per_loop(fmu_dir, fmu3_dir):
    from harness.cosim import native

    lines = []
    res = fmi_versions.bench_fmi(rounds=2, steps=2 * BLOCK, out=lines.append)
    assert set(res) == ({"native", "python"} if native.library(locations.native_dir()) is not None else {"python"})
    for loop, row in res.items():
        assert all(math.isfinite(row[f]) and row[f] > 0 for f in (2, 3))
        assert row["ratio"] == pytest.approx(row[3] / row[2]) and row["blocks"] == 2
        assert any(line.split()[:1] == [loop] and format(row["ratio"], ".3f") in line for line in lines)
    assert "FMI 3.0 vs FMI 2.0" in lines[0]
