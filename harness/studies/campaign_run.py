"""Running a campaign, the client side: atomic writes of the runs, resume, progress, outcomes.

The runs themselves run in harness.studies.worker, on a backend (harness.studies.backends).
"""

import errno
import fcntl
import json
import os
import secrets
import shutil
import signal
import sys
import time
from pathlib import Path

from ..core import budget, scenario as scn
from .campaign_file import CampaignError
from .interrupt import Interrupted, Terminated, sigterm_raises
from .results import error_report, group_not_ok, run_dir, run_status, write_json, write_summary


class DiskFull(RuntimeError):
    """The campaign's folder has no space left for a run's files: the campaign stops; what was written stays."""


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
    try:
        for name, data in files.items():
            if "/" not in name and not name.startswith("."):
                _write_file(tmp / name, data)
    except OSError:
        shutil.rmtree(tmp, ignore_errors=True)  # no half-written run is left behind
        raise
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


def _write_file(path, data):
    path.write_bytes(data)


def _write_or_stop(out, run_id, files, written):
    """write_run, replacing; a folder out of space stops the campaign (DiskFull), one line, what was written kept."""
    try:
        write_run(out, run_id, files, replace=True)
    except OSError as exc:
        if exc.errno != errno.ENOSPC:
            raise
        written.discard(run_id)
        raise DiskFull("no space left on device writing run %s into %s: the %d run(s) written before it are kept; "
                       "free space, then the same command with --resume" % (run_id, out, len(written))) from None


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


# docs/campaigns.md, "Run time limits": a run's default wall-time limit is its steps times a
# per-step bound, and never less than a floor (start-up, FMU load).
RUN_TIMEOUT_FLOOR_S = 60.0
RUN_TIMEOUT_PER_STEP_S = 1e-3


def run_limit(task, run_timeout=None):
    """A run's wall-time limit, s: run_timeout, else max(60 s, 1 ms x its co-simulation steps)."""
    if run_timeout is not None:
        return float(run_timeout)
    return max(RUN_TIMEOUT_FLOOR_S, RUN_TIMEOUT_PER_STEP_S * (task.get("steps") or 0))


def _order_longest_first(tasks):
    return sorted(tasks, key=lambda t: -t["steps"])  # stable: equal lengths keep campaign order


def _error_files(task, reason):
    """The files of a run the infrastructure lost: its scenario and a kpis.json with status "error"."""
    report = error_report(task["scenario"].get("name", ""), reason)
    return {"kpis.json": (json.dumps(report, indent=2) + "\n").encode(),
            "scenario.toml": scn.dump(task["scenario"]).encode()}


def _run_all(backend, todo, blobs, out, bar, run_timeout, written):
    """Run the tasks on the backend, writing each run as it comes (its id into the set `written`);
    returns the runs' wall times. SIGTERM raises Terminated meanwhile (in the main thread)."""
    by_id = {t["id"]: t for t in todo}
    limits = {t["id"]: run_limit(t, run_timeout) for t in todo}
    run_walls = []
    with sigterm_raises():
        runs = backend.run(_order_longest_first(todo), blobs, work_dir=out, limits=limits)
        try:
            for run_id, result, error in runs:
                if run_id in written:
                    continue  # a duplicate delivery: the row exists once
                written.add(run_id)
                task = by_id[run_id]
                if error is not None:  # the infrastructure lost the run: it is saved as an error
                    _write_or_stop(out, run_id, _error_files(task, error), written)
                    bar.update(run_id, "error", task["steps"], error)
                else:
                    _write_or_stop(out, run_id, result["files"], written)
                    run_walls.append(result["wall_time_s"])
                    bar.update(run_id, result["status"], task["steps"], result.get("reason", ""))
        finally:
            runs.close()  # an interrupt: the backend stops its runs in flight now
    return run_walls


def rerun_statuses(resume=False, retry_failed=False):
    """The saved outcomes a campaign runs again: none; with resume "error" (and "missing");
    with retry_failed also "failed"."""
    if retry_failed:
        return {"missing", "error", "failed"}
    return {"missing", "error"} if resume else {"missing"}


def run_campaign(campaign, out_dir, jobs=None, scheduler=None, resume=False, progress=True,
                 log=None, retry_failed=False, run_timeout=None):
    """Run the campaign into out_dir; returns a dict of counts and times.

    A fresh folder runs everything; resume runs what is missing and what ended
    in "error"; retry_failed (implies resume) also reruns "failed" runs.
    run_timeout: each run's wall-time limit in s (default: run_limit's).
    SIGINT or SIGTERM stops it (Interrupted): the finished runs and the summaries are kept.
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
        again = rerun_statuses(resume, retry_failed)
        todo = [t for t in campaign.tasks if saved[t["id"]] in again]
        problem = budget.campaign_disk_problem(todo, campaign.blobs, out)  # before anything is written
        if problem:
            raise CampaignError(problem)
        write_json(meta_path, campaign.meta())
        _clean_partials(out)
        kept = [t for t in have if t not in todo]
        if resume and have:
            redo = {st: sum(saved[t["id"]] == st for t in todo) for st in ("error", "failed")}
            log("resuming: %d of %d runs already done, %d to run (%d missing, %d error, %d failed)"
                % (len(kept), len(campaign.tasks), len(todo), len(todo) - redo["error"] - redo["failed"],
                   redo["error"], redo["failed"]))
        backend = backends.make(jobs=jobs, scheduler=scheduler)
        bar = Progress(len(todo), sum(t["steps"] for t in todo), enabled=progress)
        t_runs = time.perf_counter()
        written = set()
        try:
            run_walls = _run_all(backend, todo, campaign.blobs, out, bar, run_timeout, written)
        except (KeyboardInterrupt, Terminated) as exc:
            bar.close()
            signum = signal.SIGTERM if isinstance(exc, Terminated) else signal.SIGINT
            raise Interrupted(signum, out, write_summary(out)["counts"], len(written)) from None
        finally:
            bar.close()
        runs_wall = time.perf_counter() - t_runs
        summary = write_summary(out)
    counts = summary["counts"]
    return dict(counts, ran=len(todo), skipped=len(kept), runs_wall_s=runs_wall,
                wall_s=time.perf_counter() - t_start, cpu_s=sum(run_walls), backend=backend.describe(),
                reasons=group_not_ok(summary["runs"]))
