"""What every report figure shares: matplotlib (Agg) set up and saved, the controllers' line styles and
labels, the KPIs' labels and display units, and the helpers that keep data that is missing or not finite
from breaking an axis (a "no data" note, a log axis only with a positive value, NaN as a gap) and mark
a run that is not ok.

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
from ..core import thesis
from ..core.kpis import finite


STYLE = {  # colour-blind-safe (Okabe-Ito) and distinct line styles, so print in grey still reads
    "cv_smc": dict(color="#0072B2", ls="-"),
    "rv_smc": dict(color="#D55E00", ls="--"),
    "sfc": dict(color="#009E73", ls="-."),
    "pid": dict(color="#CC79A7", ls=(0, (1.2, 1.2))),
}


EXTRA_COLORS = ("#E69F00", "#56B4E9", "#000000", "#F0E442", "#999999")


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
    "chattering": ("chattering: total variation of u per second, sum over joints", "N.m/s", 1.0),
    "chattering_inf": ("total variation of u per second, largest joint", "N.m/s", 1.0),
    "hf_share": ("share of torque power above 50 Hz", "%", 100.0),
    "saturated_time": ("time saturated", "s", 1.0),
    "rms_error_after_transient": ("RMS |e| after the transient (0.5 s / 1 s)", "mm", 1e3),
    "chattering_inf_after_transient": ("total variation of u per second after the transient, largest joint",
                                       "N.m/s", 1.0),
    "chattering_command": ("total variation of the command per second, sum over joints (with an actuator)",
                           "N.m/s", 1.0),
}
KPI_NONE = {"saturated_time": "no actuator", "chattering_command": "no actuator"}  # what a KPI's None means, where it is not "no value"


BOX_KPIS = ("int_avg_error", "final_error", "max_uinf", "int_uinf", "settling_time")


DPI = 110


NO_DATA = "no data"


def label(controller):
    """A controller's name as the thesis writes it (CV-SMC, ...); another name as it is."""
    return thesis.LABELS.get(controller, controller)


def style(controller, index=0):
    """Matplotlib line keywords of a controller; one not in STYLE gets the index-th extra colour."""
    if controller in STYLE:
        return dict(STYLE[controller])
    return dict(color=EXTRA_COLORS[index % len(EXTRA_COLORS)], ls=(0, (5, 1, 1, 1, 1, 1)))


def ordered(runs):
    """The runs in the thesis's order of controllers (CV-SMC, RV-SMC, SFC, PID), then any other by name."""
    order = {c: i for i, c in enumerate(thesis.CONTROLLERS)}
    return sorted(runs, key=lambda r: (order.get(r.axes["controller"], 99), r.axes["controller"]))


def pyplot():
    """matplotlib.pyplot on the Agg backend, with the report's fonts, grid and resolution."""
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
    tick, which on the report's many log axes is most of a figure's drawing
    time, and the minor ticks of a many-decade axis add no reading.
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


def clean(table):
    """A copy of a column table with NaN for every non-finite value: matplotlib draws NaN as a gap,
    but an inf (an overflowed state) would stretch an axis to infinity."""
    return {k: np.where(np.isfinite(v), v, np.nan) for k, v in
            ((k, np.asarray(v, dtype=float)) for k, v in table.items())}


def usable(table, columns, rows=2):
    """Whether a column table has these columns and at least `rows` rows with a finite time."""
    if not table or any(c not in table for c in ("time",) + tuple(columns)):
        return False
    return int(np.isfinite(np.asarray(table["time"], dtype=float)).sum()) >= rows


def finite_range(*arrays):
    """(min, max) over the finite values of the arrays; None if there is none."""
    vals = np.concatenate([np.asarray(a, dtype=float).ravel() for a in arrays]) if arrays else np.zeros(0)
    vals = vals[np.isfinite(vals)]
    return (float(vals.min()), float(vals.max())) if vals.size else None


def _any_positive(arrays):
    """Whether any of the arrays holds a finite value > 0 (a log axis needs one)."""
    return any(np.any(np.isfinite(a) & (a > 0)) for a in (np.asarray(a, dtype=float) for a in arrays))


def no_data(ax, text=NO_DATA):
    """A boxed note in the middle of an axis that has nothing to draw."""
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", fontsize=11, color="0.35",
            bbox=dict(fc="white", ec="0.6", alpha=0.9))


def log_y(ax, arrays):
    """Log-scale ax's y axis if the arrays drawn on it have a positive finite value; else keep it linear
    and say "no data" on it (matplotlib cannot place log ticks without one). Returns whether it is log."""
    if _any_positive(arrays):
        ax.set_yscale("log")
        return True
    no_data(ax, "no data (no positive value for a log scale)")
    return False


def status_note(run):
    """'' for an ok run, else ' (status)' as saved: failed, error, ..."""
    return "" if run.ok else " (%s)" % run.status


def failed_note(ax, runs):
    """A box listing the runs that are not ok, with their status as saved and when they failed."""
    bad = [r for r in runs if not r.ok]
    if bad:
        txt = "\n".join("%s %s%s" % (label(r.axes["controller"]), r.status.upper(),
                                     "" if finite(r.report.get("failed_at")) is None
                                     else " at t = %.4g s" % finite(r.report.get("failed_at")))
                        for r in bad)
        ax.text(0.99, 0.02, txt, transform=ax.transAxes, ha="right", va="bottom", fontsize=8, color="crimson",
                bbox=dict(fc="white", ec="crimson", alpha=0.85))


def mark_singular(ax, runs):
    """On the thesis's tracking reference: a line where it comes closest to the outstretched arm."""
    if any((r.scenario or {}).get("reference", {}).get("type") == "thesis_tracking" for r in runs):
        ax.axvline(claims_mod.SINGULAR_T, color="0.25", lw=1.0, ls=(0, (4, 3)), zorder=0)
        ax.text(claims_mod.SINGULAR_T, 0.98, " nearest the\n singular pose", transform=ax.get_xaxis_transform(),
                ha="left", va="top", fontsize=8, color="0.25")
