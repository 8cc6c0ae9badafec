"""The report's sections on the runs: the introduction, the runs that are not ok, the error-effort fronts,
the KPI tables, the Monte Carlo statistics and the figures, each written into a harness.report.document.Doc.

A KPI that is missing, None or not finite is "—" (NO_VALUE) in the tables; a figure with no data to
draw is left out, and the section says which and why.
"""

from collections import Counter

import numpy as np

from . import fronts
from ..core import kpis as kpi_mod
from ..studies import results
from .grouping import slug
from .plotting import BOX_KPIS, KPI_INFO, KPI_NONE, NO_DATA, label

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


def _status_counts(statuses):
    """{status: count}, the known statuses first in STATUS_ORDER, then any other as it is saved."""
    counts = Counter(statuses)
    return {st: counts[st] for st in sorted(counts, key=lambda st: (
        STATUS_ORDER.index(st) if st in STATUS_ORDER else len(STATUS_ORDER), st))}


def _all_statuses(rows):
    """The known statuses (so a reader sees "0 failed" too), then any other the runs have, as saved."""
    return list(STATUS_ORDER) + [st for st in _status_counts(r["status"] for r in rows) if st not in STATUS_ORDER]


def intro(doc, meta, rows, out):
    """The title, the description, the runs by status, the axes and how to rebuild the report of folder out."""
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


def not_ok(doc, rows):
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


def _run_cell(row):
    """A run id, with the time it failed at [s] when it has one."""
    t = kpi_mod.finite(row.get("failed_at"))
    return row["run"] if t is None else "%s (at t = %s s)" % (row["run"], _fmt(t))


def error_effort(doc, fig_dir, front):
    """The error-effort plots and the table of who is on each front, of the front rows (harness.report.fronts)."""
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
                                 table.get((p, v), [])) or NO_DATA] for p, v in keys])
    if not keys:
        doc.p("No fronts: no ok run with a finite error and effort.")
    for p, v in keys:
        path = fronts.figure(fig_dir / ("fronts-%s-%s.png" % (p, v)), front, p, v)
        if path is not None:
            doc.fig(path, "%s, %s: int_avg_error against int_uinf and max_uinf, log-log; star: time_scale = 1, "
                          "rings: the front." % (p, v))


def kpi_tables(doc, rows, problems, controllers, grouping):
    """Per problem, a table per KPI: controllers x columns (harness.report.grouping.Grouping.column)."""
    doc.h(2, "KPI tables", "kpis")
    doc.p("Controllers x variants. Errors e = p - p_d of the TCP, u = (tau1, tau2); integrals over the whole run "
          "(trapezoid rule over every 0.1 ms sample); '%s' = no value: the KPI does not exist for the run "
          "(never settles, no constant target), was not recorded, or is not a finite number; a run that is "
          "not ok shows its status (failed, error, missing). Monte Carlo cells: median [5th, 95th percentile] "
          "over the ok runs with a value. One formula per quantity: chattering and chattering_inf are the "
          "total variation of u per second, summed over the joints (sum_k sum_i |dtau_i|) and of the largest "
          "joint (sum_k max_i |dtau_i|); rms_error and rms_error_after_transient are the RMS of |e| from the "
          "settling time and from t = 0.5 s (regulation) or 1 s (tracking); hf_share is the share of the "
          "torques' power (periodogram, mean removed, summed over the joints) above 50 Hz; saturated_time "
          "says '%s' for a run without a `saturated` column." % (NO_VALUE, KPI_NONE["saturated_time"]))
    for p in problems:
        columns = list(dict.fromkeys(grouping.column(r) for r in rows if r["problem"] == p))
        doc.h(3, "Problem: %s" % p)
        items = []
        for k in kpi_mod.NAMES + tuple(k for k in kpi_mod.COMMAND if any(r.get(k) is not None for r in rows)):
            lab, unit, scale = KPI_INFO[k]
            trs, cls = _kpi_table_rows(rows, p, columns, controllers, k, grouping)
            items.append(("%s: %s [%s]" % (p, lab, unit), ["controller"] + [grouping.column_label(c) for c in columns],
                          trs, cls))
        doc.grid(items)


def _kpi_table_rows(rows, problem, columns, controllers, k, grouping):
    """The cells of KPI k's table and their CSS classes: per controller, the value of each column's run,
    its status when it is not ok, or with several runs (Monte Carlo samples, time scales) their spread."""
    scale = KPI_INFO[k][2]
    out, classes = [], []
    for c in controllers:
        cells, cls = [label(c)], [""]
        for col_key in columns:
            members = [r for r in rows if r["problem"] == problem and r["controller"] == c and grouping.column(r) == col_key]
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
                    v = r.get(k)
                    cells.append(KPI_NONE[k] if v is None and k in KPI_NONE else _fmt(v, scale))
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
    ok = [r.get(k) for r in members if r["status"] == "ok"]
    vals = [kpi_mod.finite(v) for v in ok]
    vals = np.array([v for v in vals if v is not None], dtype=float) * scale
    if vals.size:
        p5, p50, p95 = np.percentile(vals, [5, 50, 95])
        cell = "%s [%s, %s]" % (_fmt(p50), _fmt(p5), _fmt(p95))
    elif ok and k in KPI_NONE and all(v is None for v in ok):
        cell = KPI_NONE[k]
    else:
        cell = NO_VALUE
    bad = _status_counts(r["status"] for r in members if r["status"] != "ok")
    if bad:
        cell += " (%s)" % ", ".join("%d %s" % (n, s) for s, n in bad.items())
    return cell


def monte_carlo(doc, meta, rows, grouping, boxes, drawn):
    """The Monte Carlo draws, and per group its box plots (boxes: group key -> path; drawn: the paths
    drawn) and the statistics of each controller's KPIs."""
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
    for key in grouping.groups:
        match = grouping.match(key)
        doc.h(3, grouping.title(key))
        if str(boxes[key]) in drawn:
            doc.fig(boxes[key], "%s: Monte Carlo box plots of the KPIs per controller." % grouping.title(key))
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


def figures_by_problem(doc, meta, problems, grouping, plan, drawn):
    """The figures of harness.report.figure_plan.Plan that were drawn (drawn: their paths), per problem
    and group, and which were left out for want of data."""
    doc.h(2, "Figures", "figures")
    overview, snapshots = plan.overview, plan.snapshots
    if not any(str(fig.path) in drawn for figs in plan.group_figs.values() for fig in figs) \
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
        if p in snapshots and str(snapshots[p][0]) in drawn:
            doc.fig(*snapshots[p])
        for path, caption in plan.arms3d.get(p, ()):
            if str(path) in drawn:
                doc.fig(path, caption)
        for key, figs in plan.group_figs.items():
            if key[0] != p:
                continue
            doc.h(3, grouping.title(key), slug(key))
            for fig in figs:
                if str(fig.path) in drawn:
                    doc.fig(fig.path, fig.caption)
            left_out = [(fig.kind, fig.needs) for fig in figs if str(fig.path) not in drawn]
            if left_out:
                doc.p("Not drawn, no data: %s (runs: %s)." % (
                    "; ".join("%s figure: no run of this group has %s" % (kind, needs) for kind, needs in left_out),
                    ", ".join("%s %s" % (label(r.axes["controller"]), r.status) for r in grouping.groups[key])))
