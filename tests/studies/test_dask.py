"""The same small campaign on a real Dask cluster (scheduler + 2 workers on 127.0.0.1) as locally.

One of the workers dies (os._exit) in the middle of its first run of
regulation/ideal/sfc (tests/support/worker_crash/sitecustomize.py, on the workers'
PYTHONPATH): the scheduler runs it again on a worker, and the summary still equals the
local one. Then a run that hangs (tests/support/hung_controller.py) ends at its
wall-time limit as an error, and its worker is restarted by its nanny.
"""

import ctypes
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

distributed = pytest.importorskip("distributed")

from harness.studies import campaign, campaign_run  # noqa: E402
from support.hung_campaign import HUNG_RUN, OK_RUNS, campaign_cli, hung_file, rows  # noqa: E402, F401 (a fixture)
from support.processes import gone  # noqa: E402
from support.small_campaign import small_campaign  # noqa: E402

SMALL = small_campaign(0.04, problems=("regulation", "tracking"), store_decimation=4)
CRASH_RUN = "regulation/ideal/sfc"     # tests/support/worker_crash/sitecustomize.py's
WORKER_CRASH = Path(__file__).resolve().parents[1] / "support" / "worker_crash"


def _die_with_parent():
    """Popen preexec_fn: the child gets SIGTERM when this test process dies, however it dies."""
    if sys.platform.startswith("linux"):
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG


def _start(args, log, env, cwd):
    # A session of its own: _stop reaches the worker processes a nanny started (its group).
    return subprocess.Popen([sys.executable, "-m"] + args, stdout=log, stderr=log, env=env, cwd=cwd,
                            start_new_session=True, preexec_fn=_die_with_parent)


def _stop(address, procs):
    """Ask the scheduler to shut the cluster down, then make sure every process we started is gone."""
    if address is not None:
        try:
            with distributed.Client(address, timeout=5, set_as_default=False) as client:
                try:  # the worker a nanny restarts after the crash: once registered, the shutdown reaches it
                    client.wait_for_workers(len(procs) - 1, timeout=30)
                except TimeoutError:
                    pass
                client.shutdown()
        except Exception:
            pass
    deadline = time.monotonic() + 5
    for p in procs[1:] + procs[:1]:  # workers, then the scheduler
        try:
            p.wait(max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            p.terminate()
            try:
                p.wait(5)
            except subprocess.TimeoutExpired:
                pass
        try:  # whatever is left in its group (a nanny's worker process)
            os.killpg(p.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        p.wait(5)


def _address(scheduler_file, scheduler, timeout=60):
    """The scheduler's address, from the file it writes once it listens."""
    deadline = time.monotonic() + timeout
    while True:
        try:
            return json.loads(scheduler_file.read_text())["address"]
        except (OSError, ValueError, KeyError):  # not written yet, or half written
            pass
        if scheduler.poll() is not None:
            raise RuntimeError("the scheduler exited (%s) before it listened" % scheduler.returncode)
        if time.monotonic() > deadline:
            raise TimeoutError("the scheduler wrote no %s in %d s" % (scheduler_file, timeout))
        time.sleep(0.1)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("dask")
    marker = tmp / "crashed"
    (tmp / "workertmp").mkdir()
    path = [str(WORKER_CRASH)] + [p for p in [os.environ.get("PYTHONPATH")] if p]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(path), WORKER_CRASH_MARKER=str(marker),
               TMPDIR=str(tmp / "workertmp"),  # what the crashed worker leaves behind stays in pytest's tmp
               # distributed retries a refused connection until this timeout (30 s by default): the
               # scheduler fetching a result from the worker that has just died stalled the campaign
               # for 30 s. On 127.0.0.1 a refused connection is a dead process.
               DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT="5s")
    logs = []
    procs = []
    address = None
    try:
        log = open(tmp / "scheduler.log", "w")
        logs.append(log)
        # Port 0: the scheduler binds a free port itself and says which in its scheduler file
        # (a port picked here and bound later can be taken in between on a busy machine).
        procs.append(_start(["distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", "0",
                             "--no-dashboard", "--dashboard-address", "127.0.0.1:0",
                             "--scheduler-file", str(tmp / "scheduler.json")], log, env, tmp))
        address = _address(tmp / "scheduler.json", procs[0])
        for i in range(2):
            log = open(tmp / ("worker%d.log" % i), "w")
            logs.append(log)
            procs.append(_start(["distributed.cli.dask_worker", address, "--host", "127.0.0.1",
                                 "--nthreads", "1", "--nworkers", "1", "--no-dashboard", "--name", "w%d" % i,
                                 "--local-directory", str(tmp / ("w%d" % i))], log, env, tmp))
        with distributed.Client(address, timeout=30, set_as_default=False) as client:
            client.wait_for_workers(2, timeout=120)
        yield {"address": address, "marker": marker, "tmp": tmp}
    finally:
        _stop(address, procs)
        for log in logs:
            log.close()


def _files(out):
    root = Path(out) / "runs"
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def test_dask_equals_local(cluster, tmp_path, fmu_dir):
    spec = tmp_path / "small.toml"
    spec.write_text(SMALL)
    local = tmp_path / "local"
    campaign_run.run_campaign(campaign.load(spec), local, jobs=2, progress=False)
    remote = tmp_path / "dask"
    # the command line, as a user would run it
    res = subprocess.run([sys.executable, "-m", "harness", "campaign", str(spec), "--out", str(remote),
                          "--scheduler", cluster["address"], "--no-report", "--quiet"],
                         capture_output=True, text=True, timeout=180)
    (tmp_path / "cli.log").write_text(res.stdout + "\n----\n" + res.stderr)
    assert res.returncode == 1, res.stderr        # 1: the campaign holds a failed run (pid_unstable)
    assert "Dask cluster at %s" % cluster["address"] in res.stdout
    assert cluster["marker"].is_file(), "the planted crash did not happen: no worker died mid-task"

    # The crash: the scheduler removed a worker while it ran the run, lost no data, and ran it again.
    with distributed.Client(cluster["address"], timeout=30, set_as_default=False) as client:
        events = client.get_events()
    (tmp_path / "events.txt").write_text(repr(events))
    removals = [msg for _, msg in events.get("all", ())
                if isinstance(msg, dict) and msg.get("action") == "remove-worker"]
    crashed = [msg for msg in removals if any(str(k).endswith("-%s-1" % CRASH_RUN) for k in msg["processing-tasks"])]
    assert len(crashed) == 1, removals             # one worker died, running the run's first submission
    assert not crashed[0]["lost-scattered-tasks"], crashed[0]   # and the cluster lost nothing it cannot recompute

    a = (local / "summary.json").read_bytes()
    b = (remote / "summary.json").read_bytes()
    assert a == b                                 # bit-identical summaries
    assert (local / "summary.csv").read_bytes() == (remote / "summary.csv").read_bytes()
    assert _files(local) == _files(remote)        # and every run file
    rows = json.loads(b)["runs"]
    assert len(rows) == 10 and len({r["run"] for r in rows}) == 10
    assert [r["status"] for r in rows].count("failed") == 2
    assert {r["run"]: r["status"] for r in rows}[CRASH_RUN] == "ok"   # the crashed run, run again


def test_a_hung_run_times_out_and_its_worker_is_restarted(cluster, hung_file, tmp_path):
    res = campaign_cli(tmp_path, str(hung_file), "--out", "o", "--scheduler", cluster["address"],
                       "--run-timeout", "5", "--no-report")
    (tmp_path / "cli.log").write_text(res.stdout + "\n----\n" + res.stderr)
    assert res.returncode == 1, res.stderr
    got = rows(tmp_path / "o")
    assert got[HUNG_RUN]["status"] == "error" and got[HUNG_RUN]["reason"] == "timed out after 5 s"
    assert all(got[r]["status"] == "ok" for r in OK_RUNS)
    markers = list(cluster["tmp"].glob("hung.*"))   # the workers' current folder
    assert len(markers) == 1
    assert gone(int(markers[0].suffix[1:]), timeout=30)   # the nanny killed the hung worker process
    with distributed.Client(cluster["address"], timeout=30, set_as_default=False) as client:
        client.wait_for_workers(2, timeout=60)     # the nanny started another
        events = client.get_events()
    restarts = [msg for _, msg in events.get("all", ()) if isinstance(msg, dict)
                and msg.get("action") == "restart-workers"]
    assert len(restarts) == 1 and len(restarts[0]["workers"]) == 1, restarts
