"""On realistic hardware: the report's sections for a campaign that sweeps the controller's step
(`controller.step`, the built-in hardware-rates) or the hardware presets (`hardware.preset`, the
built-in hardware-presets; docs/scenarios.md, "[hardware]").

The rate sweep: per problem and variant, the RMS of |e| after the transient and the torque's total
variation per second (largest joint, chattering_inf, over the whole run and after the transient)
against the controller's step h, log-log, a curve per controller, and each controller's fitted slope
p of KPI ~ h^p (least squares of the logarithms over its ok runs with a positive value). The presets:
a KPI table per preset and problem, controllers x variants. A run that is not ok is a result: its
points are drawn as crosses and its cell shows its status, and the table under it its reason.
"""

import math

import numpy as np

from ..core.kpis import finite
from . import findings, plotting, preset_claims

RATE_KEY, PRESET_KEY = "controller.step", "hardware.preset"
RATE_KPIS = ("rms_error_after_transient", "chattering_inf", "chattering_inf_after_transient")
PRESET_KPIS = ("rms_error_after_transient", "chattering_inf_after_transient", "max_uinf", "saturated_time",
               "hf_share", "chattering_command")
NO_VALUE = "\u2014"


def axis(meta, key):
    """The name of the campaign's sweep axis over key, or None."""
    for sweep in (meta.get("spec") or {}).get("sweeps", []):
        if sweep.get("key") == key:
            return sweep["name"]
    return None


def slope(points):
    """The least-squares slope of log(y) against log(x) over the points with x, y > 0; None below two x."""
    pts = [(math.log(x), math.log(y)) for x, y in points if finite(x) and finite(y) and x > 0 and y > 0]
    if len({p[0] for p in pts}) < 2:
        return None
    xs, ys = np.array([p[0] for p in pts]), np.array([p[1] for p in pts])
    return float(np.polyfit(xs, ys, 1)[0])


def _cell(row, kpi):
    """A KPI in the unit shown (plotting.KPI_INFO), with the run's status where it is not ok."""
    scale = plotting.KPI_INFO[kpi][2]
    v = finite(row.get(kpi))
    text = NO_VALUE if v is None else "%.4g" % (v * scale)
    return text if row["status"] == "ok" else "%s (%s)" % (text, row["status"])


def _unit(kpi):
    return plotting.KPI_INFO[kpi][1]


def _ordered(rows, key):
    return list(dict.fromkeys(r[key] for r in rows))


def _reasons(doc, rows):
    """The runs that are not ok among rows, each with its reason (never dropped)."""
    bad = [r for r in rows if r["status"] != "ok"]
    if bad:
        doc.table(["run", "status", "reason"], [[r["run"], r["status"], r.get("reason") or ""] for r in bad])


def rate_sections(doc, fig_dir, rows, step_axis):
    """The rate sweep: a figure and a table per problem and variant, the fitted slopes per controller."""
    doc.h(2, "The controller's rate", "rates")
    doc.p("Each controller stepping every h = %s s (`controller.step`), exact sensing. Log-log, a curve per "
          "controller; crosses: runs that are not ok (failed: diverged, guarded a singularity, ...), drawn where "
          "they have a value, listed below with their reason. Slopes p: KPI ~ h^p, least squares over the ok "
          "runs with a positive value (%s = fewer than two)." % (", ".join("%g" % h for h in
                                                                        sorted({r[step_axis] for r in rows})),
                                                               NO_VALUE))
    slopes = []
    for problem in _ordered(rows, "problem"):
        for variant in _ordered([r for r in rows if r["problem"] == problem], "variant"):
            group = [r for r in rows if (r["problem"], r["variant"]) == (problem, variant)]
            doc.h(3, "%s, %s" % (problem, variant))
            path = figure(fig_dir / ("rates-%s-%s.png" % (problem, variant)), group, step_axis,
                          "%s, %s" % (problem, variant))
            if path is not None:
                doc.fig(path, "%s, %s: %s against the controller's step, log-log." % (problem, variant,
                                                                                   ", ".join(RATE_KPIS)))
            doc.table(*_rate_table(group, step_axis))
            _reasons(doc, group)
            for controller in _ordered(group, "controller"):
                own = [r for r in group if r["controller"] == controller and r["status"] == "ok"]
                slopes.append([problem, variant, plotting.label(controller)] + [
                    _fmt_slope(slope([(r[step_axis], r.get(k)) for r in own])) for k in RATE_KPIS])
    doc.h(3, "Fitted slopes")
    doc.table(["problem", "variant", "controller"] + ["p of " + k for k in RATE_KPIS], slopes)


def _fmt_slope(p):
    return NO_VALUE if p is None else "%.2f" % p


def _rate_table(group, step_axis):
    """(header, rows): controllers x steps, each cell RMS after the transient / TV after the transient."""
    steps = sorted({r[step_axis] for r in group})
    header = ["controller"] + ["h = %g s: RMS [mm] / TV [N.m/s]" % h for h in steps]
    out = []
    for controller in _ordered(group, "controller"):
        cells = [plotting.label(controller)]
        for h in steps:
            row = next((r for r in group if r["controller"] == controller and r[step_axis] == h), None)
            cells.append(NO_VALUE if row is None else "%s / %s" % (
                _cell(row, "rms_error_after_transient"), _cell(row, "chattering_inf_after_transient")))
        out.append(cells)
    return header, out


def figure(path, group, step_axis, title):
    """RATE_KPIS against the step, one panel each, log-log; None when no panel has a positive value."""
    plt = plotting.pyplot()
    fig, axes = plt.subplots(1, len(RATE_KPIS), figsize=(13, 4))
    drawn = False
    for ax, kpi in zip(axes, RATE_KPIS):
        scale = plotting.KPI_INFO[kpi][2]
        for i, controller in enumerate(_ordered(group, "controller")):
            own = sorted((r for r in group if r["controller"] == controller), key=lambda r: r[step_axis])
            pts = [(r[step_axis], finite(r.get(kpi)), r["status"] == "ok") for r in own]
            ok = [(h, v * scale) for h, v, good in pts if good and v is not None and v > 0]
            bad = [(h, v * scale) for h, v, good in pts if not good and v is not None and v > 0]
            st = plotting.style(controller, i)
            p = slope([(h, v) for h, v in ok])
            name = plotting.label(controller) + ("" if p is None else " (p = %.2f)" % p)
            if ok:
                ax.plot([q[0] for q in ok], [q[1] for q in ok], marker="o", ms=3, label=name, **st)
                drawn = True
            if bad:
                ax.plot([q[0] for q in bad], [q[1] for q in bad], "x", ms=8, color=st["color"])
                drawn = True
        ax.set_xscale("log")
        if any(line.get_ydata().size for line in ax.get_lines()):
            ax.set_yscale("log")
        ax.set_xlabel("controller step h [s]")
        ax.set_ylabel("%s [%s]" % (kpi, _unit(kpi)))
        ax.set_title(plotting.KPI_INFO[kpi][0][:48], fontsize=9)
        if ax.get_lines():
            ax.legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    if not drawn:
        plt.close(fig)
        return None
    plotting.save(fig, path)
    return path


def preset_sections(doc, rows, preset_axis):
    """A KPI table per preset and problem: controllers x variants, a block per KPI; the runs not ok below."""
    doc.h(2, "The hardware presets", "presets")
    doc.p("Each preset (docs/scenarios.md, \"[hardware]\") at the controller's 1 kHz. Cells: the KPI in the unit "
          "of its heading; a run that is not ok shows its status, and its reason is listed under the table.")
    for preset in _ordered(rows, preset_axis):
        for problem in _ordered([r for r in rows if r[preset_axis] == preset], "problem"):
            group = [r for r in rows if (r[preset_axis], r["problem"]) == (preset, problem)]
            doc.h(3, "%s, %s" % (preset, problem))
            variants = _ordered(group, "variant")
            table = []
            for kpi in PRESET_KPIS:
                for controller in _ordered(group, "controller"):
                    cells = [kpi + " [%s]" % _unit(kpi), plotting.label(controller)]
                    for v in variants:
                        row = next((r for r in group if (r["controller"], r["variant"]) == (controller, v)), None)
                        cells.append(NO_VALUE if row is None else _cell(row, kpi))
                    table.append(cells)
            doc.table(["KPI", "controller"] + variants, table)
            _reasons(doc, group)


def sections(doc, fig_dir, meta, rows, runs=()):
    """The hardware sections the campaign's axes call for (none without a step or preset sweep); with a
    preset sweep, the thesis's claims per preset (harness.report.preset_claims) from the runs.
    Returns {preset: claims} ({} without a preset sweep)."""
    step_axis, preset_axis = axis(meta, RATE_KEY), axis(meta, PRESET_KEY)
    if step_axis:
        rate_sections(doc, fig_dir, rows, step_axis)
    if not preset_axis:
        return {}
    preset_sections(doc, rows, preset_axis)
    return preset_claims.section(doc, runs, preset_axis, findings.gains_label(meta))
