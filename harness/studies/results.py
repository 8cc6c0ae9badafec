"""A campaign's results on disk: the layout of DIR, atomic writes, reading runs back, summaries.

DIR/runs/<run id>/ holds a run's files (harness.core.run), DIR/campaign.json the
resolved definition, DIR/summary.csv and summary.json one row per run
(axes, status, reason, KPIs), DIR/summary_mc.csv the Monte Carlo
statistics.
"""

import json
import os
import secrets
from pathlib import Path

import numpy as np

from ..core import kpis as kpi_mod
from ..core import series, thesis
from .campaign import FORMAT
from .campaign_file import CampaignError


# --- layout and atomic writes ---------------------------------------------------------

def write_json(path, obj):
    tmp = path.with_name("." + path.name + ".tmp-" + secrets.token_hex(4))
    tmp.write_text(json.dumps(obj, indent=2, allow_nan=False) + "\n")
    os.replace(tmp, path)


def _write_text(path, text):
    tmp = path.with_name("." + path.name + ".tmp-" + secrets.token_hex(4))
    tmp.write_text(text)
    os.replace(tmp, path)


def run_dir(out_dir, run_id):
    return Path(out_dir) / "runs" / run_id


# A run's outcome (kpis.json "status"): "ok"; "failed", the simulation itself failed (an FMU
# error, a guard, a non-finite state: a result of the study); "error", the harness could not
# run it (an exception, a lost worker, a missing file: no result); "missing", not run yet.
STATUSES = ("ok", "failed", "error", "missing")


def run_status(out_dir, run_id):
    """The saved status of a run: one of STATUSES ("missing" without a readable kpis.json)."""
    path = run_dir(out_dir, run_id) / "kpis.json"
    try:
        status = json.loads(path.read_text()).get("status")
    except (OSError, ValueError, AttributeError):
        return "missing"
    return status if status in STATUSES else "error"


def failed_report(name, reason, status="failed"):
    return {"status": status, "reason": reason, "failed_at": None, "name": name, "steps": 0,
            "kpis": {k: None for k in kpi_mod.NAMES}, "singular_fraction": None}


def error_report(name, reason):
    """kpis.json of a run the harness could not run (status "error", no KPI)."""
    return failed_report(name, reason, status="error")


# --- summary ------------------------------------------------------------------------------------

def read_meta(out_dir):
    """campaign.json of DIR, or one reconstructed from the run folders (runs made by hand)."""
    out = Path(out_dir)
    path = out / "campaign.json"
    if path.is_file():
        return json.loads(path.read_text())
    runs_root = out / "runs"
    if not runs_root.is_dir():
        raise CampaignError("%s is not a campaign folder (no campaign.json, no runs/)" % out)
    order = {n: i for i, n in enumerate(thesis.PROBLEMS + thesis.VARIANTS + thesis.CONTROLLERS)}
    runs = []
    for kp in runs_root.rglob("kpis.json"):
        rel = kp.parent.relative_to(runs_root).parts
        if len(rel) < 3 or any(".tmp-" in part for part in rel):
            continue
        axes = {"problem": rel[0], "variant": rel[1], "controller": rel[2]}
        if len(rel) > 3:
            axes["extra"] = "/".join(rel[3:])
        runs.append({"id": "/".join(rel), "axes": axes, "steps": None})
    runs.sort(key=lambda r: [(order.get(p, 99), p) for p in r["id"].split("/")])
    axes = ["problem", "variant", "controller"] + (["extra"] if any("extra" in r["axes"] for r in runs) else [])
    return {"format": FORMAT, "name": out.name, "description": "runs found in %s" % runs_root,
            "fingerprint": None, "axes": axes, "kpis": list(kpi_mod.NAMES), "runs": runs, "spec": None}


def load_runs(out_dir, meta=None):
    """RunData of every run of the campaign, in campaign order (missing ones with status 'missing')."""
    out = Path(out_dir)
    meta = meta or read_meta(out)
    runs = []
    for r in meta["runs"]:
        d = run_dir(out, r["id"])
        if (d / "kpis.json").is_file():
            runs.append(series.load_run(d, r["id"], r["axes"]))
        else:
            runs.append(series.RunData(r["id"], r["axes"], {"status": "missing", "reason": "not run",
                                                            "kpis": {}}))
    return runs


def kpi_names(runs):
    """The KPI columns of a campaign's summary: the planar runs' (kpis.NAMES), then those of runs with an
    actuator (kpis.COMMAND) and of the UR5's runs (harness.core.pose_kpis.NAMES) that are not among them,
    where a run has them."""
    from ..core import pose_kpis

    extra = tuple(k for k in kpi_mod.COMMAND + pose_kpis.NAMES
                  if k not in kpi_mod.NAMES and any(k in r.kpis for r in runs))
    return kpi_mod.NAMES + extra


def summary_rows(runs, axes):
    rows = []
    names = kpi_names(runs)
    for r in runs:
        row = {"run": r.id}
        for a in axes:
            row[a] = r.axes.get(a)
        row["status"] = r.status
        row["reason"] = r.reason or ""
        row["failed_at"] = r.report.get("failed_at")
        row["steps"] = r.report.get("steps")
        row["singular_fraction"] = r.report.get("singular_fraction")
        for k in names:
            row[k] = r.kpis.get(k)
        rows.append(row)
    return rows


def count_statuses(rows):
    """{"runs": n, "ok": ..., "failed": ..., "error": ..., "missing": ...} of summary rows."""
    counts = {"runs": len(rows)}
    counts.update({status: sum(r["status"] == status for r in rows) for status in STATUSES})
    return counts


def group_not_ok(rows):
    """(status, reason) -> [summary rows] of the runs that are not ok, in order of first occurrence."""
    groups = {}
    for row in rows:
        if row["status"] != "ok":
            groups.setdefault((row["status"], row.get("reason") or "no reason given"), []).append(row)
    return groups


def mc_stats(rows, axes, names=kpi_mod.NAMES):
    """Per group of every axis but the sample ones: n, mean, std (ddof 1), p5, p50, p95 of each KPI.

    Statistics are over the runs that are ok and have the KPI (a settling
    time that never came is left out and counted in n_missing).
    """
    if "sample" not in axes:
        return []
    group_axes = axes[:axes.index("sample")]
    groups = {}
    for row in rows:
        groups.setdefault(tuple(row[a] for a in group_axes), []).append(row)
    out = []
    for key, members in groups.items():
        ok = [m for m in members if m["status"] == "ok"]
        for k in names:
            vals = np.array([m[k] for m in ok if m[k] is not None], dtype=float)
            entry = dict(zip(group_axes, key))
            entry.update(kpi=k, runs=len(members), failed=len(members) - len(ok),
                         n=int(vals.size), n_missing=len(ok) - int(vals.size))
            if vals.size:
                p5, p50, p95 = np.percentile(vals, [5, 50, 95])
                entry.update(mean=float(vals.mean()), std=float(vals.std(ddof=1)) if vals.size > 1 else 0.0,
                             p5=float(p5), p50=float(p50), p95=float(p95))
            else:
                entry.update(mean=None, std=None, p5=None, p50=None, p95=None)
            out.append(entry)
    return out


def write_summary(out_dir):
    """summary.csv, summary.json (and summary_mc.csv) from the saved runs; returns the summary dict."""
    out = Path(out_dir)
    meta = read_meta(out)
    runs = load_runs(out, meta)
    axes = meta["axes"]
    rows = summary_rows(runs, axes)
    names = kpi_names(runs)
    counts = count_statuses(rows)
    stats = mc_stats(rows, axes, names)
    summary = {"campaign": meta["name"], "fingerprint": meta.get("fingerprint"), "axes": axes,
               "kpis": list(names), "counts": counts, "runs": rows}
    if stats:
        summary["monte_carlo"] = stats
    columns = ["run"] + axes + ["status", "reason", "failed_at", "steps", "singular_fraction"] + list(names)
    _write_text(out / "summary.csv", series.rows_csv(columns, rows))
    write_json(out / "summary.json", summary)
    if stats:
        group_axes = axes[:axes.index("sample")]
        mc_cols = group_axes + ["kpi", "runs", "failed", "n", "n_missing", "mean", "std", "p5", "p50", "p95"]
        _write_text(out / "summary_mc.csv", series.rows_csv(mc_cols, stats))
    return summary
