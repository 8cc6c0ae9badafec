"""A whole campaign (`python -m harness bench --campaign NAME`): wall time of its runs and of its report,
peak memory of the process tree, the speed-up over one worker and of the native loop over the Python one."""

import os
import resource
import shutil
import tempfile
import threading
from pathlib import Path

import psutil

from ..api import run_campaign
from ..studies.campaign import load


class _MemorySampler:
    """Peak of the summed RSS of this process and all its descendants, sampled every 50 ms."""

    def __init__(self, interval=0.05):
        self.interval = interval
        self.peak = 0
        self._stop = threading.Event()

    def _sample(self):
        me = psutil.Process()
        total = 0
        for p in [me] + me.children(recursive=True):
            try:
                total += p.memory_info().rss
            except (psutil.NoSuchProcess, psutil.AccessDenied):
                pass
        self.peak = max(self.peak, total)

    def _loop(self):
        while not self._stop.wait(self.interval):
            self._sample()

    def __enter__(self):
        self._sample()
        self.thread = threading.Thread(target=self._loop, daemon=True)
        self.thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self.thread.join()


def _measure(campaign, jobs, make_report, keep_dir=None):
    """harness.api.run_campaign's result with the memory figures [MiB], into keep_dir or a removed temporary folder."""
    out = Path(keep_dir) if keep_dir else Path(tempfile.mkdtemp(prefix="armcosim-bench-"))
    try:
        with _MemorySampler() as mem:
            res = run_campaign(campaign, out, jobs=jobs, progress=False, make_report=make_report,
                               log=lambda *_: None)
        self_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        child_kb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
        return dict(res, jobs=jobs or os.cpu_count(), peak_rss_tree_mb=mem.peak / 2 ** 20,
                    maxrss_self_mb=self_kb / 1024, maxrss_largest_child_mb=child_kb / 1024, out=str(out))
    finally:
        if not keep_dir:
            shutil.rmtree(out, ignore_errors=True)


def bench_campaign(name="thesis", jobs=None, speedup=False, make_report=True, sets=(), out_dir=None, loops=False):
    """Time the whole campaign (fresh output folder); with speedup, also with jobs=1.

    Returns wall times [s] (total, runs, report), the summed RSS peak of the
    process tree [MiB] (psutil, sampled every 50 ms) and getrusage's
    max-RSS of this process and of its largest child, counts, steps, and
    with speedup the jobs=1 wall time and the ratio. With loops, the campaign
    runs once with the Python stepping loop ("python loop") and then once with
    the native one (as "parallel"), and the ratio of their wall times.
    """
    if loops:
        slow = _measure(load(name, list(sets) + ["simulation.loop=python"]), jobs, make_report)
        result = bench_campaign(name, jobs, speedup, make_report, list(sets) + ["simulation.loop=native"], out_dir)
        result["python loop"] = slow
        result["loop_speedup"] = slow["wall_s"] / result["parallel"]["wall_s"]
        result["loop_speedup_runs"] = slow["runs_wall_s"] / result["parallel"]["runs_wall_s"]
        return result
    campaign = load(name, sets)
    steps = sum(t["steps"] for t in campaign.tasks)
    result = {"campaign": campaign.name, "runs": len(campaign.tasks), "steps": steps,
              "cpus": os.cpu_count(), "parallel": _measure(campaign, jobs, make_report, out_dir)}
    if speedup:
        result["serial"] = _measure(campaign, 1, make_report)
        result["speedup_runs"] = result["serial"]["runs_wall_s"] / result["parallel"]["runs_wall_s"]
        result["speedup"] = result["serial"]["wall_s"] / result["parallel"]["wall_s"]
    return result


def format_campaign_bench(result):
    """Human-readable lines of a bench_campaign() result."""
    lines = []
    for label in ("python loop", "parallel", "serial"):
        r = result.get(label)
        if not r:
            continue
        lines.append(("%s loop: " % ("python" if label == "python loop" else "native")
                      if "python loop" in result else "") +
                     "%s campaign, %d runs, %.2f M steps, --jobs %d on %d CPUs: %.1f s wall "
                     "(runs %.1f s, report %.1f s; %.0f run-seconds of CPU, %.1f us/step); "
                     "peak memory of the process tree %.0f MiB (largest single process %.0f MiB); "
                     "%d ok, %d failed"
                     % (result["campaign"], result["runs"], result["steps"] / 1e6, r["jobs"], result["cpus"],
                        r["wall_s"], r["runs_wall_s"], r["report_wall_s"], r["cpu_s"],
                        1e6 * r["cpu_s"] / max(result["steps"], 1), r["peak_rss_tree_mb"],
                        max(r["maxrss_self_mb"], r["maxrss_largest_child_mb"]), r["ok"], r["failed"]))
    if "speedup" in result:
        lines.append("speed-up over --jobs 1: %.2fx (runs only: %.2fx)" % (result["speedup"], result["speedup_runs"]))
    if "loop_speedup" in result:
        lines.append("native loop over python loop, end to end: %.2fx (runs only: %.2fx)"
                     % (result["loop_speedup"], result["loop_speedup_runs"]))
    return "\n".join(lines)


__all__ = ["bench_campaign", "format_campaign_bench"]
