"""The report's findings: the thesis's claims (harness.report.claims), with --compare beside another
campaign's verdicts and what changed, and what a 3-link campaign shows (harness.report.redundancy),
each a table of a harness.report.document.Doc.
"""

from pathlib import Path

from . import claims as claims_mod
from .claims import as_verb
from ..studies import results

VERDICT_CLASS = {"holds": "holds", "partly": "partly", "does not hold": "nothold", "not evaluated": "na"}


def comparison(compare):
    """(meta, folder, claims) of the campaign to compare with, or None; CampaignError if unreadable."""
    if compare is None:
        return None
    folder = Path(compare)
    meta = results.read_meta(folder)
    return meta, folder, claims_mod.evaluate(results.load_runs(folder, meta))


def gains_label(meta):
    """How a campaign's gains are named in a comparison: its gains file, or the thesis's."""
    return "the tuned gains (%s)" % Path(meta["gains"]).name if meta.get("gains") else "the thesis's gains"


def change_sentence(mine, theirs, here, there):
    """One sentence on what changed in a claim between two campaigns (here: this one, there: the other)."""
    a, b = theirs["verdict"], mine["verdict"]
    if theirs["verdict"] == "not evaluated" or mine["verdict"] == "not evaluated":
        return "Not comparable: the claim is %s with %s and %s with %s." % (a, there, b, here)
    if a == b:
        flips = sum(x != y for x, y in zip(theirs.get("flags", []), mine.get("flags", [])))
        more = ", though %d of its sub-conditions changed" % flips if flips else ""
        return "Unchanged: it %s with %s as with %s%s." % (as_verb(b), here, there, more)
    return "It %s with %s (%s) but %s with %s." % (as_verb(a), there, theirs["evidence"], as_verb(b), here)


def thesis_claims(doc, claims, meta=None, other=None):
    """The claims table; with other (comparison()) the other campaign's verdict beside each, and what changed."""
    doc.h(2, "Claims of the thesis", "claims")
    doc.p("Each claim of the thesis (its chapter 5, (a)-(f)) against this campaign's runs. The "
          "evidence is computed by harness/report/claims.py from the runs' KPIs and every-sample window aggregates; "
          "the rule turns the thesis's words into thresholds. Verdict: **holds** (every sub-condition), "
          "**partly** (some), **does not hold** (none), not evaluated (a needed run is missing, was not run, "
          "could not be run (error) or is too short). \"no data\": a KPI or window mean the evidence needs "
          "is missing or not finite (a false sub-condition).")
    if other is None:
        doc.table(["", "claim", "scope", "evidence (measured)", "rule", "verdict"],
                  [["(%s)" % c["id"], c["claim"], c["scope"], c["evidence"], c["rule"], c["verdict"]]
                   for c in claims],
                  [[""] * 5 + [VERDICT_CLASS.get(c["verdict"], "na")] for c in claims])
        return
    other_meta, folder, theirs = other
    name = other_meta["name"]
    here, there = gains_label(meta or {}), gains_label(other_meta)
    doc.p("Beside each verdict: the verdict of campaign %s (%s, in %s) and what changed." % (name, there, folder))
    by_id = {c["id"]: c for c in theirs}
    rows, classes = [], []
    for c in claims:
        t = by_id.get(c["id"], {"verdict": "not evaluated", "flags": [], "evidence": ""})
        rows.append(["(%s)" % c["id"], c["claim"], c["evidence"], c["rule"], c["verdict"], t["verdict"],
                     change_sentence(c, t, here, there)])
        classes.append([""] * 4 + [VERDICT_CLASS.get(c["verdict"], "na"), VERDICT_CLASS.get(t["verdict"], "na"), ""])
    doc.table(["", "claim", "evidence (measured)", "rule", "verdict, %s" % here, "verdict, %s" % there,
               "what changed"], rows, classes)


def redundant_arm(doc, statements, only):
    """The 3-link arm's statements (harness.report.redundancy), computed from the runs; only: every run
    is of a 3-link arm (so the thesis's claims are left out, and the section says why)."""
    doc.h(2, "The redundant arm: what the runs show", "redundant")
    doc.p("The 3-link arm ([plant] links = 3) has one degree of self-motion: joint motion that leaves the TCP "
          "still. Each statement is worded from the runs by harness/report/redundancy.py (redundancy.json): "
          "tracking error, effort, the self-motion each controller lets through (the range of theta3 and the "
          "null-space joint speed |N w|, the controllers' null_speed output, from every sample) and regulation."
          + (" The thesis's claims (a)-(f) compare four controllers of the 2-link arm and are not evaluated "
             "here: PID and SFC are not built for 3 links (README, \"The 3-link arm\")." if only else ""))
    doc.table(["", "statement (measured)", "scope", "evidence"],
              [[s["id"], s["statement"], s["scope"], s["evidence"]] for s in statements])
