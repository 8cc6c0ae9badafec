"""The campaign report: DIR/report.md (figures in DIR/figures/) and a self-contained DIR/report.html.

Built from the saved runs only (DIR/campaign.json, DIR/runs/, DIR/failures.json),
so `python -m harness report DIR` redraws it without simulating. Contents:

* the claims table of the thesis (harness.claims: evidence computed from the runs, verdicts);
* failed runs with their reasons;
* KPI tables, controllers x variants, per problem;
* Monte Carlo statistics and box plots (campaigns with samples);
* per problem: KPI bars over the variants; per problem and variant: the TCP
  response (x, y, |z| against the reference, |e|, the planar path), the
  torques, both SMCs' sliding surfaces, and the thesis's KPI curves
  (average error and ||u||_inf over time, and their running integrals).

Time signals come from timeseries.csv (decimated); torques, surfaces and
the KPI curves from envelope.csv (window min / max / mean over every
sample, harness.series), since a decimated torque of a chattering sliding
mode shows one phase of its cycle, not the cycle. The figures are
harness.figures, drawn in worker processes.
"""

import base64
import html
import json
import os
from pathlib import Path

import numpy as np

from . import claims as claims_mod
from . import figures
from . import kpis as kpi_mod
from .figures import BOX_KPIS, KPI_INFO, label


def _fmt(v, scale=1.0):
    if v is None:
        return "-"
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
    extra = [a for a in _extra_axes(meta) if a != "sample" and not _is_draw(meta, a)]
    groups = {}
    for r in runs:
        if "sample" in r.axes and r.axes["sample"] != 0:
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
            ok = [r for r in members if r["status"] == "ok"]
            if len(members) == 1:
                r = members[0]
                if r["status"] != "ok":
                    cells.append(r["status"])
                    cls.append("failed")
                else:
                    cells.append(_fmt(r[k], scale))
                    cls.append("num")
            else:
                vals = np.array([r[k] for r in ok if r[k] is not None], dtype=float) * scale
                if vals.size:
                    p5, p50, p95 = np.percentile(vals, [5, 50, 95])
                    cell = "%s [%s, %s]" % (_fmt(p50), _fmt(p5), _fmt(p95))
                else:
                    cell = "-"
                if len(ok) < len(members):
                    cell += " (%d failed)" % (len(members) - len(ok))
                cells.append(cell)
                cls.append("num")
        out.append(cells)
        classes.append(cls)
    return out, classes


_COL_AXES = []


def _col(row):
    return (row["variant"],) + tuple(row.get(a) for a in _COL_AXES)


def _col_label(key):
    text = str(key[0])
    for a, v in zip(_COL_AXES, key[1:]):
        text += ", %s=%s" % (a, v)
    return text


def build(out_dir, jobs=None):
    """Write DIR/report.md, DIR/report.html and DIR/figures/*.png; returns their paths."""
    from . import results

    out = Path(out_dir)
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
    jobs_list = []
    group_figs = {}
    for key, members in groups.items():
        title = _group_title(key, extra)
        job_runs = [(r.id, r.axes, str(r.path)) for r in members if r.path is not None]
        figs = []
        for kind, caption in (
                ("response", "TCP x(t), y(t), |z|(t) against the reference, the error |e|(t) and the planar path"),
                ("inputs", "control inputs tau1, tau2"),
                ("surfaces", "sliding surfaces of both SMCs: components and modulus from every sample; the sigma "
                             "plane from the stored samples (every n-th step: a period-2 chattering cycle shows "
                             "there as one of its two phases)"),
                ("kpis", "the thesis's KPI curves: average error and ||u||_inf over time and their running "
                         "integrals")):
            if kind == "surfaces" and not any(r.axes["controller"] in ("cv_smc", "rv_smc") or
                                              (r.envelope is not None and "smod_mean" in r.envelope)
                                              for r in members if r.path is not None):
                continue
            path = fig_dir / ("%s-%s.png" % (_slug(key), kind))
            jobs_list.append({"kind": kind, "runs": job_runs, "title": title, "path": str(path)})
            figs.append((path, "%s: %s." % (title, caption)))
        group_figs[key] = figs
    variants_of = {p: list(dict.fromkeys(r["variant"] for r in rows if r["problem"] == p)) for p in problems}
    overview = {}
    if not extra and "sample" not in meta["axes"]:
        for p in problems:
            path = fig_dir / ("%s-overview.png" % _slug((p,)))
            jobs_list.append({"kind": "overview", "rows": rows, "problem": p, "variants": variants_of[p],
                              "controllers": controllers, "path": str(path)})
            overview[p] = path
    boxes = {}
    if "sample" in meta["axes"]:
        for key in groups:
            match = {"problem": key[0], "variant": key[1]}
            match.update(dict(zip(extra, key[2:])))
            path = fig_dir / ("%s-montecarlo.png" % _slug(key))
            jobs_list.append({"kind": "box", "rows": rows, "title": _group_title(key, extra),
                              "controllers": controllers, "path": str(path), "match": match})
            boxes[key] = path
    _render_all(jobs_list, jobs)

    doc = Doc()
    counts = {s: sum(r["status"] == s for r in rows) for s in ("ok", "failed", "missing")}
    doc.h(1, "Campaign %s: results" % meta["name"])
    if meta.get("description"):
        doc.p(meta["description"])
    steps = sum(r["steps"] or 0 for r in rows)
    doc.p("%d runs: %d ok, %d failed, %d missing. %.3g million co-simulation steps. KPIs are computed from every "
          "sample of each run; stored time series are decimated (store_decimation = %s), torques, sliding "
          "surfaces and KPI curves are drawn from per-window min/max/mean of every sample (envelope.csv). "
          "Axes: %s. Rebuild with `python -m harness report %s`."
          % (len(rows), counts["ok"], counts["failed"], counts["missing"], steps / 1e6,
             meta.get("store_decimation", "?"), ", ".join(meta["axes"]), out))
    if meta.get("cli_sets"):
        doc.p("Overrides for every run (--set): %s." % ", ".join("`%s`" % s for s in meta["cli_sets"]))

    claims = claims_mod.evaluate(runs)
    doc.h(2, "Claims of the thesis", "claims")
    doc.p("Each claim of the thesis (../shared/thesis-notes.md, (a)-(f)) against this campaign's runs. The "
          "evidence is computed by harness/claims.py from the runs' KPIs and every-sample window aggregates; "
          "the rule turns the thesis's words into thresholds. Verdict: **holds** (every sub-condition), "
          "**partly** (some), **does not hold** (none), not evaluated (a needed run is missing).")
    vclass = {"holds": "holds", "partly": "partly", "does not hold": "nothold", "not evaluated": "na"}
    doc.table(["", "claim", "scope", "evidence (measured)", "rule", "verdict"],
              [["(%s)" % c["id"], c["claim"], c["scope"], c["evidence"], c["rule"], c["verdict"]] for c in claims],
              [[""] * 5 + [vclass[c["verdict"]]] for c in claims])
    (out / "claims.json").write_text(json.dumps(claims, indent=2, default=_json_default) + "\n")

    bad = [r for r in rows if r["status"] != "ok"]
    doc.h(2, "Failed runs", "failed")
    if bad:
        doc.table(["run", "status", "failed at [s]", "reason"],
                  [[r["run"], r["status"], _fmt(r["failed_at"]), r["reason"]] for r in bad],
                  [["", "failed", "num", ""] for _ in bad])
    else:
        doc.p("None: every run completed.")

    doc.h(2, "KPI tables", "kpis")
    doc.p("Controllers x variants. Errors e = p - p_d of the TCP, u = (tau1, tau2); integrals over the whole run "
          "(trapezoid rule over every 0.1 ms sample); '-' = does not exist (never settles, no constant target). "
          "Monte Carlo cells: median [5th, 95th percentile].")
    for p in problems:
        columns = list(dict.fromkeys(_col(r) for r in rows if r["problem"] == p))
        doc.h(3, "Problem: %s" % p)
        items = []
        for k in kpi_mod.NAMES:
            lab, unit, scale = KPI_INFO[k]
            trs, cls = _kpi_table_rows(rows, p, columns, controllers, k)
            items.append(("%s: %s [%s]" % (p, lab, unit), ["controller"] + [_col_label(c) for c in columns], trs, cls))
        doc.grid(items)

    if "sample" in meta["axes"]:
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
            match = {"problem": key[0], "variant": key[1]}
            match.update(dict(zip(extra, key[2:])))
            doc.h(3, _group_title(key, extra))
            doc.fig(boxes[key], "%s: Monte Carlo box plots of the KPIs per controller." % _group_title(key, extra))
            trs = []
            for s in stats:
                if all(s.get(a) == v for a, v in match.items()) and s["kpi"] in BOX_KPIS:
                    lab, unit, scale = KPI_INFO[s["kpi"]]
                    trs.append([label(s["controller"]), "%s [%s]" % (s["kpi"], unit), s["n"]] +
                               [_fmt(s[c], scale) for c in ("mean", "std", "p5", "p50", "p95")] + [s["failed"]])
            doc.table(["controller", "KPI", "n", "mean", "std", "p5", "p50", "p95", "failed runs"], trs,
                      [["", "", "num"] + ["num"] * 6 for _ in trs])

    doc.h(2, "Figures", "figures")
    if "sample" in meta["axes"]:
        doc.p("Time-series figures show Monte Carlo sample 0 of each group.")
    for p in problems:
        doc.h(2, "Problem: %s" % p, "problem-" + p)
        if p in overview:
            doc.fig(overview[p], "%s: KPIs of every controller and variant (log scales)." % p)
        for key, figs in group_figs.items():
            if key[0] != p:
                continue
            doc.h(3, _group_title(key, extra), _slug(key))
            for path, caption in figs:
                doc.fig(path, caption)
    md = out / "report.md"
    page = out / "report.html"
    _write(md, doc.markdown(out))
    _write(page, doc.html("Campaign %s" % meta["name"]))
    return {"md": md, "html": page, "figures": sorted(fig_dir.glob("*.png")), "claims": claims}


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    raise TypeError(type(o))


def _write(path, text):
    tmp = path.with_name("." + path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def _render_all(jobs_list, jobs):
    n = min(jobs or os.cpu_count() or 1, len(jobs_list))
    if n <= 1:
        for j in jobs_list:
            figures.render(j)
        return
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    from .backends import _init_worker

    # heavy jobs first, so the pool ends together
    ordered = sorted(jobs_list, key=lambda j: -sum(1 for _ in j.get("runs", ())))
    with ProcessPoolExecutor(n, mp_context=multiprocessing.get_context("spawn"), initializer=_init_worker) as pool:
        list(pool.map(figures.render, ordered))
