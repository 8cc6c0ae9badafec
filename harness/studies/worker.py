"""A campaign's worker side: one run in a worker process, its files returned as bytes.

The backends (harness.studies.backends) call `run_task(task, payloads)` in a
local pool process or on a Dask worker; the client (campaign_run) alone
writes the campaign's folder.
"""

import hashlib
import json
import os
import secrets
import shutil
import socket
import tempfile
import threading
import time
from pathlib import Path

from ..core import scenario as scn
from ..core import series
from .results import failed_report, error_report

_LOCK = threading.Lock()   # one run at a time per process (FMUs share the interpreter)


def use_work_dir(path):
    """In a local pool worker: stage files (and FMU extractions, via tempfile) under the campaign's
    DIR/.work-*/ folder, which the client removes at the end (or at the next start, after a kill)."""
    tempfile.tempdir = str(Path(path).resolve())  # the worker's cwd is the client's, but be explicit


def _stage_dir():
    """This process's staging folder: inside its FMU-extraction folder, removed with it at exit."""
    from ..cosim.fmi import process_dir

    path = process_dir() / "stage"
    path.mkdir(exist_ok=True)
    return path


def _stage_files(files, payloads):
    """A folder holding the task's files under their names (once per process and file set)."""
    key = hashlib.sha256(json.dumps(sorted(files.items())).encode()).hexdigest()[:16]
    folder = _stage_dir() / key
    if not folder.is_dir():
        part = Path(tempfile.mkdtemp(prefix=".part-", dir=_stage_dir()))
        for name, sha in files.items():
            payload = payloads[sha]
            data = Path(payload[1]).read_bytes() if isinstance(payload, tuple) else payload
            if hashlib.sha256(data).hexdigest() != sha:
                raise RuntimeError("file %s changed since the campaign started (sha256 mismatch)" % name)
            (part / name).write_bytes(data)
        part.rename(folder)
    return folder


def run_task(task, payloads):
    """Simulate one run; returns {"id", "files": {name: bytes}, "status", "reason", ...}.

    payloads maps each needed file's sha256 to its bytes, or to ("path", path)
    on a machine that shares the client's file system. Never raises for a bad
    or failing run: a simulation that failed (an FMU error, a guard, a
    non-finite state) is a result with status "failed"; a run the harness
    could not run (a bad file, any other exception) one with status "error".
    """
    with _LOCK:
        return _run_task(task, payloads)


def _run_task(task, payloads):
    from ..core import run, signals
    from ..cosim.fmi import FmuError

    wall = time.perf_counter()
    sc = task["scenario"]
    name = sc.get("name", "")
    out = Path(tempfile.mkdtemp(prefix="run-", dir=_stage_dir()))
    scenario_file = None
    try:
        try:
            folder = _stage_files(task["files"], payloads)
            scenario_file = folder / ("scenario-%s.toml" % secrets.token_hex(8))
            scenario_file.write_text(scn.dump(sc))
            prepared = run.Prepared(scenario_file)
        except (scn.ScenarioError, run.RunError, signals.SignalError) as exc:
            report = error_report(name, str(exc))
        else:
            # run.execute computes the KPIs from every sample; its full-rate table gives envelope.csv
            result = run.execute(prepared, out, store_decimation=task["store_decimation"])
            report = result.report
            if len(result.series["time"]):
                (out / series.ENVELOPE_FILE).write_text(series.envelope_csv(series.envelope(result.series,
                                                                                           result.arm)))
            del result   # the full-rate table is not kept while the files are read
    except FmuError as exc:  # an FMU refused its set-up or a step: the simulation failed
        report = failed_report(name, str(exc))
    except run.RunError as exc:  # the run could not be written (no space left on device): its own words
        report = error_report(name, str(exc))
    except Exception as exc:  # any other failure of one run is that run's outcome, not the campaign's
        report = error_report(name, "%s: %s" % (type(exc).__name__, exc))
    finally:
        if scenario_file is not None and scenario_file.exists():
            scenario_file.unlink()
    if not (out / "kpis.json").is_file():  # a run that failed before run.execute wrote its files
        (out / "kpis.json").write_text(json.dumps(report, indent=2) + "\n")
        if not (out / "scenario.toml").is_file():
            (out / "scenario.toml").write_text(scn.dump(sc))
    files = {p.name: p.read_bytes() for p in sorted(out.iterdir()) if p.is_file() and not p.name.startswith(".")}
    shutil.rmtree(out, ignore_errors=True)
    return {"id": task["id"], "files": files, "status": report.get("status"), "reason": report.get("reason", ""),
            "failed_at": report.get("failed_at"), "wall_time_s": time.perf_counter() - wall,
            "worker": "%s:%d" % (socket.gethostname(), os.getpid())}
