"""Key performance indicators of one run, from every communication point.

Notation: t_k the communication points, e = p - p_d the TCP error [m],
u = (tau1, ..., tauN) the joint torques held over [t_k, t_k+1) [N.m]. Integrals use
the trapezoid rule over the communication points. A KPI that does not
exist for a run (a settling time that never comes) is None; so is one
that cannot be computed (no sample, or a value that is not finite).
A run whose state turned non-finite is measured up to its last finite sample.
Every KPI, its formula and unit: docs/scenarios.md, "KPIs".
"""

import math

import numpy as np
from scipy import signal as _signal

NAMES = ("int_avg_error", "int_einf", "max_uinf", "int_uinf", "settling_time",
         "overshoot_x", "overshoot_y", "final_error", "rms_error", "chattering",
         "chattering_inf", "hf_share", "saturated_time", "rms_error_after_transient",
         "chattering_inf_after_transient")
# A run with an actuator also has these: the command's own total variation (the torque KPIs are then
# of the torque the arm felt, tau_act*; docs/scenarios.md, "KPIs").
COMMAND = ("chattering_command",)
BAND = 0.02  # settling band, fraction of |z_d|
HF_CUTOFF = 50.0  # [Hz]: hf_share is the torques' power above it
# the initial transient's end [s] after the start, per problem: rms_error_after_transient from there on
TRANSIENT = {"regulation": 0.5, "tracking": 1.0}


def problem_of(reference_type):
    """The problem a [reference] type poses: a "point" (the UR5's "pose") is regulation, any other type
    tracking; None for None."""
    if reference_type is None:
        return None
    return "regulation" if reference_type in ("point", "pose") else "tracking"


def finite(v):
    """A KPI value as a finite float, else None (None, NaN, +-inf, a missing or non-numeric value).

    -0.0 becomes 0.0, so that a table prints "0" and a ratio test sees a zero.
    """
    if v is None or isinstance(v, (bool, str)):
        return None
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f + 0.0 if math.isfinite(f) else None


def trapezoid(y, t):
    return float(np.trapezoid(y, t)) if len(t) > 1 else 0.0


def int_avg_error(t, ex, ey):
    """Integral of the average absolute error, int (|e_x| + |e_y|) / 2 dt [m.s] (thesis)."""
    return trapezoid(0.5 * (np.abs(ex) + np.abs(ey)), t)


def int_einf(t, ex, ey):
    """Integral of the infinity norm of the error, int max(|e_x|, |e_y|) dt [m.s] (thesis)."""
    return trapezoid(np.maximum(np.abs(ex), np.abs(ey)), t)


def uinf(*taus):
    """||u||_inf = max_i |tau_i| per sample [N.m]."""
    return np.max(np.abs(np.vstack(taus)), axis=0)


def max_uinf(*taus):
    """Peak control effort, max_k max_i |tau_i| [N.m] (thesis)."""
    return float(np.max(uinf(*taus))) if len(taus[0]) else 0.0


def int_uinf(t, *taus):
    """Integral of the infinity norm of the input, int max_i |tau_i| dt [N.m.s] (thesis)."""
    return trapezoid(uinf(*taus), t)


def settling_time(t, x, y, x_ref, y_ref):
    """Time [s] from the start after which |z| stays within 2 % of |z_d| for good.

    The band is BAND * |z_d(t)| around |z_d(t)|: for a set point, 2 % of the
    final |z_d|. None if |z| is outside the band at the last sample.
    """
    r = np.hypot(x, y)
    rd = np.hypot(x_ref, y_ref)
    return settled_from(t, np.abs(r - rd) > BAND * rd)


def settled_from(t, outside):
    """Time [s] from the start after which `outside` (per sample: out of a band) stays false for good;
    None if it is true at the last sample, 0 if it never is."""
    if outside[-1]:
        return None
    if not outside.any():
        return 0.0
    last = len(outside) - 1 - int(np.argmax(outside[::-1]))
    return float(t[last + 1] - t[0])


def overshoot(p, p_ref):
    """Overshoot [%] of one coordinate past a constant target, relative to the initial distance.

    100 * max(0, max_t (p - p_f) sign(p_f - p_0)) / |p_f - p_0|; None when the
    reference moves or the start is on the target (no direction to overshoot in).
    """
    if np.ptp(p_ref) > 1e-12:
        return None
    target, d = p_ref[-1], p_ref[-1] - p[0]
    if abs(d) < 1e-9:
        return None
    return float(100.0 * max(0.0, float(np.max((p - target) * math.copysign(1.0, d)))) / abs(d))


def final_error(ex, ey):
    """|e| at the last communication point [m]."""
    return float(math.hypot(ex[-1], ey[-1]))


def rms_error(t, ex, ey, t_from):
    """RMS of |e| over the samples at and after t_from [s] from the start [m]; None if t_from is None.

    The one RMS error: rms_error from the settling time, rms_error_after_transient from TRANSIENT.
    """
    if t_from is None:
        return None
    after = (t - t[0]) >= t_from - 1e-12
    return float(np.sqrt(np.mean(ex[after] ** 2 + ey[after] ** 2))) if after.any() else None


def chattering(t, *taus):
    """Total variation of u per second in the 1-norm, sum_k sum_i |dtau_i| / duration [N.m/s].

    Over every row: a row where the controller did not sample (a controller at its own
    step d h changes u every d-th row) holds u and adds 0, so the sum is the same as over
    the controller's samples.
    """
    duration = t[-1] - t[0]
    if duration <= 0:
        return 0.0
    return float(sum(np.abs(np.diff(u)).sum() for u in taus) / duration)


def chattering_inf(t, *taus, t_from=0.0):
    """Total variation of u per second in the infinity norm, sum_k max_i |dtau_i| / duration [N.m/s].

    The largest joint's torque step at each sample, summed: what the fastest-moving actuator
    must follow. Held rows add 0, as in chattering. t_from [s after the start]: only the steps
    that end at or after it, over the duration from it (chattering_inf_after_transient: from
    TRANSIENT); None gives None.
    """
    if t_from is None:
        return None
    start = t[0] + t_from
    duration = t[-1] - start
    if duration <= 0 or len(t) < 2:
        return 0.0 if t_from == 0.0 else None
    steps = np.abs(np.diff(np.vstack(taus), axis=1)).max(axis=0)
    return float(steps[(t[1:] - t[0]) >= t_from - 1e-12].sum() / duration)


def hf_share(t, *taus):
    """Fraction [-] of the torques' power above HF_CUTOFF: sum_i P_i(f > 50 Hz) / sum_i P_i(f).

    P_i: the one-sided periodogram (scipy.signal.periodogram, boxcar window) of tau_i minus its
    mean, sampled at the base step (the communication points, uniform); summed over the joints.
    A torque with no power at all (constant, or under two samples) has none above 50 Hz: 0.
    """
    if len(t) < 2 or t[-1] <= t[0]:
        return 0.0
    fs = (len(t) - 1) / (t[-1] - t[0])
    f, p = _signal.periodogram(np.vstack(taus), fs=fs, detrend="constant", axis=1)
    total = float(p.sum())
    return float(p[:, f > HF_CUTOFF].sum() / total) if total > 0 else 0.0


def saturated_time(t, saturated):
    """Time [s] the actuator was saturated: sum of t_k+1 - t_k over the rows k where `saturated` is 1.

    A row's flag holds over [t_k, t_k+1), like the torque. The master reads Boolean outputs only
    at stored rows (-1 elsewhere): an unread row holds the last read flag (0 before the first).
    None without a `saturated` column (no actuator).
    """
    if saturated is None:
        return None
    flag = np.asarray(saturated, dtype=float)
    held = flag[np.maximum.accumulate(np.where(flag >= 0, np.arange(len(flag)), 0))]
    return float(np.sum(np.diff(t) * (held[:-1] > 0.5))) if len(t) > 1 else 0.0


def finite_prefix(*signals):
    """The signals cut before their first sample where any of them is not finite (NaN, +-inf).

    A diverging run's state overflows at its end: the KPIs measure what it did until then.
    """
    arrays = [np.asarray(s, dtype=float) for s in signals]
    bad = ~np.isfinite(np.vstack(arrays)).all(axis=0)
    n = int(np.argmax(bad)) if bad.any() else len(bad)
    return [a[:n] for a in arrays]


def compute(t, x, y, x_ref, y_ref, *taus, problem=None, saturated=None, commands=None):
    """Every KPI, as a dict keyed by NAMES (all None without a finite sample); taus: tau1, ..., tauN.

    problem: "regulation" or "tracking" (problem_of), where the transient ends; None gives no
    rms_error_after_transient. saturated: the run's `saturated` column, or None without an actuator.
    commands: with an actuator, the controller's commands tau1..tauN (taus are then the applied
    torques): adds COMMAND, their total variation per second.
    """
    n = len(taus)
    t, x, y, x_ref, y_ref, *taus = finite_prefix(t, x, y, x_ref, y_ref, *taus, *(commands or ()))
    taus, commands = taus[:n], (taus[n:] if commands is not None else None)
    names = NAMES + (COMMAND if commands is not None else ())
    if not len(t):
        return {name: None for name in names}
    if saturated is not None:
        saturated = np.asarray(saturated)[:len(t)]
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow becomes None below, not a warning
        out = _all(t, x, y, x_ref, y_ref, taus)
        out.update(chattering_inf=chattering_inf(t, *taus), hf_share=hf_share(t, *taus),
                   saturated_time=saturated_time(t, saturated),
                   rms_error_after_transient=rms_error(t, x - x_ref, y - y_ref, TRANSIENT.get(problem)),
                   chattering_inf_after_transient=chattering_inf(t, *taus, t_from=TRANSIENT.get(problem)))
        if commands is not None:
            out["chattering_command"] = chattering(t, *commands)
    # finite inputs can still overflow (an integral of 1e308 N.m): kpis.json holds no NaN or inf
    return {k: finite(v) for k, v in out.items()}


def _all(t, x, y, x_ref, y_ref, taus):
    """Every KPI of finite signals (SI units), before the non-finite ones become None."""
    ex, ey = x - x_ref, y - y_ref
    ts = settling_time(t, x, y, x_ref, y_ref)
    return {
        "int_avg_error": int_avg_error(t, ex, ey),
        "int_einf": int_einf(t, ex, ey),
        "max_uinf": max_uinf(*taus),
        "int_uinf": int_uinf(t, *taus),
        "settling_time": ts,
        "overshoot_x": overshoot(x, x_ref),
        "overshoot_y": overshoot(y, y_ref),
        "final_error": final_error(ex, ey),
        "rms_error": rms_error(t, ex, ey, ts),
        "chattering": chattering(t, *taus),
    }
