"""The campaign report: DIR/report.md (figures in DIR/figures/) and a self-contained DIR/report.html.

Built from the saved runs only (DIR/campaign.json, DIR/runs/), so `python -m harness report DIR`
redraws it without simulating. Contents:

* the claims table of the thesis (harness.report.claims: evidence computed from the runs, verdicts),
  with --compare DIR2 beside the other campaign's verdicts and what changed (harness.report.findings);
  for a 3-link campaign, what the redundant arm shows (harness.report.redundancy); for a campaign of the
  UR5, its KPI tables and claim (e) on it (harness.report.ur5_section), beside a planar --compare campaign;
* error-effort fronts (harness.report.fronts) for a campaign that sweeps controller.time_scale;
* on realistic hardware (harness.report.hardware): KPIs against the controller's step for a campaign
  that sweeps controller.step, a KPI table per preset for one that sweeps hardware.preset, and the
  thesis's claims per preset beside the exact preset's (harness.report.preset_claims, claims_presets.json);
* the runs that are not ok (failed, error, missing), grouped by status and reason;
* KPI tables, controllers x variants, per problem;
* Monte Carlo statistics and box plots (campaigns with samples);
* per problem: KPI bars over the variants; per problem and variant: the TCP
  response (x, y, |z| against the reference, |e|, the planar path), the
  torques, both SMCs' sliding surfaces, and the thesis's KPI curves
  (average error and ||u||_inf over time, and their running integrals).

The sections are harness.report.sections and harness.report.findings, written into a
harness.report.document.Doc; the figures are planned and drawn, in worker processes, by
harness.report.figure_plan.
"""

import json
import os
from pathlib import Path

import numpy as np

from . import claims as claims_mod
from . import figure_plan, findings, fronts, hardware, redundancy, sections, ur5_section
from ..studies import results
from .document import Doc
from .grouping import Grouping


def build(out_dir, jobs=None, compare=None):
    """Write DIR/report.md, DIR/report.html and DIR/figures/*.png; returns their paths.

    compare: another campaign's folder (e.g. the thesis-gains study beside a tuned
    one): each claim's verdict there is shown beside this one's, with what changed.
    """
    out = Path(out_dir)
    other = findings.comparison(compare)
    meta = results.read_meta(out)
    runs = results.load_runs(out, meta)
    rows = results.summary_rows(runs, meta["axes"])
    fig_dir = out / "figures"
    fig_dir.mkdir(exist_ok=True)
    for old in fig_dir.glob("*.png"):
        old.unlink()
    grouping = Grouping(runs, meta)
    problems = list(dict.fromkeys(r.axes["problem"] for r in runs))
    controllers = list(dict.fromkeys(r.axes["controller"] for r in runs))
    plan = figure_plan.plan(meta, rows, grouping, problems, controllers, fig_dir)
    drawn = figure_plan.draw(plan.jobs, jobs)

    doc = Doc()
    sections.intro(doc, meta, rows, out)
    claims = claims_mod.evaluate(runs)
    statements = redundancy.evaluate(runs)
    if statements:
        findings.redundant_arm(doc, statements, all(redundancy.is_redundant(r) for r in runs))
    only_spatial = all(ur5_section.is_spatial(r) for r in runs)
    if (not statements or not all(redundancy.is_redundant(r) for r in runs)) and not only_spatial:
        findings.thesis_claims(doc, claims, meta, other)
    if any(ur5_section.is_spatial(r) for r in runs):
        claim = ur5_section.section(doc, runs, _planar(other))
        _write(out / "spatial.json", json.dumps(claim, indent=2, default=_json_default) + "\n")
    (out / "claims.json").write_text(json.dumps(claims, indent=2, default=_json_default) + "\n")
    if statements:
        _write(out / "redundancy.json", json.dumps(statements, indent=2, default=_json_default) + "\n")
    sections.not_ok(doc, rows)
    if fronts.axis(meta):
        front = fronts.rows(rows, fronts.axis(meta))
        _write(out / "fronts.csv", fronts.csv_text(front))
        sections.error_effort(doc, fig_dir, front)
    per_preset = hardware.sections(doc, fig_dir, meta, rows, runs)
    if per_preset:
        (out / "claims_presets.json").write_text(json.dumps(per_preset, indent=2, default=_json_default) + "\n")
    if not only_spatial:   # a UR5 campaign's KPIs are the spatial section's tables
        sections.kpi_tables(doc, rows, problems, controllers, grouping)
    if "sample" in meta["axes"]:
        sections.monte_carlo(doc, meta, rows, grouping, plan.boxes, drawn)
    sections.figures_by_problem(doc, meta, problems, grouping, plan, drawn)
    md = out / "report.md"
    page = out / "report.html"
    _write(md, doc.markdown(out))
    _write(page, doc.html("Campaign %s" % meta["name"]))
    return {"md": md, "html": page, "figures": sorted(fig_dir.glob("*.png")), "claims": claims}


def _planar(other):
    """(name, runs, claims) of a planar campaign given with --compare, for the spatial tables; else None."""
    if other is None:
        return None
    meta, folder, theirs = other
    planar_runs = [r for r in results.load_runs(folder, meta) if not ur5_section.is_spatial(r)]
    return (meta["name"], planar_runs, theirs) if planar_runs else None


def _json_default(o):
    """numpy numbers in the claims and statements as JSON numbers."""
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    raise TypeError(type(o))


def _write(path, text):
    """Write through a temporary file, so a reader never sees half a file."""
    tmp = path.with_name("." + path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)
