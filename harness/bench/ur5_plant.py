"""The UR5 plant's cost and its step's accuracy (`python -m harness bench --ur5`, `--ur5-steps`).

`bench_ur5`: fmi2DoStep of fmus/Ur5.fmu alone (h = max_step = 1e-4 s: one RK4 substep, four
forward dynamics), per block of BLOCK calls, and the spatial chain's physics calls (mass
matrix, bias, forward dynamics) timed in this process, per block of calls: medians.
`step_accuracy`: a representative motion of 1 s through the FMU at several max_step against
the FMU at a tiny one, for choosing the plant's default max_step (docs/performance.md,
"The UR5 plant").
"""

import math
import statistics
import time
from ctypes import c_double, c_int, c_void_p

from ..fmus import build
from ..cosim.fmi import Instance
from .timing import BLOCK

JOINTS = range(1, 7)
THETAS = tuple("theta%d" % i for i in JOINTS)
OMEGAS = tuple("omega%d" % i for i in JOINTS)
START = (0.0, -math.pi / 4, math.pi / 3, -math.pi / 2, -math.pi / 2, 0.0)   # rad: an angled pose
# The PD motion: joint targets [rad], gains [N.m/rad, N.m.s/rad], torques clamped to the UR5's efforts [N.m]
TARGET = (0.5, -1.2, 1.2, -1.0, -1.2, 0.5)
KP = (300.0, 300.0, 300.0, 30.0, 30.0, 30.0)
KD = (40.0, 40.0, 40.0, 4.0, 4.0, 4.0)
EFFORTS = (150.0, 150.0, 150.0, 28.0, 28.0, 28.0)
MAX_STEPS = (1e-4, 2e-4, 5e-4, 1e-3, 2e-3)
MOTIONS = ("swing", "pd")
CALLS = 200   # physics calls per timed block


def _plant(name, max_step, fmi="2.0"):
    """A Ur5 instance at START, at rest, with max_step [s], initialized."""
    inst = Instance(build.fmu_dir(fmi) / "Ur5.fmu", name)
    try:
        inst.initialize(0.0)
        inst.set_values(dict({"theta%d_0" % i: q for i, q in zip(JOINTS, START)}, max_step=max_step))
        inst.exit_initialization()
    except BaseException:
        inst.close()
        raise
    return inst


def _physics_blocks(blocks):
    """{call: [µs per call, per block of CALLS calls]} of the spatial chain's M, bias and forward dynamics."""
    # The FMU's inner loop timed directly: the same plain-Python module the FMU ships.
    from plant_fmu import spatial, ur5_model

    chain = ur5_model.UR5
    q, w, tau = START, (0.5, -0.3, 0.8, 1.0, -1.2, 0.7), (10.0, -20.0, 5.0, 1.0, -1.0, 0.5)
    calls = {"mass_matrix": lambda: spatial.mass_matrix(chain, q), "bias": lambda: spatial.bias(chain, q, w),
             "forward_dynamics": lambda: spatial.forward_dynamics(chain, q, w, tau)}
    out = {name: [] for name in calls}
    for _ in range(blocks):
        for name, call in calls.items():
            t0 = time.perf_counter()
            for _ in range(CALLS):
                call()
            out[name].append((time.perf_counter() - t0) / CALLS * 1e6)
    return out


def bench_ur5(rounds=5, steps=2 * BLOCK, out=print):
    """The Ur5 FMU's doStep and the physics calls; prints and returns {"do_step": row, "physics":
    {call: row}, "rounds", "steps"}, each row {"median_us", "per_s", "samples"} (a block's first
    round of doStep is a warm-up, not counted)."""
    if steps < BLOCK:
        raise ValueError("bench_ur5: steps = %d, need at least %d (one block)" % (steps, BLOCK))
    inst = _plant("bench-ur5", 1e-4)
    try:
        step = inst.hot("do_step")
        comp, t, h, true = c_void_p(inst.component), c_double(0.0), c_double(1e-4), c_int(1)
        inst.check(step(comp, t, h, true), "fmi2DoStep", 0.0)
        t.value += 1e-4
        samples, physics = [], {}
        for r in range(rounds + 1):
            for _ in range(steps // BLOCK):
                t0 = time.perf_counter()
                for _ in range(BLOCK):
                    step(comp, t, h, true)
                    t.value += 1e-4
                if r:
                    samples.append((time.perf_counter() - t0) / BLOCK * 1e6)
            for name, values in _physics_blocks(1 if r else 0).items():
                physics.setdefault(name, []).extend(values)
        inst.check(step(comp, t, h, true), "fmi2DoStep", t.value)
    finally:
        inst.close()
    res = {"do_step": _row(samples), "physics": {k: _row(v) for k, v in physics.items()},
           "rounds": rounds, "steps": steps}
    out("UR5 plant (fmus/Ur5.fmu, FMI 2.0): fmi2DoStep alone at h = max_step = 1e-4 s, torques 0, "
        "%d rounds of %d steps" % (rounds, steps))
    out("  doStep            %8.1f µs median  %9.0f steps/s" % (res["do_step"]["median_us"],
                                                                res["do_step"]["per_s"]))
    for name, row in res["physics"].items():
        out("  %-17s %8.1f µs median  (plant_fmu.spatial, %d calls a block)" % (name, row["median_us"], CALLS))
    return res


def _row(samples):
    median = statistics.median(samples)
    return {"median_us": median, "per_s": 1e6 / median, "samples": list(samples)}


def _torques(motion, state):
    if motion == "swing":
        return [0.0] * 6
    return [max(-e, min(e, kp * (r - q) - kd * w))
            for e, kp, kd, r, q, w in zip(EFFORTS, KP, KD, TARGET, state[:6], state[6:])]


def _trajectory(motion, max_step, h, stop):
    """[(theta1..6, x, y, z)] at every communication point of the motion through the FMU."""
    inst = _plant("ur5-steps", max_step)
    names = THETAS + OMEGAS + ("x", "y", "z")
    try:
        row = inst.get_reals(list(names))
        rows = [row[:6] + row[12:]]
        comp, step = c_void_p(inst.component), inst.do_step_raw
        for k in range(round(stop / h)):
            inst.set_values(dict(zip(("tau%d" % i for i in JOINTS), _torques(motion, row[:12]))))
            inst.check(step(comp, k * h, h, 1), "fmi2DoStep", k * h)
            row = inst.get_reals(list(names))
            rows.append(row[:6] + row[12:])
    finally:
        inst.close()
    return rows


def step_accuracy(max_steps=MAX_STEPS, reference=1e-5, h=2e-3, stop=1.0, out=print):
    """Each motion (MOTIONS: a free swing from START, torques 0; a PD law to TARGET, torques
    clamped, recomputed every h) through the Ur5 FMU at each max_step against max_step =
    reference; prints the table and returns {motion: {max_step: (max |theta error| [rad],
    max tool-position error [m])}} over the communication points."""
    if any(not reference < m <= h for m in max_steps):
        raise ValueError("step_accuracy: every max_step must lie in (reference, h] = (%g, %g] s" % (reference, h))
    res = {}
    out("UR5 plant: max_step against max_step = %g s, %g s of motion, communication step %g s" % (reference, stop, h))
    out("  %-6s %10s %16s %16s" % ("motion", "max_step", "joint error", "tool error"))
    for motion in MOTIONS:
        ref = _trajectory(motion, reference, h, stop)
        res[motion] = {}
        for m in max_steps:
            rows = _trajectory(motion, m, h, stop)
            joint = max(abs(a - b) for r, s in zip(rows, ref) for a, b in zip(r[:6], s[:6]))
            tool = max(math.dist(r[6:], s[6:]) for r, s in zip(rows, ref))
            res[motion][m] = (joint, tool)
            out("  %-6s %10g %12.2e rad %14.2e m" % (motion, m, joint, tool))
    return res


__all__ = ["bench_ur5", "step_accuracy"]
