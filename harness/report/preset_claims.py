"""The thesis's claims (harness.report.claims) judged per hardware preset, each beside the exact preset's.

A campaign that sweeps `hardware.preset` (docs/scenarios.md, "[hardware]") runs every cell of the
thesis's matrix once per preset, on one gain set (the thesis's, or a gains file's). Here the claims
are evaluated for each preset's runs alone, and each verdict gets one sentence on what changed from
the ideal study: the same gains on the `exact` preset (the thesis's exact sensing and actuation), when
the campaign has it. The sentence names the verdicts, the sub-conditions that hold, and the claim's
headline number (HEADLINES) on both, all computed from the runs.
"""

import copy

from ..core.kpis import finite
from . import claims as claims_mod
from .claims import as_verb

REFERENCE = "exact"   # the preset of the ideal study


def by_preset(runs, preset_axis):
    """{preset: claims.evaluate of its runs with the preset axis removed}, presets in campaign order; each
    claim of a preset but the reference with its `exact_verdict` and the sentence on what `change`d."""
    groups = {}
    for r in runs:
        if preset_axis not in r.axes:
            continue
        mine = copy.copy(r)
        mine.axes = {k: v for k, v in r.axes.items() if k != preset_axis}
        groups.setdefault(r.axes[preset_axis], []).append(mine)
    per_preset = {preset: claims_mod.evaluate(group) for preset, group in groups.items()}
    ideal = {c["id"]: c for c in per_preset.get(REFERENCE, [])}
    for preset, claims in per_preset.items():
        for c in claims if preset != REFERENCE else ():
            ref = ideal.get(c["id"])
            c["exact_verdict"] = ref["verdict"] if ref else "not run"
            c["change"] = change_sentence(c, ref)
    return per_preset


def _s(v):
    return "%.3g s" % v


def _mm(v):
    return "%.3g mm" % (1e3 * v)


def _span(values, fmt):
    """'lo to hi' of the finite values in fmt; 'no data' without any."""
    vals = [v for v in (finite(x) for x in values) if v is not None]
    if not vals:
        return claims_mod.NO_DATA
    lo, hi = min(vals), max(vals)
    return fmt(lo) if lo == hi else "%s to %s" % (fmt(lo), fmt(hi))


def _headline_a(n):
    ts = [n[c]["settling_time"] for c in claims_mod.CONTROLLERS if c in n]
    never = sum(1 for v in ts if finite(v) is None)
    return "settling times " + _span(ts, _s) + (" (%d of 4 never settle or have no data)" % never if never else "")


def _headline_b(n):
    os_ = [max([v for v in (n[c]["overshoot_x"], n[c]["overshoot_y"]) if finite(v) is not None], default=None)
           for c in claims_mod.LINEAR if c in n]
    return "the PID's and SFC's overshoots " + _span(os_, lambda v: "%.3g %%" % v)


def _headline_c(n):
    return "the SMC/linear peak-input ratios " + _span(n.get("ratios", {}).values(), lambda v: "%.3g" % v)


def _headline_d(n):
    deltas = [v["delta"] for k, v in n.items() if k.split("/")[1] in claims_mod.SMC]
    return "the SMCs' steady-error changes " + _span(deltas, _mm)


def _headline_e(n):
    err = n.get("rms_error", {})
    return "the CV-SMC's RMS error after 1 s %s (lowest of the others %s), its effort integral %s of the RV-SMC's" % (
        _span([err.get("cv_smc")], _mm), _span([min((v for c, v in err.items() if c != "cv_smc" and finite(v)
                                                    is not None), default=None)], _mm),
        _span([n.get("ratio_int_uinf")], lambda v: "%.3g" % v))


def _headline_f(n):
    return "the PID's and SFC's error rise near 4.7 s x" + _span(
        [n[c]["ratio"] for c in claims_mod.LINEAR if c in n], lambda v: "%.2f" % v)


HEADLINES = {"a": _headline_a, "b": _headline_b, "c": _headline_c, "d": _headline_d, "e": _headline_e,
             "f": _headline_f}


def _held(claim, short=False):
    flags = claim.get("flags", [])
    return "%d of %d%s" % (sum(bool(f) for f in flags), len(flags), "" if short else " sub-conditions")


def change_sentence(mine, ideal):
    """One sentence on a claim on this preset (mine) against the exact preset's (ideal; None: not run)."""
    v = mine["verdict"]
    if mine["verdict"] == "not evaluated":
        return "Not evaluated here: %s." % mine["evidence"].rstrip(".")
    head = HEADLINES[mine["id"]](mine["numbers"])
    if ideal is None:
        return "It %s (%s); no exact-hardware runs in this campaign to compare with: %s." % (
            as_verb(v), _held(mine), head)
    if ideal["verdict"] == "not evaluated":
        return "It %s (%s), and is not evaluated on exact hardware: %s." % (as_verb(v), _held(mine), head)
    before = HEADLINES[ideal["id"]](ideal["numbers"])
    if v == ideal["verdict"]:
        opening = "It %s as on exact hardware (%s, there %s)" % (as_verb(v), _held(mine), _held(ideal, True))
    else:
        opening = "It %s (%s) where it %s on exact hardware (%s)" % (as_verb(v), _held(mine), as_verb(ideal["verdict"]),
                                                                    _held(ideal, True))
    return "%s: %s, against %s there." % (opening, head, before)


def rows(per_preset):
    """Table rows [preset, claim, verdict, exact's verdict, what changed], every preset but the reference."""
    return [[preset, "(%s)" % c["id"], c["verdict"], c["exact_verdict"], c["change"]]
            for preset, claims in per_preset.items() if preset != REFERENCE for c in claims]


def section(doc, runs, preset_axis, gains_label):
    """The claims per preset on this campaign's gain set, with what changed from the exact preset."""
    per_preset = by_preset(runs, preset_axis)
    if not per_preset:
        return {}
    doc.h(3, "The thesis's claims per preset, %s" % gains_label)
    doc.p("Each claim of the thesis (the table \"Claims of the thesis\" explains the rules) evaluated on one "
          "preset's runs alone, on %s; beside it the verdict on the `exact` preset (the thesis's exact sensing "
          "and actuation, the same gains) and what changed, computed from the runs (harness/report/"
          "preset_claims.py)." % gains_label)
    if REFERENCE in per_preset:
        doc.table(["claim", "verdict on exact hardware", "evidence"],
                  [["(%s)" % c["id"], c["verdict"], c["evidence"]] for c in per_preset[REFERENCE]])
    doc.table(["preset", "claim", "verdict", "on exact hardware", "what changed"], rows(per_preset))
    return per_preset
