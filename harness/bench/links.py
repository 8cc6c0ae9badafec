"""The 3-link arm against the 2-link one (`python -m harness bench --links`): the master's loop on
thesis/tracking/ideal/cv_smc and rv_smc with either arm, and each FMU's fmi2DoStep alone."""

import statistics
import time
from ctypes import c_double, c_int, c_void_p

from ..core import run, schema
from ..core.closed_loop import measured
from ..cosim.fmi import Instance
from .timing import BLOCK, harness_blocks

LINK_CONTROLLERS = ("cv_smc", "rv_smc")
# The 3-link runs' null-space damping [N.m.s/rad] (the 3-link chain's self-motion needs one).
D_NULL_3 = {"cv_smc": 1.0, "rv_smc": 20.0}
LINKS_STEPS = 5000


def _links_sets(controller, links):
    """The --set of the arm of `links` links (none for 2 links: the scenarios' own)."""
    return ["plant.links=3", "controller.d_null=%r" % D_NULL_3[controller]] if links == 3 else []


def _links_scenario(controller):
    return "thesis/tracking/ideal/" + controller


class _Stepper:
    """One FMU instance alone, initialized as the scenario's, stepped by fmi2DoStep with its inputs held."""

    def __init__(self, prepared, section, name, inputs=None):
        path = prepared.plant_fmu if section == "plant" else prepared.ctrl_fmu
        self.fmu = path.name
        self.inst = Instance(path, name)
        try:
            self.inst.initialize(0.0)
            self.inst.set_values(schema.fmu_parameters(section, prepared.scenario[section]))
            if inputs:
                self.inst.set_values(inputs)
            self.inst.exit_initialization()
            self._step = self.inst.hot("do_step")
            self._args = (c_void_p(self.inst.component), c_double(0.0), c_double(1e-4), c_int(1))
            self.inst.check(self._step(*self._args), "fmi2DoStep", 0.0)  # once with a status check
            self._args[1].value += 1e-4
            self.block()  # warm-up, untimed
        except BaseException:
            self.inst.close()
            raise

    def block(self):
        """µs per fmi2DoStep over BLOCK calls (no set/get: the inputs stay as they are)."""
        step, (comp, t, h, true) = self._step, self._args
        t0 = time.perf_counter()
        for _ in range(BLOCK):
            step(comp, t, h, true)
            t.value += 1e-4
        return (time.perf_counter() - t0) / BLOCK * 1e6

    def close(self):
        self.inst.close()


def _alone_steppers(links):
    """{"plant": _Stepper, controller: _Stepper, ...} for the arm of `links` links.

    The plant: the scenario's parameters and initial state, torques 0 (it swings
    under gravity; its cost per step does not depend on the state). Each
    controller: the scenario's gains, its inputs held at the plant's initial
    joint state and the reference at t = 0 (the law's work per step is the same).
    """
    steppers = {}
    try:
        for controller in LINK_CONTROLLERS:
            prepared = run.Prepared(_links_scenario(controller), _links_sets(controller, links))
            if "plant" not in steppers:
                steppers["plant"] = _Stepper(prepared, "plant", "bench-plant-%d" % links)
            joints = measured(links)
            inputs = dict(zip(joints, steppers["plant"].inst.get_reals(list(joints))))
            inputs.update({k: float(v[0]) for k, v in prepared.ref.columns().items()})
            steppers[controller] = _Stepper(prepared, "controller", "bench-%s-%d" % (controller, links), inputs)
        return steppers
    except BaseException:
        for s in steppers.values():
            s.close()
        raise


def bench_links(rounds=5, steps=LINKS_STEPS, out=print):
    """The 3-link arm's loop against the 2-link arm's, and each FMU's doStep alone; prints and returns them.

    Loop: thesis/tracking/ideal/cv_smc and rv_smc through the master
    (harness.core.run.Prepared + run.simulate), 2-link and with --set
    plant.links=3 --set controller.d_null=D_NULL_3[controller], `steps` steps a
    run, timed per block of BLOCK steps by the progress callback (each run's
    first block, with its start-up, is not counted: steps // BLOCK - 1 blocks a
    run). Each round runs every controller 2-link and 3-link back to back, the
    order swapped every round, so machine noise hits both alike. FMUs alone:
    fmi2DoStep of the plant (Manipulator, Manipulator3) and of each controller
    (CvSmc, CvSmc3, RvSmc, RvSmc3) with inputs held, steps // BLOCK blocks of
    BLOCK calls each a round, the six instances alternating block by block.

    Returns {"loop": {controller: row}, "alone": {"plant" | controller: row},
    "rounds", "steps", "block"}, each row {"us_per_step": {2: median, 3: median},
    "steps_per_s": {2:, 3:}, "ratio": 3-link / 2-link, "blocks": {2: n, 3: n},
    "samples": {2: [µs/step per block], 3: [...]}}, an "alone" row also
    "fmu": {2: file name, 3: file name}.
    """
    if steps < 2 * BLOCK:
        raise ValueError("bench_links: steps = %d, need at least %d (two blocks of %d)" % (steps, 2 * BLOCK, BLOCK))
    loop, alone, fmus = _samples(rounds, steps)
    res = {"loop": {c: _row(v) for c, v in loop.items()}, "alone": {}, "rounds": rounds, "steps": steps,
           "block": BLOCK}
    for name, samples in alone.items():
        res["alone"][name] = dict(_row(samples), fmu=fmus[name])
    _print_loop(res, out)
    _print_alone(res, out)
    return res


def _samples(rounds, steps):
    """({controller: {2: [µs/step per block], 3: [...]}} of the loop, {FMU: {2: [...], 3: [...]}} of
    each FMU alone, {FMU: {2: file name, 3: file name}}), the arms taking turns in each round."""
    loop = {c: {2: [], 3: []} for c in LINK_CONTROLLERS}
    steppers = {}
    try:
        for links in (2, 3):
            steppers[links] = _alone_steppers(links)
        names = list(steppers[2])
        alone = {name: {2: [], 3: []} for name in names}
        for r in range(rounds):
            order = (2, 3) if r % 2 == 0 else (3, 2)
            for controller in LINK_CONTROLLERS:
                for links in order:
                    loop[controller][links] += harness_blocks(steps, _links_scenario(controller),
                                                              _links_sets(controller, links))
            for _ in range(steps // BLOCK):
                for name in names:
                    for links in order:
                        alone[name][links].append(steppers[links][name].block())
    finally:
        for group in steppers.values():
            for s in group.values():
                s.close()
    return loop, alone, {name: {n: steppers[n][name].fmu for n in (2, 3)} for name in names}


def _row(samples):
    """One row of the result: medians, steps per second, the ratio and the block counts of both arms."""
    med = {n: statistics.median(v) for n, v in samples.items()}
    return {"us_per_step": med, "steps_per_s": {n: 1e6 / m for n, m in med.items()},
            "ratio": med[3] / med[2], "blocks": {n: len(v) for n, v in samples.items()}, "samples": samples}


def _print_loop(res, out):
    lp = res["loop"][LINK_CONTROLLERS[0]]
    out("3-link arm vs 2-link, thesis/tracking/ideal/<controller> (3-link: --set plant.links=3 --set "
        "controller.d_null=%s), Gauss-Seidel, h = 1e-4 s; master loop, medians over %d blocks of %d steps "
        "each, 2- and 3-link runs interleaved in %d rounds, one process:"
        % (" / ".join("%r (%s)" % (D_NULL_3[c], c) for c in LINK_CONTROLLERS), lp["blocks"][2], BLOCK,
           res["rounds"]))
    out("  %-12s %15s %10s %15s %10s %9s" % ("controller", "2-link us/step", "steps/s", "3-link us/step",
                                             "steps/s", "3 / 2"))
    for c in LINK_CONTROLLERS:
        r = res["loop"][c]
        out("  %-12s %15.2f %10.0f %15.2f %10.0f %9.2f" % (c, r["us_per_step"][2], r["steps_per_s"][2],
                                                         r["us_per_step"][3], r["steps_per_s"][3], r["ratio"]))


def _print_alone(res, out):
    ap = res["alone"]["plant"]
    out("each FMU alone, fmi2DoStep only with its inputs held, medians over %d blocks of %d calls, "
        "2- and 3-link blocks alternating:" % (ap["blocks"][2], BLOCK))
    out("  %-28s %15s %15s %9s" % ("FMU (2-link / 3-link)", "2-link us/step", "3-link us/step", "3 / 2"))
    for name, r in res["alone"].items():
        label = "%s / %s" % (r["fmu"][2].rsplit(".", 1)[0], r["fmu"][3].rsplit(".", 1)[0])
        out("  %-28s %15.2f %15.2f %9.2f" % (label, r["us_per_step"][2], r["us_per_step"][3], r["ratio"]))
    out("where the 3-link loop's extra time per step goes (3-link - 2-link medians; the rest, not measured "
        "itself: the master's extra signals (fmi2Set/GetReal of more values) and the FMUs' doStep costing more "
        "in the loop than alone, where one FMU's code keeps the CPU caches to itself):")
    for c in LINK_CONTROLLERS:
        r, pc = res["loop"][c], res["alone"][c]
        extra = r["us_per_step"][3] - r["us_per_step"][2]
        dp = ap["us_per_step"][3] - ap["us_per_step"][2]
        dc = pc["us_per_step"][3] - pc["us_per_step"][2]
        out("  %-12s loop %+7.2f us/step = plant doStep %+7.2f + controller doStep %+7.2f + the rest %+7.2f"
            % (c, extra, dp, dc, extra - dp - dc))


__all__ = ["D_NULL_3", "LINK_CONTROLLERS", "LINKS_STEPS", "bench_links"]
