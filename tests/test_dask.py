"""The same small campaign on a real Dask cluster (scheduler + 2 workers on 127.0.0.1) as locally.

One of the workers dies (os._exit) in the middle of its first run of
regulation/ideal/sfc (ARMCOSIM_CRASH_ONCE, a test hook of harness.campaign):
the run is retried on a worker, and the summary still equals the local one.
"""

import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

distributed = pytest.importorskip("distributed")

from harness import campaign, campaign_run  # noqa: E402
from small_campaign import small_campaign  # noqa: E402

SMALL = small_campaign(0.04, problems=("regulation", "tracking"), store_decimation=4)
CRASH_RUN = "regulation/ideal/sfc"


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stop(address, procs):
    """Ask the scheduler to shut the cluster down, then make sure every process we started is gone."""
    try:
        with distributed.Client(address, timeout=5, set_as_default=False) as client:
            client.shutdown()
    except Exception:
        pass
    deadline = time.monotonic() + 1
    for p in procs[1:] + procs[:1]:  # workers, then the scheduler
        try:
            p.wait(max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            p.terminate()
            try:
                p.wait(5)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(5)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("dask")
    port = _free_port()
    address = "tcp://127.0.0.1:%d" % port
    marker = tmp / "crashed"
    (tmp / "workertmp").mkdir()
    env = dict(os.environ, ARMCOSIM_CRASH_ONCE="%s=%s" % (CRASH_RUN, marker),
               TMPDIR=str(tmp / "workertmp"))  # what the crashed worker leaves behind stays in pytest's tmp
    logs = []
    procs = []
    try:
        log = open(tmp / "scheduler.log", "w")
        logs.append(log)
        procs.append(subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                                       "--port", str(port), "--no-dashboard"], stdout=log, stderr=log, env=env,
                                      cwd=tmp))
        for i in range(2):
            log = open(tmp / ("worker%d.log" % i), "w")
            logs.append(log)
            procs.append(subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address,
                                           "--host", "127.0.0.1", "--nthreads", "1", "--nworkers", "1",
                                           "--no-dashboard", "--name", "w%d" % i,
                                           "--local-directory", str(tmp / ("w%d" % i))], stdout=log, stderr=log,
                                          env=env, cwd=tmp))
        client = None
        deadline = time.monotonic() + 60
        while client is None:
            try:
                client = distributed.Client(address, timeout=5, set_as_default=False)
            except OSError:
                if time.monotonic() > deadline or any(p.poll() is not None for p in procs):
                    raise
                time.sleep(0.3)
        client.wait_for_workers(2, timeout=60)
        client.close()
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
    campaign_run.run_campaign(campaign.load(spec), local, jobs=2, progress=False, make_report=False)
    remote = tmp_path / "dask"
    # the command line, as a user would run it
    res = subprocess.run([sys.executable, "-m", "harness", "campaign", str(spec), "--out", str(remote),
                          "--scheduler", cluster["address"], "--no-report", "--quiet"],
                         capture_output=True, text=True, timeout=180)
    assert res.returncode == 1, res.stderr        # 1: the campaign holds a failed run (pid_unstable)
    assert "Dask cluster at %s" % cluster["address"] in res.stdout
    assert cluster["marker"].is_file(), "the crash hook did not fire: no worker died mid-task"
    a = (local / "summary.json").read_bytes()
    b = (remote / "summary.json").read_bytes()
    assert a == b                                 # bit-identical summaries
    assert (local / "summary.csv").read_bytes() == (remote / "summary.csv").read_bytes()
    assert _files(local) == _files(remote)        # and every run file
    rows = json.loads(b)["runs"]
    assert len(rows) == 10 and len({r["run"] for r in rows}) == 10
    assert [r["status"] for r in rows].count("failed") == 2
    assert not (remote / "failures.json").exists() or json.loads((remote / "failures.json").read_text()) == {}
