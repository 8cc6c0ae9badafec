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

from ..core import arms, joint_limits, ur5_study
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


def label(controller, joints=6):
    """A controller's name on the UR5 (quaternion CV-SMC, ...); another name as the planar report has it."""
    text = ur5_study.LABELS.get(controller, plotting.label(controller))
    return text.replace("(6)", "(%d)" % joints) if controller == RV else text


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


def kpi_table(runs, problem, variant, planar=False, joints=6):
    """(header, rows, classes) of one problem and variant: a row per controller, a column per KPI of
    TABLE_KPIS (planar: the planar counterpart, NO_VALUE where there is none); a run that is not ok
    shows its status with its value where it has one."""
    group = [r for r in runs if (r.axes.get("problem"), r.axes.get("variant")) == (problem, variant)]
    rows, classes = [], []
    for c in _ordered(group, "controller"):
        r = next(r for r in group if r.axes.get("controller") == c)
        cells, cls = [plotting.label(c) if planar else label(c, joints)], [""]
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


def _cell(runs, controller, scope=SCOPE):
    for r in runs:
        if (r.axes.get("problem"), r.axes.get("variant"), r.axes.get("controller")) == scope + (controller,):
            return r
    return None


def _shown(run, value, unit, scale=1.0):
    """A KPI in the evidence: the value of an ok run, "failed at t = ..." for one that is not."""
    if not run.ok:
        at = finite(run.report.get("failed_at"))
        return run.status + ("" if at is None else " at t = %.3g s" % at)
    return claims.NO_DATA if value is None else "%.3g %s" % (value * scale, unit)


def _evidence(cells, n, joints=6):
    cv, rv = label(CV), label(RV, joints)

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


def _sentence(cells, n, flags, verdict, arm="UR5", joints=6):
    """The claim's one sentence, worded from the numbers and the runs' statuses."""
    cv, rv = label(CV), label(RV, joints)
    failed = ["the %s %s (its reason is under the tables)" % (label(c, joints), _shown(r, None, ""))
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
    return "On the %s, tracking (ideal), %s%s; %s: claim (e) %s." % (
        arm, "; ".join(failed) + "; " if failed else "", err, effort, {"partly": "holds partly"}.get(verdict, verdict))


def claim_e(runs, problem=SCOPE[0], arm="UR5", joints=6):
    """Claim (e) on the spatial runs of one arm: {id, claim, scope, rule, evidence, numbers, flags, verdict,
    sentence}; problem: the tracking problem's name in the campaign ("tracking"; the arms study's
    "<arm>-tracking"), arm: how the texts name the arm, joints: its joint count.

    Not evaluated when either controller's tracking/ideal run is absent, not run or an error. As in the
    planar claim (e), a failed run does not compete: a failed CV-SMC's flags are false, a failed RV-SMC
    leaves the CV-SMC's errors the lower, and the effort of a failed run is not compared.
    """
    scope = (problem, SCOPE[1])
    out = {"id": "e", "claim": dict((c[0], c[1]) for c in claims.CLAIMS)["e"], "scope": "%s, %s (%s)" % (scope + (arm,)),
           "rule": "%s's RMS |p - p_d| and RMS orientation error after the transient each lower than the %s's "
                   "(or the %s failed); its integral and its peak of ||u||_inf each at most %.2g of the %s's"
                   % (label(CV), label(RV, joints), label(RV, joints), claims.FAR_LESS, label(RV, joints))}
    cells = {c: _cell(runs, c, scope) for c in (CV, RV)}
    absent = ["%s/%s/%s (%s)" % (scope + (c,) + ("not in the campaign" if r is None else r.status,))
              for c, r in cells.items() if r is None or r.status not in ("ok", "failed")]
    if absent:
        return dict(out, evidence="needs run " + ", ".join(absent), numbers={}, flags=[],
                    verdict="not evaluated", sentence="Claim (e) is not evaluated on the %s: it needs run %s."
                                                      % (arm, ", ".join(absent)))
    n = {key: {c: claims.kpi_of(cells[c], name) for c in cells} for key, name in (
        ("position", POSITION), ("orientation", ORIENTATION), ("int_uinf", "int_uinf"), ("max_uinf", "max_uinf"))}
    n["ratio_int_uinf"] = claims.finite_ratio(n["int_uinf"][CV], n["int_uinf"][RV])
    n["ratio_max_uinf"] = claims.finite_ratio(n["max_uinf"][CV], n["max_uinf"][RV])
    flags = [_lower(cells, n, "position"), _lower(cells, n, "orientation")]
    flags += [n[k] is not None and n[k] <= claims.FAR_LESS for k in ("ratio_int_uinf", "ratio_max_uinf")]
    verdict = claims.verdict(flags)
    return dict(out, evidence=_evidence(cells, n, joints), numbers=n, flags=flags, verdict=verdict,
                sentence=_sentence(cells, n, flags, verdict, arm, joints))


def _by_arm(runs):
    """{arm name: its runs} in the order the runs come, and {arm name: the Arm}."""
    groups, described = {}, {}
    for r in runs:
        arm = arms.of_run(r.scenario)
        groups.setdefault(arm.name, []).append(r)
        described[arm.name] = arm
    return groups, described


def _tracking_problem(runs):
    """The campaign's name of the tracking problem among an arm's runs ("tracking", or "<arm>-tracking")."""
    for problem in _ordered(runs, "problem"):
        if problem is not None and (problem == SCOPE[0] or problem.endswith("-" + SCOPE[0])):
            return problem
    return SCOPE[0]


def beyond_limits(runs):
    """[run, time beyond a joint limit, the joint] of each run whose joints crossed a position or velocity
    limit (harness.core.joint_limits; a simulated arm has no hard stops)."""
    rows = []
    for r in runs:
        k = r.kpis or {}
        if finite(k.get("limit_time")):
            arm = arms.of_run(r.scenario)
            rows.append([r.id, "%.3g s" % k["limit_time"], joint_limits.joint_name(arm.table, k["limit_joint"])])
    return rows


def section(doc, runs, planar=None):
    """The spatial section of a report: claim (e) on the UR5 runs and its sentence, a KPI table per problem
    and variant (planar: (name, runs, claims) of a planar campaign given with --compare, whose table of the
    same problem and variant stands beside each), and the runs that are not ok with their reasons."""
    from .findings import VERDICT_CLASS

    runs = [r for r in runs if is_spatial(r)]
    names = list(dict.fromkeys(arms.of_run(r.scenario).label() for r in runs))
    doc.h(2, "The spatial arm (UR5)" if names in ([], ["UR5"]) else "The spatial arms (%s)" % ", ".join(names),
          "spatial")
    doc.p(("The six-joint UR5 ([plant] model = \"ur5\")" if names in ([], ["UR5"]) else
           "The spatial arms (%s, one claim (e) and one set of tables each)" % ", ".join(names)) + " tracking a tool pose: position error |p - p_d| and "
          "orientation error 2 acos|eta| (the angle of the rotation between the tool frame and the reference "
          "frame), KPIs from every sample (kpis.json); effort: ||u||_inf = max_i |tau_i|; TV: the torques' total "
          "variation per second of the largest joint. A run that is not ok shows its status in its cells and its "
          "reason under the tables." + (" Beside each table: the same problem and variant of the planar campaign "
                                        "%s, in the same columns (the planar arm has no orientation)." % planar[0]
                                        if planar else ""))
    groups, described = _by_arm(runs)
    titles = {name: arm.label() for name, arm in described.items()}
    several = len(groups) > 1
    rows, classes, claims_of = [], [], {}
    for name, members in groups.items():
        claims_of[name] = claim_e(members, _tracking_problem(members), titles[name], described[name].joints)
    entries = list(claims_of.values()) or [claim_e(runs)]   # no spatial run: the claim not evaluated
    claim = entries[0]
    header = ["", "claim", "scope", "evidence (measured)", "rule", "verdict, UR5" if not several else "verdict"]
    for c in entries:
        rows.append(["(e)", c["claim"], c["scope"], c["evidence"], c["rule"], c["verdict"]])
        classes.append([""] * 5 + [VERDICT_CLASS.get(c["verdict"], "na")])
    if planar:
        theirs = next((c for c in planar[2] if c["id"] == "e"), {"verdict": "not evaluated"})
        header.append("verdict, planar (%s)" % planar[0])
        for row, cls in zip(rows, classes):
            row.append(theirs["verdict"])
            cls.append(VERDICT_CLASS.get(theirs["verdict"], "na"))
    doc.table(header, rows, classes)
    for c in entries:
        doc.p(c["sentence"])
    for name, members in groups.items():
        title, joints = titles[name], described[name].joints
        for problem in _ordered(members, "problem"):
            doc.h(3, "%s, problem: %s" % (title, problem))
            items = []
            for variant in _ordered([r for r in members if r.axes.get("problem") == problem], "variant"):
                items.append(("%s, %s: %s" % (problem, variant, title),)
                             + kpi_table(members, problem, variant, joints=joints))
                theirs = [r for r in (planar[1] if planar else ()) if
                          (r.axes.get("problem"), r.axes.get("variant")) == (problem, variant)]
                if theirs:
                    items.append(("%s, %s: planar (%s)" % (problem, variant, planar[0]),) +
                                 kpi_table(theirs, problem, variant, planar=True))
            doc.grid(items)
    bad = not_ok(runs)
    if bad:
        doc.table(["run", "status", "reason"], bad)
    limits = beyond_limits(runs)
    if limits:
        doc.p("Runs whose joints went beyond a position or velocity limit of their URDF (the simulated arm has "
              "no hard stops; the run goes on): the time any joint spent beyond a limit, and the joint that "
              "spent the longest there.")
        doc.table(["run", "beyond a limit", "joint"], limits)
    return claim
