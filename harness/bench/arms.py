"""The chain arms' cost (`python -m harness bench --arms`): the plant's and each controller's
fmi2DoStep alone, and the closed loop, for the 6-joint UR10 and the 7-joint Panda.

Each FMU is stepped through FMI at h = 1e-3 s (the arms study's step; the plant's max_step
1e-3 s, one RK4 substep: four forward dynamics) with its inputs held at the arm's home, per block
of BLOCK calls, the two arms' blocks interleaved round by round; the closed loop is
`harness run` of arms/<arm>-regulation/ideal/<controller> timed per block of steps
(timing.harness_blocks' progress callback). Medians, and the 7-joint / 6-joint ratios per joint
(docs/performance.md, "The chain arms").
"""

import statistics
import time
from ctypes import c_double, c_int, c_void_p

from ..core import arms
from ..cosim.fmi import Instance
from ..fmus import build
from .timing import BLOCK

ARMS = ("ur10", "panda")        # 6 and 7 joints, each a built-in chain arm
H = 1e-3
KINDS = ("plant", "cv_smc", "rv_smc")


def _instance(arm, kind, name):
    """An initialized instance of the arm's plant or controller at its home (inputs held there)."""
    path = build.fmu_dir() / (arm.plant_fmu if kind == "plant" else arm.controller_fmus[kind])
    inst = Instance(path, name)
    try:
        inst.initialize(0.0)
        home = {"theta%d" % k: q for k, q in enumerate(arm.home, 1)}
        if kind == "plant":
            inst.set_values(dict({"theta%d_0" % k: q for k, q in enumerate(arm.home, 1)}, max_step=H))
        else:   # the tool held a little off its home's pose: the law runs, no guard
            inst.set_values(dict(home, x_ref=0.3, y_ref=0.1, z_ref=0.4))
        inst.exit_initialization()
    except BaseException:
        inst.close()
        raise
    return inst


def _blocks(inst, rounds, clock):
    """µs per doStep, per block of BLOCK; clock[inst.name]: the instance's time [s], carried on."""
    step = inst.hot("do_step")
    comp, t, h, true = c_void_p(inst.component), c_double(clock.get(inst.name, 0.0)), c_double(H), c_int(1)
    samples = []
    for _ in range(rounds):
        t0 = time.perf_counter()
        for _ in range(BLOCK):
            step(comp, t, h, true)
            t.value += H
        samples.append((time.perf_counter() - t0) / BLOCK * 1e6)
    inst.check(step(comp, t, h, true), "fmi2DoStep", t.value)   # every call of the blocks was ok
    clock[inst.name] = t.value + H
    return samples


def _loop_blocks(arm_name, controller, rounds):
    """µs/step of the closed loop (harness run) of the arm's ideal regulation, per block of BLOCK steps."""
    from ..core import run

    prepared = run.Prepared("arms/%s-regulation/ideal/%s" % (arm_name, controller),
                            ["simulation.stop=%r" % (H * BLOCK * (rounds + 1))])
    stamps = []
    run.simulate(prepared, lambda k, n: stamps.append(time.perf_counter()))
    return [(b - a) / BLOCK * 1e6 for a, b in zip(stamps, stamps[1:])][1:]   # the first block warms up


def bench_arms(rounds=5, out=print):
    """Prints and returns {arm: {kind: median µs, "loop_" + controller: median µs/step}, "ratios": ...}."""
    chains = {name: arms.describe({"plant": {"arm": name}}) for name in ARMS}
    for arm in chains.values():
        arm.ensure_built()
    samples = {name: {kind: [] for kind in KINDS} for name in ARMS}
    instances = {(name, kind): _instance(chains[name], kind, "bench-%s-%s" % (name, kind))
                 for name in ARMS for kind in KINDS}
    clock = {}
    try:
        for inst in instances.values():
            _blocks(inst, 1, clock)                       # warm-up
        for _ in range(rounds):
            for kind in KINDS:
                for name in ARMS:                         # the arms interleaved, block by block
                    samples[name][kind] += _blocks(instances[name, kind], 1, clock)
    finally:
        for inst in instances.values():
            inst.close()
    res = {name: {kind: statistics.median(v) for kind, v in rows.items()} for name, rows in samples.items()}
    for name in ARMS:
        for controller in ("cv_smc", "rv_smc"):
            res[name]["loop_" + controller] = statistics.median(_loop_blocks(name, controller, rounds))
    six, seven = (chains[n].joints for n in ARMS)
    res["ratios"] = {kind: (res[ARMS[1]][kind] / seven) / (res[ARMS[0]][kind] / six)
                     for kind in KINDS + ("loop_cv_smc", "loop_rv_smc")}
    out("chain arms: fmi2DoStep alone at h = 1e-3 s (plant: one RK4 substep), inputs held at the home; "
        "the closed loop of arms/<arm>-regulation/ideal/<controller>; medians of %d blocks of %d steps"
        % (rounds, BLOCK))
    out("  %-22s %12s %12s %16s" % ("", "%s (%d)" % (ARMS[0], six), "%s (%d)" % (ARMS[1], seven),
                                    "per joint 7/6"))
    for kind in KINDS + ("loop_cv_smc", "loop_rv_smc"):
        label = {"plant": "plant doStep", "cv_smc": "QuatSmc doStep", "rv_smc": "RvSmc doStep",
                 "loop_cv_smc": "closed loop, QuatSmc", "loop_rv_smc": "closed loop, RvSmc"}[kind]
        out("  %-22s %9.1f µs %9.1f µs %16.2f" % (label, res[ARMS[0]][kind], res[ARMS[1]][kind], res["ratios"][kind]))
    return res
