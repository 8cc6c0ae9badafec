"""`python -m harness bench`: where a co-simulation step's time goes, measured.

Four figures, printed from one invocation:

* harness (steps.py): the master's loop on plant + CV-SMC
  (thesis/tracking/ideal/cv_smc), timed per block of 1000 steps (the
  master's progress callback, timing.py), median over the blocks, in
  microseconds per step, with the native stepping loop (harness.cosim.native,
  if built) and with the Python loop, and with the controller at its own
  step of 1e-3 s (`[controller] step`, the first of those loops) against
  1e-4 s;
* floors (floors.py): the same sequence of FMI calls on the same two FMUs
  with nothing else (no signals, no recording, no checks), likewise per
  block of 1000 steps: in C (native_loop.c's arm_floor, GIL held, on the
  master's own layout), and in a minimal Python ctypes loop three ways:
  ctypes.PyDLL with ready-made ctypes arguments (as the Python loop calls),
  PyDLL with argtypes conversion, and ctypes.CDLL with argtypes (as fmpy
  calls: GIL released per call);
* a whole `python -m harness run` of the 75 000-step tracking scenario in
  a subprocess (steps.py): wall time including interpreter start and FMU
  load, and its peak resident memory;
* links (links.py, alone with `--links`): the master's loop on
  thesis/tracking/ideal/cv_smc and rv_smc with the 2-link arm and with the
  3-link one (--set plant.links=3 --set controller.d_null=1.0 for CV-SMC,
  20.0 for RV-SMC), per block of 1000 steps as above, the 2- and 3-link
  runs interleaved round by round; per controller the median µs/step,
  steps per second and the 3-link / 2-link ratio. Then each FMU's
  fmi2DoStep alone with its inputs held (Manipulator vs Manipulator3,
  CvSmc vs CvSmc3, RvSmc vs RvSmc3, blocks alternating), and the loop's
  extra time per step split into plant, controller and the rest.

* ur5_loop (ur5_loop.py, alone with `--ur5-loop`): the master's loop on the UR5 (spatial/tracking/ideal/cv_smc
  and rv_smc, 0.5 ms steps), FMI 2.0 and 3.0: µs per step, steps per second, simulated seconds
  per wall second.

Harness and floor blocks alternate in one process, so machine noise hits
both alike. `bench_fmi` (fmi_versions.py, `--fmi`) times the loop on the
FMI 3.0 FMUs against the FMI 2.0 ones. `bench_engines` (engines.py,
`--engines`) times the same loop, exported as SSP, in the harness (Jacobi),
libcosim and Ecos, pinned to one CPU and not, then the thread-state probe
(probe.py). `bench_campaign` (campaign.py) times a whole campaign
(`--campaign thesis`): wall time of the runs and of the report, peak memory
of the process tree, the speed-up over one worker (`--speedup`) and of the
native loop over the Python one (`--loops`). `bench_ur5` (ur5_plant.py, `--ur5`) times the UR5
plant's doStep alone and its physics calls; `step_accuracy` (`--ur5-steps`) measures its
accuracy against max_step, for the plant's default. `bench_loader` (loader.py, `--loader`) times
the FMUs' binary per call: the loader forwarding to the wrapper, the wrapper alone, and pythonfmu's own
library.
"""

import importlib

# Each entry point's module, imported when first asked for: a bench process loads only what its
# figure needs, so `--campaign`'s memory figures are of the campaign, not of the other benches.
_HOMES = {"bench_campaign": "campaign", "format_campaign_bench": "campaign", "bench_engines": "engines",
          "bench_fmi": "fmi_versions", "bench_links": "links", "thread_state_probe": "probe",
          "bench_steps": "steps", "bench_ur5": "ur5_plant", "step_accuracy": "ur5_plant",
          "bench_ur5_loop": "ur5_loop", "bench_loader": "loader", "bench_arms": "arms"}


def __getattr__(name):
    if name not in _HOMES:
        raise AttributeError("module %r has no attribute %r" % (__name__, name))
    return getattr(importlib.import_module("." + _HOMES[name], __name__), name)


__all__ = sorted(_HOMES)
