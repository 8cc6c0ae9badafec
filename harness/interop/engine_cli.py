"""The engines from the command line: one run of an SSP archive, or the µs per step of a stepping loop.

    python -m harness.interop.engine_cli run ENGINE SSP OUT.npz     # one run, in this process
    python -m harness.interop.engine_cli time ENGINE SSP [--pin]    # µs per step of the stepping loop, as JSON

The C++ engines run the FMUs on worker threads, and pythonfmu FMUs take the
Python lock on every call: threads on different CPUs hand the lock back and
forth, so `--pin` (and `python -m harness bench --engines`) measures both ways.
"""

import argparse
import json
import os
import sys
import time as _time

import numpy as np

from . import ssp as _ssp
from .engines import ENGINES, EngineError, ecos_simulation, experiment_times, libcosim_execution, run
from .harness_engine import time_harness


def time_stepping(engine, ssp_path, n_steps=None, pin=False):
    """Microseconds per step of an engine's stepping loop (load and initialization excluded).

    engine: "libcosim", "ecos" or "harness" (harness.cosim.master, Jacobi, on the
    archive's own FMUs and start values as `harness.interop.system` would wire them:
    here rebuilt from the SSD). pin: first restrict this process (and the
    threads it will start) to CPU 0.
    """
    if pin:
        os.sched_setaffinity(0, {0})
    start, step, n = experiment_times(ssp_path, None, None, None)
    n = n_steps or n
    if engine == "libcosim":
        ex, h_ns = libcosim_execution(ssp_path, step)
        ex.step(1)  # initializes
        t0 = _time.perf_counter()
        ok = ex.step(n)
        wall = _time.perf_counter() - t0
        if not ok:
            raise EngineError("libcosim: the simulation failed")
    elif engine == "ecos":
        sim = ecos_simulation(ssp_path, step)
        sim.init(start, _ssp.PARAMETER_SET)
        sim.step(1)
        t0 = _time.perf_counter()
        sim.step(n)
        wall = _time.perf_counter() - t0
        sim.terminate()
        sim.free()
    elif engine == "harness":
        return time_harness(ssp_path, start, step, n)
    else:
        raise EngineError("unknown engine %r" % engine)
    return 1e6 * wall / n


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m harness.interop.engine_cli",
                                     description="Run or time an SSP archive in libcosim, Ecos or fmpy.ssp.")
    sub = parser.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("run")
    p.add_argument("engine", choices=ENGINES)
    p.add_argument("ssp")
    p.add_argument("out", help="an .npz file for the arrays")
    p = sub.add_parser("time")
    p.add_argument("engine", choices=("harness", "libcosim", "ecos"))
    p.add_argument("ssp")
    p.add_argument("--steps", type=int, default=None)
    p.add_argument("--pin", action="store_true", help="restrict the process to CPU 0 first")
    args = parser.parse_args(argv)
    rc = 0
    try:
        if args.cmd == "run":
            out = run(args.engine, args.ssp)
            np.savez(args.out, **{k.replace(".", "__"): v for k, v in out.items()})
        else:
            us = time_stepping(args.engine, args.ssp, args.steps, args.pin)
            print(json.dumps({"engine": args.engine, "pinned": args.pin, "us_per_step": us}))
    except (EngineError, _ssp.SspError, OSError) as exc:
        print("error: %s" % exc, file=sys.stderr)
        rc = 1
    return rc


if __name__ == "__main__":
    from ..fmus.process import exit_process

    exit_process(main())
