"""Random FMI call sequences, legal and illegal, on every FMU of both versions, against the standard.

support.fmi_calls drives one FMU through hypothesis's RuleBasedStateMachine and checks each
call against support.fmi_standard (the FMI 2.0 / 3.0 co-simulation state machines, and what
pythonfmu's binaries let a refusal look like). Each FMU's machine runs in a process of its
own: a crash (a segmentation fault in a binary) fails that FMU's test with the signal and the
last calls made, instead of taking the test session down.

The budget is small for CI (all 28 FMUs within about a minute); `ARMCOSIM_SOAK=N` multiplies
the number of sequences by N and draws them at random instead of the fixed CI sequences; with
`-s` each FMU prints its counts (sequences, FMI calls, illegal calls and how many were refused).
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

NAMES = ["Manipulator", "Manipulator3", "Ur5", "CvSmc", "RvSmc", "Sfc", "Pid", "CvSmc3", "RvSmc3", "Trajectory",
         "SensorNoise", "Encoder", "Encoder3", "Actuator", "Actuator3"]
SOAK = int(os.environ.get("ARMCOSIM_SOAK", "0") or 0)
EXAMPLES, STEPS = 25 * max(SOAK, 1), 40
TESTS = Path(__file__).resolve().parents[1]


def run_machine(path, trace, survey=False):
    """Run support.fmi_calls on one FMU in a child process: (return code, stdout, stderr)."""
    cmd = [sys.executable, "-m", "support.fmi_calls", str(path), "--examples", str(EXAMPLES),
           "--steps", str(STEPS), "--trace", str(trace)] + ["--random"] * bool(SOAK) + ["--survey"] * survey
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(TESTS), str(TESTS.parent)] + [env.get("PYTHONPATH", "")])
    proc = subprocess.run(cmd, cwd=TESTS.parent, env=env, capture_output=True, text=True,
                          timeout=300 * max(SOAK, 1))
    return proc.returncode, proc.stdout, proc.stderr


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("name", NAMES)
def test_random_call_sequences(fmu_dir, fmu3_dir, name, version, tmp_path):
    path = (fmu_dir if version == 2 else fmu3_dir) / (name + ".fmu")
    code, out, err = run_machine(path, tmp_path / "calls.txt")
    summary = [line[8:] for line in out.splitlines() if line.startswith("SUMMARY ")]
    if code < 0 or not summary:
        calls = (tmp_path / "calls.txt").read_text().splitlines()[-20:]
        pytest.fail("%s (FMI %d) crashed (exit status %d); its last calls:\n%s\n%s"
                    % (name, version, code, "\n".join(calls), err[-2000:]))
    print("%s FMI %d: %s" % (name, version, summary[0]))
    assert code == 0, out[:6000]
    counts = json.loads(summary[0])
    assert counts["illegal"] > 0 and counts["refused"] == counts["illegal"]
