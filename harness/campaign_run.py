"""Running a campaign: worker-side tasks, client-side atomic writes, resume, progress."""

import fcntl
import hashlib
import json
import os
import secrets
import shutil
import socket
import sys
import tempfile
import threading
import time
from pathlib import Path

from . import scenario as scn
from . import series
from .campaign import CampaignError
from .results import (_failed_report, _write_json, error_report, group_not_ok, run_dir, run_status,
                      write_summary)


# --- the worker side ---------------------------------------------------------------------

_LOCK = threading.Lock()   # one run at a time per process (FMUs share the interpreter)


def use_work_dir(path):
    """In a local pool worker: stage files (and FMU extractions, via tempfile) under the campaign's
    DIR/.work-*/ folder, which the client removes at the end (or at the next start, after a kill)."""
    tempfile.tempdir = str(Path(path).resolve())  # the worker's cwd is the client's, but be explicit


def _stage_dir():
    """This process's staging folder: inside its FMU-extraction folder, removed with it at exit."""
    from .fmi import process_dir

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


def _crash_hook(task_id):
    """Test hook: ARMCOSIM_CRASH_ONCE=<run id>=<marker file> kills this process once, mid-task."""
    spec = os.environ.get("ARMCOSIM_CRASH_ONCE", "")
    rid, _, marker = spec.rpartition("=")
    if rid == task_id and marker and not os.path.exists(marker):
        Path(marker).write_text("%s:%d\n" % (socket.gethostname(), os.getpid()))
        os._exit(17)


def _raise_hook(task_id):
    """Test hook: ARMCOSIM_RAISE=<run id>[,<run id>...] makes those runs raise in the worker
    (a harness error, status "error"), as a missing file or a bug would."""
    if task_id in os.environ.get("ARMCOSIM_RAISE", "").split(","):
        raise RuntimeError("ARMCOSIM_RAISE test hook: run %s raised in the worker" % task_id)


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
    from . import run, signals
    from .fmi import FmuError

    _crash_hook(task["id"])
    wall = time.perf_counter()
    sc = task["scenario"]
    name = sc.get("name", "")
    out = Path(tempfile.mkdtemp(prefix="run-", dir=_stage_dir()))
    scenario_file = None
    captured = []
    try:
        try:
            _raise_hook(task["id"])
            folder = _stage_files(task["files"], payloads)
            scenario_file = folder / ("scenario-%s.toml" % secrets.token_hex(8))
            scenario_file.write_text(scn.dump(sc))
            prepared = run.Prepared(scenario_file)
        except (scn.ScenarioError, run.RunError, signals.SignalError) as exc:
            report = error_report(name, str(exc))
        else:
            # run.execute computes the KPIs from every sample; keep its full-rate table for envelope.csv
            report = run.execute(prepared, out, store_decimation=task["store_decimation"],
                                 on_table=captured.append)
            report.pop("wall_time_s", None)
            if captured and len(captured[0]["time"]):
                (out / series.ENVELOPE_FILE).write_text(series.envelope_csv(series.envelope(captured[0])))
    except FmuError as exc:  # an FMU refused its set-up or a step: the simulation failed
        report = _failed_report(name, str(exc))
    except Exception as exc:  # any other failure of one run is that run's outcome, not the campaign's
        report = error_report(name, "%s: %s" % (type(exc).__name__, exc))
    finally:
        if scenario_file is not None and scenario_file.exists():
            scenario_file.unlink()
        captured.clear()
    if not (out / "kpis.json").is_file():  # a run that failed before run.execute wrote its files
        (out / "kpis.json").write_text(json.dumps(report, indent=2) + "\n")
        if not (out / "scenario.toml").is_file():
            (out / "scenario.toml").write_text(scn.dump(sc))
    files = {p.name: p.read_bytes() for p in sorted(out.iterdir()) if p.is_file() and not p.name.startswith(".")}
    shutil.rmtree(out, ignore_errors=True)
    return {"id": task["id"], "files": files, "status": report.get("status"), "reason": report.get("reason", ""),
            "failed_at": report.get("failed_at"), "wall_time_s": time.perf_counter() - wall,
            "worker": "%s:%d" % (socket.gethostname(), os.getpid())}


# --- the client side ---------------------------------------------------------------------

def write_run(out_dir, run_id, files, replace=False):
    """Write a run's files atomically: a temp folder renamed to the final name.

    False if the run is already there, unless replace (a rerun of a failed or
    broken run): the old folder is moved aside first, so the run is at every
    moment either the old one, absent, or the new one.
    """
    final = run_dir(out_dir, run_id)
    if (final / "kpis.json").is_file():
        if not replace:
            return False
        old = final.with_name(final.name + ".tmp-old-" + secrets.token_hex(6))
        os.rename(final, old)
        shutil.rmtree(old, ignore_errors=True)
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = final.with_name(final.name + ".tmp-" + secrets.token_hex(6))
    tmp.mkdir()
    for name, data in files.items():
        if "/" in name or name.startswith("."):
            continue
        (tmp / name).write_bytes(data)
    if "kpis.json" not in files:
        shutil.rmtree(tmp)
        raise RuntimeError("run %s returned no kpis.json" % run_id)
    if final.exists():  # a folder without kpis.json (incomplete, or holding runs of extra axes): merge
        for p in sorted(tmp.iterdir(), key=lambda p: p.name == "kpis.json"):
            os.replace(p, final / p.name)  # kpis.json last: complete only once every file is in
        tmp.rmdir()
    else:
        os.rename(tmp, final)
    return True


def _clean_partials(out_dir):
    for p in Path(out_dir).glob(".work-*"):  # a killed campaign's scratch (we hold DIR's lock)
        shutil.rmtree(p, ignore_errors=True)
    runs = Path(out_dir) / "runs"
    if runs.is_dir():
        for p in sorted(runs.rglob("*.tmp-*")):
            if p.is_dir():
                shutil.rmtree(p, ignore_errors=True)


class _DirLock:
    """An exclusive flock on DIR/.lock for the campaign's life (released by the kernel on any exit)."""

    def __init__(self, out_dir):
        self.path = Path(out_dir) / ".lock"

    def __enter__(self):
        self.f = open(self.path, "a+")
        try:
            fcntl.flock(self.f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self.f.close()
            raise CampaignError("%s is in use by another campaign" % self.path.parent) from None
        return self

    def __exit__(self, *exc):
        fcntl.flock(self.f, fcntl.LOCK_UN)
        self.f.close()


class Progress:
    """Runs done / not ok and time left: a tqdm bar on a terminal, one line per run otherwise.

    Time left is estimated from co-simulation steps, not runs (a tracking run is 7.5 regulation runs).
    A reason is printed in full the first time it comes; a run that repeats it refers to it by
    number, and `reasons` collects every distinct one with its runs (for the closing summary).
    """

    def __init__(self, total_runs, total_steps, enabled=True, stream=None):
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self.total_runs, self.total_steps = total_runs, max(total_steps, 1)
        self.done = self.not_ok = self.steps = 0
        self.reasons = {}  # (status, reason) -> [run id, ...], in order of first appearance
        self.t0 = time.perf_counter()
        self.bar = None
        if enabled and total_runs and getattr(self.stream, "isatty", lambda: False)():
            from tqdm import tqdm
            self.bar = tqdm(total=self.total_steps, unit="step", unit_scale=True, file=self.stream,
                            desc="runs 0/%d" % total_runs, dynamic_ncols=True, smoothing=0.1,
                            bar_format="{desc} |{bar}| {percentage:3.0f}% [{elapsed}<{remaining}, {rate_fmt}]")

    def _note(self, run_id, status, reason):
        """The text for a run that is not ok: the reason the first time, its number after."""
        key = (status, reason or "no reason given")
        first = key not in self.reasons
        self.reasons.setdefault(key, []).append(run_id)
        number = list(self.reasons).index(key) + 1
        if first:
            return "%s (reason %d): %s" % (status, number, key[1])
        return "%s (reason %d, as above)" % (status, number)

    def update(self, run_id, status, steps, reason=""):
        self.done += 1
        self.steps += steps
        note = None
        if status != "ok":
            self.not_ok += 1
            note = self._note(run_id, status, reason)
        if not self.enabled:
            return
        desc = "runs %d/%d, %d not ok" % (self.done, self.total_runs, self.not_ok)
        if self.bar is not None:
            self.bar.set_description_str(desc, refresh=False)
            self.bar.update(steps)
            if note is not None and "as above" not in note:
                self.bar.write("%s %s" % (run_id, note))
        else:
            elapsed = time.perf_counter() - self.t0
            left = elapsed * (self.total_steps - self.steps) / max(self.steps, 1)
            line = "[%s] %s %s" % (desc, run_id, note or status)
            print("%s; %.0f s elapsed, about %.0f s left" % (line, elapsed, left), file=self.stream, flush=True)

    def close(self):
        if self.bar is not None:
            self.bar.close()


def format_reasons(reasons, most=3):
    """One line per distinct (status, reason) of results.group_not_ok: its count and first runs."""
    lines = []
    for (status, reason), rows in reasons.items():
        ids = [r["run"] for r in rows]
        shown = ", ".join(ids[:most]) + (" and %d more" % (len(ids) - most) if len(ids) > most else "")
        lines.append("%d run(s) %s: %s [%s]" % (len(ids), status, reason, shown))
    return lines


def _order_longest_first(tasks):
    return sorted(tasks, key=lambda t: -t["steps"])  # stable: equal lengths keep campaign order


def _error_files(task, reason):
    """The files of a run the infrastructure lost: its scenario and a kpis.json with status "error"."""
    report = error_report(task["scenario"].get("name", ""), reason)
    return {"kpis.json": (json.dumps(report, indent=2) + "\n").encode(),
            "scenario.toml": scn.dump(task["scenario"]).encode()}


def rerun_statuses(resume=False, retry_failed=False):
    """The saved outcomes a campaign runs again: none; with resume "error" (and "missing");
    with retry_failed also "failed"."""
    if retry_failed:
        return {"missing", "error", "failed"}
    return {"missing", "error"} if resume else {"missing"}


def run_campaign(campaign, out_dir, jobs=None, scheduler=None, resume=False, progress=True,
                 log=None, retry_failed=False):
    """Run the campaign into out_dir; returns a dict of counts and times.

    A fresh folder runs everything; resume runs what is missing and what ended
    in "error"; retry_failed (implies resume) also reruns "failed" runs.
    """
    resume = resume or retry_failed
    from . import backends

    log = log or (lambda msg: print(msg, file=sys.stderr))
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    with _DirLock(out):
        meta_path = out / "campaign.json"
        if meta_path.is_file():
            old = json.loads(meta_path.read_text())
            if old.get("fingerprint") != campaign.fingerprint:
                raise CampaignError("%s holds another campaign (%s; its definition, overrides or FMUs differ): "
                                    "use another --out" % (out, old.get("name")))
        saved = {t["id"]: run_status(out, t["id"]) for t in campaign.tasks}
        have = [t for t in campaign.tasks if saved[t["id"]] != "missing"]
        if have and not resume:
            n = {st: sum(saved[t["id"]] == st for t in have) for st in ("ok", "failed", "error")}
            raise CampaignError("%s already holds %d run(s) of this campaign (%d ok, %d failed, %d error): pass "
                                "--resume to run what is missing or ended in error, --retry-failed to rerun "
                                "failed runs too, or use another --out"
                                % (out, len(have), n["ok"], n["failed"], n["error"]))
        if not meta_path.is_file() and (out / "runs").is_dir() and any((out / "runs").iterdir()):
            raise CampaignError("%s/runs holds runs of no known campaign: use another --out" % out)
        _write_json(meta_path, campaign.meta())
        _clean_partials(out)
        failures_path = out / "failures.json"  # runs lost by a campaign of an earlier version
        failures = json.loads(failures_path.read_text()) if failures_path.is_file() else {}
        again = rerun_statuses(resume, retry_failed)
        todo = [t for t in campaign.tasks if saved[t["id"]] in again or t["id"] in failures]
        kept = [t for t in have if t not in todo]
        if resume and have:
            redo = {st: sum(saved[t["id"]] == st for t in todo) for st in ("error", "failed")}
            log("resuming: %d of %d runs already done, %d to run (%d missing, %d error, %d failed)"
                % (len(kept), len(campaign.tasks), len(todo), len(todo) - redo["error"] - redo["failed"],
                   redo["error"], redo["failed"]))
        backend = backends.make(jobs=jobs, scheduler=scheduler)
        bar = Progress(len(todo), sum(t["steps"] for t in todo), enabled=progress)
        by_id = {t["id"]: t for t in todo}
        written = set()
        run_walls = []
        t_runs = time.perf_counter()
        try:
            for run_id, result, error in backend.run(_order_longest_first(todo), campaign.blobs, work_dir=out):
                if run_id in written:
                    continue  # a duplicate delivery: the row exists once
                written.add(run_id)
                task = by_id[run_id]
                if error is not None:  # the infrastructure lost the run: it is saved as an error
                    write_run(out, run_id, _error_files(task, error), replace=True)
                    bar.update(run_id, "error", task["steps"], error)
                else:
                    write_run(out, run_id, result["files"], replace=True)
                    run_walls.append(result["wall_time_s"])
                    bar.update(run_id, result["status"], task["steps"], result.get("reason", ""))
                if run_id in failures:
                    del failures[run_id]
                    _write_json(failures_path, failures)
        finally:
            bar.close()
        runs_wall = time.perf_counter() - t_runs
        if failures_path.is_file() and not failures:
            failures_path.unlink()
        summary = write_summary(out)
    counts = summary["counts"]
    return dict(counts, ran=len(todo), skipped=len(kept), runs_wall_s=runs_wall,
                wall_s=time.perf_counter() - t_start, cpu_s=sum(run_walls), backend=backend.describe(),
                reasons=group_not_ok(summary["runs"]))
