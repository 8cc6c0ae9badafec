"""The harness beside the engines (harness.interop.harness_engine): configured as fmpy.ssp starts, and timed.

Short runs: 0.3 s at h = 1e-3 s of the PID loop with a disturbance (tau_d
start values on the plant's unconnected inputs).
"""

import subprocess
import sys

import pytest

from harness.cosim.diagram import Diagram
from harness.interop import engines, harness_engine, ssp, system as hs

SHORT = ["simulation.step=1e-3", "simulation.stop=0.3"]
SCENARIO = "thesis/regulation/disturbance/pid"


@pytest.fixture(scope="module")
def pid_disturbance(fmu_dir):
    return hs.from_scenario(SCENARIO, SHORT)


def test_harness_fmpy_convention_zeroes_the_first_inputs(pid_disturbance):
    """Configured like fmpy.ssp, the plant gets no torque over the first step, and then the loop's."""
    s = pid_disturbance
    z = harness_engine.harness_fmpy_convention(s)
    jacobi = hs.run(s, "jacobi")
    h = s.step
    plant = s.component("plant")  # its tau_d start values (unconnected inputs) still apply
    alone = hs.run(Diagram("plant, no torque", [plant], [], s.start, s.start + h, h))
    for v in engines.OBSERVED:
        assert z[v][0] == jacobi[v][0]
        assert z[v][1] == alone[v][1] != jacobi[v][1]


def test_timing_too_short_a_run_is_an_error_of_the_engines_command(pid_disturbance, tmp_path):
    """`python -m harness.interop.engine_cli time harness` reports the harness's EngineError as an error line."""
    archive = ssp.export(pid_disturbance, tmp_path / "pid.ssp")
    proc = subprocess.run([sys.executable, "-m", "harness.interop.engine_cli", "time", "harness", str(archive)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1, proc.stderr
    assert proc.stderr.strip().splitlines()[-1] == "error: harness: give at least 2000 steps to time"
