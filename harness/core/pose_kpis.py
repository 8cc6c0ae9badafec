"""Key performance indicators of a UR5 run: the tool pose's error and the torques' effort.

e_p = p - p_d the tool point's position error [m], its norm |e_p|; the orientation error the
angle of q_d* q, 2 acos(|eta|) [deg] (harness.core.pose_signals.orientation_error). The effort
KPIs are the planar runs' (harness.core.kpis), over six torques. Every KPI, its formula and unit:
docs/scenarios.md, "KPIs of the UR5".
"""

import numpy as np

from . import kpis, pose_signals

# The settling bands: 2 % of the regulation problem's move (0.30 m, 90 degrees), as the planar
# settling band is 2 % of |z_d| (docs/scenarios.md, "KPIs of the UR5")
POSITION_BAND = 6e-3   # m
ANGLE_BAND = 1.8       # deg
NAMES = ("settling_time", "settling_time_position", "settling_time_orientation",
         "final_error", "max_error", "int_error", "rms_error_after_transient",
         "final_angle", "max_angle", "int_angle", "rms_angle_after_transient",
         "max_uinf", "int_uinf", "chattering", "chattering_inf", "chattering_inf_after_transient",
         "hf_share")
POSE = ("x", "y", "z", "qw", "qx", "qy", "qz")   # the UR5 plant's tool pose outputs [m, 1]


def errors(table):
    """(|e_p| [m], orientation error [deg]) per sample of a UR5 run's table."""
    p = np.column_stack([table[c] for c in "xyz"])
    p_ref = np.column_stack([table[c + "_ref"] for c in "xyz"])
    q = np.column_stack([table["q" + c] for c in "wxyz"])
    q_ref = np.column_stack([table["q%s_ref" % c] for c in "wxyz"])
    return (np.linalg.norm(p - p_ref, axis=1),
            np.degrees(pose_signals.orientation_error(q, q_ref)))


def compute(table, problem=None, joints=6):
    """Every KPI of a UR5 run's full-rate table, keyed by NAMES; problem ("regulation" or
    "tracking") sets where the transient ends (kpis.TRANSIENT), None gives no RMS after it."""
    columns = [table[c] for c in ("time",) + POSE + tuple(c + "_ref" for c in POSE)]
    taus = [table["tau%d" % i] for i in range(1, joints + 1)]
    cut = kpis.finite_prefix(*columns, *taus)
    if not len(cut[0]):
        return {name: None for name in NAMES}
    names = ("time",) + POSE + tuple(c + "_ref" for c in POSE)
    finite = dict(zip(names, cut[:len(names)]))
    taus = cut[len(names):]
    t = finite["time"]
    ep, eo = errors(finite)
    t_from = kpis.TRANSIENT.get(problem)
    ts_p, ts_o = kpis.settled_from(t, ep > POSITION_BAND), kpis.settled_from(t, eo > ANGLE_BAND)
    with np.errstate(over="ignore", invalid="ignore"):
        out = {
            "settling_time": None if ts_p is None or ts_o is None else max(ts_p, ts_o),
            "settling_time_position": ts_p, "settling_time_orientation": ts_o,
            "final_error": float(ep[-1]), "max_error": float(ep.max()),
            "int_error": kpis.trapezoid(ep, t), "rms_error_after_transient": kpis.rms_error(t, ep, 0.0 * ep, t_from),
            "final_angle": float(eo[-1]), "max_angle": float(eo.max()),
            "int_angle": kpis.trapezoid(eo, t), "rms_angle_after_transient": kpis.rms_error(t, eo, 0.0 * eo, t_from),
            "max_uinf": kpis.max_uinf(*taus), "int_uinf": kpis.int_uinf(t, *taus),
            "chattering": kpis.chattering(t, *taus), "chattering_inf": kpis.chattering_inf(t, *taus),
            "chattering_inf_after_transient": kpis.chattering_inf(t, *taus, t_from=t_from),
            "hf_share": kpis.hf_share(t, *taus),
        }
    return {k: kpis.finite(v) for k, v in out.items()}


def line(k):
    """The `run` summary's KPIs of a UR5 run: RMS position and orientation error after the transient
    (else the final ones), and the peak torque."""
    def fmt(v, unit):
        return "none" if v is None else "%.3g %s" % (v, unit)
    if k.get("rms_error_after_transient") is not None:
        return "rms_error_after_transient %s, rms_angle_after_transient %s, max_uinf %s" % (
            fmt(k["rms_error_after_transient"], "m"), fmt(k.get("rms_angle_after_transient"), "deg"),
            fmt(k.get("max_uinf"), "N.m"))
    return "final_error %s, final_angle %s, max_uinf %s" % (
        fmt(k.get("final_error"), "m"), fmt(k.get("final_angle"), "deg"), fmt(k.get("max_uinf"), "N.m"))


