"""The time-series figures of one group (a problem and variant, all controllers on shared axes), each from
its runs' saved data (harness.core.series): the TCP response (x, y, |z| against the reference, |e|, the
planar path) from timeseries.csv; the torques, both SMCs' sliding surfaces and the thesis's KPI curves
from envelope.csv (window min / max / mean over every sample: a decimated torque of a chattering sliding
mode shows one phase of its cycle, not the cycle). Each returns the PNG's path, or None with no data.
"""

import numpy as np

from ..core import series
from ..core.kpis import finite
from .plotting import clean, failed_note, finite_range, label, log_y, mark_singular, no_data, ordered, pyplot, save, status_note, style, usable

REF_STYLE = dict(color="0.55", lw=3.2, alpha=0.55, solid_capstyle="butt")
PLANE_FROM = 0.5  # the sigma-plane panel shows the second half of a run (after the reaching phase)


def load(job_runs):
    """The saved runs of a figure job: [(run id, axes, run folder)] -> [harness.core.series.RunData]."""
    return [series.load_run(path, rid, axes) for rid, axes, path in job_runs]


MAX_POINTS = 2500


def thin_series(ts, max_points=MAX_POINTS):
    """Every k-th row of a time-series dict so at most ~max_points remain (the last row kept)."""
    if ts is None or "time" not in ts:
        return ts
    ts = clean(ts)
    if len(ts["time"]) <= max_points:
        return ts
    n = len(ts["time"])
    idx = np.arange(0, n, -(-n // max_points))
    if idx[-1] != n - 1:
        idx = np.append(idx, n - 1)
    return {k: v[idx] for k, v in ts.items()}


TS_COLUMNS = ("x", "y", "x_ref", "y_ref")


def _responses(runs):
    """(index, run, thinned time series) of each run with at least two rows of TCP position and reference."""
    for i, r in enumerate(runs):
        ts = r.timeseries
        if usable(ts, TS_COLUMNS):
            yield i, r, thin_series(ts)


def _last_finite(x, y):
    """The last point [m] where both coordinates are finite; None if none."""
    ok = np.flatnonzero(np.isfinite(x) & np.isfinite(y))
    return None if not ok.size else (x[ok[-1]], y[ok[-1]])


def fig_response(runs, title, path):
    """TCP x, y, |z| against the reference, |e| (log) and the planar path; None if no run has a time series."""
    runs = ordered(runs)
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
        lab = label(r.axes["controller"]) + status_note(r)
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
        steady = finite_range(e[len(e) // 2:] if len(e) > 2 else e)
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
    mark_singular(ax_e, runs)
    if log_y(ax_e, errors) and emin:
        ax_e.set_ylim(bottom=max(min(emin) * 1e3 / 3, 1e-6))
    ax_e.set_ylabel("|e| = |p - p_d| [mm]")
    ax_e.set_title("TCP error |e|(t), log scale")
    for ax in (ax_y, ax_e):
        ax.set_xlabel("time t [s]")
    _planar_frame(ax_p, starts, finite_range(*paths[0::2]), finite_range(*paths[1::2]))
    ax_x.legend(loc="best", fontsize=8, framealpha=0.9)
    failed_note(ax_e, runs)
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


def drawable_envelope(run, *columns):
    """The run's envelope (non-finite values as NaN) without its last row (the last sample alone,
    not a window mean); None unless it has two rows and the given columns."""
    env = run.envelope
    if not usable(env, columns):
        return None
    env = clean(env)
    if len(env["time"]) < 3:
        return env
    return {k: v[:-1] for k, v in env.items()}


def _enveloped(runs, *columns):
    """(run, envelope, line style, legend label, time) of each run whose envelope has these columns."""
    for i, r in enumerate(runs):
        env = drawable_envelope(r, *columns)
        if env is None:
            continue
        lab = label(r.axes["controller"]) + status_note(r)
        yield r, env, style(r.axes["controller"], i), lab, env["time"]


def draw_band(ax, t, lo, hi, mean, st, lab, scale=1.0):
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


def symlog_axis(ax, linthresh):
    """A symmetric log y axis, linear within +-linthresh, with a line at 0."""
    ax.set_yscale("symlog", linthresh=linthresh, linscale=0.6)
    ax.axhline(0, color="0.3", lw=0.6)


INPUT_COLUMNS = tuple("tau%d_%s" % (j, s) for j in (1, 2) for s in ("min", "max", "mean"))


def fig_inputs(runs, title, path):
    """Torques from the envelope: window means, a zoom, and peak-to-peak per window; None without an envelope."""
    runs = ordered(runs)
    drawn = list(_enveloped(runs, *INPUT_COLUMNS))
    if not drawn:
        return None
    plt = pyplot()
    fig, axes = plt.subplots(2, 3, figsize=(14.5, 7.8), gridspec_kw=dict(
        width_ratios=[1.6, 1, 1.3], left=0.06, right=0.99, bottom=0.08, top=0.88, wspace=0.3, hspace=0.32))
    t_end, window, ptps = 0.0, None, ([], [])
    for r, env, st, lab, t in drawn:
        t_end = max(t_end, (finite_range(t) or (0.0, 0.0))[1])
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
            symlog_axis(axes[row, col], 1.0)
            axes[row, col].set_ylabel("tau%s [N.m] (symlog: linear for |tau| < 1)" % j)
        axes[row, 0].set_title("joint %s torque tau%s: mean over each %.2g ms window" % (j, j, 1e3 * (window or 0)))
        axes[row, 1].set_title("the same, first %.2g s" % zoom)
        axes[row, 1].set_xlim(0, zoom)
        top = finite_range(*ptps[row])
        if log_y(axes[row, 2], ptps[row]) and top is not None and top[1] > 1e-3:
            axes[row, 2].set_ylim(bottom=1e-3)  # below 1 mN.m peak-to-peak is no chattering worth a decade
        axes[row, 2].set_title("chattering: peak-to-peak of tau%s per window" % j)
        axes[row, 2].set_ylabel("peak-to-peak tau%s [N.m], log" % j)
    for ax in axes[1]:
        ax.set_xlabel("time t [s]")
    axes[0, 0].legend(loc="best", fontsize=8, ncol=2, framealpha=0.9)
    fig.suptitle("%s: control inputs (window statistics over every 0.1 ms sample: a decimated "
                 "sliding-mode torque would hide its chattering)" % title, fontsize=12)
    failed_note(axes[1, 0], runs)
    save(fig, path)
    return path


SURFACE_COLUMNS = tuple("%s_%s" % (c, s) for c in ("sigx", "sigy", "smod") for s in ("min", "max", "mean"))


def fig_surfaces(runs, title, path):
    """Both SMCs' sliding surfaces from the envelope and the sigma plane; None if no run has them."""
    smc = [r for r in ordered(runs) if drawable_envelope(r, *SURFACE_COLUMNS) is not None]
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
        env = drawable_envelope(r, *SURFACE_COLUMNS)
        st = style(r.axes["controller"], i)
        c = r.axes["controller"]
        ctrl = (r.scenario or {}).get("controller", {})
        joint = ctrl.get("space") == "joint"
        lab = "%s (lambda = %s s)%s%s" % (label(c), ctrl.get("lam", "?"), ", joint space [rad]" if joint else "",
                                          status_note(r))
        t = env["time"]
        draw_band(axes[0], t, env["sigx_min"], env["sigx_max"], env["sigx_mean"], st, lab, 1e3)
        draw_band(axes[1], t, env["sigy_min"], env["sigy_max"], env["sigy_mean"], st, lab, 1e3)
        draw_band(axes[2], t, np.maximum(env["smod_min"], 1e-9), np.maximum(env["smod_max"], 1e-9),
              np.maximum(env["smod_mean"], 1e-9), st, lab, 1e3)
        mods.append(np.maximum(env["smod_max"], 1e-9))
        ts = r.timeseries
        cols = next(((cx, cy) for cx, cy in series.SIGMA_COLUMNS if ts is not None and cx in ts and cy in ts),
                    None)
        if cols is not None and usable(ts, cols, rows=5):
            ts = clean(ts)
            steady = ts["time"] >= np.nanmin(ts["time"]) + PLANE_FROM * (np.nanmax(ts["time"]) -
                                                                         np.nanmin(ts["time"]))
            ax_plane.plot(ts[cols[0]][steady] * 1e3, ts[cols[1]][steady] * 1e3, ls="none", marker=".",
                          ms=2.5, alpha=0.5, color=st["color"], label=label(c))
            plane = True
    for ax in axes[:2]:
        symlog_axis(ax, 0.1)
    axes[0].set_title("sigma, x component\n(CV-SMC: Re sigma, RV-SMC: sigma_1)")
    axes[1].set_title("sigma, y component\n(CV-SMC: Im sigma, RV-SMC: sigma_2)")
    axes[2].set_title("modulus |sigma|, log scale")
    axes[0].set_ylabel("sigma_x [mm], symlog (linear within +-0.1 mm)")
    axes[1].set_ylabel("sigma_y [mm], symlog")
    axes[2].set_ylabel("|sigma| [mm]")
    log_y(axes[2], mods)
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
        no_data(ax_plane, "no data (no stored sigma samples)")
    fig.suptitle("%s: sliding surfaces sigma = e + lambda de/dt of both SMCs (line: window mean; "
                 "band: min to max within each window, every 0.1 ms sample)" % title, fontsize=12)
    save(fig, path)
    return path


KPI_CURVE_COLUMNS = ("eavg_mean", "cum_eavg", "uinf_mean", "uinf_max", "cum_uinf")


def fig_kpi_curves(runs, title, path):
    """Average error and ||u||_inf over time and their running integrals; None without an envelope."""
    runs = ordered(runs)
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
    mark_singular(axes[0, 0], runs)
    axes[0, 0].set_title("average error (|e_x| + |e_y|)/2, window mean")
    axes[0, 0].set_ylabel("average error [mm], log")
    axes[0, 1].set_title("its running integral (area; last value = KPI int_avg_error)")
    axes[0, 1].set_ylabel("integral of avg. error [mm.s]")
    axes[1, 0].set_title("||u||_inf = max(|tau1|, |tau2|): window mean (line), up to window max (shaded)")
    axes[1, 0].set_ylabel("||u||_inf [N.m], log")
    axes[1, 1].set_title("its running integral (area; last value = KPI int_uinf)")
    axes[1, 1].set_ylabel("integral of ||u||_inf [N.m.s], log")
    for key, arrays in logged.items():
        if log_y(axes[key], arrays):
            _log_floor(axes[key], 1e-7)
    for ax in axes[1]:
        ax.set_xlabel("time t [s]")
    axes[0, 1].legend(loc="upper left", fontsize=8, framealpha=0.9)
    fig.suptitle("%s: the thesis's KPIs over time (from every 0.1 ms sample)" % title, fontsize=12)
    save(fig, path)
    return path


FIGURES = {  # the kind of a figure job -> its figure of a group's runs
    "response": fig_response, "inputs": fig_inputs, "surfaces": fig_surfaces, "kpis": fig_kpi_curves}
