"""Key performance indicators of one run, from every communication point.

Notation: t_k the communication points, e = p - p_d the TCP error [m],
u = (tau1, ..., tauN) the joint torques held over [t_k, t_k+1) [N.m]. Integrals use
the trapezoid rule over the communication points. A KPI that does not
exist for a run (a settling time that never comes) is None; so is one
that cannot be computed (no sample, or a value that is not finite).
A run whose state turned non-finite is measured up to its last finite sample.
"""

import math

import numpy as np

NAMES = ("int_avg_error", "int_einf", "max_uinf", "int_uinf", "settling_time",
         "overshoot_x", "overshoot_y", "final_error", "rms_error", "chattering")
BAND = 0.02  # settling band, fraction of |z_d|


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


def _trapz(y, t):
    return float(np.trapezoid(y, t)) if len(t) > 1 else 0.0


def int_avg_error(t, ex, ey):
    """Integral of the average absolute error, int (|e_x| + |e_y|) / 2 dt [m.s] (thesis)."""
    return _trapz(0.5 * (np.abs(ex) + np.abs(ey)), t)


def int_einf(t, ex, ey):
    """Integral of the infinity norm of the error, int max(|e_x|, |e_y|) dt [m.s] (thesis)."""
    return _trapz(np.maximum(np.abs(ex), np.abs(ey)), t)


def uinf(*taus):
    """||u||_inf = max_i |tau_i| per sample [N.m]."""
    return np.max(np.abs(np.vstack(taus)), axis=0)


def max_uinf(*taus):
    """Peak control effort, max_k max_i |tau_i| [N.m] (thesis)."""
    return float(np.max(uinf(*taus))) if len(taus[0]) else 0.0


def int_uinf(t, *taus):
    """Integral of the infinity norm of the input, int max_i |tau_i| dt [N.m.s] (thesis)."""
    return _trapz(uinf(*taus), t)


def settling_time(t, x, y, x_ref, y_ref):
    """Time [s] from the start after which |z| stays within 2 % of |z_d| for good.

    The band is BAND * |z_d(t)| around |z_d(t)|: for a set point, 2 % of the
    final |z_d|. None if |z| is outside the band at the last sample.
    """
    r = np.hypot(x, y)
    rd = np.hypot(x_ref, y_ref)
    outside = np.abs(r - rd) > BAND * rd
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


def rms_error(t, ex, ey, t_settle):
    """RMS of |e| over the samples at and after the settling time [m]; None if never settled."""
    if t_settle is None:
        return None
    after = (t - t[0]) >= t_settle - 1e-12
    return float(np.sqrt(np.mean(ex[after] ** 2 + ey[after] ** 2)))


def chattering(t, *taus):
    """Total variation of u per second, sum_k sum_i |dtau_i| / duration [N.m/s]."""
    duration = t[-1] - t[0]
    if duration <= 0:
        return 0.0
    return float(sum(np.abs(np.diff(u)).sum() for u in taus) / duration)


def finite_prefix(*signals):
    """The signals cut before their first sample where any of them is not finite (NaN, +-inf).

    A diverging run's state overflows at its end: the KPIs measure what it did until then.
    """
    arrays = [np.asarray(s, dtype=float) for s in signals]
    bad = ~np.isfinite(np.vstack(arrays)).all(axis=0)
    n = int(np.argmax(bad)) if bad.any() else len(bad)
    return [a[:n] for a in arrays]


def compute(t, x, y, x_ref, y_ref, *taus):
    """Every KPI, as a dict keyed by NAMES (all None without a finite sample); taus: tau1, ..., tauN."""
    t, x, y, x_ref, y_ref, *taus = finite_prefix(t, x, y, x_ref, y_ref, *taus)
    if not len(t):
        return {name: None for name in NAMES}
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow becomes None below, not a warning
        out = _all(t, x, y, x_ref, y_ref, taus)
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
