"""The report's figures of KPI values: per problem, bars of the KPIs over its variants and controllers;
per group, Monte Carlo box plots; and a tuning's settling time against time scale (harness.studies.tune).
The report's figures return the PNG's path, or None when there is no value to draw.
"""

import math

import numpy as np

from ..core.kpis import finite
from .plotting import BOX_KPIS, KPI_INFO, NO_DATA, label, log_y, no_data, pyplot, save, style


def _bar_axes(ax, values, groups, controllers, log):
    """Bars of values {(group, controller): number or text}; a text (a run's status, "no data") or a
    value a log axis cannot show (<= 0) is written where its bar would stand. Returns the bar heights."""
    n = len(controllers)
    width = 0.8 / max(n, 1)
    heights = []
    for j, c in enumerate(controllers):
        st = style(c, j)
        xs, hs, notes = [], [], []
        for g, key in enumerate(groups):
            v = values.get((key, c))
            x = g - 0.4 + width * (j + 0.5)
            if isinstance(v, str):
                notes.append((x, v, "crimson"))
            elif v is not None and (v > 0 or not log):
                xs.append(x)
                hs.append(v)
            elif v is not None:
                notes.append((x, "%g" % v, "0.35"))   # 0 on a log scale: no bar, say its value
            elif (key, c) in values:
                notes.append((x, NO_DATA, "0.35"))
        ax.bar(xs, hs, width=width * 0.95, color=st["color"], label=label(c), edgecolor="k", lw=0.4)
        heights += hs
        for x, text, colour in notes:
            ax.text(x, 0.02, text, rotation=90, transform=ax.get_xaxis_transform(), ha="center",
                    va="bottom", fontsize=7, color=colour)
    ax.set_xticks(range(len(groups)))
    ax.set_xticklabels(groups)
    ax.set_xlim(-0.5, len(groups) - 0.5)  # every group, also one whose runs have no bar
    if log:
        log_y(ax, [heights])
    return heights


OVERVIEW_KPIS = ("int_avg_error", "int_uinf", "max_uinf", "final_error")


def _overview_values(rows, problem, k):
    """{(variant, controller): KPI k in its display unit, None (no finite value) or the status of a run
    that is not ok} over the summary rows of one problem."""
    scale = KPI_INFO[k][2]
    values = {}
    for row in rows:
        if row["problem"] != problem:
            continue
        key = (row["variant"], row["controller"])
        v = finite(row.get(k))
        values[key] = row["status"] if row["status"] != "ok" else (None if v is None else v * scale)
    return values


def fig_overview(rows, problem, variants, controllers, path):
    """KPI bars (log) per variant and controller; None if no KPI of the problem has a positive value."""
    panels = {k: _overview_values(rows, problem, k) for k in OVERVIEW_KPIS}
    if not any(isinstance(v, float) and v > 0 for vals in panels.values() for v in vals.values()):
        return None
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(14.5, 7.8), gridspec_kw=dict(
        left=0.06, right=0.99, bottom=0.05, top=0.88, wspace=0.18, hspace=0.3))
    for ax, k in zip(axes.flat, OVERVIEW_KPIS):
        lab, unit, scale = KPI_INFO[k]
        _bar_axes(ax, panels[k], variants, controllers, log=True)
        ax.set_title(lab)
        ax.set_ylabel("%s [%s], log" % (k, unit))
    from matplotlib.patches import Patch

    # handles of their own: a controller without any bar would get matplotlib's default colour
    handles = [Patch(facecolor=style(c, j)["color"], edgecolor="k", lw=0.4) for j, c in enumerate(controllers)]
    labels_ = [label(c) for c in controllers]
    fig.legend(handles, labels_, loc="upper center", bbox_to_anchor=(0.5, 0.955), ncol=len(controllers), fontsize=9)
    fig.suptitle("%s: KPIs of every controller and variant (log scales)" % problem, fontsize=13, y=0.995)
    save(fig, path)
    return path


def _box_values(rows, k, controller, group_filter):
    """KPI k [display unit] of the ok runs of one controller in the group, finite values only."""
    scale = KPI_INFO[k][2]
    vals = [finite(row.get(k)) for row in rows if group_filter(row) and row["controller"] == controller
            and row["status"] == "ok"]
    return [v * scale for v in vals if v is not None]


def fig_box(rows, title, controllers, path, group_filter):
    """Monte Carlo box plots of BOX_KPIS per controller; None if no ok run of the group has a KPI value."""
    data = {k: [_box_values(rows, k, c, group_filter) for c in controllers] for k in BOX_KPIS}
    if not any(v for per_c in data.values() for v in per_c):
        return None
    plt = pyplot()
    fig, axes = plt.subplots(1, len(BOX_KPIS), figsize=(3.0 * len(BOX_KPIS), 4.8), gridspec_kw=dict(
        left=0.05, right=0.99, bottom=0.16, top=0.84, wspace=0.45))
    for ax, k in zip(axes, BOX_KPIS):
        lab, unit, scale = KPI_INFO[k]
        labs = ["%s\n(n=%d)" % (label(c), len(v)) for c, v in zip(controllers, data[k])]
        cols = [style(c, j)["color"] for j, c in enumerate(controllers)]
        bp = ax.boxplot([v if v else [np.nan] for v in data[k]], whis=(5, 95), showfliers=True,
                        patch_artist=True, widths=0.6, medianprops=dict(color="k", lw=1.5),
                        flierprops=dict(marker=".", ms=4))
        for patch, col in zip(bp["boxes"], cols):
            patch.set_facecolor(col)
            patch.set_alpha(0.55)
        ax.set_xticks(range(1, len(labs) + 1))
        ax.set_xticklabels(labs, fontsize=8)
        flat = [v for d in data[k] for v in d]
        if not flat:
            no_data(ax)
        # log only when every value is positive: a zero on a log axis would vanish unseen
        if flat and min(flat) > 0 and max(flat) / min(flat) > 20:
            ax.set_yscale("log")
            ax.set_ylabel("[%s], log" % unit)
        else:
            ax.set_ylabel("[%s]" % unit)
        ax.set_title(lab, fontsize=9)
    fig.suptitle("%s: Monte Carlo spread (box: 25-75 %%, line: median, whiskers: 5-95 %%)" % title,
                 fontsize=12)
    save(fig, path)
    return path


def fig_tune(path, searches, entries):
    """A tuning (harness.studies.tune): settling time against time scale, one panel per controller, the
    target band shaded, the tuned point starred."""
    from ..studies.tune import STARTS, TOLERANCE

    plt = pyplot()
    fig, axes = plt.subplots(1, len(searches), figsize=(3.6 * len(searches), 3.3), squeeze=False)
    for ax, s in zip(axes[0], searches):
        target = s.target
        ax.axhspan(target * (1 - TOLERANCE), target * (1 + TOLERANCE), color="0.85", label="target +- 2 %")
        ax.axhline(target, color="0.5", lw=0.8)
        for start, marker in zip(STARTS, "ox"):
            pts = [(a, ev.settling(start)) for a, ev in sorted(s.evaluations.items())]
            ok = [(a, t) for a, t in pts if t is not None and t != math.inf]
            if ok:
                ax.plot(*zip(*ok), marker=marker, ls="-" if start == "ideal" else "--", lw=0.8, ms=4,
                        color=style(s.controller)["color"], label="start %s" % start)
            bad = [a for a, t in pts if t is None]
            if bad:
                ax.plot(bad, [target] * len(bad), "k^", ms=5, label="failed run" if start == "ideal" else None)
        e = entries[(s.problem, s.controller)]
        if e.get("time_scale"):
            ax.plot([e["time_scale"]], [e["settling_time"] if e["settling_time"] != math.inf else target],
                    "*", ms=12, color="gold", mec="k", label="tuned (%s)" % e["status"].split(":")[0])
        ax.set_xscale("log")
        ax.set_xlabel("time scale a")
        ax.set_title("%s, %s" % (label(s.controller), s.problem))
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].set_ylabel("settling time of |z| [s]")
    axes[0][-1].legend(fontsize=7)
    fig.tight_layout()
    save(fig, path)
