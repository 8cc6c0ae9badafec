"""harness.bench.probe: the thread-state probe (`python -m harness bench --engines`) runs.

Structure only: the machine is shared, so no timing is asserted beyond being positive and finite.
"""

import math
import shutil

import pytest

from harness.bench import probe


def test_thread_state_probe_measures_both_kinds_of_thread(fmu_dir):
    if shutil.which("gcc") is None:
        pytest.skip("the probe compiles a C helper: no gcc on this machine")
    lines = []
    result = probe.thread_state_probe(n=2000, repeats=1, out=lines.append)
    assert set(result) == {"with", "without"}
    assert all(math.isfinite(v) and v > 0 for v in result.values())
    assert lines and "from a new thread without one" in lines[0]
