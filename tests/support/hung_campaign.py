"""A campaign whose one run hangs: two thesis controllers and a CV-SMC that never returns from doStep.

The fixture `hung_file` builds tests/support/hung_controller.py with the
project's builder (harness.fmus.build.build_one), as the project's FMUs are
built, and writes the campaign file beside it.
"""

import json
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from harness.fmus import build

HUNG_FMU = build.FmuSpec("HungCvSmc", "tests.support.hung_controller",
                         build.SPECS[[s.identifier for s in build.SPECS].index("CvSmc")].files
                         + ("tests/support/hung_controller.py",))
HUNG_RUN = "regulation/ideal/hung"
OK_RUNS = ("regulation/ideal/pid", "regulation/ideal/sfc")


@pytest.fixture(scope="module")
def hung_file(tmp_path_factory, fmu_dir):
    """A campaign file (tests/support/hung_campaign.py's) beside its built HungCvSmc.fmu."""
    tmp = tmp_path_factory.mktemp("hung")
    path = tmp / "hung.toml"
    path.write_text(hung_campaign(build.build_one(HUNG_FMU, tmp)))
    return path


def hung_campaign(fmu_path):
    """Campaign TOML text: pid and sfc (0.02 s each), then the hanging CV-SMC of fmu_path."""
    return """
name = "hung"
problems = ["regulation"]
variants = ["ideal"]
controllers = ["pid", "sfc", "hung"]
set = ["simulation.stop=0.02"]
store_decimation = 4

[controller.hung]
from = "cv_smc"
set = ['controller.fmu="%s"']
""" % fmu_path


def _interruptible():
    """In the child: SIGINT as a terminal's Ctrl-C finds it. Tests started in the background by a shell
    without job control inherit SIGINT ignored, and Python then installs no KeyboardInterrupt for it."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def campaign_cli(cwd, *args, timeout=180, **popen):
    """`python -m harness campaign ARGS --quiet` in cwd: a CompletedProcess (text), or with popen
    keywords the running Popen (its own session: a test can signal its whole group)."""
    cmd = [sys.executable, "-m", "harness", "campaign", *args, "--quiet"]
    if popen:
        return subprocess.Popen(cmd, cwd=cwd, text=True, start_new_session=True, preexec_fn=_interruptible, **popen)
    return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout)


def rows(out):
    """{run id: summary row} of out/summary.json."""
    return {r["run"]: r for r in json.loads((Path(out) / "summary.json").read_text())["runs"]}
