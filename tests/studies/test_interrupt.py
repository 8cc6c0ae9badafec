"""SIGINT (Ctrl-C, to the whole process group) or SIGTERM (to the client) stops a campaign cleanly:
the finished runs kept with the summaries, the run in flight (a hung FMU's) killed and not written,
exit 130 / 143 and one line; --resume completes the campaign."""

import os
import signal
import subprocess
import time

import pytest

from support.hung_campaign import HUNG_RUN, OK_RUNS, campaign_cli, hung_file, rows  # noqa: F401 (a fixture)
from support.processes import gone



def _wait_for_the_hang(proc, cwd, out, timeout=60):
    """The hung worker's pid, once the other runs are written and the FMU hangs (it writes cwd/hung.<pid>)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        markers = list(cwd.glob("hung.*"))
        if markers and all((out / "runs" / r / "kpis.json").is_file() for r in OK_RUNS):
            return int(markers[0].suffix[1:])
        assert proc.poll() is None, "the campaign ended before the hung run started"
        time.sleep(0.05)
    raise TimeoutError("the hung run did not start in %d s" % timeout)


@pytest.mark.parametrize("signum, group", [(signal.SIGINT, True), (signal.SIGTERM, False)],
                         ids=["SIGINT-to-the-group", "SIGTERM-to-the-client"])
def test_a_signal_stops_the_campaign_keeps_the_finished_runs_and_resume_completes(hung_file, tmp_path, signum,
                                                                                 group):
    out = tmp_path / "o"
    proc = campaign_cli(tmp_path, str(hung_file), "--out", "o", "--jobs", "2", "--no-report",
                        stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        hung_pid = _wait_for_the_hang(proc, tmp_path, out)
        kept = {r: (out / "runs" / r / "timeseries.csv").stat().st_mtime_ns for r in OK_RUNS}
        if group:
            os.killpg(proc.pid, signum)  # as Ctrl-C in a terminal: the client and its workers
        else:
            os.kill(proc.pid, signum)
        stdout, stderr = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(10)
    assert proc.returncode == 128 + signum, stderr
    assert "Traceback" not in stderr
    last = stderr.strip().splitlines()[-1]
    assert last.startswith("interrupted by %s: kept 2 of 3 runs in o (2 ok, 0 failed, 0 error; 2 finished now)"
                           % signal.Signals(signum).name), stderr
    assert last.endswith("the same command with --resume runs the 1 missing")
    assert gone(hung_pid)                      # its worker was killed, not left hanging
    got = rows(out)                                  # the summaries, written for what finished
    assert got[HUNG_RUN]["status"] == "missing" and all(got[r]["status"] == "ok" for r in OK_RUNS)
    assert not (out / "runs" / HUNG_RUN).exists() and not list((out / "runs").rglob("*.tmp-*"))
    assert not list(out.glob(".work-*"))             # the workers' scratch (FMU extractions) is gone too

    res = campaign_cli(tmp_path, str(hung_file), "--out", "o", "--resume", "--run-timeout", "2", "--no-report")
    assert res.returncode == 1, res.stderr           # it completes; the hung run ends as an error
    assert "resuming: 2 of 3 runs already done, 1 to run (1 missing, 0 error, 0 failed)" in res.stderr
    assert rows(out)[HUNG_RUN]["reason"] == "timed out after 2 s"
    assert {r: (out / "runs" / r / "timeseries.csv").stat().st_mtime_ns for r in OK_RUNS} == kept
