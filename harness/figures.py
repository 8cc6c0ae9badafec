"""The report's figures: matplotlib (Agg), one PNG per call, drawn in worker processes.

Per problem and variant, all controllers on shared axes: the TCP response
(x, y, |z| against the reference, |e|, the planar path), the torques, both
SMCs' sliding surfaces, the thesis's KPI curves; per problem, KPI bars over
the variants; Monte Carlo box plots. Torques, surfaces and KPI curves come
from envelope.csv (window min / max / mean over every sample, harness.series).
"""

import math

import numpy as np

from . import claims as claims_mod
from . import series, thesis


STYLE = {  # colour-blind-safe (Okabe-Ito) and distinct line styles, so print in grey still reads
    "cv_smc": dict(color="#0072B2", ls="-"),
    "rv_smc": dict(color="#D55E00", ls="--"),
    "sfc": dict(color="#009E73", ls="-."),
    "pid": dict(color="#CC79A7", ls=(0, (1.2, 1.2))),
}
EXTRA_COLORS = ("#E69F00", "#56B4E9", "#000000", "#F0E442", "#999999")
REF_STYLE = dict(color="0.55", lw=3.2, alpha=0.55, solid_capstyle="butt")
KPI_INFO = {  # name: (label, unit, scale to the unit shown)
    "int_avg_error": ("integral of avg. error (|e_x|+|e_y|)/2", "mm.s", 1e3),
    "int_einf": ("integral of ||e||_inf", "mm.s", 1e3),
    "max_uinf": ("peak ||u||_inf", "N.m", 1.0),
    "int_uinf": ("integral of ||u||_inf", "N.m.s", 1.0),
    "settling_time": ("settling time of |z| (2 % band)", "s", 1.0),
    "overshoot_x": ("overshoot in x", "%", 1.0),
    "overshoot_y": ("overshoot in y", "%", 1.0),
    "final_error": ("final |e|", "mm", 1e3),
    "rms_error": ("RMS |e| after settling", "mm", 1e3),
    "chattering": ("chattering: total variation of u per second", "N.m/s", 1.0),
}
BOX_KPIS = ("int_avg_error", "final_error", "max_uinf", "int_uinf", "settling_time")
DPI = 110
PLANE_FROM = 0.5  # the sigma-plane panel shows the second half of a run (after the reaching phase)


def label(controller):
    return thesis.LABELS.get(controller, controller)


def style(controller, index=0):
    if controller in STYLE:
        return dict(STYLE[controller])
    return dict(color=EXTRA_COLORS[index % len(EXTRA_COLORS)], ls=(0, (5, 1, 1, 1, 1, 1)))



# --- figures (run in worker processes) -------------------------------------------------------

def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    plt.rcParams.update({"font.size": 10, "axes.titlesize": 11, "axes.labelsize": 10, "legend.fontsize": 9,
                         "axes.grid": True, "grid.alpha": 0.3, "figure.dpi": DPI, "savefig.dpi": DPI,
                         "axes.spines.top": False, "axes.spines.right": False, "lines.linewidth": 1.4,
                         "axes.titley": 1.0, "axes.titlepad": 5.0})  # fixed title position: no costly auto-placement
    return plt


def _save(fig, path):
    """Save with plain tick labels and few minor ticks on log and symlog axes.

    Matplotlib draws log labels as mathtext and builds a Tick object per minor
    tick, about 2 ms each here: on the report's many log axes those were most
    of a figure's cost, and the minor ticks of a many-decade axis add no reading.
    """
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter, NullLocator

    plain = FuncFormatter(lambda v, _: "%g" % v)
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            scale = axis.get_scale()
            if scale not in ("symlog", "log"):
                continue
            axis.set_major_formatter(plain)
            lo, hi = sorted(axis.get_view_interval())
            if scale == "log" and lo > 0 and math.log10(hi / lo) < 2.2:
                axis.set_minor_locator(LogLocator(subs=(2.0, 5.0)))  # a short log axis: label 2 and 5 too
                axis.set_minor_formatter(plain)
            elif scale == "log" and lo > 0 and math.log10(hi / lo) <= 4:
                axis.set_minor_formatter(NullFormatter())
            else:
                axis.set_minor_locator(NullLocator())
    fig.savefig(path)
    plt.close(fig)


def _env(run):
    """The run's envelope without its last row (the last sample alone, not a window mean)."""
    env = run.envelope
    if not env or len(env["time"]) < 3:
        return env
    return {k: v[:-1] for k, v in env.items()}


def _enveloped(runs):
    """(run, envelope, line style, legend label, time) of each run that has an envelope."""
    for i, r in enumerate(runs):
        env = _env(r)
        if not env or len(env["time"]) < 2:
            continue
        lab = label(r.axes["controller"]) + ("" if r.ok else " (failed)")
        yield r, env, style(r.axes["controller"], i), lab, env["time"]


def _load(job_runs):
    return [series.load_run(path, rid, axes) for rid, axes, path in job_runs]


def _ordered(runs):
    order = {c: i for i, c in enumerate(thesis.CONTROLLERS)}
    return sorted(runs, key=lambda r: (order.get(r.axes["controller"], 99), r.axes["controller"]))


def _legend_runs(runs):
    return [r for r in runs if r.timeseries is not None and len(r.timeseries.get("time", ())) > 1]


MAX_POINTS = 2500


def _thin(ts, max_points=MAX_POINTS):
    """Every k-th row of a time-series dict so at most ~max_points remain (the last row kept)."""
    if ts is None or "time" not in ts or len(ts["time"]) <= max_points:
        return ts
    n = len(ts["time"])
    idx = np.arange(0, n, -(-n // max_points))
    if idx[-1] != n - 1:
        idx = np.append(idx, n - 1)
    return {k: v[idx] for k, v in ts.items()}


def _mark_singular(ax, runs):
    """On the thesis's tracking reference: a line where it comes closest to the outstretched arm."""
    if any((r.scenario or {}).get("reference", {}).get("type") == "thesis_tracking" for r in runs):
        ax.axvline(claims_mod.SINGULAR_T, color="0.25", lw=1.0, ls=(0, (4, 3)), zorder=0)
        ax.text(claims_mod.SINGULAR_T, 0.98, " nearest the\n singular pose", transform=ax.get_xaxis_transform(),
                ha="left", va="top", fontsize=8, color="0.25")


def _failed_note(ax, runs):
    bad = [r for r in runs if not r.ok]
    if bad:
        txt = "\n".join("%s FAILED at t = %s s" % (label(r.axes["controller"]), r.report.get("failed_at"))
                        for r in bad)
        ax.text(0.99, 0.02, txt, transform=ax.transAxes, ha="right", va="bottom", fontsize=8, color="crimson",
                bbox=dict(fc="white", ec="crimson", alpha=0.85))


def fig_response(runs, title, path):
    plt = _plt()
    runs = _ordered(runs)
    fig = plt.figure(figsize=(14.5, 8.0))
    gs = fig.add_gridspec(2, 3, width_ratios=[1, 1, 0.95], left=0.06, right=0.985, bottom=0.07, top=0.9,
                          wspace=0.28, hspace=0.3)
    ax_x, ax_y = fig.add_subplot(gs[0, 0]), fig.add_subplot(gs[1, 0])
    ax_r, ax_e = fig.add_subplot(gs[0, 1]), fig.add_subplot(gs[1, 1])
    ax_p = fig.add_subplot(gs[:, 2])
    for ax in (ax_y, ax_r, ax_e):
        ax.sharex(ax_x)
    ref_done = False
    emin, starts = [], []
    bounds = [math.inf, -math.inf, math.inf, -math.inf]
    for i, r in enumerate(runs):
        ts = _thin(r.timeseries)
        if ts is None or len(ts.get("time", ())) < 2:
            continue
        st = style(r.axes["controller"], i)
        lab = label(r.axes["controller"]) + ("" if r.ok else " (failed)")
        t = ts["time"]
        if not ref_done:
            ax_x.plot(t, ts["x_ref"], **REF_STYLE, label="reference")
            ax_y.plot(t, ts["y_ref"], **REF_STYLE, label="reference")
            rd = np.hypot(ts["x_ref"], ts["y_ref"])
            ax_r.fill_between(t, rd * 0.98, rd * 1.02, color="0.85", lw=0, label="2 % band")
            ax_r.plot(t, rd, **REF_STYLE, label="|z_d|")
            ax_p.plot(ts["x_ref"], ts["y_ref"], **REF_STYLE, label="reference")
            if np.ptp(ts["x_ref"]) < 1e-12 and np.ptp(ts["y_ref"]) < 1e-12:
                ax_p.plot(ts["x_ref"][-1], ts["y_ref"][-1], marker="+", ms=16, mew=2, color="k", ls="none",
                          label="target")
            ref_done = True
        ax_x.plot(t, ts["x"], label=lab, **st)
        ax_y.plot(t, ts["y"], label=lab, **st)
        ax_r.plot(t, np.hypot(ts["x"], ts["y"]), label=lab, **st)
        e = np.hypot(ts["x"] - ts["x_ref"], ts["y"] - ts["y_ref"])
        emin.append(np.min(e[len(e) // 2:]) if len(e) > 2 else e.min())
        ax_e.plot(t, np.maximum(e, 1e-9) * 1e3, label=lab, **st)
        ax_p.plot(ts["x"], ts["y"], label=lab, **dict(st, lw=1.2))
        starts.append((ts["x"][0], ts["y"][0]))
        bounds = [min(bounds[0], ts["x"].min()), max(bounds[1], ts["x"].max()),
                  min(bounds[2], ts["y"].min()), max(bounds[3], ts["y"].max())]
        if not r.ok:
            ax_p.plot(ts["x"][-1], ts["y"][-1], marker="X", ms=9, color=st["color"], ls="none")
    ax_x.set_ylabel("x [m]")
    ax_x.set_title("TCP x(t)")
    ax_y.set_ylabel("y [m]")
    ax_y.set_title("TCP y(t)")
    ax_r.set_ylabel("|z| [m]")
    ax_r.set_title("TCP modulus |z|(t)")
    _mark_singular(ax_e, runs)
    ax_e.set_yscale("log")
    ax_e.set_ylabel("|e| = |p - p_d| [mm]")
    ax_e.set_title("TCP error |e|(t), log scale")
    if emin:
        lo = max(min(emin) * 1e3 / 3, 1e-6)
        ax_e.set_ylim(bottom=lo)
    for ax in (ax_y, ax_e):
        ax.set_xlabel("time t [s]")
    th = np.linspace(0, 2 * np.pi, 400)
    for rad, txt in ((0.3, "reach l1 + l2"), (0.1, "|l1 - l2|")):
        ax_p.plot(rad * np.cos(th), rad * np.sin(th), color="0.6", lw=0.8, ls=":")
    ax_p.plot([], [], color="0.6", lw=0.8, ls=":", label="workspace limits |z| = 0.1, 0.3 m")
    for k, (x0, y0) in enumerate(dict.fromkeys(starts)):
        ax_p.plot(x0, y0, marker="o", ms=8, mfc="none", mec="k", mew=1.5, ls="none",
                  label="start" if k == 0 else None)
    ax_p.plot(0, 0, marker="s", ms=5, color="k", ls="none", label="base joint")
    if math.isfinite(bounds[0]):
        cx, cy = (bounds[0] + bounds[1]) / 2, (bounds[2] + bounds[3]) / 2
        half = max(bounds[1] - bounds[0], bounds[3] - bounds[2]) / 2 * 1.15 + 0.01
        ax_p.set_xlim(cx - half, cx + half)
        ax_p.set_ylim(cy - half, cy + half)
    ax_p.set_aspect("equal", adjustable="box")
    ax_p.set_xlabel("x [m]")
    ax_p.set_ylabel("y [m]")
    ax_p.set_title("planar TCP path (equal scales)")
    ax_p.legend(loc="upper center", bbox_to_anchor=(0.5, -0.11), fontsize=8, ncol=2, framealpha=0.9)
    ax_x.legend(loc="best", fontsize=8, framealpha=0.9)
    _failed_note(ax_e, runs)
    fig.suptitle("%s: TCP response" % title, fontsize=13)
    _save(fig, path)


def _band(ax, t, lo, hi, mean, st, lab, scale=1.0):
    """A min-max band (behind) and its mean line (on top, with a white outline so it stays visible)."""
    import matplotlib.patheffects as pe

    ax.fill_between(t, lo * scale, hi * scale, color=st["color"], alpha=0.16, lw=0, zorder=1)
    ax.plot(t, mean * scale, label=lab, zorder=3, path_effects=[pe.Stroke(linewidth=3.2, foreground="white"),
                                                                pe.Normal()], **st)


def _positive(a):
    """Values for a log axis: zeros (an exact controller's error) become gaps, not a fake floor."""
    a = np.asarray(a, dtype=float)
    return np.where(a > 0, a, np.nan)


def _log_floor(ax, ratio):
    """Keep a log axis within `ratio` of its top (a curve falling to 1e-12 would squash the rest)."""
    lo, hi = ax.get_ylim()
    if hi > 0 and lo < hi * ratio:
        ax.set_ylim(hi * ratio, hi)


def _symlog(ax, data_max, linthresh):
    ax.set_yscale("symlog", linthresh=linthresh, linscale=0.6)
    ax.axhline(0, color="0.3", lw=0.6)


def fig_inputs(runs, title, path):
    plt = _plt()
    runs = _ordered(runs)
    fig, axes = plt.subplots(2, 3, figsize=(14.5, 7.8), gridspec_kw=dict(
        width_ratios=[1.6, 1, 1.3], left=0.06, right=0.99, bottom=0.08, top=0.88, wspace=0.3, hspace=0.32))
    t_end, window = 0.0, None
    for r, env, st, lab, t in _enveloped(runs):
        t_end = max(t_end, float(t[-1]))
        window = float(t[1] - t[0])
        for row, j in enumerate(("tau1", "tau2")):
            for col in range(2):
                axes[row, col].plot(t, env[j + "_mean"], label=lab, **st)
            ptp = np.maximum(env[j + "_max"] - env[j + "_min"], 1e-6)
            axes[row, 2].plot(t[:-1], ptp[:-1], label=lab, **st)
    zoom = 0.1 * t_end if t_end else 0.1
    for row, j in enumerate(("1", "2")):
        for col in range(2):
            _symlog(axes[row, col], None, 1.0)
            axes[row, col].set_ylabel("tau%s [N.m] (symlog: linear for |tau| < 1)" % j)
        axes[row, 0].set_title("joint %s torque tau%s: mean over each %.2g ms window" % (j, j, 1e3 * (window or 0)))
        axes[row, 1].set_title("the same, first %.2g s" % zoom)
        axes[row, 1].set_xlim(0, zoom)
        axes[row, 2].set_yscale("log")
        axes[row, 2].set_ylim(bottom=1e-3)
        axes[row, 2].set_title("chattering: peak-to-peak of tau%s per window" % j)
        axes[row, 2].set_ylabel("peak-to-peak tau%s [N.m], log" % j)
    for ax in axes[1]:
        ax.set_xlabel("time t [s]")
    axes[0, 0].legend(loc="best", fontsize=8, ncol=2, framealpha=0.9)
    fig.suptitle("%s: control inputs (window statistics over every 0.1 ms sample: a decimated "
                 "sliding-mode torque would hide its chattering)" % title, fontsize=12)
    _failed_note(axes[1, 0], runs)
    _save(fig, path)


def fig_surfaces(runs, title, path):
    plt = _plt()
    smc = [r for r in _ordered(runs) if r.envelope and "smod_mean" in r.envelope]
    fig, axes = plt.subplots(1, 4, figsize=(15.5, 5.0), gridspec_kw=dict(
        left=0.05, right=0.99, bottom=0.11, top=0.8, wspace=0.32, width_ratios=[1, 1, 1, 0.8]))
    ax_plane = axes[3]
    axes = axes[:3]
    for ax in axes[1:]:
        ax.sharex(axes[0])
    lam = {}
    for i, r in enumerate(smc):
        env = _env(r)
        st = style(r.axes["controller"], i)
        c = r.axes["controller"]
        ctrl = (r.scenario or {}).get("controller", {})
        lam[c] = ctrl.get("lam")
        joint = ctrl.get("space") == "joint"
        lab = "%s (lambda = %s s)%s" % (label(c), ctrl.get("lam", "?"), ", joint space [rad]" if joint else "")
        t = env["time"]
        _band(axes[0], t, env["sigx_min"], env["sigx_max"], env["sigx_mean"], st, lab, 1e3)
        _band(axes[1], t, env["sigy_min"], env["sigy_max"], env["sigy_mean"], st, lab, 1e3)
        _band(axes[2], t, np.maximum(env["smod_min"], 1e-9), np.maximum(env["smod_max"], 1e-9),
              np.maximum(env["smod_mean"], 1e-9), st, lab, 1e3)
        ts = r.timeseries
        cols = next(((cx, cy) for cx, cy in series.SIGMA_COLUMNS if ts is not None and cx in ts), None)
        if cols is not None and len(ts["time"]) > 4:
            steady = ts["time"] >= ts["time"][0] + PLANE_FROM * (ts["time"][-1] - ts["time"][0])
            ax_plane.plot(ts[cols[0]][steady] * 1e3, ts[cols[1]][steady] * 1e3, ls="none", marker=".",
                          ms=2.5, alpha=0.5, color=st["color"], label=label(c))
    for ax in axes[:2]:
        _symlog(ax, None, 0.1)
    axes[0].set_title("sigma, x component\n(CV-SMC: Re sigma, RV-SMC: sigma_1)")
    axes[1].set_title("sigma, y component\n(CV-SMC: Im sigma, RV-SMC: sigma_2)")
    axes[2].set_title("modulus |sigma|, log scale")
    axes[0].set_ylabel("sigma_x [mm], symlog (linear within +-0.1 mm)")
    axes[1].set_ylabel("sigma_y [mm], symlog")
    axes[2].set_ylabel("|sigma| [mm]")
    axes[2].set_yscale("log")
    for ax in axes:
        ax.set_xlabel("time t [s]")
    ax_plane.set_aspect("equal", adjustable="datalim")
    ax_plane.axhline(0, color="0.3", lw=0.6)
    ax_plane.axvline(0, color="0.3", lw=0.6)
    ax_plane.set_xlabel("sigma_x [mm]")
    ax_plane.set_ylabel("sigma_y [mm]")
    ax_plane.set_title("sigma plane, last %d %% of the run\n(stored samples)" % round(100 * (1 - PLANE_FROM)))
    if smc:
        axes[2].legend(loc="upper right", fontsize=8, framealpha=0.9)
        ax_plane.legend(loc="upper right", fontsize=8, markerscale=4, framealpha=0.9)
    else:
        axes[1].text(0.5, 0.5, "no sliding-mode controller in this group", transform=axes[1].transAxes,
                     ha="center")
    fig.suptitle("%s: sliding surfaces sigma = e + lambda de/dt of both SMCs (line: window mean; "
                 "band: min to max within each window, every 0.1 ms sample)" % title, fontsize=12)
    _save(fig, path)


def fig_kpi_curves(runs, title, path):
    plt = _plt()
    runs = _ordered(runs)
    fig, axes = plt.subplots(2, 2, figsize=(14.5, 8.0), sharex=True, gridspec_kw=dict(
        left=0.06, right=0.99, bottom=0.07, top=0.9, wspace=0.18, hspace=0.25))
    for r, env, st, lab, t in _enveloped(runs):
        axes[0, 0].plot(t, _positive(env["eavg_mean"]) * 1e3, label=lab, **st)
        axes[0, 1].plot(t[1:], env["cum_eavg"][1:] * 1e3, label=lab, **st)
        axes[1, 0].fill_between(t, np.maximum(env["uinf_mean"], 1e-6), np.maximum(env["uinf_max"], 1e-6),
                                color=st["color"], alpha=0.18, lw=0)
        axes[1, 0].plot(t, np.maximum(env["uinf_mean"], 1e-6), label=lab, **st)
        axes[1, 1].plot(t[1:], np.maximum(env["cum_uinf"][1:], 1e-9), label=lab, **st)
    _mark_singular(axes[0, 0], runs)
    axes[0, 0].set_title("average error (|e_x| + |e_y|)/2, window mean")
    axes[0, 0].set_ylabel("average error [mm], log")
    axes[0, 1].set_title("its running integral (area; last value = KPI int_avg_error)")
    axes[0, 1].set_ylabel("integral of avg. error [mm.s]")
    axes[1, 0].set_title("||u||_inf = max(|tau1|, |tau2|): window mean (line), up to window max (shaded)")
    axes[1, 0].set_ylabel("||u||_inf [N.m], log")
    axes[1, 1].set_title("its running integral (area; last value = KPI int_uinf)")
    axes[1, 1].set_ylabel("integral of ||u||_inf [N.m.s], log")
    for ax in (axes[0, 0], axes[1, 0], axes[1, 1]):
        ax.set_yscale("log")
        _log_floor(ax, 1e-7)
    for ax in axes[1]:
        ax.set_xlabel("time t [s]")
    axes[0, 1].legend(loc="upper left", fontsize=8, framealpha=0.9)
    fig.suptitle("%s: the thesis's KPIs over time (from every 0.1 ms sample)" % title, fontsize=12)
    _save(fig, path)


def _bar_axes(ax, values, groups, controllers, log):
    n = len(controllers)
    width = 0.8 / max(n, 1)
    for j, c in enumerate(controllers):
        st = style(c, j)
        xs, hs, fails = [], [], []
        for g, key in enumerate(groups):
            v = values.get((key, c))
            x = g - 0.4 + width * (j + 0.5)
            if v == "failed":
                fails.append(x)
            elif v is not None and (v > 0 or not log):
                xs.append(x)
                hs.append(v)
        ax.bar(xs, hs, width=width * 0.95, color=st["color"], label=label(c), edgecolor="k", lw=0.4)
        for x in fails:
            ax.text(x, 0.02, "failed", rotation=90, transform=ax.get_xaxis_transform(), ha="center",
                    va="bottom", fontsize=7, color="crimson")
    ax.set_xticks(range(len(groups)))
    ax.set_xticklabels(groups)
    if log:
        ax.set_yscale("log")


def fig_overview(rows, problem, variants, controllers, path):
    plt = _plt()
    names = ("int_avg_error", "int_uinf", "max_uinf", "final_error")
    fig, axes = plt.subplots(2, 2, figsize=(14.5, 7.8), gridspec_kw=dict(
        left=0.06, right=0.99, bottom=0.05, top=0.88, wspace=0.18, hspace=0.3))
    for ax, k in zip(axes.flat, names):
        lab, unit, scale = KPI_INFO[k]
        values = {}
        for row in rows:
            if row["problem"] != problem:
                continue
            key = (row["variant"], row["controller"])
            if row["status"] != "ok":
                values[key] = "failed"
            elif row[k] is not None:
                values[key] = row[k] * scale
        _bar_axes(ax, values, variants, controllers, log=True)
        ax.set_title(lab)
        ax.set_ylabel("%s [%s], log" % (k, unit))
    handles, labels_ = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels_, loc="upper center", bbox_to_anchor=(0.5, 0.955), ncol=len(controllers), fontsize=9)
    fig.suptitle("%s: KPIs of every controller and variant (log scales)" % problem, fontsize=13, y=0.995)
    _save(fig, path)


def fig_box(rows, title, controllers, path, group_filter):
    plt = _plt()
    names = [k for k in BOX_KPIS]
    fig, axes = plt.subplots(1, len(names), figsize=(3.0 * len(names), 4.8), gridspec_kw=dict(
        left=0.05, right=0.99, bottom=0.16, top=0.84, wspace=0.45))
    for ax, k in zip(axes, names):
        lab, unit, scale = KPI_INFO[k]
        data, labs, cols = [], [], []
        for j, c in enumerate(controllers):
            vals = [row[k] * scale for row in rows if group_filter(row) and row["controller"] == c
                    and row["status"] == "ok" and row[k] is not None]
            data.append(vals if vals else [np.nan])
            labs.append("%s\n(n=%d)" % (label(c), len(vals)))
            cols.append(style(c, j)["color"])
        bp = ax.boxplot(data, whis=(5, 95), showfliers=True, patch_artist=True, widths=0.6,
                        medianprops=dict(color="k", lw=1.5), flierprops=dict(marker=".", ms=4))
        for patch, col in zip(bp["boxes"], cols):
            patch.set_facecolor(col)
            patch.set_alpha(0.55)
        ax.set_xticks(range(1, len(labs) + 1))
        ax.set_xticklabels(labs, fontsize=8)
        flat = [v for d in data for v in d if np.isfinite(v) and v > 0]
        if flat and max(flat) / min(flat) > 20:
            ax.set_yscale("log")
            ax.set_ylabel("[%s], log" % unit)
        else:
            ax.set_ylabel("[%s]" % unit)
        ax.set_title(lab, fontsize=9)
    fig.suptitle("%s: Monte Carlo spread (box: 25-75 %%, line: median, whiskers: 5-95 %%)" % title,
                 fontsize=12)
    _save(fig, path)


def render(job):
    """Draw one figure job (a dict from the report's plan); returns its path."""
    kind = job["kind"]
    if kind in ("response", "inputs", "surfaces", "kpis"):
        runs = _load(job["runs"])
        {"response": fig_response, "inputs": fig_inputs, "surfaces": fig_surfaces,
         "kpis": fig_kpi_curves}[kind](runs, job["title"], job["path"])
    elif kind == "overview":
        fig_overview(job["rows"], job["problem"], job["variants"], job["controllers"], job["path"])
    elif kind == "box":
        keys = job["match"]
        fig_box(job["rows"], job["title"], job["controllers"], job["path"],
                lambda row: all(row.get(a) == v for a, v in keys.items()))
    return job["path"]
