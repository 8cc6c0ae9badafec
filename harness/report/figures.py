"""The report's figures: matplotlib (Agg), one PNG per call, drawn in worker processes.

Per problem and variant, all controllers on shared axes: the TCP response
(x, y, |z| against the reference, |e|, the planar path), the torques, both
SMCs' sliding surfaces, the thesis's KPI curves; per problem, KPI bars over
the variants; Monte Carlo box plots. Torques, surfaces and KPI curves come
from envelope.csv (window min / max / mean over every sample, harness.core.series).

Every figure draws what data there is and no more: a run without a time
series (it failed or errored before its first step) is left out, a value
that is not finite is a gap, and a log axis without a positive value says
"no data" instead of being drawn. A figure with nothing to draw is not
written: its function returns None (else the PNG's path), and the report
says which figures it left out and why.
"""

import math

import numpy as np

from . import claims as claims_mod
from ..core import series, thesis
from ..core.kpis import finite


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

def pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    plt.rcParams.update({"font.size": 10, "axes.titlesize": 11, "axes.labelsize": 10, "legend.fontsize": 9,
                         "axes.grid": True, "grid.alpha": 0.3, "figure.dpi": DPI, "savefig.dpi": DPI,
                         "axes.spines.top": False, "axes.spines.right": False, "lines.linewidth": 1.4,
                         "axes.titley": 1.0, "axes.titlepad": 5.0})  # fixed title position: no costly auto-placement
    return plt


def save(fig, path):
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


NO_DATA = "no data"


def _clean(table):
    """A copy of a column table with NaN for every non-finite value: matplotlib draws NaN as a gap,
    but an inf (an overflowed state) would stretch an axis to infinity."""
    return {k: np.where(np.isfinite(v), v, np.nan) for k, v in
            ((k, np.asarray(v, dtype=float)) for k, v in table.items())}


def _usable(table, columns, rows=2):
    """Whether a column table has these columns and at least `rows` rows with a finite time."""
    if not table or any(c not in table for c in ("time",) + tuple(columns)):
        return False
    return int(np.isfinite(np.asarray(table["time"], dtype=float)).sum()) >= rows


def _env(run, *columns):
    """The run's envelope (non-finite values as NaN) without its last row (the last sample alone,
    not a window mean); None unless it has two rows and the given columns."""
    env = run.envelope
    if not _usable(env, columns):
        return None
    env = _clean(env)
    if len(env["time"]) < 3:
        return env
    return {k: v[:-1] for k, v in env.items()}


def _status_note(run):
    """'' for an ok run, else ' (status)' as saved: failed, error, ..."""
    return "" if run.ok else " (%s)" % run.status


def _enveloped(runs, *columns):
    """(run, envelope, line style, legend label, time) of each run whose envelope has these columns."""
    for i, r in enumerate(runs):
        env = _env(r, *columns)
        if env is None:
            continue
        lab = label(r.axes["controller"]) + _status_note(r)
        yield r, env, style(r.axes["controller"], i), lab, env["time"]


def _any_positive(arrays):
    """Whether any of the arrays holds a finite value > 0 (a log axis needs one)."""
    return any(np.any(np.isfinite(a) & (a > 0)) for a in (np.asarray(a, dtype=float) for a in arrays))


def _no_data(ax, text=NO_DATA):
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", fontsize=11, color="0.35",
            bbox=dict(fc="white", ec="0.6", alpha=0.9))


def _log_y(ax, arrays):
    """Log-scale ax's y axis if the arrays drawn on it have a positive finite value; else keep it linear
    and say "no data" on it (matplotlib cannot place log ticks without one). Returns whether it is log."""
    if _any_positive(arrays):
        ax.set_yscale("log")
        return True
    _no_data(ax, "no data (no positive value for a log scale)")
    return False


def _finite_range(*arrays):
    """(min, max) over the finite values of the arrays; None if there is none."""
    vals = np.concatenate([np.asarray(a, dtype=float).ravel() for a in arrays]) if arrays else np.zeros(0)
    vals = vals[np.isfinite(vals)]
    return (float(vals.min()), float(vals.max())) if vals.size else None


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
    if ts is None or "time" not in ts:
        return ts
    ts = _clean(ts)
    if len(ts["time"]) <= max_points:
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
    """A box listing the runs that are not ok, with their status as saved and when they failed."""
    bad = [r for r in runs if not r.ok]
    if bad:
        txt = "\n".join("%s %s%s" % (label(r.axes["controller"]), r.status.upper(),
                                     "" if finite(r.report.get("failed_at")) is None
                                     else " at t = %.4g s" % finite(r.report.get("failed_at")))
                        for r in bad)
        ax.text(0.99, 0.02, txt, transform=ax.transAxes, ha="right", va="bottom", fontsize=8, color="crimson",
                bbox=dict(fc="white", ec="crimson", alpha=0.85))


TS_COLUMNS = ("x", "y", "x_ref", "y_ref")


def _responses(runs):
    """(index, run, thinned time series) of each run with at least two rows of TCP position and reference."""
    for i, r in enumerate(runs):
        ts = r.timeseries
        if _usable(ts, TS_COLUMNS):
            yield i, r, _thin(ts)


def _last_finite(x, y):
    """The last point [m] where both coordinates are finite; None if none."""
    ok = np.flatnonzero(np.isfinite(x) & np.isfinite(y))
    return None if not ok.size else (x[ok[-1]], y[ok[-1]])


def fig_response(runs, title, path):
    """TCP x, y, |z| against the reference, |e| (log) and the planar path; None if no run has a time series."""
    runs = _ordered(runs)
    drawn = list(_responses(runs))
    if not drawn:
        return None
    plt = pyplot()
    fig = plt.figure(figsize=(14.5, 8.0))
    gs = fig.add_gridspec(2, 3, width_ratios=[1, 1, 0.95], left=0.06, right=0.985, bottom=0.07, top=0.9,
                          wspace=0.28, hspace=0.3)
    ax_x, ax_y = fig.add_subplot(gs[0, 0]), fig.add_subplot(gs[1, 0])
    ax_r, ax_e = fig.add_subplot(gs[0, 1]), fig.add_subplot(gs[1, 1])
    ax_p = fig.add_subplot(gs[:, 2])
    for ax in (ax_y, ax_r, ax_e):
        ax.sharex(ax_x)
    ref_done = False
    emin, starts, errors, paths = [], [], [], []
    for i, r, ts in drawn:
        st = style(r.axes["controller"], i)
        lab = label(r.axes["controller"]) + _status_note(r)
        t = ts["time"]
        if not ref_done:
            ax_x.plot(t, ts["x_ref"], **REF_STYLE, label="reference")
            ax_y.plot(t, ts["y_ref"], **REF_STYLE, label="reference")
            rd = np.hypot(ts["x_ref"], ts["y_ref"])
            ax_r.fill_between(t, rd * 0.98, rd * 1.02, color="0.85", lw=0, label="2 % band")
            ax_r.plot(t, rd, **REF_STYLE, label="|z_d|")
            ax_p.plot(ts["x_ref"], ts["y_ref"], **REF_STYLE, label="reference")
            target = _last_finite(ts["x_ref"], ts["y_ref"])
            if target is not None and np.nanmax(ts["x_ref"]) - np.nanmin(ts["x_ref"]) < 1e-12 \
                    and np.nanmax(ts["y_ref"]) - np.nanmin(ts["y_ref"]) < 1e-12:
                ax_p.plot(*target, marker="+", ms=16, mew=2, color="k", ls="none", label="target")
            ref_done = True
        ax_x.plot(t, ts["x"], label=lab, **st)
        ax_y.plot(t, ts["y"], label=lab, **st)
        ax_r.plot(t, np.hypot(ts["x"], ts["y"]), label=lab, **st)
        e = np.hypot(ts["x"] - ts["x_ref"], ts["y"] - ts["y_ref"])
        steady = _finite_range(e[len(e) // 2:] if len(e) > 2 else e)
        if steady is not None:
            emin.append(steady[0])
        errors.append(np.maximum(e, 1e-9) * 1e3)  # NaN stays NaN: a gap, not the floor
        ax_e.plot(t, errors[-1], label=lab, **st)
        ax_p.plot(ts["x"], ts["y"], label=lab, **dict(st, lw=1.2))
        paths += [ts["x"], ts["y"]]
        start = _last_finite(ts["x"][:1], ts["y"][:1])
        if start is not None:
            starts.append(start)
        end = _last_finite(ts["x"], ts["y"])
        if not r.ok and end is not None:
            ax_p.plot(*end, marker="X", ms=9, color=st["color"], ls="none")
    ax_x.set_ylabel("x [m]")
    ax_x.set_title("TCP x(t)")
    ax_y.set_ylabel("y [m]")
    ax_y.set_title("TCP y(t)")
    ax_r.set_ylabel("|z| [m]")
    ax_r.set_title("TCP modulus |z|(t)")
    _mark_singular(ax_e, runs)
    if _log_y(ax_e, errors) and emin:
        ax_e.set_ylim(bottom=max(min(emin) * 1e3 / 3, 1e-6))
    ax_e.set_ylabel("|e| = |p - p_d| [mm]")
    ax_e.set_title("TCP error |e|(t), log scale")
    for ax in (ax_y, ax_e):
        ax.set_xlabel("time t [s]")
    _planar_frame(ax_p, starts, _finite_range(*paths[0::2]), _finite_range(*paths[1::2]))
    ax_x.legend(loc="best", fontsize=8, framealpha=0.9)
    _failed_note(ax_e, runs)
    fig.suptitle("%s: TCP response" % title, fontsize=13)
    save(fig, path)
    return path


def _planar_frame(ax_p, starts, xr, yr):
    """The planar panel's workspace circles, start markers and equal-scale limits around the paths [m]."""
    th = np.linspace(0, 2 * np.pi, 400)
    for rad in (0.3, 0.1):
        ax_p.plot(rad * np.cos(th), rad * np.sin(th), color="0.6", lw=0.8, ls=":")
    ax_p.plot([], [], color="0.6", lw=0.8, ls=":", label="workspace limits |z| = 0.1, 0.3 m")
    for k, (x0, y0) in enumerate(dict.fromkeys(starts)):
        ax_p.plot(x0, y0, marker="o", ms=8, mfc="none", mec="k", mew=1.5, ls="none",
                  label="start" if k == 0 else None)
    ax_p.plot(0, 0, marker="s", ms=5, color="k", ls="none", label="base joint")
    if xr is not None and yr is not None:
        cx, cy = (xr[0] + xr[1]) / 2, (yr[0] + yr[1]) / 2
        half = max(xr[1] - xr[0], yr[1] - yr[0]) / 2 * 1.15 + 0.01
        ax_p.set_xlim(cx - half, cx + half)
        ax_p.set_ylim(cy - half, cy + half)
    ax_p.set_aspect("equal", adjustable="box")
    ax_p.set_xlabel("x [m]")
    ax_p.set_ylabel("y [m]")
    ax_p.set_title("planar TCP path (equal scales)")
    ax_p.legend(loc="upper center", bbox_to_anchor=(0.5, -0.11), fontsize=8, ncol=2, framealpha=0.9)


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


INPUT_COLUMNS = tuple("tau%d_%s" % (j, s) for j in (1, 2) for s in ("min", "max", "mean"))


def fig_inputs(runs, title, path):
    """Torques from the envelope: window means, a zoom, and peak-to-peak per window; None without an envelope."""
    runs = _ordered(runs)
    drawn = list(_enveloped(runs, *INPUT_COLUMNS))
    if not drawn:
        return None
    plt = pyplot()
    fig, axes = plt.subplots(2, 3, figsize=(14.5, 7.8), gridspec_kw=dict(
        width_ratios=[1.6, 1, 1.3], left=0.06, right=0.99, bottom=0.08, top=0.88, wspace=0.3, hspace=0.32))
    t_end, window, ptps = 0.0, None, ([], [])
    for r, env, st, lab, t in drawn:
        t_end = max(t_end, (_finite_range(t) or (0.0, 0.0))[1])
        window = finite(t[1] - t[0]) or window
        for row, j in enumerate(("tau1", "tau2")):
            for col in range(2):
                axes[row, col].plot(t, env[j + "_mean"], label=lab, **st)
            ptp = np.maximum(env[j + "_max"] - env[j + "_min"], 1e-6)
            axes[row, 2].plot(t[:-1], ptp[:-1], label=lab, **st)
            ptps[row].append(ptp[:-1])
    zoom = 0.1 * t_end if t_end else 0.1
    for row, j in enumerate(("1", "2")):
        for col in range(2):
            _symlog(axes[row, col], None, 1.0)
            axes[row, col].set_ylabel("tau%s [N.m] (symlog: linear for |tau| < 1)" % j)
        axes[row, 0].set_title("joint %s torque tau%s: mean over each %.2g ms window" % (j, j, 1e3 * (window or 0)))
        axes[row, 1].set_title("the same, first %.2g s" % zoom)
        axes[row, 1].set_xlim(0, zoom)
        top = _finite_range(*ptps[row])
        if _log_y(axes[row, 2], ptps[row]) and top is not None and top[1] > 1e-3:
            axes[row, 2].set_ylim(bottom=1e-3)  # below 1 mN.m peak-to-peak is no chattering worth a decade
        axes[row, 2].set_title("chattering: peak-to-peak of tau%s per window" % j)
        axes[row, 2].set_ylabel("peak-to-peak tau%s [N.m], log" % j)
    for ax in axes[1]:
        ax.set_xlabel("time t [s]")
    axes[0, 0].legend(loc="best", fontsize=8, ncol=2, framealpha=0.9)
    fig.suptitle("%s: control inputs (window statistics over every 0.1 ms sample: a decimated "
                 "sliding-mode torque would hide its chattering)" % title, fontsize=12)
    _failed_note(axes[1, 0], runs)
    save(fig, path)
    return path


SURFACE_COLUMNS = tuple("%s_%s" % (c, s) for c in ("sigx", "sigy", "smod") for s in ("min", "max", "mean"))


def fig_surfaces(runs, title, path):
    """Both SMCs' sliding surfaces from the envelope and the sigma plane; None if no run has them."""
    smc = [r for r in _ordered(runs) if _env(r, *SURFACE_COLUMNS) is not None]
    if not smc:
        return None
    plt = pyplot()
    fig, axes = plt.subplots(1, 4, figsize=(15.5, 5.0), gridspec_kw=dict(
        left=0.05, right=0.99, bottom=0.11, top=0.8, wspace=0.32, width_ratios=[1, 1, 1, 0.8]))
    ax_plane = axes[3]
    axes = axes[:3]
    for ax in axes[1:]:
        ax.sharex(axes[0])
    mods, plane = [], False
    for i, r in enumerate(smc):
        env = _env(r, *SURFACE_COLUMNS)
        st = style(r.axes["controller"], i)
        c = r.axes["controller"]
        ctrl = (r.scenario or {}).get("controller", {})
        joint = ctrl.get("space") == "joint"
        lab = "%s (lambda = %s s)%s%s" % (label(c), ctrl.get("lam", "?"), ", joint space [rad]" if joint else "",
                                          _status_note(r))
        t = env["time"]
        _band(axes[0], t, env["sigx_min"], env["sigx_max"], env["sigx_mean"], st, lab, 1e3)
        _band(axes[1], t, env["sigy_min"], env["sigy_max"], env["sigy_mean"], st, lab, 1e3)
        _band(axes[2], t, np.maximum(env["smod_min"], 1e-9), np.maximum(env["smod_max"], 1e-9),
              np.maximum(env["smod_mean"], 1e-9), st, lab, 1e3)
        mods.append(np.maximum(env["smod_max"], 1e-9))
        ts = r.timeseries
        cols = next(((cx, cy) for cx, cy in series.SIGMA_COLUMNS if ts is not None and cx in ts and cy in ts),
                    None)
        if cols is not None and _usable(ts, cols, rows=5):
            ts = _clean(ts)
            steady = ts["time"] >= np.nanmin(ts["time"]) + PLANE_FROM * (np.nanmax(ts["time"]) -
                                                                         np.nanmin(ts["time"]))
            ax_plane.plot(ts[cols[0]][steady] * 1e3, ts[cols[1]][steady] * 1e3, ls="none", marker=".",
                          ms=2.5, alpha=0.5, color=st["color"], label=label(c))
            plane = True
    for ax in axes[:2]:
        _symlog(ax, None, 0.1)
    axes[0].set_title("sigma, x component\n(CV-SMC: Re sigma, RV-SMC: sigma_1)")
    axes[1].set_title("sigma, y component\n(CV-SMC: Im sigma, RV-SMC: sigma_2)")
    axes[2].set_title("modulus |sigma|, log scale")
    axes[0].set_ylabel("sigma_x [mm], symlog (linear within +-0.1 mm)")
    axes[1].set_ylabel("sigma_y [mm], symlog")
    axes[2].set_ylabel("|sigma| [mm]")
    _log_y(axes[2], mods)
    for ax in axes:
        ax.set_xlabel("time t [s]")
    ax_plane.set_aspect("equal", adjustable="datalim")
    ax_plane.axhline(0, color="0.3", lw=0.6)
    ax_plane.axvline(0, color="0.3", lw=0.6)
    ax_plane.set_xlabel("sigma_x [mm]")
    ax_plane.set_ylabel("sigma_y [mm]")
    ax_plane.set_title("sigma plane, last %d %% of the run\n(stored samples)" % round(100 * (1 - PLANE_FROM)))
    axes[2].legend(loc="upper right", fontsize=8, framealpha=0.9)
    if plane:
        ax_plane.legend(loc="upper right", fontsize=8, markerscale=4, framealpha=0.9)
    else:
        _no_data(ax_plane, "no data (no stored sigma samples)")
    fig.suptitle("%s: sliding surfaces sigma = e + lambda de/dt of both SMCs (line: window mean; "
                 "band: min to max within each window, every 0.1 ms sample)" % title, fontsize=12)
    save(fig, path)
    return path


KPI_CURVE_COLUMNS = ("eavg_mean", "cum_eavg", "uinf_mean", "uinf_max", "cum_uinf")


def fig_kpi_curves(runs, title, path):
    """Average error and ||u||_inf over time and their running integrals; None without an envelope."""
    runs = _ordered(runs)
    drawn = list(_enveloped(runs, *KPI_CURVE_COLUMNS))
    if not drawn:
        return None
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(14.5, 8.0), sharex=True, gridspec_kw=dict(
        left=0.06, right=0.99, bottom=0.07, top=0.9, wspace=0.18, hspace=0.25))
    logged = {(0, 0): [], (1, 0): [], (1, 1): []}  # the arrays drawn on each log axis
    for r, env, st, lab, t in drawn:
        logged[0, 0].append(_positive(env["eavg_mean"]) * 1e3)
        axes[0, 0].plot(t, logged[0, 0][-1], label=lab, **st)
        axes[0, 1].plot(t[1:], env["cum_eavg"][1:] * 1e3, label=lab, **st)
        axes[1, 0].fill_between(t, np.maximum(env["uinf_mean"], 1e-6), np.maximum(env["uinf_max"], 1e-6),
                                color=st["color"], alpha=0.18, lw=0)
        logged[1, 0].append(np.maximum(env["uinf_mean"], 1e-6))
        axes[1, 0].plot(t, logged[1, 0][-1], label=lab, **st)
        logged[1, 1].append(np.maximum(env["cum_uinf"][1:], 1e-9))
        axes[1, 1].plot(t[1:], logged[1, 1][-1], label=lab, **st)
    _mark_singular(axes[0, 0], runs)
    axes[0, 0].set_title("average error (|e_x| + |e_y|)/2, window mean")
    axes[0, 0].set_ylabel("average error [mm], log")
    axes[0, 1].set_title("its running integral (area; last value = KPI int_avg_error)")
    axes[0, 1].set_ylabel("integral of avg. error [mm.s]")
    axes[1, 0].set_title("||u||_inf = max(|tau1|, |tau2|): window mean (line), up to window max (shaded)")
    axes[1, 0].set_ylabel("||u||_inf [N.m], log")
    axes[1, 1].set_title("its running integral (area; last value = KPI int_uinf)")
    axes[1, 1].set_ylabel("integral of ||u||_inf [N.m.s], log")
    for key, arrays in logged.items():
        if _log_y(axes[key], arrays):
            _log_floor(axes[key], 1e-7)
    for ax in axes[1]:
        ax.set_xlabel("time t [s]")
    axes[0, 1].legend(loc="upper left", fontsize=8, framealpha=0.9)
    fig.suptitle("%s: the thesis's KPIs over time (from every 0.1 ms sample)" % title, fontsize=12)
    save(fig, path)
    return path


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
        _log_y(ax, [heights])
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
            _no_data(ax)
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


def render(job):
    """Draw one figure job (a dict from the report's plan); returns its path, or None if it had no data."""
    kind = job["kind"]
    if kind in ("response", "inputs", "surfaces", "kpis"):
        runs = _load(job["runs"])
        return {"response": fig_response, "inputs": fig_inputs, "surfaces": fig_surfaces,
                "kpis": fig_kpi_curves}[kind](runs, job["title"], job["path"])
    if kind == "overview":
        return fig_overview(job["rows"], job["problem"], job["variants"], job["controllers"], job["path"])
    if kind == "box":
        keys = job["match"]
        return fig_box(job["rows"], job["title"], job["controllers"], job["path"],
                       lambda row: all(row.get(a) == v for a, v in keys.items()))
    raise ValueError("unknown figure kind %r" % kind)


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
