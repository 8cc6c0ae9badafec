"""harness.bench's thread-state probe runs (its figures are printed by `python -m harness bench --engines`)."""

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
