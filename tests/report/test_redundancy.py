"""The redundant arm's statements are computed from the runs: synthetic 3-link runs with known numbers,
and the words follow the numbers when they turn around."""

import numpy as np
import pytest

from harness.core import thesis
from harness.core.series import RunData
from harness.report import redundancy

VARIANTS = thesis.VARIANTS
LINKS3 = {"plant": {"links": 3}}


def _env(duration, error, theta3, null_speed):
    """A 3-link envelope: |e| = error [m] throughout, theta3 over [theta3[0], theta3[1]] rad,
    null_speed [rad/s] = 10 x the given value in the transient (to t = 1 s in tracking, to the
    last fifth of a regulation run) and the value after."""
    t = np.linspace(0.0, duration, int(round(duration * 100)) + 1)
    th = np.linspace(theta3[0], theta3[1], len(t))
    ns = np.where(t < min(1.0, 0.8 * duration) - 1e-9, 10 * null_speed, null_speed)
    return {"time": t, "eavg_mean": np.full_like(t, error / np.sqrt(2)), "e2_mean": np.full_like(t, error ** 2),
            "theta3_min": th - 0.01, "theta3_max": th + 0.01, "null_speed_mean": ns, "null_speed_max": 2 * ns}


def _run(problem, variant, controller, error, theta3, null_speed, status="ok", links=3, **kpis):
    duration = thesis.DURATION[problem]
    report = {"status": status, "reason": "" if status == "ok" else "diverged", "kpis": kpis}
    return RunData("%s/%s/%s" % (problem, variant, controller),
                   {"problem": problem, "variant": variant, "controller": controller}, report,
                   envelope=_env(duration, error, theta3, null_speed), scenario={"plant": {"links": links}})


def dataset(cv_better=True, links=3):
    runs = []
    for p in thesis.PROBLEMS:
        for v in VARIANTS:
            for c in ("cv_smc", "rv_smc"):
                good = (c == "cv_smc") == cv_better
                runs.append(_run(p, v, c, error=1e-3 if good else 4e-3, theta3=(0.0, 0.5 if good else 2.0),
                                 null_speed=0.1 if good else 0.4, links=links,
                                 int_uinf=400.0 if good else 4000.0, max_uinf=70.0 if good else 700.0,
                                 settling_time=0.29 if good else 0.31, final_error=1e-3))
    return runs


def by_id(statements):
    return {s["id"]: s for s in statements}


def test_statements_follow_the_numbers():
    s = by_id(redundancy.evaluate(dataset(cv_better=True)))
    assert list(s) == ["tracking", "effort", "self-motion", "regulation"]
    assert s["tracking"]["statement"] == "Tracking: CV-SMC tracks better in 5 of 5 variants (RMS |e| over t >= 1 s)."
    assert s["tracking"]["numbers"]["ideal"] == {"cv_smc": pytest.approx(1e-3), "rv_smc": pytest.approx(4e-3)}
    assert "ideal: CV-SMC 1 mm, RV-SMC 4 mm" in s["tracking"]["evidence"]
    assert s["effort"]["statement"] == ("Effort: CV-SMC needs less effort in 5 of 5 variants; CV-SMC / RV-SMC "
                                        "integral of ||u||_inf from 0.1 to 0.1 (integral of ||u||_inf).")
    assert "CV-SMC 400 N.m.s (peak 70 N.m)" in s["effort"]["evidence"]
    assert s["self-motion"]["statement"].startswith(
        "Self-motion: CV-SMC lets joint 3 wander less in 10 of 10 variants (range of theta3); CV-SMC moves "
        "slower in the null space in 10 of 10 variants")
    motion = s["self-motion"]["numbers"]["tracking/ideal"]
    # the range over every window's min and max; the mean after t = 1 s (tracking), not the transient
    assert motion["cv_smc"]["theta3_range"] == pytest.approx(0.52)
    assert motion["rv_smc"]["null_mean"] == pytest.approx(0.4) and motion["rv_smc"]["null_max"] == pytest.approx(0.8)
    # regulation: over the last fifth of the run
    assert s["self-motion"]["numbers"]["regulation/ideal"]["cv_smc"]["null_mean"] == pytest.approx(0.1)
    assert s["regulation"]["statement"] == "Regulation: 10 of 10 runs settle (|z| within 2 % of |z_d| for good)."
    assert "ideal: CV-SMC settles in 0.29 s to 1 mm, RV-SMC settles in 0.31 s to 1 mm" in s["regulation"]["evidence"]


def test_the_words_turn_around_with_the_numbers():
    s = by_id(redundancy.evaluate(dataset(cv_better=False)))
    assert s["tracking"]["statement"].startswith("Tracking: RV-SMC tracks better in 5 of 5")
    assert s["effort"]["statement"].startswith("Effort: RV-SMC needs less effort in 5 of 5 variants; CV-SMC / "
                                               "RV-SMC integral of ||u||_inf from 10 to 10")
    assert s["self-motion"]["statement"].startswith("Self-motion: RV-SMC lets joint 3 wander less")


def test_a_run_that_is_not_ok_is_shown_and_left_out():
    runs = dataset()
    runs[[r.id for r in runs].index("tracking/ideal/cv_smc")] = _run(
        "tracking", "ideal", "cv_smc", 1e-3, (0, 0.5), 0.1, status="failed")
    s = by_id(redundancy.evaluate(runs))
    assert "ideal: CV-SMC failed, RV-SMC 4 mm" in s["tracking"]["evidence"]
    assert s["tracking"]["statement"].startswith("Tracking: CV-SMC tracks better in 4 of 4 variants")
    assert s["tracking"]["numbers"]["ideal"]["cv_smc"] is None
    runs[[r.id for r in runs].index("regulation/noise/rv_smc")].report["kpis"]["settling_time"] = None
    assert by_id(redundancy.evaluate(runs))["regulation"]["statement"].startswith("Regulation: 9 of 10 runs settle")


def test_no_statement_without_3_link_runs():
    assert redundancy.evaluate(dataset(links=2)) == []
    assert redundancy.evaluate([]) == []
