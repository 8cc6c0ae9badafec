"""Error-effort fronts: is a controller better, or only tuned harder?

One tuning per controller compares points, not controllers: a controller is
better only if it needs less effort for the same error. A campaign that
sweeps `controller.time_scale` (the built-in `fronts`: each controller's
tuned gains, time scaled from about half to about twice the target settling
time) gives each controller a curve of error (int_avg_error [m.s], the
integral of (|e_x| + |e_y|) / 2) against effort (int_uinf [N.m.s], the
integral of ||u||_inf, and max_uinf [N.m], its peak). A point is on the
front (Pareto-optimal) of its problem and variant when no other point there,
of any controller, has a lower or equal error and a lower or equal int_uinf,
one of them strictly lower.

Writes DIR/fronts.csv and, through the report, a plot per problem and
variant and the table of which controllers are on the front over which
range of effort.
"""

import csv
import io
import math

from ..core.kpis import finite
from . import plotting

KEY = "controller.time_scale"
COLUMNS = ("problem", "variant", "controller", "time_scale", "settling_time", "int_avg_error", "int_uinf",
           "max_uinf", "pareto")
ERROR, EFFORT = "int_avg_error", "int_uinf"


def axis(meta):
    """The name of the campaign's time-scale sweep axis, or None (then it has no fronts)."""
    for sweep in (meta.get("spec") or {}).get("sweeps", []):
        if sweep.get("key") == KEY:
            return sweep["name"]
    return None


def dominates(p, q):
    """p has error and effort each lower or equal to q's, one of them strictly lower."""
    return p[0] <= q[0] and p[1] <= q[1] and (p[0] < q[0] or p[1] < q[1])


def pareto_flags(points):
    """For each (error, effort) point: True when no other point dominates it."""
    return [not any(dominates(q, p) for j, q in enumerate(points) if j != i) for i, p in enumerate(points)]


def rows(summary_rows, axis_name):
    """fronts.csv rows from a campaign's summary rows: the ok runs with a finite error and effort.

    A run that failed, errored or has no finite error or effort is no point of a front
    (it stays in summary.csv with its reason).
    """
    out = []
    for r in summary_rows:
        if r["status"] != "ok" or finite(r.get(ERROR)) is None or finite(r.get(EFFORT)) is None:
            continue
        out.append({"problem": r["problem"], "variant": r["variant"], "controller": r["controller"],
                    "time_scale": r[axis_name], "settling_time": finite(r.get("settling_time")),
                    ERROR: r[ERROR], EFFORT: r[EFFORT], "max_uinf": finite(r.get("max_uinf"))})
    for key in dict.fromkeys((r["problem"], r["variant"]) for r in out):
        group = [r for r in out if (r["problem"], r["variant"]) == key]
        for r, flag in zip(group, pareto_flags([(r[ERROR], r[EFFORT]) for r in group])):
            r["pareto"] = flag
    return out


def csv_text(front_rows):
    """fronts.csv: COLUMNS, floats in shortest round-trip form, pareto as true/false, empty = none."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    for r in front_rows:
        w.writerow(["" if r[c] is None else ("true" if r[c] else "false") if c == "pareto"
                    else repr(r[c]) if isinstance(r[c], float) else r[c] for c in COLUMNS])
    return buf.getvalue()


def read_csv(path):
    """fronts.csv back as rows (numbers as floats, pareto as bool)."""
    out = []
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            row = {}
            for c in COLUMNS:
                v = r[c]
                if c == "pareto":
                    row[c] = v == "true"
                elif c in ("problem", "variant", "controller"):
                    row[c] = v
                else:
                    row[c] = float(v) if v != "" else None
            out.append(row)
    return out


def summary(front_rows):
    """Per problem and variant: [(controller, points on the front, min int_uinf, max int_uinf)]."""
    out = {}
    for r in front_rows:
        if r["pareto"]:
            entry = out.setdefault((r["problem"], r["variant"]), {}).setdefault(r["controller"], [])
            entry.append(r[EFFORT])
    return {key: [(c, len(v), min(v), max(v)) for c, v in sorted(ctrls.items(), key=lambda kv: min(kv[1]))]
            for key, ctrls in out.items()}


def figure(path, front_rows, problem, variant, tuned=1.0):
    """int_avg_error against int_uinf and against max_uinf (log-log), a curve per controller,
    its tuned point (time_scale == tuned) starred and the front's points ringed."""
    group = [r for r in front_rows if (r["problem"], r["variant"]) == (problem, variant)]
    if not group:
        return None
    plt = plotting.pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, effort, unit in ((axes[0], EFFORT, "N.m.s"), (axes[1], "max_uinf", "N.m")):
        for controller in dict.fromkeys(r["controller"] for r in group):
            pts = sorted((r["time_scale"], r[effort], r[ERROR], r["pareto"]) for r in group
                         if r["controller"] == controller and r[effort] is not None and r[effort] > 0)
            if not pts:
                continue
            st = plotting.style(controller)
            ax.plot([p[1] for p in pts], [p[2] for p in pts], marker="o", ms=3, label=plotting.label(controller),
                    **st)
            ring = [p for p in pts if p[3]]
            if ring and effort == EFFORT:
                ax.plot([p[1] for p in ring], [p[2] for p in ring], "o", ms=8, mfc="none", mec=st["color"])
            star = [p for p in pts if math.isclose(p[0], tuned, rel_tol=1e-12)]
            if star:
                ax.plot([star[0][1]], [star[0][2]], "*", ms=13, color=st["color"], mec="k")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("%s [%s]" % (effort, unit))
        ax.set_ylabel("int_avg_error [m.s]")
    axes[0].set_title("%s, %s: error against effort (front ringed)" % (problem, variant))
    axes[1].set_title("error against peak torque")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    plotting.save(fig, path)
    return path
