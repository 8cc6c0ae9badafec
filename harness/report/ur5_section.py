"""The spatial arm (the UR5, `[plant] model = "ur5"`) in the report: which runs are spatial, the KPI
tables per problem and variant, and the thesis's claim (e) judged on the spatial runs.

The tables read each run's own KPIs (kpis.json, harness.core.pose_kpis; docs/scenarios.md, "KPIs
of the UR5"): the position error |p - p_d| and the orientation error 2 acos|eta|, the effort and the
torques' total variation. With --compare DIR2 of a planar campaign (the thesis-tuned one, say), each
spatial table has the planar campaign's table of the same problem and variant beside it, in the same
columns (a planar run has no orientation). A run that is not ok shows its status in its cells and
its reason under the table.

Claim (e), "in tracking the CV-SMC has the lowest error once converged and needs far less control
effort than the RV-SMC", on the spatial runs (tracking, ideal): the quaternion CV-SMC (cv_smc on the
UR5) against the six-joint RV-SMC (rv_smc), four sub-conditions: a lower RMS position error and a
lower RMS orientation error after the transient, and an integral and a peak of ||u||_inf each at
most claims.FAR_LESS of the RV-SMC's.
"""

from ..core import arms, ur5_study
from ..core.kpis import finite
from . import claims, plotting

CV, RV = "cv_smc", "rv_smc"   # on the UR5: the quaternion CV-SMC (QuatSmc) and the 6-joint RV-SMC (RvSmc6)
SCOPE = ("tracking", "ideal")
NO_VALUE = "\u2014"
# (KPI of harness.core.pose_kpis, column header, scale to the unit shown, the planar KPI of the same meaning)
TABLE_KPIS = (
    ("rms_error_after_transient", "RMS |p - p_d| after the transient [mm]", 1e3, "rms_error_after_transient"),
    ("final_error", "final |p - p_d| [mm]", 1e3, "final_error"),
    ("rms_angle_after_transient", "RMS orientation error after the transient [deg]", 1.0, None),
    ("final_angle", "final orientation error [deg]", 1.0, None),
    ("int_uinf", "integral of ||u||_inf [N.m.s]", 1.0, "int_uinf"),
    ("max_uinf", "peak ||u||_inf [N.m]", 1.0, "max_uinf"),
    ("chattering_inf", "TV of u per second, largest joint [N.m/s]", 1.0, "chattering_inf"),
)
POSITION, ORIENTATION = TABLE_KPIS[0][0], TABLE_KPIS[2][0]


def label(controller):
    """A controller's name on the UR5 (quaternion CV-SMC, ...); another name as the planar report has it."""
    return ur5_study.LABELS.get(controller, plotting.label(controller))


def is_spatial(run):
    """Whether a run is of a spatial arm (its description's drawing, harness.core.arms)."""
    arm = arms.of_run(run.scenario)
    return arm is not None and arm.three_d


def is_spatial_group(members):
    """Whether a group of runs has a spatial one (then it is drawn as the spatial arm)."""
    return any(is_spatial(r) for r in members)


def _ordered(runs, key):
    return list(dict.fromkeys(r.axes.get(key) for r in runs))


def _fmt(v, scale):
    v = finite(v)
    return NO_VALUE if v is None else "%.4g" % (v * scale)


def kpi_table(runs, problem, variant, planar=False):
    """(header, rows, classes) of one problem and variant: a row per controller, a column per KPI of
    TABLE_KPIS (planar: the planar counterpart, NO_VALUE where there is none); a run that is not ok
    shows its status with its value where it has one."""
    group = [r for r in runs if (r.axes.get("problem"), r.axes.get("variant")) == (problem, variant)]
    rows, classes = [], []
    for c in _ordered(group, "controller"):
        r = next(r for r in group if r.axes.get("controller") == c)
        cells, cls = [plotting.label(c) if planar else label(c)], [""]
        for kpi, _, scale, counterpart in TABLE_KPIS:
            name = counterpart if planar else kpi
            text = NO_VALUE if name is None else _fmt(r.kpis.get(name), scale)
            cells.append(text if r.ok else "%s (%s)" % (text, r.status) if text != NO_VALUE else r.status)
            cls.append("num" if r.ok else "failed")
        rows.append(cells)
        classes.append(cls)
    return ["controller"] + [h for _, h, _, _ in TABLE_KPIS], rows, classes


def not_ok(runs):
    """[run, status, reason] of each run that is not ok (never dropped: a diverged run is a result)."""
    return [[r.id, r.status, r.reason or "no reason given"] for r in runs if not r.ok]


def _cell(runs, controller):
    for r in runs:
        if (r.axes.get("problem"), r.axes.get("variant"), r.axes.get("controller")) == SCOPE + (controller,):
            return r
    return None


def _shown(run, value, unit, scale=1.0):
    """A KPI in the evidence: the value of an ok run, "failed at t = ..." for one that is not."""
    if not run.ok:
        at = finite(run.report.get("failed_at"))
        return run.status + ("" if at is None else " at t = %.3g s" % at)
    return claims.NO_DATA if value is None else "%.3g %s" % (value * scale, unit)


def _evidence(cells, n):
    cv, rv = label(CV), label(RV)

    def pair(key, unit, scale):
        return "%s %s, %s %s" % (cv, _shown(cells[CV], n[key][CV], unit, scale), rv,
                                 _shown(cells[RV], n[key][RV], unit, scale))

    return ("RMS |p - p_d| after the transient: %s; RMS orientation error: %s; %s / %s: integral of ||u||_inf "
            "%s, peak %s" % (pair("position", "mm", 1e3), pair("orientation", "deg", 1.0), cv, rv,
                             claims.number_text(n["ratio_int_uinf"]), claims.number_text(n["ratio_max_uinf"])))


def _lower(cells, n, key):
    """The CV-SMC's error is the lower: both ok and it is below the RV-SMC's, or only the RV-SMC failed
    (as in the planar claim (e): a failed run does not compete)."""
    if n[key][CV] is None:
        return False
    return not cells[RV].ok or (n[key][RV] is not None and n[key][CV] < n[key][RV])


def _sentence(cells, n, flags, verdict):
    """The claim's one sentence, worded from the numbers and the runs' statuses."""
    cv, rv = label(CV), label(RV)
    failed = ["the %s %s (its reason is under the tables)" % (label(c), _shown(r, None, ""))
              for c, r in cells.items() if not r.ok]
    lower = [what for what, flag in zip(("position", "orientation"), flags) if flag]
    if not cells[CV].ok:
        err = "the %s does not track to the end" % cv
    elif not cells[RV].ok:
        err = "the %s tracks to the end with %s and %s RMS error after the transient" % (
            cv, _shown(cells[CV], n["position"][CV], "mm", 1e3), _shown(cells[CV], n["orientation"][CV], "deg"))
    else:
        err = "the %s has %s once converged" % (cv, "a lower %s error than the %s" % (" and ".join(lower), rv)
                                                  if lower else "no lower error than the %s" % rv)
    r_int, r_max = n["ratio_int_uinf"], n["ratio_max_uinf"]
    effort = ("needs %.2g of its effort (integral of ||u||_inf) and %.2g of its peak" % (r_int, r_max)
              if r_int is not None and r_max is not None else
              "the effort is not compared (a failed run's stops at its failure)" if failed else
              "the effort cannot be compared (no data)")
    return "On the UR5, tracking (ideal), %s%s; %s: claim (e) %s." % (
        "; ".join(failed) + "; " if failed else "", err, effort, {"partly": "holds partly"}.get(verdict, verdict))


def claim_e(runs):
    """Claim (e) on the spatial runs: {id, claim, scope, rule, evidence, numbers, flags, verdict, sentence}.

    Not evaluated when either controller's tracking/ideal run is absent, not run or an error. As in the
    planar claim (e), a failed run does not compete: a failed CV-SMC's flags are false, a failed RV-SMC
    leaves the CV-SMC's errors the lower, and the effort of a failed run is not compared.
    """
    out = {"id": "e", "claim": dict((c[0], c[1]) for c in claims.CLAIMS)["e"], "scope": "%s, %s (UR5)" % SCOPE,
           "rule": "%s's RMS |p - p_d| and RMS orientation error after the transient each lower than the %s's "
                   "(or the %s failed); its integral and its peak of ||u||_inf each at most %.2g of the %s's"
                   % (label(CV), label(RV), label(RV), claims.FAR_LESS, label(RV))}
    cells = {c: _cell(runs, c) for c in (CV, RV)}
    absent = ["%s/%s/%s (%s)" % (SCOPE + (c,) + ("not in the campaign" if r is None else r.status,))
              for c, r in cells.items() if r is None or r.status not in ("ok", "failed")]
    if absent:
        return dict(out, evidence="needs run " + ", ".join(absent), numbers={}, flags=[],
                    verdict="not evaluated", sentence="Claim (e) is not evaluated on the UR5: it needs run %s."
                                                      % ", ".join(absent))
    n = {key: {c: claims.kpi_of(cells[c], name) for c in cells} for key, name in (
        ("position", POSITION), ("orientation", ORIENTATION), ("int_uinf", "int_uinf"), ("max_uinf", "max_uinf"))}
    n["ratio_int_uinf"] = claims.finite_ratio(n["int_uinf"][CV], n["int_uinf"][RV])
    n["ratio_max_uinf"] = claims.finite_ratio(n["max_uinf"][CV], n["max_uinf"][RV])
    flags = [_lower(cells, n, "position"), _lower(cells, n, "orientation")]
    flags += [n[k] is not None and n[k] <= claims.FAR_LESS for k in ("ratio_int_uinf", "ratio_max_uinf")]
    verdict = claims.verdict(flags)
    return dict(out, evidence=_evidence(cells, n), numbers=n, flags=flags, verdict=verdict,
                sentence=_sentence(cells, n, flags, verdict))


def section(doc, runs, planar=None):
    """The spatial section of a report: claim (e) on the UR5 runs and its sentence, a KPI table per problem
    and variant (planar: (name, runs, claims) of a planar campaign given with --compare, whose table of the
    same problem and variant stands beside each), and the runs that are not ok with their reasons."""
    from .findings import VERDICT_CLASS

    runs = [r for r in runs if is_spatial(r)]
    doc.h(2, "The spatial arm (UR5)", "spatial")
    doc.p("The six-joint UR5 ([plant] model = \"ur5\") tracking a tool pose: position error |p - p_d| and "
          "orientation error 2 acos|eta| (the angle of the rotation between the tool frame and the reference "
          "frame), KPIs from every sample (kpis.json); effort: ||u||_inf = max_i |tau_i|; TV: the torques' total "
          "variation per second of the largest joint. A run that is not ok shows its status in its cells and its "
          "reason under the tables." + (" Beside each table: the same problem and variant of the planar campaign "
                                        "%s, in the same columns (the planar arm has no orientation)." % planar[0]
                                        if planar else ""))
    claim = claim_e(runs)
    header = ["", "claim", "scope", "evidence (measured)", "rule", "verdict, UR5"]
    row = ["(e)", claim["claim"], claim["scope"], claim["evidence"], claim["rule"], claim["verdict"]]
    cls = [""] * 5 + [VERDICT_CLASS.get(claim["verdict"], "na")]
    if planar:
        theirs = next((c for c in planar[2] if c["id"] == "e"), {"verdict": "not evaluated"})
        header.append("verdict, planar (%s)" % planar[0])
        row.append(theirs["verdict"])
        cls.append(VERDICT_CLASS.get(theirs["verdict"], "na"))
    doc.table(header, [row], [cls])
    doc.p(claim["sentence"])
    for problem in _ordered(runs, "problem"):
        doc.h(3, "UR5, problem: %s" % problem)
        items = []
        for variant in _ordered([r for r in runs if r.axes.get("problem") == problem], "variant"):
            items.append(("%s, %s: UR5" % (problem, variant),) + kpi_table(runs, problem, variant))
            theirs = [r for r in (planar[1] if planar else ()) if
                      (r.axes.get("problem"), r.axes.get("variant")) == (problem, variant)]
            if theirs:
                items.append(("%s, %s: planar (%s)" % (problem, variant, planar[0]),) +
                             kpi_table(theirs, problem, variant, planar=True))
        doc.grid(items)
    bad = not_ok(runs)
    if bad:
        doc.table(["run", "status", "reason"], bad)
    return claim
