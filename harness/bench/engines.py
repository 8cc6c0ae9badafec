"""The same loop in other engines (`python -m harness bench --engines`): the harness (Jacobi), libcosim and
Ecos on one exported SSP archive, pinned to one CPU and not, then the thread-state probe."""

import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from ..cosim import native
from ..fmus import locations
from ..fmus.locations import ROOT, child_env
from ..interop import engines as interop_engines, ssp, system
from .probe import thread_state_probe
from .timing import SCENARIO, sets_for

ENGINE_STEPS = 5000


def _time_engine(engine, ssp_path, steps, pin):
    """µs/step of one engine's stepping loop, in a fresh process (`python -m harness.interop.engine_cli time`)."""
    cmd = [sys.executable, "-m", "harness.interop.engine_cli", "time", engine, str(ssp_path), "--steps", str(steps)]
    if pin:
        cmd.append("--pin")
    # cwd: where `harness` imports from (a checkout); the environment names this process's FMU folder
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=str(ROOT), env=child_env())
    if proc.returncode != 0:
        raise RuntimeError("%s: %s" % (" ".join(cmd[2:]), (proc.stderr.strip().splitlines() or ["failed"])[-1]))
    return json.loads(proc.stdout.strip().splitlines()[-1])["us_per_step"]


def _loop_name():
    """The stepping loop a run here gets by default (harness.cosim.native.choose)."""
    return native.choose("auto", locations.native_dir())


def bench_engines(repeats=3, steps=ENGINE_STEPS, out=print):
    """Harness (Jacobi) vs libcosim vs Ecos on plant + CV-SMC + trajectory, pinned to CPU 0 and not.

    The loop is SCENARIO as `harness.interop.system` wires it, exported once with
    `harness.interop.ssp` (h = 1e-4 s, `steps` steps); every engine runs that archive
    (the harness: its FMUs and start values, through harness.cosim.master, Jacobi).
    Each measurement is one fresh process timing the stepping loop only (load
    and initialization excluded); pinned = os.sched_setaffinity({0}) before
    anything is loaded, so the engines' worker threads share the one CPU.
    Rounds interleave the engines. Prints a table of medians and ratios to the
    harness with the same pinning; returns the samples {(engine, pinned):
    [µs/step, ...]}, their medians and the engines skipped (not installed).
    """
    sysm = system.from_scenario(SCENARIO, sets_for(steps))
    names = ["harness"]
    skipped = {}
    for engine in ("libcosim", "ecos"):
        why = interop_engines.missing(engine)
        if why:
            skipped[engine] = why
        else:
            names.append(engine)
    samples = {(e, pin): [] for e in names for pin in (True, False)}
    with tempfile.TemporaryDirectory(prefix="armcosim-bench-ssp-") as tmp:
        path = ssp.export(sysm, Path(tmp) / "bench.ssp")
        for _ in range(repeats):
            for pin in (True, False):
                for engine in names:
                    samples[(engine, pin)].append(_time_engine(engine, path, steps, pin))
    med = {key: statistics.median(v) for key, v in samples.items()}
    out("%s as FMUs (plant + CV-SMC + trajectory), Jacobi, h = 1e-4 s, %d steps; median of %d runs, "
        "each in its own process, stepping loop only; %d CPUs; the harness's %s loop:"
        % (SCENARIO, steps, repeats, os.cpu_count(), _loop_name()))
    out("  %-10s %14s %10s %16s %10s %18s" % ("engine", "pinned us/step", "/ harness", "unpinned us/step",
                                              "/ harness", "unpinned / pinned"))
    for engine in names:
        p, u = med[(engine, True)], med[(engine, False)]
        out("  %-10s %14.1f %10.2f %16.1f %10.2f %18.2f" % (engine, p, p / med[("harness", True)], u,
                                                         u / med[("harness", False)], u / p))
    for engine, why in skipped.items():
        out("  %-10s skipped: %s" % (engine, why))
    probe = thread_state_probe(out=out)
    return {"samples": samples, "median_us_per_step": med, "skipped": skipped, "steps": steps,
            "repeats": repeats, "thread_state_probe": probe}


__all__ = ["ENGINE_STEPS", "bench_engines"]
