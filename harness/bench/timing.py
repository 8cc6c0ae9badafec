"""The master's loop on a scenario, timed per block of BLOCK steps: the figure the per-step benches share."""

import time

from ..core import run

BLOCK = 1000                              # steps per timed block
SCENARIO = "thesis/tracking/ideal/cv_smc"
H = 1e-4                                  # the thesis scenarios' communication step [s]


def sets_for(steps, sets=()):
    """The --set of a run of `steps` steps (from t = 0), then `sets`."""
    return ["simulation.stop=%r" % (steps * H)] + list(sets)


def harness_blocks(steps, scenario=SCENARIO, sets=()):
    """µs/step of the master's loop on `scenario` per block of BLOCK steps (progress callback to callback)."""
    prepared = run.Prepared(scenario, sets_for(steps, sets))
    stamps = []

    def on_progress(k, n):
        stamps.append(time.perf_counter())

    run.simulate(prepared, on_progress)
    return [(b - a) / BLOCK * 1e6 for a, b in zip(stamps, stamps[1:])]


__all__ = ["BLOCK", "H", "SCENARIO", "harness_blocks", "sets_for"]
