"""Synthetic runs of the thesis's matrix for the claims' tests: every claim clearly holds or clearly fails."""

import numpy as np

from harness.core import thesis
from harness.core.series import RunData

TARGET = (0.0866, 0.25)


def envelope(duration, error, bump=1.0):
    """Envelope of a run whose |e| is `error` [m] throughout, times `bump` within 4.7 +- 0.5 s."""
    t = np.linspace(0.0, duration, int(round(duration * 100)) + 1)
    e = np.full_like(t, error)
    e[(t >= 4.2) & (t < 5.2)] *= bump
    return {"time": t, "eavg_mean": e / np.sqrt(2), "e2_mean": e ** 2}


def run(problem, variant, controller, status="ok", error=1e-4, bump=1.0, **kpis):
    duration = thesis.DURATION[problem]
    report = {"status": status, "reason": "" if status == "ok" else "diverged", "kpis": dict(kpis)}
    ts = {"time": np.array([0.0, duration]), "x_ref": np.array(TARGET[:1] * 2), "y_ref": np.array(TARGET[1:] * 2)}
    return RunData("%s/%s/%s" % (problem, variant, controller),
                   {"problem": problem, "variant": variant, "controller": controller}, report,
                   timeseries=ts, envelope=envelope(duration, error, bump))


def dataset(good, overrides=None):
    """40 runs; with good=True every claim holds, with good=False none does."""
    overrides = overrides or {}
    runs = []
    for p in thesis.PROBLEMS:
        for v in thesis.VARIANTS:
            for c in thesis.CONTROLLERS:
                smc = c in ("cv_smc", "rv_smc")
                k = {"settling_time": 0.3 if good else 0.8, "final_error": 1e-4,
                     "overshoot_x": (5.0 if not smc else 0.0) if good else 0.0, "overshoot_y": 0.0,
                     "max_uinf": (20.0 if smc else 200.0) if good else 200.0, "int_uinf": 10.0}
                err, bump = 1e-4, 1.0
                if p == "regulation" and v in ("disturbance", "uncertainty"):
                    err = (1e-4 if smc else 5e-3) if good else (5e-3 if smc else 1e-4)
                if p == "tracking" and v == "ideal":
                    if c == "cv_smc":
                        err = 2e-4 if good else 9e-3
                        k["int_uinf"], k["max_uinf"] = (10.0, 5.0) if good else (500.0, 60.0)
                    elif c == "rv_smc":
                        err = 3e-3
                        k["int_uinf"], k["max_uinf"] = 100.0, 50.0
                    else:
                        err, bump = 1e-3, (3.0 if good else 1.0)
                kw = dict(k, error=err, bump=bump)
                kw.update(overrides.get((p, v, c), {}))
                runs.append(run(p, v, c, **kw))
    return runs
