"""The UR5's closed loop (`python -m harness bench --ur5-loop`): the master's loop on spatial/tracking/ideal/
<controller> with QuatSmc (cv_smc) and RvSmc6 (rv_smc), per block of BLOCK steps, both FMI versions."""

import statistics

from ..core import ur5_study
from .timing import BLOCK, harness_blocks

UR5_STEPS = 4000   # per run: 4 s at the study's 1 ms step


def _scenario(controller):
    return "spatial/tracking/ideal/" + controller


CASES = tuple((c, fmi) for c in ur5_study.CONTROLLERS for fmi in (2, 3))


def bench_ur5_loop(rounds=3, steps=UR5_STEPS, out=print, cases=CASES):
    """µs per closed-loop UR5 step and steps per second, per controller and FMI version (cases); prints and
    returns {(controller, fmi): {"us": median µs/step, "steps_per_s": ..., "realtime": simulated s per wall
    s}}. Runs of `steps` steps, the cases alternating round by round (every other round reversed)."""
    samples = {case: [] for case in cases}
    sets = ["simulation.stop=%r" % (steps * ur5_study.STEP)]
    for r in range(rounds):
        for c, fmi in (cases if r % 2 == 0 else cases[::-1]):
            samples[(c, fmi)] += harness_blocks(steps, _scenario(c), sets + ["simulation.fmi=%d" % fmi])
    res = {}
    for key, blocks in samples.items():
        us = statistics.median(blocks)
        res[key] = {"us": us, "steps_per_s": 1e6 / us, "realtime": ur5_study.STEP * 1e6 / us, "blocks": len(blocks)}
    out("The UR5's closed loop, spatial/tracking/ideal/<controller>, h = %g s (one RK4 substep); medians over "
        "%d blocks of %d steps, in %d rounds, one process:" % (ur5_study.STEP, res[key]["blocks"], BLOCK, rounds))
    out("  controller  FMI   us/step   steps/s   simulated s per wall s")
    for (c, fmi), r in res.items():
        out("  %-10s %4d %9.0f %9.0f %10.3f" % (c, fmi, r["us"], r["steps_per_s"], r["realtime"]))
    return res


__all__ = ["bench_ur5_loop"]
