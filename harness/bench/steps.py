"""Per step (`python -m harness bench`): the master's native and Python loops against the floors, the
controller at its own step of 1e-3 s against 1e-4 s, and a whole `python -m harness run` of the tracking
scenario."""

import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time

from ..cosim import choices, native
from ..fmus import locations
from .floors import FLOORS, c_floor_blocks, python_floor_blocks
from .timing import BLOCK, SCENARIO, harness_blocks

RATED = "controller.step=1e-3"   # the controller every 10 base steps (docs/models.md, "Multi-rate co-simulation")


def _whole_run():
    """(wall time [s], peak RSS [MB], steps) of `python -m harness run SCENARIO` in a subprocess."""
    out = tempfile.mkdtemp(prefix="bench-run-")
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "harness", "run", SCENARIO, "--out", out],
                          capture_output=True, text=True)
    wall = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    if proc.returncode != 0:
        raise RuntimeError("bench run failed: %s" % proc.stderr.strip())
    with open(os.path.join(out, "kpis.json")) as f:
        steps = json.load(f)["steps"]
    return wall, max(peak, before) / 1024.0, steps


def _samples(rounds, steps, built):
    """({loop: [µs/step per block]}, [C floor's], {floor: [...]}, [µs/step with RATED, the first loop]),
    the kinds taking turns in each round."""
    loops = {loop: [] for loop in (choices.STEPPING_LOOPS if built else ("python",))}
    c_floor, floors, rated = [], {kind: [] for kind in FLOORS}, []
    for _ in range(rounds):
        for loop in loops:
            loops[loop] += harness_blocks(steps, sets=["simulation.loop=" + loop])
        rated += harness_blocks(steps, sets=["simulation.loop=" + next(iter(loops)), RATED])
        if built:
            c_floor += c_floor_blocks(steps)
        for kind in FLOORS:
            floors[kind] += python_floor_blocks(steps, kind)
    return loops, c_floor, floors, rated


def _print_steps(res, built, out):
    med_loop, c_med, med = res["loops_us_per_step"], res["c_floor_us_per_step"], res["floors_us_per_step"]
    out("plant + CV-SMC, Gauss-Seidel, h = 1e-4 s; medians over %d blocks of %d steps, one process:"
        % (res["blocks"], BLOCK))
    if not built:
        out("  (the native loop is not built: `python -m harness build` with a C compiler)")
    for loop, v in med_loop.items():
        line = "  harness, %-6s loop                          %6.2f us/step" % (loop, v)
        if c_med:
            line += "   / C floor = %.3f" % (v / c_med)
        if loop == "native":
            line += "   python loop / native loop = %.3f" % (med_loop["python"] / v)
        out(line)
    if c_med:
        out("  floor, C (native_loop.c arm_floor)            %6.2f us/step" % c_med)
    for kind in FLOORS:
        out("  floor, Python ctypes, %-26s %6.2f us/step   python loop / floor = %.3f"
            % (kind, med[kind], med_loop["python"] / med[kind]))
    loop = next(iter(med_loop))
    out("  harness, %-6s loop, controller at 1e-3 s     %6.2f us/step   / controller at 1e-4 s = %.3f"
        % (loop, res["rated_us_per_step"], res["rated_us_per_step"] / med_loop[loop]))
    out("%s (%d steps) via `python -m harness run`: %.2f s wall including start-up and FMU load, "
        "peak RSS %.0f MB" % (SCENARIO, res["tracking_run_steps"], res["tracking_run_wall_s"],
                              res["tracking_run_peak_mb"]))


def bench_steps(rounds=5, steps=10000, out=print):
    """Print and return the per-step figures (see harness.bench).

    Each round runs, in one process and in turn, the master's native loop and its Python loop,
    the C floor (if the native loop is built) and the three Python ctypes floors.
    """
    built = native.library(locations.native_dir()) is not None
    loops, c_floor, floors, rated = _samples(rounds, steps, built)
    med_loop = {loop: statistics.median(v) for loop, v in loops.items()}
    med = {kind: statistics.median(v) for kind, v in floors.items()}
    c_med = statistics.median(c_floor) if c_floor else None
    h = med_loop.get("native", med_loop["python"])
    wall, peak_mb, n = _whole_run()
    res = {"harness_us_per_step": h, "loops_us_per_step": med_loop, "c_floor_us_per_step": c_med,
           "floors_us_per_step": med, "ratio_to_floor": {kind: h / v for kind, v in med.items()},
           "tracking_run_wall_s": wall, "tracking_run_steps": n, "tracking_run_peak_mb": peak_mb,
           "blocks": len(loops["python"]), "rated_us_per_step": statistics.median(rated)}
    _print_steps(res, built, out)
    return res


__all__ = ["bench_steps"]
