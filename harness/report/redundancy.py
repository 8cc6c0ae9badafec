"""What a campaign of the redundant (3-link) arm shows, as statements computed from its runs.

The thesis's claims (harness.report.claims) compare four controllers of the
2-link arm; on the 3-link arm only the sliding-mode laws are built (PID and
SFC need a unique inverse kinematics). The questions for such a campaign
(docs/study.md, "The 3-link arm: a redundant arm under the thesis's matrix"):
which controller tracks better, at what effort, and how much self-motion
each lets through. Each statement below is worded from the numbers, not
typed in; its evidence lists them per variant:

    tracking     RMS |e| over t >= CONVERGED_FROM (claims.CONVERGED_FROM) per tracking variant
    effort       integral and peak of ||u||_inf (the KPIs int_uinf, max_uinf) per tracking variant
    self-motion  the range of theta3 over the run (envelope theta3_min/max, every sample) and the
                 null-space joint speed |N w| (the controllers' null_speed output), its mean over
                 t >= CONVERGED_FROM (regulation: over the last STEADY_FRACTION of the run) and its peak
    regulation   the settling time of |z| and the final error per regulation variant

A run that is not ok, or lacks the data, shows its status or "no data" and
is left out of the comparison. Statements are only made for 3-link runs
([plant] links = 3 in their scenario.toml); `evaluate` returns [] without any.
"""

import numpy as np

from ..core import arms
from ..core.kpis import finite
from ..core.thesis import LABELS
from . import claims
from .claims import CONVERGED_FROM, NO_DATA, STEADY_FRACTION, kpi_of, mm_text, number_text, finite_ratio

PAIR = ("cv_smc", "rv_smc")


def is_redundant(run):
    """Whether a run is of a redundant arm, one with self-motion (its description, harness.core.arms)."""
    arm = arms.of_run(run.scenario)
    return arm is not None and arm.self_motion is not None


def _label(c):
    return LABELS.get(c, c)


def _runs(runs):
    """{(problem, variant, controller): run} of the 3-link runs of the matrix (no sweep, no samples)."""
    out = {}
    for r in runs:
        if set(r.axes) - {"problem", "variant", "controller"} or not is_redundant(r):
            continue
        out[(r.axes["problem"], r.axes["variant"], r.axes["controller"])] = r
    return out


def _axis(cells, index, **fixed):
    """The values of one axis (0 problem, 1 variant, 2 controller) among cells matching `fixed`, in order."""
    names = ("problem", "variant", "controller")
    keep = [k for k in cells if all(k[names.index(a)] == v for a, v in fixed.items())]
    return list(dict.fromkeys(k[index] for k in keep))


def _per_variant(cells, problem, measure, show):
    """(numbers, evidence parts) of one problem: per variant, per controller, measure(run) of an ok run
    (None otherwise) and its text show(value), or the run's status."""
    numbers, parts = {}, []
    for v in _axis(cells, 1, problem=problem):
        row, shown = {}, []
        for c in _axis(cells, 2, problem=problem, variant=v):
            r = cells[(problem, v, c)]
            row[c] = measure(r) if r.ok else None
            shown.append("%s %s" % (_label(c), show(row[c]) if r.ok else r.status))
        numbers[v] = row
        parts.append("%s: %s" % (v, ", ".join(shown)))
    return numbers, parts


def _comparison(per_variant, better, what):
    """The sentence of a per-variant comparison of the pair: who is lower in how many variants.

    per_variant: {variant: {controller: value or None}}; better: the word for "lower".
    """
    wins = {c: 0 for c in PAIR}
    counted = 0
    for values in per_variant.values():
        a, b = (values.get(c) for c in PAIR)
        if a is None or b is None:
            continue
        counted += 1
        if a != b:
            wins[PAIR[0] if a < b else PAIR[1]] += 1
    if not counted:
        return "no variant has the %s of both controllers" % what
    lead = max(PAIR, key=lambda c: wins[c])
    if wins[PAIR[0]] == wins[PAIR[1]]:
        return "neither %s: each is %s in %d of %d variants" % (better, better, wins[lead], counted)
    return "%s %s in %d of %d variants" % (_label(lead), better, wins[lead], counted)


def _of(numbers, key):
    """{variant: {controller: value[key] or None}} of per-variant dicts."""
    return {v: {c: (x or {}).get(key) for c, x in row.items()} for v, row in numbers.items()}


def _tracking(cells):
    numbers, parts = _per_variant(cells, "tracking", lambda r: claims.rms_error(r, CONVERGED_FROM), mm_text)
    return {"id": "tracking", "scope": "tracking, every variant",
            "statement": "Tracking: %s (RMS |e| over t >= %g s)." % (
                _comparison(numbers, "tracks better", "error"), CONVERGED_FROM),
            "evidence": "; ".join(parts), "numbers": numbers}


def _effort(cells):
    numbers, parts = _per_variant(
        cells, "tracking", lambda r: {"int_uinf": kpi_of(r, "int_uinf"), "max_uinf": kpi_of(r, "max_uinf")},
        lambda x: "%s (peak %s)" % (number_text(x["int_uinf"], "N.m.s", "%.4g"),
                                    number_text(x["max_uinf"], "N.m", "%.4g")))
    effort = _of(numbers, "int_uinf")
    ratios = [r for r in (finite_ratio(row.get(PAIR[0]), row.get(PAIR[1])) for row in effort.values()) if r is not None]
    text = _comparison(effort, "needs less effort", "effort")
    if ratios:
        text += "; %s / %s integral of ||u||_inf from %.3g to %.3g" % (
            _label(PAIR[0]), _label(PAIR[1]), min(ratios), max(ratios))
    return {"id": "effort", "scope": "tracking, every variant",
            "statement": "Effort: %s (integral of ||u||_inf)." % text,
            "evidence": "integral of ||u||_inf (peak): " + "; ".join(parts), "numbers": numbers}


def _self_motion_of(run, problem):
    """{theta3_range [rad], null_mean, null_max [rad/s]} of one run (None where it has no data)."""
    out = {"theta3_range": None, "null_mean": None, "null_max": None}
    env = run.envelope
    if not env or "time" not in env:
        return out
    if "theta3_min" in env and "theta3_max" in env:
        out["theta3_range"] = finite(float(np.max(env["theta3_max"]) - np.min(env["theta3_min"])))
    if "null_speed_mean" in env:
        t = np.asarray(env["time"], float)
        t0 = CONVERGED_FROM if problem == "tracking" else t[-1] - STEADY_FRACTION * (t[-1] - t[0])
        out["null_mean"] = claims.window_mean(run, "null_speed_mean", t0, np.inf)
        after = t >= t0 - 1e-12
        out["null_max"] = finite(float(np.max(np.asarray(env["null_speed_max"], float)[after]))) \
            if after.any() else None
    return out


def _self_motion(cells):
    numbers, parts = {}, []
    for p in _axis(cells, 0):
        per, text = _per_variant(cells, p, lambda r, p=p: _self_motion_of(r, p), lambda x: (
            "theta3 over %s, |N w| mean %s, peak %s" % (number_text(x["theta3_range"], "rad"),
                                                        number_text(x["null_mean"], "rad/s"),
                                                        number_text(x["null_max"], "rad/s"))))
        numbers.update({"%s/%s" % (p, v): row for v, row in per.items()})
        parts += ["%s/%s" % (p, t) for t in text]
    return {"id": "self-motion", "scope": "every problem and variant",
            "statement": "Self-motion: %s (range of theta3); %s (mean |N w| once converged: t >= %g s in "
                         "tracking, the last %d %% of a regulation run)." % (
                             _comparison(_of(numbers, "theta3_range"), "lets joint 3 wander less", "theta3 range"),
                             _comparison(_of(numbers, "null_mean"), "moves slower in the null space",
                                         "null-space speed"),
                             CONVERGED_FROM, 100 * STEADY_FRACTION),
            "evidence": "; ".join(parts), "numbers": numbers}


def _regulation(cells):
    numbers, parts = _per_variant(
        cells, "regulation", lambda r: {"settling_time": kpi_of(r, "settling_time"),
                                        "final_error": kpi_of(r, "final_error")},
        lambda x: "settles in %s to %s" % (number_text(x["settling_time"], "s"), mm_text(x["final_error"])))
    settled = sum(1 for row in _of(numbers, "settling_time").values() for ts in row.values() if ts is not None)
    total = sum(len(row) for row in numbers.values())
    return {"id": "regulation", "scope": "regulation, every variant",
            "statement": "Regulation: %d of %d runs settle (|z| within %g %% of |z_d| for good)." % (
                settled, total, 100 * claims.TARGET_BAND),
            "evidence": "; ".join(parts), "numbers": numbers}


def evaluate(runs):
    """The statements of a campaign's 3-link runs: [{id, statement, scope, evidence, numbers}]; [] if none."""
    cells = _runs(runs)
    if not cells:
        return []
    out = []
    problems = _axis(cells, 0)
    if "tracking" in problems:
        out += [_tracking(cells), _effort(cells)]
    out.append(_self_motion(cells))
    if "regulation" in problems:
        out.append(_regulation(cells))
    for s in out:
        if s["evidence"] == "":
            s["evidence"] = NO_DATA
    return out
