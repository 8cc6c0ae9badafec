"""The campaign report: DIR/report.md (figures in DIR/figures/) and a self-contained DIR/report.html.

Built from the saved runs only (DIR/campaign.json, DIR/runs/; DIR/failures.json of older folders),
so `python -m harness report DIR` redraws it without simulating. Contents:

* the claims table of the thesis (harness.report.claims: evidence computed from the runs, verdicts),
  with --compare DIR2 beside the other campaign's verdicts and what changed;
* error-effort fronts (harness.report.fronts) for a campaign that sweeps controller.time_scale;
* the runs that are not ok (failed, error, missing), grouped by status and reason;
* KPI tables, controllers x variants, per problem;
* Monte Carlo statistics and box plots (campaigns with samples);
* per problem: KPI bars over the variants; per problem and variant: the TCP
  response (x, y, |z| against the reference, |e|, the planar path), the
  torques, both SMCs' sliding surfaces, and the thesis's KPI curves
  (average error and ||u||_inf over time, and their running integrals).

Time signals come from timeseries.csv (decimated); torques, surfaces and
the KPI curves from envelope.csv (window min / max / mean over every
sample, harness.core.series), since a decimated torque of a chattering sliding
mode shows one phase of its cycle, not the cycle. The figures are
harness.report.figures, drawn in worker processes.

A KPI that is missing, None or not finite is "—" in the tables; a figure
with no data to draw is left out, and the report says which and why.
"""

import base64
import html
import json
import os
from collections import Counter
from pathlib import Path

import numpy as np

from . import claims as claims_mod
from . import arm, figures, fronts, redundancy
from ..core import kpis as kpi_mod
from ..studies import results
from .figures import BOX_KPIS, KPI_INFO, label

NO_VALUE = "\u2014"  # an em dash: the KPI tables' mark for a value that does not exist or is not finite
STATUS_ORDER = ("ok", "failed", "error", "missing")  # the statuses of harness.studies.results, in this order
STATUS_MEANING = {
    "failed": "the simulation failed (an FMU error, a guard, a non-finite state; KPIs up to the failure where "
              "there are samples)",
    "error": "the harness could not run it (no time series, no KPI)",
    "missing": "not run",
}


def _fmt(v, scale=1.0):
    """A number for the tables; NO_VALUE for None, NaN, +-inf or a non-number."""
    v = kpi_mod.finite(v)
    if v is None:
        return NO_VALUE
    v = v * scale
    if v == 0:
        return "0"
    a = abs(v)
    if a >= 1e5 or a < 1e-3:
        return "%.3g" % v
    return "%.4g" % v


# --- grouping -----------------------------------------------------------------------------

def _extra_axes(meta):
    return [a for a in meta["axes"] if a not in ("problem", "variant", "controller")]


def _groups(runs, meta):
    """Figure groups: (problem, variant, extra values) -> runs of every controller.

    With Monte Carlo samples, the time-series figures show sample 0 (the box plots show all).
    """
    scale = fronts.axis(meta)  # a fronts campaign: time series of the tuned point only
    extra = [a for a in _extra_axes(meta) if a != "sample" and a != scale and not _is_draw(meta, a)]
    groups = {}
    for r in runs:
        if "sample" in r.axes and r.axes["sample"] != 0:
            continue
        if scale is not None and r.axes.get(scale) != 1.0:
            continue
        key = (r.axes["problem"], r.axes["variant"]) + tuple(r.axes.get(a) for a in extra)
        groups.setdefault(key, []).append(r)
    return extra, groups


def _is_draw(meta, axis):
    spec = meta.get("spec") or {}
    mc = spec.get("monte_carlo") or {}
    return any(d["name"] == axis for d in mc.get("draws", []))


def _group_title(key, extra):
    problem, variant = key[:2]
    text = "%s, %s" % (problem, variant)
    for a, v in zip(extra, key[2:]):
        text += ", %s = %s" % (a, v)
    return text


def _slug(key):
    import re
    return re.sub(r"[^A-Za-z0-9_.=+-]+", "_", "-".join(str(k) for k in key))



# --- document ------------------------------------------------------------------------------------

class Doc:
    """Blocks rendered both as Markdown and as HTML."""

    def __init__(self):
        self.blocks = []

    def h(self, level, text, anchor=None):
        self.blocks.append(("h", level, text, anchor))

    def p(self, text):
        self.blocks.append(("p", text))

    def table(self, header, rows, classes=None):
        self.blocks.append(("table", header, rows, classes))

    def fig(self, path, caption):
        self.blocks.append(("fig", path, caption))

    def grid(self, items):
        """Small titled tables side by side in HTML, one after another in Markdown: [(title, header, rows, classes)]."""
        self.blocks.append(("grid", items))

    def markdown(self, out_dir):
        lines = []
        for b in self.blocks:
            if b[0] == "h":
                lines += ["#" * b[1] + " " + b[2], ""]
            elif b[0] == "p":
                lines += [b[1], ""]
            elif b[0] == "table":
                lines += self._md_table(b[1], b[2])
            elif b[0] == "grid":
                for title, header, rows, _ in b[1]:
                    lines += ["**%s**" % title, ""]
                    lines += self._md_table(header, rows)
            elif b[0] == "fig":
                rel = os.path.relpath(b[1], out_dir)
                lines += ["![%s](%s)" % (b[2], rel), "", "*%s*" % b[2], ""]
        return "\n".join(lines)

    @staticmethod
    def _md_table(header, rows):
        def esc(s):
            return str(s).replace("|", "\\|").replace("\n", " ")
        lines = ["| " + " | ".join(esc(h) for h in header) + " |", "|" + "|".join("---" for _ in header) + "|"]
        lines += ["| " + " | ".join(esc(c) for c in r) + " |" for r in rows]
        return lines + [""]

    @staticmethod
    def _html_table(header, rows, classes):
        out = ["<table><thead><tr>%s</tr></thead><tbody>"
               % "".join("<th>%s</th>" % html.escape(str(h)) for h in header)]
        for i, r in enumerate(rows):
            cells = []
            for j, c in enumerate(r):
                cls = classes[i][j] if classes and classes[i] and classes[i][j] else ""
                cells.append("<td%s>%s</td>" % (' class="%s"' % cls if cls else "", _inline(str(c))))
            out.append("<tr>%s</tr>" % "".join(cells))
        out.append("</tbody></table>")
        return out

    def html(self, title):
        out = ["<!DOCTYPE html>", "<html lang=\"en\"><head><meta charset=\"utf-8\">",
               "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">",
               "<title>%s</title>" % html.escape(title), "<style>", CSS, "</style></head><body>"]
        for b in self.blocks:
            if b[0] == "h":
                anchor = (' id="%s"' % html.escape(b[3])) if b[3] else ""
                out.append("<h%d%s>%s</h%d>" % (b[1], anchor, html.escape(b[2]), b[1]))
            elif b[0] == "p":
                out.append("<p>%s</p>" % _inline(b[1]))
            elif b[0] == "table":
                out += self._html_table(b[1], b[2], b[3])
            elif b[0] == "grid":
                out.append('<div class="grid">')
                for t, header, rows, classes in b[1]:
                    out.append('<div class="cell"><h4>%s</h4>' % html.escape(t))
                    out += self._html_table(header, rows, classes)
                    out.append("</div>")
                out.append("</div>")
            elif b[0] == "fig":
                data = base64.b64encode(Path(b[1]).read_bytes()).decode("ascii")
                out.append('<figure><img src="data:image/png;base64,%s" alt="%s"><figcaption>%s</figcaption>'
                           '</figure>' % (data, html.escape(b[2], quote=True), html.escape(b[2])))
        out.append("</body></html>")
        return "\n".join(out) + "\n"


def _inline(text):
    """Markdown-ish inline: **bold** and `code`, everything else escaped."""
    import re
    s = html.escape(text)
    s = re.sub(r"\*\*(.+?)\*\*", r"<strong>\1</strong>", s)
    s = re.sub(r"`(.+?)`", r"<code>\1</code>", s)
    return s


CSS = """
body { font-family: "DejaVu Sans", Helvetica, Arial, sans-serif; max-width: 1500px; margin: 1.5em auto;
       padding: 0 1.5em; color: #111; line-height: 1.4; background: #fff; }
h1 { font-size: 1.7em; border-bottom: 2px solid #333; padding-bottom: .2em; }
h2 { font-size: 1.35em; border-bottom: 1px solid #999; margin-top: 1.8em; }
h3 { font-size: 1.12em; margin-top: 1.4em; }
table { border-collapse: collapse; margin: .6em 0 1.2em; font-size: .9em; }
th, td { border: 1px solid #bbb; padding: .25em .55em; vertical-align: top; text-align: left; }
th { background: #eee; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
td.holds { background: #d9f2d9; font-weight: bold; }
td.partly { background: #fff1c7; font-weight: bold; }
td.nothold { background: #f8d4d4; font-weight: bold; }
td.na { background: #eee; }
td.failed { color: #b00; font-weight: bold; }
figure { margin: 1em 0 2em; page-break-inside: avoid; }
figure img { max-width: 100%; height: auto; border: 1px solid #ddd; }
figcaption { font-size: .9em; color: #333; margin-top: .3em; }
code { background: #f3f3f3; padding: 0 .2em; }
.grid { display: flex; flex-wrap: wrap; gap: 0 2em; }
.grid .cell h4 { margin: .8em 0 .2em; font-size: .95em; }
@media print { body { max-width: none; } h2 { page-break-before: auto; } }
"""


def _kpi_table_rows(rows, problem, columns, controllers, k):
    lab, unit, scale = KPI_INFO[k]
    out, classes = [], []
    for c in controllers:
        cells, cls = [label(c)], [""]
        for col_key in columns:
            members = [r for r in rows if r["problem"] == problem and r["controller"] == c and _col(r) == col_key]
            if not members:
                cells.append("")
                cls.append("na")
                continue
            if len(members) == 1:
                r = members[0]
                if r["status"] != "ok":
                    cells.append(r["status"])  # as saved: failed, error, missing
                    cls.append("failed")
                else:
                    cells.append(_fmt(r.get(k), scale))
                    cls.append("num")
            else:
                cells.append(_spread_cell(members, k, scale))
                cls.append("num")
        out.append(cells)
        classes.append(cls)
    return out, classes


def _spread_cell(members, k, scale):
    """Median [5th, 95th percentile] of KPI k over the ok runs with a finite value, and how many
    runs are not ok, per status."""
    vals = [kpi_mod.finite(r.get(k)) for r in members if r["status"] == "ok"]
    vals = np.array([v for v in vals if v is not None], dtype=float) * scale
    if vals.size:
        p5, p50, p95 = np.percentile(vals, [5, 50, 95])
        cell = "%s [%s, %s]" % (_fmt(p50), _fmt(p5), _fmt(p95))
    else:
        cell = NO_VALUE
    bad = _status_counts(r["status"] for r in members if r["status"] != "ok")
    if bad:
        cell += " (%s)" % ", ".join("%d %s" % (n, s) for s, n in bad.items())
    return cell


def _status_counts(statuses):
    """{status: count}, the known statuses first in STATUS_ORDER, then any other as it is saved."""
    counts = Counter(statuses)
    return {st: counts[st] for st in sorted(counts, key=lambda st: (
        STATUS_ORDER.index(st) if st in STATUS_ORDER else len(STATUS_ORDER), st))}


def _run_cell(row):
    """A run id, with the time it failed at [s] when it has one."""
    t = kpi_mod.finite(row.get("failed_at"))
    return row["run"] if t is None else "%s (at t = %s s)" % (row["run"], _fmt(t))


def _not_ok_section(doc, rows):
    """The runs that are not ok: one table row per distinct status and reason, with its count and runs."""
    groups = results.group_not_ok(rows)
    doc.h(2, "Runs that are not ok", "failed")
    if not groups:
        doc.p("None: every run completed.")
        return
    counts = _status_counts(r["status"] for r in rows if r["status"] != "ok")
    meaning = "; ".join("**%s**, %s" % (st, STATUS_MEANING[st]) for st in counts if st in STATUS_MEANING)
    doc.p("%d of %d runs are not ok (%s), for %d distinct reason(s)%s. Each run is in summary.csv with its reason."
          % (sum(counts.values()), len(rows), ", ".join("%d %s" % (n, s) for s, n in counts.items()), len(groups),
             ". Status: " + meaning if meaning else ""))
    table = [[status, len(members), reason, ", ".join(_run_cell(m) for m in members)]
             for (status, reason), members in groups.items()]
    doc.table(["status", "runs", "reason", "which runs"], table, [["failed", "num", "", ""] for _ in table])


_COL_AXES = []


def _col(row):
    return (row["variant"],) + tuple(row.get(a) for a in _COL_AXES)


def _col_label(key):
    text = str(key[0])
    for a, v in zip(_COL_AXES, key[1:]):
        text += ", %s=%s" % (a, v)
    return text


GROUP_FIGURES = (  # kind, caption, the data it needs (said when no run of a group has it)
    ("response", "TCP x(t), y(t), |z|(t) against the reference, the error |e|(t) and the planar path",
     "a stored time series"),
    ("inputs", "control inputs tau1, tau2", "torque window statistics (envelope.csv)"),
    ("surfaces", "sliding surfaces of both SMCs: components and modulus from every sample; the sigma "
                 "plane from the stored samples (every n-th step: a period-2 chattering cycle shows "
                 "there as one of its two phases)", "sliding-surface window statistics of an SMC run"),
    ("kpis", "the thesis's KPI curves: average error and ||u||_inf over time and their running "
             "integrals", "error and effort window statistics (envelope.csv)"),
)


def _wants_surfaces(members):
    """Whether a group has a sliding-mode run (or one whose envelope has sliding surfaces)."""
    return any(r.axes["controller"] in ("cv_smc", "rv_smc") or
               (r.envelope is not None and "smod_mean" in r.envelope) for r in members if r.path is not None)


def _plan_groups(groups, extra, fig_dir):
    """Figure jobs of the (problem, variant, ...) groups, and per group [(kind, path, caption, needs)]."""
    jobs_list, group_figs = [], {}
    for key, members in groups.items():
        title = _group_title(key, extra)
        # runs without a folder (an error before it was made, or not run) have nothing to draw
        job_runs = [(r.id, r.axes, str(r.path)) for r in members if r.path is not None]
        figs = []
        for kind, caption, needs in GROUP_FIGURES:
            if kind == "surfaces" and not _wants_surfaces(members):
                continue
            path = fig_dir / ("%s-%s.png" % (_slug(key), kind))
            if job_runs:
                jobs_list.append({"kind": kind, "runs": job_runs, "title": title, "path": str(path)})
            figs.append((kind, path, "%s: %s." % (title, caption), needs))
        group_figs[key] = figs
    return jobs_list, group_figs


def _plan_snapshots(groups, extra, fig_dir):
    """Stick-figure jobs (harness.report.arm): per problem, the arm of each controller's run of its
    first variant (ideal in the thesis's order) at a few instants; problem -> (path, caption)."""
    jobs_list, snapshots = [], {}
    for key, members in groups.items():
        if extra or key[0] in snapshots:
            continue
        job_runs = [(r.id, r.axes, str(r.path)) for r in figures._ordered(members) if r.path is not None]
        if not job_runs:
            continue
        path = fig_dir / ("%s-arm.png" % _slug(key))
        title = _group_title(key, extra)
        jobs_list.append({"kind": "snapshots", "runs": job_runs, "title": title, "path": str(path)})
        snapshots[key[0]] = (path, "%s: the arm at five instants over the reference (thin grey) and the TCP "
                                   "path, one panel per controller; darker = later." % title)
    return jobs_list, snapshots


def _plan_overviews(rows, problems, controllers, fig_dir):
    """Figure jobs of the per-problem KPI bars, and problem -> path."""
    jobs_list, overview = [], {}
    for p in problems:
        path = fig_dir / ("%s-overview.png" % _slug((p,)))
        variants = list(dict.fromkeys(r["variant"] for r in rows if r["problem"] == p))
        jobs_list.append({"kind": "overview", "rows": rows, "problem": p, "variants": variants,
                          "controllers": controllers, "path": str(path)})
        overview[p] = path
    return jobs_list, overview


def _match(key, extra):
    match = {"problem": key[0], "variant": key[1]}
    match.update(dict(zip(extra, key[2:])))
    return match


def _plan_boxes(rows, groups, extra, controllers, fig_dir):
    """Figure jobs of the Monte Carlo box plots, and group key -> path."""
    jobs_list, boxes = [], {}
    for key in groups:
        path = fig_dir / ("%s-montecarlo.png" % _slug(key))
        jobs_list.append({"kind": "box", "rows": rows, "title": _group_title(key, extra),
                          "controllers": controllers, "path": str(path), "match": _match(key, extra)})
        boxes[key] = path
    return jobs_list, boxes


def build(out_dir, jobs=None, compare=None):
    """Write DIR/report.md, DIR/report.html and DIR/figures/*.png; returns their paths.

    compare: another campaign's folder (e.g. the thesis-gains study beside a tuned
    one): each claim's verdict there is shown beside this one's, with what changed.
    """
    out = Path(out_dir)
    other = _comparison(compare)
    meta = results.read_meta(out)
    runs = results.load_runs(out, meta)
    rows = results.summary_rows(runs, meta["axes"])
    fig_dir = out / "figures"
    fig_dir.mkdir(exist_ok=True)
    for old in fig_dir.glob("*.png"):
        old.unlink()
    extra, groups = _groups(runs, meta)
    global _COL_AXES
    _COL_AXES = extra
    problems = list(dict.fromkeys(r.axes["problem"] for r in runs))
    controllers = list(dict.fromkeys(r.axes["controller"] for r in runs))
    jobs_list, group_figs = _plan_groups(groups, extra, fig_dir)
    overview, boxes = {}, {}
    if not extra and "sample" not in meta["axes"]:
        more, overview = _plan_overviews(rows, problems, controllers, fig_dir)
        jobs_list += more
    more, snapshots = _plan_snapshots(groups, extra, fig_dir)
    jobs_list += more
    if "sample" in meta["axes"]:
        more, boxes = _plan_boxes(rows, groups, extra, controllers, fig_dir)
        jobs_list += more
    drawn = _render_all(jobs_list, jobs)

    doc = Doc()
    _intro(doc, meta, rows, out)
    claims = claims_mod.evaluate(runs)
    statements = redundancy.evaluate(runs)
    if statements:
        _redundancy_section(doc, statements, all(redundancy.is_redundant(r) for r in runs))
    if not statements or not all(redundancy.is_redundant(r) for r in runs):
        _claims_section(doc, claims, meta, other)
    (out / "claims.json").write_text(json.dumps(claims, indent=2, default=_json_default) + "\n")
    if statements:
        _write(out / "redundancy.json", json.dumps(statements, indent=2, default=_json_default) + "\n")
    _not_ok_section(doc, rows)
    if fronts.axis(meta):
        _fronts_section(doc, out, fig_dir, rows, fronts.axis(meta))
    _kpi_section(doc, rows, problems, controllers)
    if "sample" in meta["axes"]:
        _monte_carlo_section(doc, meta, rows, groups, extra, boxes, drawn)
    _figures_section(doc, meta, runs, problems, groups, extra, group_figs, overview, drawn, snapshots)
    md = out / "report.md"
    page = out / "report.html"
    _write(md, doc.markdown(out))
    _write(page, doc.html("Campaign %s" % meta["name"]))
    return {"md": md, "html": page, "figures": sorted(fig_dir.glob("*.png")), "claims": claims}


def _intro(doc, meta, rows, out):
    counts = _status_counts(r["status"] for r in rows)
    doc.h(1, "Campaign %s: results" % meta["name"])
    if meta.get("description"):
        doc.p(meta["description"])
    steps = sum(kpi_mod.finite(r["steps"]) or 0 for r in rows)
    doc.p("%d runs: %s. %.3g million co-simulation steps. KPIs are computed from every "
          "sample of each run; stored time series are decimated (store_decimation = %s), torques, sliding "
          "surfaces and KPI curves are drawn from per-window min/max/mean of every sample (envelope.csv). "
          "Axes: %s. Rebuild with `python -m harness report %s`."
          % (len(rows), ", ".join("%d %s" % (counts.get(st, 0), st) for st in _all_statuses(rows)),
             steps / 1e6, meta.get("store_decimation", "?"), ", ".join(meta["axes"]), out))
    if meta.get("cli_sets"):
        doc.p("Overrides for every run (--set): %s." % ", ".join("`%s`" % s for s in meta["cli_sets"]))
    if meta.get("gains"):
        doc.p("Gains: every controller's from `%s` (a `python -m harness tune` output: tuned to one settling "
              "time from its worst start), before the runs' own overrides." % meta["gains"])


def _fronts_section(doc, out, fig_dir, rows, axis):
    """fronts.csv, the error-effort plots and the table of who is on each front (harness.report.fronts)."""
    front = fronts.rows(rows, axis)
    _write(out / "fronts.csv", fronts.csv_text(front))
    doc.h(2, "Error-effort fronts", "fronts")
    doc.p("Each controller's gains time scaled (`controller.time_scale`, 1 = the campaign's gains, starred) "
          "from slower to faster: error (int_avg_error) against effort (int_uinf, and the peak max_uinf). A "
          "point is on the front (ringed) when no point of any controller in the same problem and variant "
          "has both a lower or equal error and a lower or equal int_uinf, one strictly lower. Points: the "
          "ok runs with a finite error and effort (fronts.csv); the others are under \"Runs that are not ok\".")
    table = fronts.summary(front)
    keys = list(dict.fromkeys((r["problem"], r["variant"]) for r in front))
    doc.table(["problem", "variant", "on the front: controller (points), range of int_uinf [N.m.s]"],
              [[p, v, "; ".join("%s (%d): %s to %s" % (label(c), n, _fmt(lo), _fmt(hi)) for c, n, lo, hi in
                                 table.get((p, v), [])) or figures.NO_DATA] for p, v in keys])
    if not keys:
        doc.p("No fronts: no ok run with a finite error and effort.")
    for p, v in keys:
        path = fronts.figure(fig_dir / ("fronts-%s-%s.png" % (p, v)), front, p, v)
        if path is not None:
            doc.fig(path, "%s, %s: int_avg_error against int_uinf and max_uinf, log-log; star: time_scale = 1, "
                          "rings: the front." % (p, v))


def _comparison(compare):
    """(meta, folder, claims) of the campaign to compare with, or None; CampaignError if unreadable."""
    if compare is None:
        return None
    folder = Path(compare)
    meta = results.read_meta(folder)
    return meta, folder, claims_mod.evaluate(results.load_runs(folder, meta))


def _gains_label(meta):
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
        return "Unchanged: it %s with %s as with %s%s." % (_verb(b), here, there, more)
    return "It %s with %s (%s) but %s with %s." % (_verb(a), there, theirs["evidence"], _verb(b), here)


def _verb(verdict):
    return {"holds": "holds", "partly": "holds partly", "does not hold": "does not hold"}.get(verdict, verdict)


def _claims_section(doc, claims, meta=None, other=None):
    doc.h(2, "Claims of the thesis", "claims")
    doc.p("Each claim of the thesis (../shared/thesis-notes.md, (a)-(f)) against this campaign's runs. The "
          "evidence is computed by harness/report/claims.py from the runs' KPIs and every-sample window aggregates; "
          "the rule turns the thesis's words into thresholds. Verdict: **holds** (every sub-condition), "
          "**partly** (some), **does not hold** (none), not evaluated (a needed run is missing, was not run, "
          "could not be run (error) or is too short). \"no data\": a KPI or window mean the evidence needs "
          "is missing or not finite (a false sub-condition).")
    vclass = {"holds": "holds", "partly": "partly", "does not hold": "nothold", "not evaluated": "na"}
    if other is None:
        doc.table(["", "claim", "scope", "evidence (measured)", "rule", "verdict"],
                  [["(%s)" % c["id"], c["claim"], c["scope"], c["evidence"], c["rule"], c["verdict"]]
                   for c in claims],
                  [[""] * 5 + [vclass.get(c["verdict"], "na")] for c in claims])
        return
    other_meta, folder, theirs = other
    name = other_meta["name"]
    here, there = _gains_label(meta or {}), _gains_label(other_meta)
    doc.p("Beside each verdict: the verdict of campaign %s (%s, in %s) and what changed." % (name, there, folder))
    by_id = {c["id"]: c for c in theirs}
    rows, classes = [], []
    for c in claims:
        t = by_id.get(c["id"], {"verdict": "not evaluated", "flags": [], "evidence": ""})
        rows.append(["(%s)" % c["id"], c["claim"], c["evidence"], c["rule"], c["verdict"], t["verdict"],
                     change_sentence(c, t, here, there)])
        classes.append([""] * 4 + [vclass.get(c["verdict"], "na"), vclass.get(t["verdict"], "na"), ""])
    doc.table(["", "claim", "evidence (measured)", "rule", "verdict, %s" % here, "verdict, %s" % there,
               "what changed"], rows, classes)


def _redundancy_section(doc, statements, only):
    """The 3-link arm's statements (harness.report.redundancy), computed from the runs."""
    doc.h(2, "The redundant arm: what the runs show", "redundant")
    doc.p("The 3-link arm ([plant] links = 3) has one degree of self-motion: joint motion that leaves the TCP "
          "still. Each statement is worded from the runs by harness/report/redundancy.py (redundancy.json): "
          "tracking error, effort, the self-motion each controller lets through (the range of theta3 and the "
          "null-space joint speed |N w|, the controllers' null_speed output, from every sample) and regulation."
          + (" The thesis's claims (a)-(f) compare four controllers of the 2-link arm and are not evaluated "
             "here: PID and SFC are not built for 3 links (README, \"The 3-link arm\")." if only else ""))
    doc.table(["", "statement (measured)", "scope", "evidence"],
              [[s["id"], s["statement"], s["scope"], s["evidence"]] for s in statements])


def _kpi_section(doc, rows, problems, controllers):
    doc.h(2, "KPI tables", "kpis")
    doc.p("Controllers x variants. Errors e = p - p_d of the TCP, u = (tau1, tau2); integrals over the whole run "
          "(trapezoid rule over every 0.1 ms sample); '%s' = no value: the KPI does not exist for the run "
          "(never settles, no constant target), was not recorded, or is not a finite number; a run that is "
          "not ok shows its status (failed, error, missing). Monte Carlo cells: median [5th, 95th percentile] "
          "over the ok runs with a value." % NO_VALUE)
    for p in problems:
        columns = list(dict.fromkeys(_col(r) for r in rows if r["problem"] == p))
        doc.h(3, "Problem: %s" % p)
        items = []
        for k in kpi_mod.NAMES:
            lab, unit, scale = KPI_INFO[k]
            trs, cls = _kpi_table_rows(rows, p, columns, controllers, k)
            items.append(("%s: %s [%s]" % (p, lab, unit), ["controller"] + [_col_label(c) for c in columns], trs, cls))
        doc.grid(items)


def _monte_carlo_section(doc, meta, rows, groups, extra, boxes, drawn):

    doc.h(2, "Monte Carlo robustness", "montecarlo")
    spec = meta.get("spec") or {}
    mc = spec.get("monte_carlo") or {}
    doc.p("%s samples per controller (seed %s); drawn: %s. Statistics over the runs that are ok; "
          "full table in summary_mc.csv and summary.json." % (
              mc.get("samples"), mc.get("seed"),
              "; ".join("%s (%s)" % (d["key"], ", ".join("%s %s" % (k, v) for k, v in d.items()
                                                         if k not in ("key", "name")))
                        for d in mc.get("draws", []))))
    stats = results.mc_stats(rows, meta["axes"])
    for key in groups:
        match = _match(key, extra)
        doc.h(3, _group_title(key, extra))
        if str(boxes[key]) in drawn:
            doc.fig(boxes[key], "%s: Monte Carlo box plots of the KPIs per controller." % _group_title(key, extra))
        else:
            doc.p("No box plots: no ok run of this group has a finite KPI value.")
        trs = []
        for s in stats:
            if all(s.get(a) == v for a, v in match.items()) and s["kpi"] in BOX_KPIS:
                lab, unit, scale = KPI_INFO[s["kpi"]]
                trs.append([label(s["controller"]), "%s [%s]" % (s["kpi"], unit), s["n"]] +
                           [_fmt(s[c], scale) for c in ("mean", "std", "p5", "p50", "p95")] + [s["failed"]])
        doc.table(["controller", "KPI", "n", "mean", "std", "p5", "p50", "p95", "runs not ok"], trs,
                  [["", "", "num"] + ["num"] * 6 for _ in trs])


def _figures_section(doc, meta, runs, problems, groups, extra, group_figs, overview, drawn, snapshots=None):
    doc.h(2, "Figures", "figures")
    if not any(str(path) in drawn for figs in group_figs.values() for _, path, _, _ in figs) \
            and not any(str(path) in drawn for path in overview.values()):
        doc.p("No figures: no run has data to draw (no stored time series, no finite KPI value); the runs "
              "and their reasons are under \"Runs that are not ok\".")
        return
    if "sample" in meta["axes"]:
        doc.p("Time-series figures show Monte Carlo sample 0 of each group.")
    for p in problems:
        doc.h(2, "Problem: %s" % p, "problem-" + p)
        if p in overview:
            if str(overview[p]) in drawn:
                doc.fig(overview[p], "%s: KPIs of every controller and variant (log scales)." % p)
            else:
                doc.p("No KPI overview: no run of this problem has a positive finite KPI value to draw on "
                      "its log scales.")
        if p in (snapshots or {}) and str(snapshots[p][0]) in drawn:
            doc.fig(*snapshots[p])
        for key, figs in group_figs.items():
            if key[0] != p:
                continue
            doc.h(3, _group_title(key, extra), _slug(key))
            for kind, path, caption, needs in figs:
                if str(path) in drawn:
                    doc.fig(path, caption)
            left_out = [(kind, needs) for kind, path, _, needs in figs if str(path) not in drawn]
            if left_out:
                doc.p("Not drawn, no data: %s (runs: %s)." % (
                    "; ".join("%s figure: no run of this group has %s" % (kind, needs) for kind, needs in left_out),
                    ", ".join("%s %s" % (label(r.axes["controller"]), r.status) for r in groups[key])))


def _all_statuses(rows):
    """The known statuses (so a reader sees "0 failed" too), then any other the runs have, as saved."""
    return list(STATUS_ORDER) + [st for st in _status_counts(r["status"] for r in rows) if st not in STATUS_ORDER]


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    raise TypeError(type(o))


def _write(path, text):
    tmp = path.with_name("." + path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def _render(job):
    """Draw one figure job: the arm's (harness.report.arm) or any other (harness.report.figures)."""
    return arm.fig_run_snapshots(job) if job["kind"] == "snapshots" else figures.render(job)


def _render_all(jobs_list, jobs):
    """Draw the figure jobs (in a process pool if jobs > 1); returns the paths (str) of those drawn."""
    n = min(jobs or os.cpu_count() or 1, len(jobs_list))
    if n <= 1:
        return {p for p in map(_render, jobs_list) if p is not None}
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    from ..studies.backends import _init_worker

    # heavy jobs first, so the pool ends together
    ordered = sorted(jobs_list, key=lambda j: -sum(1 for _ in j.get("runs", ())))
    with ProcessPoolExecutor(n, mp_context=multiprocessing.get_context("spawn"), initializer=_init_worker) as pool:
        return {p for p in pool.map(_render, ordered) if p is not None}
