"""`python -m harness bench`: where a co-simulation step's time goes, measured.

Three figures, printed from one invocation:

* harness: the master's loop on plant + CV-SMC (thesis/tracking/ideal/cv_smc),
  timed per block of 1000 steps (the master's progress callback), median
  over the blocks, in microseconds per step;
* floor: the same sequence of FMI calls on the same two FMUs in a minimal
  ctypes loop (no layout, no signals, no recording, no checks), likewise
  per block of 1000 steps, both through ctypes.PyDLL (as the master calls)
  and through ctypes.CDLL (as fmpy calls, GIL released per call);
* a whole `python -m harness run` of the 75 000-step tracking scenario in
  a subprocess: wall time including interpreter start and FMU load, and
  its peak resident memory.

Harness and floor blocks alternate in one process, so machine noise hits
both alike.
"""

import ctypes
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from ctypes import c_double, c_int, c_uint, c_void_p, POINTER, c_size_t

BLOCK = 1000
SCENARIO = "thesis/tracking/ideal/cv_smc"


def _harness_blocks(steps):
    from . import run

    prepared = run.Prepared(SCENARIO, ["simulation.stop=%r" % (steps * 1e-4)])
    stamps = []

    def on_progress(k, n):
        stamps.append(time.perf_counter())

    run.simulate(prepared, on_progress)
    return [(b - a) / BLOCK * 1e6 for a, b in zip(stamps, stamps[1:])]


def _floor_blocks(steps, kind):
    """The FMI call sequence of one Gauss-Seidel step, with nothing else."""
    from . import run
    from .fmi import Instance

    prepared = run.Prepared(SCENARIO)
    sc = prepared.scenario
    plant = Instance(prepared.plant_fmu, "plant")
    ctrl = Instance(prepared.ctrl_fmu, "controller")
    try:
        for inst, section in ((plant, "plant"), (ctrl, "controller")):
            inst.initialize(0.0)
            inst.set_values({k: v for k, v in sc[section].items() if k not in ("fmu", "type")})
        for inst in (plant, ctrl):
            inst.exit_initialization()
        lib = {"PyDLL": ctypes.PyDLL, "CDLL": ctypes.CDLL}[kind]

        def fns(inst):
            dll = lib(inst.fmu.dll._name)
            out = []
            for name, args in (("fmi2SetReal", [c_void_p, POINTER(c_uint), c_size_t, c_void_p]),
                               ("fmi2GetReal", [c_void_p, POINTER(c_uint), c_size_t, c_void_p]),
                               ("fmi2GetBoolean", [c_void_p, POINTER(c_uint), c_size_t, c_void_p]),
                               ("fmi2DoStep", [c_void_p, c_double, c_double, c_int])):
                f = getattr(dll, name)
                f.argtypes, f.restype = args, c_int
                out.append(f)
            return out

        p_set, p_get, _, p_step = fns(plant)
        c_set, c_get, c_getb, c_step = fns(ctrl)
        pc, cc = plant.component, ctrl.component
        meas = ["theta1", "theta2", "omega1", "omega2"]
        c_in_names = meas + ["x_ref", "y_ref", "vx_ref", "vy_ref", "ax_ref", "ay_ref"]
        c_in_vr = (c_uint * 10)(*[ctrl.vr(n) for n in c_in_names])
        c_in = (c_double * 10)()
        c_out_vr = (c_uint * 4)(*[ctrl.vr(n) for n in ("tau1", "tau2", "sigma_re", "sigma_im")])
        c_out = (c_double * 4)()
        p_in_vr = (c_uint * 2)(*[plant.vr(n) for n in ("tau1", "tau2")])
        p_out_vr = (c_uint * 6)(*[plant.vr(n) for n in meas + ["x", "y"]])
        p_out = (c_double * 6)()
        b_vr = (c_uint * 1)(ctrl.vr("singular"))
        b_out = (c_int * 1)()
        ref = prepared.ref
        for i, v in enumerate((ref.x[0], ref.y[0], 0.0, 0.0, 0.0, 0.0)):
            c_in[4 + i] = v
        p_get(pc, p_out_vr, 6, p_out)
        h, t = 1e-4, 0.0
        dec = sc["simulation"]["decimation"]
        blocks = []
        k = 0
        # As the master calls them: the 10 controller inputs (the reference moves), the
        # 4 controller outputs, the plant's 2 torques (tau_d is constant: set once),
        # its 6 outputs, and the Boolean `singular` at stored rows only.
        for _ in range(steps // BLOCK):
            t0 = time.perf_counter()
            for _ in range(BLOCK):
                ctypes.memmove(c_in, p_out, 32)  # the measured joint state
                c_set(cc, c_in_vr, 10, c_in)
                c_step(cc, t, h, 1)
                c_get(cc, c_out_vr, 4, c_out)
                if k % dec == 0:
                    c_getb(cc, b_vr, 1, b_out)
                p_set(pc, p_in_vr, 2, c_out)     # tau1, tau2 straight from the controller's outputs
                p_step(pc, t, h, 1)
                p_get(pc, p_out_vr, 6, p_out)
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


def bench_steps(rounds=5, steps=10000, out=print):
    """Print and return the per-step figures (see the module docstring)."""
    harness, floor_py, floor_c = [], [], []
    for _ in range(rounds):
        harness += _harness_blocks(steps)
        floor_py += _floor_blocks(steps, "PyDLL")
        floor_c += _floor_blocks(steps, "CDLL")
    h = statistics.median(harness)
    fp = statistics.median(floor_py)
    fc = statistics.median(floor_c)
    wall, peak_mb, n = _whole_run()
    res = {"harness_us_per_step": h, "floor_pydll_us_per_step": fp, "floor_cdll_us_per_step": fc,
           "ratio_to_pydll_floor": h / fp, "ratio_to_cdll_floor": h / fc,
           "tracking_run_wall_s": wall, "tracking_run_steps": n, "tracking_run_peak_mb": peak_mb,
           "blocks": len(harness)}
    out("plant + CV-SMC, Gauss-Seidel, h = 1e-4 s; medians over %d blocks of %d steps, one process:"
        % (len(harness), BLOCK))
    out("  harness            %6.2f us/step" % h)
    out("  floor (PyDLL)      %6.2f us/step   harness / floor = %.3f" % (fp, h / fp))
    out("  floor (CDLL)       %6.2f us/step   harness / floor = %.3f" % (fc, h / fc))
    out("%s (%d steps) via `python -m harness run`: %.2f s wall including start-up and FMU load, "
        "peak RSS %.0f MB" % (SCENARIO, n, wall, peak_mb))
    return res
