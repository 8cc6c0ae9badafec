"""The time-series figures of a group of spatial (UR5) runs, all controllers on shared axes: the tool
point against the reference, the position and orientation errors, the effort; and the six torques.

The errors are the spatial KPIs' own (harness.core.pose_kpis.errors), from the table's columns: the
position error |p - p_d| [m] and the orientation error, the angle of the rotation q_d* q,
2 acos|eta| [deg] (the sign of a quaternion is no rotation). Each figure returns its PNG's path, or
None with no data.
"""

import numpy as np

from ..core import pose_kpis
from .plotting import failed_note, finite_range, log_y, ordered, pyplot, save, status_note, style, usable
from .ur5_section import label
from .time_figures import REF_STYLE, draw_band, drawable_envelope, symlog_axis, thin_series

POSE_COLUMNS = ("x", "y", "z", "x_ref", "y_ref", "z_ref", "qw", "qx", "qy", "qz", "qw_ref", "qx_ref", "qy_ref",
                "qz_ref")
ERROR_FLOOR = 1e-9   # a zero error on a log axis: drawn at this floor (mm or deg), a NaN stays a gap
JOINTS = 6


def _pose_runs(runs):
    """(index, run, thinned time series) of each run with two rows of its pose and reference."""
    for i, r in enumerate(runs):
        if usable(r.timeseries, POSE_COLUMNS):
            yield i, r, thin_series(r.timeseries)


def fig_pose(runs, title, path):
    """x, y, z of the tool point against the reference; the position error [mm] and the orientation
    error [deg] (log), and ||u||_inf (window mean, log, from the envelope); None without a pose."""
    runs = ordered(runs)
    drawn = list(_pose_runs(runs))
    if not drawn:
        return None
    plt = pyplot()
    fig, axes = plt.subplots(2, 3, figsize=(14.5, 7.8), sharex=True, gridspec_kw=dict(
        left=0.06, right=0.99, bottom=0.07, top=0.9, wspace=0.25, hspace=0.25))
    errors = ([], [])
    for k, (i, r, ts) in enumerate(drawn):
        st, lab, t = style(r.axes["controller"], i), label(r.axes["controller"]) + status_note(r), ts["time"]
        for ax, c in zip(axes[0], ("x", "y", "z")):
            if k == 0:
                ax.plot(t, ts[c + "_ref"], **REF_STYLE, label="reference")
            ax.plot(t, ts[c], label=lab, **st)
        for j, (e, scale) in enumerate(zip(pose_kpis.errors(ts), (1e3, 1.0))):   # [m] -> mm, [deg]
            errors[j].append(np.maximum(e * scale, ERROR_FLOOR))   # NaN stays NaN: a gap
            axes[1, j].plot(t, errors[j][-1], label=lab, **st)
    for ax, c in zip(axes[0], ("x", "y", "z")):
        ax.set_title("tool point %s(t)" % c)
        ax.set_ylabel("%s [m]" % c)
    for j, (name, unit) in enumerate((("position error |p - p_d|", "mm"),
                                      ("orientation error 2 acos|eta|", "deg"))):
        _log_errors(axes[1, j], errors[j])
        axes[1, j].set_title("%s, log scale" % name)
        axes[1, j].set_ylabel("%s [%s]" % (name.split(" ")[0], unit))
    _effort(axes[1, 2], runs)
    for ax in axes[1]:
        ax.set_xlabel("time t [s]")
    axes[0, 0].legend(loc="best", fontsize=8, framealpha=0.9)
    failed_note(axes[1, 0], runs)
    fig.suptitle("%s: tool pose against the reference" % title, fontsize=13)
    save(fig, path)
    return path


def _log_errors(ax, arrays):
    """A log axis for the errors, its floor a third of the smallest steady error (second half of a run)."""
    steady = [finite_range(a[len(a) // 2:]) for a in arrays]
    if log_y(ax, arrays) and any(s is not None for s in steady):
        ax.set_ylim(bottom=max(min(s[0] for s in steady if s is not None) / 3, ERROR_FLOOR))


def _effort(ax, runs):
    """||u||_inf, log: the envelope's window mean (line) up to its max (shaded) over every sample where
    the envelope covers all six torques, else max_i |tau_i| of the stored samples; "no data" without."""
    logged = []
    for i, r in enumerate(runs):
        st, lab = style(r.axes["controller"], i), label(r.axes["controller"]) + status_note(r)
        env = drawable_envelope(r, "uinf_mean", "uinf_max", "tau%d_max" % JOINTS)
        taus = ["tau%d" % j for j in range(1, JOINTS + 1)]
        if env is not None:
            t = env["time"]
            ax.fill_between(t, np.maximum(env["uinf_mean"], 1e-6), np.maximum(env["uinf_max"], 1e-6),
                            color=st["color"], alpha=0.18, lw=0)
            logged.append(np.maximum(env["uinf_mean"], 1e-6))
        elif usable(r.timeseries, taus):
            ts = thin_series(r.timeseries)
            t = ts["time"]
            logged.append(np.maximum(np.max(np.abs([ts[c] for c in taus]), axis=0), 1e-6))
            lab += " (stored samples)"
        else:
            continue
        ax.plot(t, logged[-1], label=lab, **st)
    log_y(ax, logged)
    ax.set_title("||u||_inf = max_i |tau_i|: window mean, up to max")
    ax.set_ylabel("||u||_inf [N.m], log")


def _torque_source(run, j):
    """(time, (min, max, mean) or None, stored samples or None) of joint j's torque: the envelope's window
    statistics of every sample where it has them, else the stored (decimated) time series; None without."""
    env = drawable_envelope(run, *("tau%d_%s" % (j, s) for s in ("min", "max", "mean")))
    if env is not None:
        return env["time"], tuple(env["tau%d_%s" % (j, s)] for s in ("min", "max", "mean")), None
    if usable(run.timeseries, ("tau%d" % j,)):
        ts = thin_series(run.timeseries)
        return ts["time"], None, ts["tau%d" % j]
    return None


def fig_torques(runs, title, path):
    """The six joint torques, symlog: the envelope's window mean in its min-max band (every sample), or
    the stored samples of a run without one; None if no run has a torque."""
    runs = ordered(runs)
    sources = [[_torque_source(r, j) for j in range(1, JOINTS + 1)] for r in runs]
    if not any(s is not None for per_run in sources for s in per_run):
        return None
    plt = pyplot()
    fig, axes = plt.subplots(2, 3, figsize=(14.5, 7.4), sharex=True, gridspec_kw=dict(
        left=0.06, right=0.99, bottom=0.07, top=0.88, wspace=0.25, hspace=0.25))
    for i, (r, per_run) in enumerate(zip(runs, sources)):
        st, lab = style(r.axes["controller"], i), label(r.axes["controller"]) + status_note(r)
        for ax, source in zip(axes.flat, per_run):
            if source is None:
                continue
            t, band, samples = source
            if band is not None:
                draw_band(ax, t, *band, st, lab)
            else:
                ax.plot(t, samples, label=lab + " (stored samples)", **st)
    for j, ax in enumerate(axes.flat, 1):
        symlog_axis(ax, 1.0)
        ax.set_title("joint %d torque tau%d" % (j, j))
        ax.set_ylabel("tau%d [N.m] (symlog)" % j)
    for ax in axes[1]:
        ax.set_xlabel("time t [s]")
    axes[0, 0].legend(loc="best", fontsize=8, framealpha=0.9)
    fig.suptitle("%s: joint torques (line: window mean; band: min to max within each window, every sample)"
                 % title, fontsize=12)
    save(fig, path)
    return path


FIGURES = {"pose": fig_pose, "torques": fig_torques}   # the kind of a spatial figure job -> its figure
