"""FMI 3.0 against FMI 2.0 (`python -m harness bench --fmi`): the master's loop on either version's FMUs."""

import statistics

from ..cosim import choices, native
from ..fmus import locations
from .timing import BLOCK, SCENARIO, harness_blocks


def bench_fmi(rounds=5, steps=5000, out=print):
    """The master's loop on the FMI 3.0 FMUs against the FMI 2.0 ones, per step; prints and returns them.

    SCENARIO with [simulation] fmi = 2 and 3, each loop (native if built, and Python), runs of
    `steps` steps timed per block of BLOCK steps, the four alternating round by round.
    Returns {loop: {2: median µs/step, 3: median, "ratio": 3 / 2, "blocks": n}}.
    """
    loops = choices.STEPPING_LOOPS if native.library(locations.native_dir()) is not None else ("python",)
    samples = {(loop, fmi): [] for loop in loops for fmi in (2, 3)}
    for r in range(rounds):
        for loop in loops:
            for fmi in ((2, 3) if r % 2 == 0 else (3, 2)):
                samples[(loop, fmi)] += harness_blocks(steps, sets=["simulation.loop=" + loop,
                                                                    "simulation.fmi=%d" % fmi])
    res = {}
    for loop in loops:
        med = {fmi: statistics.median(samples[(loop, fmi)]) for fmi in (2, 3)}
        res[loop] = dict(med, ratio=med[3] / med[2], blocks=len(samples[(loop, 2)]))
    out("FMI 3.0 vs FMI 2.0 FMUs, %s, Gauss-Seidel, h = 1e-4 s; medians over %d blocks of %d steps, "
        "the versions alternating in %d rounds, one process:" % (SCENARIO, res[loops[0]]["blocks"], BLOCK, rounds))
    out("  loop      FMI 2.0 us/step  FMI 3.0 us/step   3.0 / 2.0")
    for loop in loops:
        out("  %-8s %16.2f %16.2f %11.3f" % (loop, res[loop][2], res[loop][3], res[loop]["ratio"]))
    return res


__all__ = ["bench_fmi"]
