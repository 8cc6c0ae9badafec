"""`python -m harness bench`: where a co-simulation step's time goes, measured.

Four figures, printed from one invocation:

* harness: the master's loop on plant + CV-SMC (thesis/tracking/ideal/cv_smc),
  timed per block of 1000 steps (the master's progress callback), median
  over the blocks, in microseconds per step, with the native stepping loop
  (harness.core.native, if built) and with the Python loop;
* floors: the same sequence of FMI calls on the same two FMUs with nothing
  else (no signals, no recording, no checks), likewise per block of 1000
  steps: in C (native_loop.c's arm_floor, GIL held, on the master's own
  layout), and in a minimal Python ctypes loop three ways: ctypes.PyDLL with
  ready-made ctypes arguments (as the Python loop calls), PyDLL with
  argtypes conversion, and ctypes.CDLL with argtypes (as fmpy calls: GIL
  released per call);
* a whole `python -m harness run` of the 75 000-step tracking scenario in
  a subprocess: wall time including interpreter start and FMU load, and
  its peak resident memory;
* links (`bench_links`, alone with `--links`): the master's loop on
  thesis/tracking/ideal/cv_smc and rv_smc with the 2-link arm and with the
  3-link one (--set plant.links=3 --set controller.d_null=1.0 for CV-SMC,
  20.0 for RV-SMC), per block of 1000 steps as above, the 2- and 3-link
  runs interleaved round by round; per controller the median µs/step,
  steps per second and the 3-link / 2-link ratio. Then each FMU's
  fmi2DoStep alone with its inputs held (Manipulator vs Manipulator3,
  CvSmc vs CvSmc3, RvSmc vs RvSmc3, blocks alternating), and the loop's
  extra time per step split into plant, controller and the rest (10 to
  15 s at the default 5 rounds).

Harness and floor blocks alternate in one process, so machine noise hits
both alike. `bench_engines` (`--engines`) times the same loop, exported as
SSP, in the harness (Jacobi), libcosim and Ecos, pinned to one CPU and not.
`bench_campaign` times a whole campaign (`--campaign thesis`): wall time of
the runs and of the report, peak memory of the process tree, the speed-up
over one worker (`--speedup`) and of the native loop over the Python one
(`--loops`).
"""

import ctypes
import json
import shutil
import os
import resource
import statistics
import threading
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from ctypes import c_double, c_int, c_uint, c_void_p, POINTER, c_size_t

BLOCK = 1000
SCENARIO = "thesis/tracking/ideal/cv_smc"


def _harness_blocks(steps, scenario=SCENARIO, sets=()):
    """µs/step of the master's loop on `scenario` per block of BLOCK steps (progress callback to callback)."""
    from .core import run

    prepared = run.Prepared(scenario, ["simulation.stop=%r" % (steps * 1e-4)] + list(sets))
    stamps = []

    def on_progress(k, n):
        stamps.append(time.perf_counter())

    run.simulate(prepared, on_progress)
    return [(b - a) / BLOCK * 1e6 for a, b in zip(stamps, stamps[1:])]


def _floor_blocks(steps, kind):
    """The FMI call sequence of one Gauss-Seidel step, with nothing else."""
    from .core import run, schema
    from .core.fmi import Instance

    prepared = run.Prepared(SCENARIO)
    sc = prepared.scenario
    plant = Instance(prepared.plant_fmu, "plant")
    ctrl = Instance(prepared.ctrl_fmu, "controller")
    try:
        for inst, section in ((plant, "plant"), (ctrl, "controller")):
            inst.initialize(0.0)
            inst.set_values(schema.fmu_parameters(section, sc[section]))
        for inst in (plant, ctrl):
            inst.exit_initialization()
        prebuilt = kind == "PyDLL, ready-made arguments"
        lib = ctypes.CDLL if kind == "CDLL" else ctypes.PyDLL

        def fns(inst):
            dll = lib(inst.fmu.dll._name)
            out = []
            for name, args in (("fmi2SetReal", [c_void_p, POINTER(c_uint), c_size_t, c_void_p]),
                               ("fmi2GetReal", [c_void_p, POINTER(c_uint), c_size_t, c_void_p]),
                               ("fmi2GetBoolean", [c_void_p, POINTER(c_uint), c_size_t, c_void_p]),
                               ("fmi2DoStep", [c_void_p, c_double, c_double, c_int])):
                f = dll[name]
                f.restype = c_int
                if not prebuilt:
                    f.argtypes = args
                out.append(f)
            return out

        p_set, p_get, _, p_step = fns(plant)
        c_set, c_get, c_getb, c_step = fns(ctrl)
        pc, cc = plant.component, ctrl.component
        if prebuilt:
            pc, cc = c_void_p(pc), c_void_p(cc)
        meas = ["theta1", "theta2", "omega1", "omega2"]
        c_in_names = meas + ["x_ref", "y_ref", "vx_ref", "vy_ref", "ax_ref", "ay_ref"]
        c_in_vr = (c_uint * 10)(*[ctrl.vr(n) for n in c_in_names])
        # One row as the master lays it out: x, y, then the controller's 10 inputs, whose
        # first four (the joint state) the plant's fmi2GetReal writes in place.
        row = (c_double * 12)()
        c_out_vr = (c_uint * 4)(*[ctrl.vr(n) for n in ("tau1", "tau2", "sigma_re", "sigma_im")])
        c_out = (c_double * 4)()
        p_in_vr = (c_uint * 2)(*[plant.vr(n) for n in ("tau1", "tau2")])
        p_out_vr = (c_uint * 6)(*[plant.vr(n) for n in ["x", "y"] + meas])
        p_out = ctypes.addressof(row)
        c_in = p_out + 16
        if prebuilt:
            p_out, c_in = c_void_p(p_out), c_void_p(c_in)
        b_vr = (c_uint * 1)(ctrl.vr("singular"))
        b_out = (c_int * 1)()
        ref = prepared.ref
        for i, v in enumerate((ref.x[0], ref.y[0], 0.0, 0.0, 0.0, 0.0)):
            row[6 + i] = v
        p_get(pc, p_out_vr, 6, p_out)
        dec = sc["simulation"]["decimation"]
        if prebuilt:
            h, t = c_double(1e-4), c_double(0.0)
            n10, n4, n2, n6, n1, true = (c_size_t(n) for n in (10, 4, 2, 6, 1, 1))
            true = c_int(1)
        else:
            h, t = 1e-4, 0.0
            n10, n4, n2, n6, n1, true = 10, 4, 2, 6, 1, 1
        blocks = []
        k = 0
        # As the master calls them: the 10 controller inputs (the reference moves), the
        # 4 controller outputs, the plant's 2 torques (tau_d is constant: set once),
        # its 6 outputs, and the Boolean `singular` at stored rows only.
        for _ in range(steps // BLOCK):
            t0 = time.perf_counter()
            for _ in range(BLOCK):
                c_set(cc, c_in_vr, n10, c_in)
                c_step(cc, t, h, true)
                c_get(cc, c_out_vr, n4, c_out)
                if k % dec == 0:
                    c_getb(cc, b_vr, n1, b_out)
                p_set(pc, p_in_vr, n2, c_out)     # tau1, tau2 straight from the controller's outputs
                p_step(pc, t, h, true)
                p_get(pc, p_out_vr, n6, p_out)
                if prebuilt:
                    t.value += 1e-4
                else:
                    t += h
                k += 1
            blocks.append((time.perf_counter() - t0) / BLOCK * 1e6)
        return blocks
    finally:
        plant.close()
        ctrl.close()


def _whole_run():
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


FLOORS = ("PyDLL, ready-made arguments", "PyDLL", "CDLL")
LOOPS = ("native", "python")


def _c_floor_blocks(steps):
    """µs/step of native_loop.c's floor (the master's FMI calls in a plain C loop, GIL held) per block."""
    from .core import run

    prepared = run.Prepared(SCENARIO, ["simulation.stop=%r" % (steps * 1e-4)])
    with prepared.master() as master:
        return master.native_floor(0.0, 1e-4, prepared.n, BLOCK, prepared.scenario["simulation"]["decimation"])


def bench_steps(rounds=5, steps=10000, out=print):
    """Print and return the per-step figures (see the module docstring).

    Each round runs, in one process and in turn, the master's native loop and its Python loop,
    the C floor (if the native loop is built) and the three Python ctypes floors.
    """
    from .core import native

    built = native.library() is not None
    loops = {loop: [] for loop in (LOOPS if built else ("python",))}
    c_floor, floors = [], {kind: [] for kind in FLOORS}
    for _ in range(rounds):
        for loop in loops:
            loops[loop] += _harness_blocks(steps, sets=["simulation.loop=" + loop])
        if built:
            c_floor += _c_floor_blocks(steps)
        for kind in FLOORS:
            floors[kind] += _floor_blocks(steps, kind)
    med_loop = {loop: statistics.median(v) for loop, v in loops.items()}
    med = {kind: statistics.median(v) for kind, v in floors.items()}
    c_med = statistics.median(c_floor) if c_floor else None
    h = med_loop.get("native", med_loop["python"])
    wall, peak_mb, n = _whole_run()
    res = {"harness_us_per_step": h, "loops_us_per_step": med_loop, "c_floor_us_per_step": c_med,
           "floors_us_per_step": med, "ratio_to_floor": {kind: h / v for kind, v in med.items()},
           "tracking_run_wall_s": wall, "tracking_run_steps": n, "tracking_run_peak_mb": peak_mb,
           "blocks": len(loops["python"])}
    out("plant + CV-SMC, Gauss-Seidel, h = 1e-4 s; medians over %d blocks of %d steps, one process:"
        % (len(loops["python"]), BLOCK))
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
    out("%s (%d steps) via `python -m harness run`: %.2f s wall including start-up and FMU load, "
        "peak RSS %.0f MB" % (SCENARIO, n, wall, peak_mb))
    return res


# --- FMI 3.0 against FMI 2.0 (--fmi) ----------------------------------------------------------------

def bench_fmi(rounds=5, steps=5000, out=print):
    """The master's loop on the FMI 3.0 FMUs against the FMI 2.0 ones, per step; prints and returns them.

    SCENARIO with [simulation] fmi = 2 and 3, each loop (native if built, and Python), runs of
    `steps` steps timed per block of BLOCK steps, the four alternating round by round.
    Returns {loop: {2: median µs/step, 3: median, "ratio": 3 / 2, "blocks": n}}.
    """
    from .core import native

    loops = ("native", "python") if native.library() is not None else ("python",)
    samples = {(loop, fmi): [] for loop in loops for fmi in (2, 3)}
    for r in range(rounds):
        for loop in loops:
            for fmi in ((2, 3) if r % 2 == 0 else (3, 2)):
                samples[(loop, fmi)] += _harness_blocks(steps, sets=["simulation.loop=" + loop,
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


# --- the 3-link arm against the 2-link one (--links) ------------------------------------------------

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
        from .core import schema
        from .core.fmi import Instance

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
    from .core import run

    steppers = {}
    try:
        for controller in LINK_CONTROLLERS:
            prepared = run.Prepared(_links_scenario(controller), _links_sets(controller, links))
            if "plant" not in steppers:
                steppers["plant"] = _Stepper(prepared, "plant", "bench-plant-%d" % links)
            joints = run.measured(links)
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
    loop = {c: {2: [], 3: []} for c in LINK_CONTROLLERS}
    alone = {}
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
                    loop[controller][links] += _harness_blocks(steps, _links_scenario(controller),
                                                               _links_sets(controller, links))
            for _ in range(steps // BLOCK):
                for name in names:
                    for links in order:
                        alone[name][links].append(steppers[links][name].block())
    finally:
        for group in steppers.values():
            for s in group.values():
                s.close()

    def row(samples):
        med = {n: statistics.median(v) for n, v in samples.items()}
        return {"us_per_step": med, "steps_per_s": {n: 1e6 / m for n, m in med.items()},
                "ratio": med[3] / med[2], "blocks": {n: len(v) for n, v in samples.items()}, "samples": samples}

    res = {"loop": {c: row(v) for c, v in loop.items()}, "alone": {}, "rounds": rounds, "steps": steps,
           "block": BLOCK}
    for name, samples in alone.items():
        res["alone"][name] = dict(row(samples), fmu={n: steppers[n][name].fmu for n in (2, 3)})

    lp = res["loop"][LINK_CONTROLLERS[0]]
    out("3-link arm vs 2-link, thesis/tracking/ideal/<controller> (3-link: --set plant.links=3 --set "
        "controller.d_null=%s), Gauss-Seidel, h = 1e-4 s; master loop, medians over %d blocks of %d steps "
        "each, 2- and 3-link runs interleaved in %d rounds, one process:"
        % (" / ".join("%r (%s)" % (D_NULL_3[c], c) for c in LINK_CONTROLLERS), lp["blocks"][2], BLOCK, rounds))
    out("  %-12s %15s %10s %15s %10s %9s" % ("controller", "2-link us/step", "steps/s", "3-link us/step",
                                             "steps/s", "3 / 2"))
    for c in LINK_CONTROLLERS:
        r = res["loop"][c]
        out("  %-12s %15.2f %10.0f %15.2f %10.0f %9.2f" % (c, r["us_per_step"][2], r["steps_per_s"][2],
                                                         r["us_per_step"][3], r["steps_per_s"][3], r["ratio"]))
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
    return res


# --- the whole campaign ---------------------------------------------------------------------------------

class _MemorySampler:
    """Peak of the summed RSS of this process and all its descendants, sampled every 50 ms."""

    def __init__(self, interval=0.05):
        self.interval = interval
        self.peak = 0
        self._stop = threading.Event()

    def _sample(self):
        import psutil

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
    import resource

    out = Path(keep_dir) if keep_dir else Path(tempfile.mkdtemp(prefix="armcosim-bench-"))
    try:
        with _MemorySampler() as mem:
            from .api import run_campaign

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
    from .studies.campaign import load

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


# --- the same loop in other engines (--engines) -------------------------------------------------------

ENGINE_STEPS = 5000


def _time_engine(engine, ssp_path, steps, pin):
    """µs/step of one engine's stepping loop, in a fresh process (`python -m harness.interop.engines time`)."""
    cmd = [sys.executable, "-m", "harness.interop.engines", "time", engine, str(ssp_path), "--steps", str(steps)]
    if pin:
        cmd.append("--pin")
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=str(Path(__file__).resolve().parents[1]))
    if proc.returncode != 0:
        raise RuntimeError("%s: %s" % (" ".join(cmd[2:]), (proc.stderr.strip().splitlines() or ["failed"])[-1]))
    return json.loads(proc.stdout.strip().splitlines()[-1])["us_per_step"]


def _loop_name():
    """The stepping loop a run here gets by default (harness.core.native.choose)."""
    from .core import native

    return native.choose("auto")


def bench_engines(repeats=3, steps=ENGINE_STEPS, out=print):
    """Harness (Jacobi) vs libcosim vs Ecos on plant + CV-SMC + trajectory, pinned to CPU 0 and not.

    The loop is SCENARIO as `harness.interop.system` wires it, exported once with
    `harness.interop.ssp` (h = 1e-4 s, `steps` steps); every engine runs that archive
    (the harness: its FMUs and start values, through harness.core.master, Jacobi).
    Each measurement is one fresh process timing the stepping loop only (load
    and initialization excluded); pinned = os.sched_setaffinity({0}) before
    anything is loaded, so the engines' worker threads share the one CPU.
    Rounds interleave the engines. Prints a table of medians and ratios to the
    harness with the same pinning; returns the samples {(engine, pinned):
    [µs/step, ...]}, their medians and the engines skipped (not installed).
    """
    from .interop import engines, ssp, system

    sysm = system.from_scenario(SCENARIO, ["simulation.stop=%r" % (steps * 1e-4)])
    names = ["harness"]
    skipped = {}
    for engine in ("libcosim", "ecos"):
        why = engines.missing(engine)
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


# Calls an FMI function n times on the calling thread, or on a new thread the
# Python interpreter has never seen (as an engine's worker thread is).
_PROBE_C = r"""
#include <pthread.h>
#include <stddef.h>
#include <time.h>
typedef int (*get_real_t)(void *, const unsigned *, size_t, double *);
struct job { get_real_t f; void *c; unsigned vr; int n; double secs; };
static double now(void) { struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t); return t.tv_sec + 1e-9 * t.tv_nsec; }
static void *run(void *p) {
    struct job *j = p; double v, t0 = now();
    for (int i = 0; i < j->n; i++) j->f(j->c, &j->vr, 1, &v);
    j->secs = now() - t0; return NULL;
}
double calls_here(get_real_t f, void *c, unsigned vr, int n) { struct job j = {f, c, vr, n, 0}; run(&j); return j.secs; }
double calls_on_new_thread(get_real_t f, void *c, unsigned vr, int n) {
    struct job j = {f, c, vr, n, 0}; pthread_t t;
    if (pthread_create(&t, NULL, run, &j)) return -1.0;
    pthread_join(t, NULL); return j.secs;
}
"""


def thread_state_probe(n=20000, repeats=3, out=print):
    """µs per fmi2GetReal of the plant FMU from a thread with a Python thread state and from one without.

    pythonfmu takes the GIL with PyGILState_Ensure on every call; on a thread
    the interpreter has no state for (an engine's worker thread) that creates
    and, at the matching Release, destroys a thread state each time. Needs gcc
    (compiles a 20-line C helper); returns {"with": us, "without": us} or None.
    """
    from .core import build
    from .core.fmi import Instance

    gcc = shutil.which("gcc")
    plant = build.FMU_DIR / "Manipulator.fmu"
    if gcc is None or not plant.is_file():
        out("thread-state probe skipped: %s" % ("no gcc" if gcc is None else "%s not built" % plant))
        return None
    with tempfile.TemporaryDirectory(prefix="armcosim-probe-") as tmp:
        src, lib = Path(tmp) / "probe.c", Path(tmp) / "libprobe.so"
        src.write_text(_PROBE_C)
        res = subprocess.run([gcc, "-O2", "-shared", "-fPIC", "-o", str(lib), str(src), "-lpthread"],
                             capture_output=True, text=True)
        if res.returncode != 0:
            out("thread-state probe skipped: gcc failed: %s" % res.stderr.strip()[:200])
            return None
        probe = ctypes.CDLL(str(lib))  # CDLL: the GIL is released across the call
        with Instance(plant, "probe") as inst:
            inst.initialize(0.0)
            inst.exit_initialization()
            f = ctypes.cast(inst.fmu.dll.fmi2GetReal, c_void_p)
            result = {}
            for key, name in (("with", "calls_here"), ("without", "calls_on_new_thread")):
                fn = getattr(probe, name)
                fn.restype, fn.argtypes = c_double, [c_void_p, c_void_p, c_uint, c_int]
                secs = [fn(f, inst.component, inst.vr("x"), n) for _ in range(repeats)]
                result[key] = 1e6 * statistics.median(secs) / n
    out("pythonfmu call cost, fmi2GetReal of one variable, median of %d x %d calls: %.2f us from a thread "
        "with a Python thread state, %.2f us from a new thread without one (%.1fx): the toll an engine's "
        "worker threads pay on every call" % (repeats, n, result["with"], result["without"],
                                             result["without"] / result["with"]))
    return result
