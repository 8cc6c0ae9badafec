"""The thesis's claims (a)-(f) (its chapter 5, sections 5.3 to 5.5; docs/study.md, One settling time for every controller), checked against a campaign's runs.

Every number in the claims table is computed here from the runs' KPIs
(kpis.json, from every sample) and envelope.csv (window aggregates of
every sample, harness.core.series); nothing is typed in. Each claim is split
into sub-conditions ("flags"), one per controller or pair it speaks of:

    holds          every flag is true
    partly         some flags are true
    does not hold  no flag is true
    not evaluated  a run the claim needs is not in the campaign, was not run
                   ("missing") or could not be run ("error"), or is too short

A failed run counts as a false flag (a diverged controller does not reach
its target), except in (d), where a failed PID or SFC does miss its
target as the claim says; an "error" run says nothing about the controller, so it
leaves the claim not evaluated. A KPI or window mean that is missing,
None or not finite is "no data" in the evidence and a false flag. The
thresholds below turn the thesis's words into numbers; each is stated in
the table's "rule" column.
"""

import math

import numpy as np

from ..core.kpis import BAND, finite
from ..core.thesis import CONTROLLERS, LABELS

SMC = ("cv_smc", "rv_smc")
LINEAR = ("sfc", "pid")

# (a) "reach the regulation target in about 0.3 s": the KPI settling time of |z|
# (2 % band) within +-1/3 of 0.3 s, and the final error inside that 2 % band.
SETTLE_RANGE = (0.2, 0.4)
TARGET_BAND = BAND  # the settling KPI's band
# (b) "overshoot": the larger of the x and y overshoots (% of the initial distance) above 1 %.
OVERSHOOT_MIN = 1.0
# (c) "about a tenth": peak ||u||_inf of each SMC over each linear controller within a factor 2 of 1/10.
TENTH_RANGE = (0.05, 0.2)
# (d) "miss the target" / "hold": the steady error (RMS of |e| over the last fifth of the run)
# under the perturbation exceeds the same controller's ideal-run steady error by more than 1 mm
# (about the RV-SMC's own chattering offset h k / 2 = 1.25 mm per axis), or not.
STEADY_FRACTION = 0.2
MISS_DELTA = 1e-3
# (e) "lowest error once converged": RMS of |e| over t >= 1 s (every controller's initial
# transient is over by then) lowest of the four; "far less control effort": the CV-SMC's
# integral and peak of ||u||_inf at most a third of the RV-SMC's.
CONVERGED_FROM = 1.0
FAR_LESS = 1.0 / 3.0
# (f) "error rises near t = 4.7 s": mean average error (|e_x| + |e_y|)/2 over 4.7 +- 0.5 s at
# least 1.5 times its mean over the rest of t >= 1 s.
SINGULAR_T = 4.7
SINGULAR_HALF_WIDTH = 0.5
RISE_RATIO = 1.5


def verdict(flags):
    flags = list(flags)
    if all(flags):
        return "holds"
    if any(flags):
        return "partly"
    return "does not hold"


def as_verb(verdict):
    """A verdict as a verb phrase for a sentence: "holds", "holds partly", "does not hold"."""
    return {"holds": "holds", "partly": "holds partly", "does not hold": "does not hold"}.get(verdict, verdict)


NO_DATA = "no data"


def mm_text(v):
    """A length [m] as text in mm; "no data" for None or a non-finite value."""
    v = finite(v)
    return NO_DATA if v is None else "%.3g mm" % (1e3 * v)


def number_text(v, unit="", fmt="%.3g"):
    v = finite(v)
    return NO_DATA if v is None else (fmt % v) + (" " + unit if unit else "")


def finite_ratio(a, b):
    """a / b as a finite float; None if either is missing or b is zero (no ratio to speak of)."""
    return finite(a / b) if a is not None and b else None


def kpi_of(run, name):
    """A KPI of an ok run as a finite float; None for a run that is not ok or a missing / non-finite value."""
    return finite(run.kpis.get(name)) if run.ok else None


class _Missing(Exception):
    pass


class Table:
    """Runs of the thesis matrix by (problem, variant, controller)."""

    def __init__(self, runs):
        self.cells = {}
        for r in runs:
            extra = set(r.axes) - {"problem", "variant", "controller"}
            if extra:
                continue  # claims are about the matrix itself, not sweeps or Monte Carlo samples
            self.cells[(r.axes.get("problem"), r.axes.get("variant"), r.axes.get("controller"))] = r

    def get(self, problem, variant, controller):
        """The run; _Missing unless it ran and is ok or failed (an "error" run is no evidence)."""
        r = self.cells.get((problem, variant, controller))
        rid = "%s/%s/%s" % (problem, variant, controller)
        if r is None:
            raise _Missing("needs run %s, which is not in this campaign" % rid)
        # folders from before the "error" status mark harness failures with stage "infrastructure"
        if r.status not in ("ok", "failed") or r.report.get("stage") == "infrastructure":
            why = (": %s" % r.reason) if r.reason and r.status != "missing" else ""
            raise _Missing("needs run %s, which is %s%s" % (rid, "error" if r.status == "failed" else r.status,
                                                             why))
        return r


def _envelope(run, *columns):
    """The run's envelope if it has a time axis and these columns, else None."""
    env = run.envelope
    if not env or "time" not in env or not len(env["time"]) or any(c not in env for c in columns):
        return None
    return env


def _weights(env):
    """Window start times [s] and widths [s] of an envelope (one window of weight 1 if one row)."""
    t = np.asarray(env["time"], float)
    if len(t) < 2:
        return t, np.ones_like(t)
    w = np.diff(t)
    return t[:-1], w


def window_mean(run, column, t0, t1):
    """Time-weighted mean of an envelope column over windows starting in [t0, t1); None if none."""
    env = _envelope(run, column)
    if not run.ok or env is None:
        return None
    t, w = _weights(env)
    v = np.asarray(env[column], float)[:len(t)]
    sel = (t >= t0 - 1e-12) & (t < t1 - 1e-12)
    return _weighted_mean(v, w, sel)


def _weighted_mean(v, w, sel):
    """Mean of v weighted by w over sel and the finite values; None if none (or zero weight)."""
    sel = sel & np.isfinite(v) & np.isfinite(w)
    if not sel.any() or np.sum(w[sel]) <= 0:
        return None
    return finite(np.sum(v[sel] * w[sel]) / np.sum(w[sel]))


def rms_error(run, t0, t1=math.inf):
    m = window_mean(run, "e2_mean", t0, t1)
    return None if m is None or m < 0 else math.sqrt(m)


def duration(run):
    """Time [s] from the envelope's first to its last row; None without a finite one."""
    env = _envelope(run)
    return None if env is None else finite(env["time"][-1] - env["time"][0])


def _require(run, t_needed):
    """A run that ended (ok) before t_needed cannot speak for the claim: not evaluated."""
    d = duration(run)
    if not run.ok:
        return
    if d is None:
        raise _Missing("needs run %s up to t = %g s; it has no time series" % (run.id, t_needed))
    if float(run.envelope["time"][0]) + d < t_needed - 1e-9:
        raise _Missing("needs run %s up to t = %g s; it ends at t = %.3g s" % (run.id, t_needed,
                                                                               run.envelope["time"][0] + d))


def steady_error(run):
    d = duration(run)
    if not run.ok or d is None:
        return None
    t0 = float(run.envelope["time"][0])
    return rms_error(run, t0 + (1.0 - STEADY_FRACTION) * d)


def _target_band(run):
    """Half-width [m] of the 2 % band around the final target |z_d|; None without a finite target."""
    ts = run.timeseries
    if ts is None or not len(ts.get("x_ref", ())) or not len(ts.get("y_ref", ())):
        return None
    return finite(TARGET_BAND * math.hypot(ts["x_ref"][-1], ts["y_ref"][-1]))


def _settling_text(run, ts):
    """A settling time [s]; a stored None is a run that never settles, a missing or non-finite one no data."""
    if ts is not None:
        return "%.3f s" % ts
    return "never settles" if "settling_time" in run.kpis and run.kpis["settling_time"] is None else NO_DATA


def _claim_a(tab):
    parts, flags, numbers, reasons = [], [], {}, []
    for c in CONTROLLERS:
        r = tab.get("regulation", "ideal", c)
        ts, fe = kpi_of(r, "settling_time"), kpi_of(r, "final_error")
        band = _target_band(r)
        ok = (ts is not None and SETTLE_RANGE[0] <= ts <= SETTLE_RANGE[1] and fe is not None
              and (band is None or fe <= band))
        flags.append(ok)
        numbers[c] = {"settling_time": ts, "final_error": fe}
        if not r.ok:  # a reason the previous run gave already is not repeated
            parts.append("%s %s (%s)" % (LABELS[c], r.status, "same reason" if r.reason in reasons else r.reason))
            reasons.append(r.reason)
        else:
            parts.append("%s %s (final |e| %s)" % (LABELS[c], _settling_text(r, ts), mm_text(fe)))
    return {"scope": "regulation, ideal",
            "rule": "settling time of |z| (2 %% band) in [%.2f, %.2f] s and final |e| within the band, "
                    "for each of the four" % SETTLE_RANGE,
            "evidence": "settling time: " + "; ".join(parts), "numbers": numbers, "flags": flags}


def _claim_b(tab):
    parts, flags, numbers = [], [], {}
    for c in CONTROLLERS:
        r = tab.get("regulation", "ideal", c)
        ox, oy = kpi_of(r, "overshoot_x"), kpi_of(r, "overshoot_y")
        os_ = max([v for v in (ox, oy) if v is not None], default=None)
        numbers[c] = {"overshoot_x": ox, "overshoot_y": oy}
        if c in LINEAR:
            flags.append(os_ is not None and os_ > OVERSHOOT_MIN)
        parts.append("%s x %s, y %s" % (LABELS[c], number_text(ox, "%"), number_text(oy, "%")) if r.ok
                     else "%s %s" % (LABELS[c], r.status))
    return {"scope": "regulation, ideal",
            "rule": "max(overshoot x, overshoot y) > %g %% of the initial distance, for PID and SFC"
                    % OVERSHOOT_MIN,
            "evidence": "overshoot: " + "; ".join(parts), "numbers": numbers, "flags": flags}


def _claim_c(tab):
    peak, shown = {}, {}
    for c in CONTROLLERS:
        r = tab.get("regulation", "ideal", c)
        peak[c] = kpi_of(r, "max_uinf")
        shown[c] = number_text(peak[c], "N.m", "%.4g") if r.ok else r.status
    flags, ratios = [], {}
    for s in SMC:
        for lin in LINEAR:
            q = finite_ratio(peak[s], peak[lin])
            ratios["%s/%s" % (s, lin)] = q
            flags.append(q is not None and TENTH_RANGE[0] <= q <= TENTH_RANGE[1])
    ev = "peak ||u||_inf: " + ", ".join("%s %s" % (LABELS[c], shown[c]) for c in CONTROLLERS)
    ev += "; SMC/linear ratios: " + ", ".join("%s/%s %s" % (LABELS[k.split("/")[0]], LABELS[k.split("/")[1]],
                                                             number_text(v, "", "%.3g")) for k, v in ratios.items())
    return {"scope": "regulation, ideal",
            "rule": "each SMC's peak ||u||_inf / each linear controller's in [%g, %g] (1/10 within a factor 2)"
                    % TENTH_RANGE,
            "evidence": ev, "numbers": {"max_uinf": peak, "ratios": ratios}, "flags": flags}


def _claim_d(tab):
    flags, parts, numbers = [], [], {}
    ideal = {c: steady_error(tab.get("regulation", "ideal", c)) for c in CONTROLLERS}
    for variant in ("disturbance", "uncertainty"):
        cells = []
        for c in CONTROLLERS:
            r = tab.get("regulation", variant, c)
            e = steady_error(r)
            delta = None if e is None or ideal[c] is None else e - ideal[c]
            if not r.ok:
                missed = True    # a failed run misses its target
            elif delta is None:
                missed = None    # no data (this run's or the ideal run's): evidence neither way
            else:
                missed = delta > MISS_DELTA
            flags.append(missed is not None and (missed if c in LINEAR else not missed))
            numbers["%s/%s" % (variant, c)] = {"steady_error": e, "ideal_steady_error": ideal[c], "delta": delta}
            cells.append("%s %s (%s%s)" % (LABELS[c], mm_text(e), "+" if (delta or 0) >= 0 else "-",
                                           mm_text(abs(delta)) if delta is not None else NO_DATA)
                         if r.ok else "%s %s" % (LABELS[c], r.status))
        parts.append("%s: %s" % (variant, ", ".join(cells)))
    return {"scope": "regulation, disturbance and uncertainty",
            "rule": "steady error = RMS |e| over the last %d %% of the run; a controller misses the target if it "
                    "exceeds its ideal-run value by more than %g mm, holds it otherwise; PID and SFC must miss, "
                    "the SMCs hold (8 cases)" % (100 * STEADY_FRACTION, 1e3 * MISS_DELTA),
            "evidence": "steady error (change from ideal): " + "; ".join(parts), "numbers": numbers,
            "flags": flags}


def _claim_e(tab):
    err, int_u, max_u, shown = {}, {}, {}, {}
    for c in CONTROLLERS:
        r = tab.get("tracking", "ideal", c)
        _require(r, CONVERGED_FROM + 0.5)
        err[c] = rms_error(r, CONVERGED_FROM) if r.ok else None
        shown[c] = mm_text(err[c]) if r.ok else r.status
        int_u[c] = kpi_of(r, "int_uinf")
        max_u[c] = kpi_of(r, "max_uinf")
    valid = {c: v for c, v in err.items() if v is not None}
    lowest = min(valid, key=valid.get) if valid else None
    r_int = finite_ratio(int_u["cv_smc"], int_u["rv_smc"])
    r_max = finite_ratio(max_u["cv_smc"], max_u["rv_smc"])
    flags = [lowest == "cv_smc" and err["cv_smc"] is not None,
             r_int is not None and r_int <= FAR_LESS, r_max is not None and r_max <= FAR_LESS]
    ev = ("RMS |e| for t >= %g s: %s (lowest: %s); CV-SMC / RV-SMC: integral of ||u||_inf %s / %s = %s, "
          "peak %s / %s = %s" % (CONVERGED_FROM, ", ".join("%s %s" % (LABELS[c], shown[c]) for c in CONTROLLERS),
                                 LABELS.get(lowest, NO_DATA), number_text(int_u["cv_smc"], "N.m.s", "%.4g"),
                                 number_text(int_u["rv_smc"], "N.m.s", "%.4g"), number_text(r_int),
                                 number_text(max_u["cv_smc"], "N.m", "%.4g"),
                                 number_text(max_u["rv_smc"], "N.m", "%.4g"), number_text(r_max)))
    return {"scope": "tracking, ideal",
            "rule": "CV-SMC has the lowest RMS |e| over t >= %g s of the four; its integral and its peak of "
                    "||u||_inf are each at most 1/3 of the RV-SMC's" % CONVERGED_FROM,
            "evidence": ev, "numbers": {"rms_error": err, "int_uinf": int_u, "max_uinf": max_u,
                                        "ratio_int_uinf": r_int, "ratio_max_uinf": r_max}, "flags": flags}


def _claim_f(tab):
    t0, t1 = SINGULAR_T - SINGULAR_HALF_WIDTH, SINGULAR_T + SINGULAR_HALF_WIDTH
    flags, parts, numbers = [], [], {}
    for c in LINEAR + SMC:
        r = tab.get("tracking", "ideal", c)
        _require(r, t1 + 0.5)
        near = window_mean(r, "eavg_mean", t0, t1)
        env = _envelope(r, "eavg_mean") if r.ok else None
        rest = None
        t_peak = None
        if env is not None:
            t, w = _weights(env)
            v = np.asarray(env["eavg_mean"], float)[:len(t)]
            rest = _weighted_mean(v, w, (t >= CONVERGED_FROM) & ~((t >= t0) & (t < t1)))
            after = (t >= CONVERGED_FROM) & np.isfinite(v)
            if after.any():
                t_peak = float(t[after][int(np.argmax(v[after]))])
        ratio = finite_ratio(near, rest)
        numbers[c] = {"near": near, "rest": rest, "ratio": ratio, "t_peak": t_peak}
        if c in LINEAR:
            flags.append(ratio is not None and ratio >= RISE_RATIO)
        parts.append("%s %s vs %s elsewhere = x%s, peak at t = %s" % (
            LABELS[c], mm_text(near), mm_text(rest), number_text(ratio, "", "%.2f"), number_text(t_peak, "s", "%.2f"))
            if r.ok else "%s %s" % (LABELS[c], r.status))
    return {"scope": "tracking, ideal",
            "rule": "mean (|e_x|+|e_y|)/2 over %.1f-%.1f s >= %.1f x its mean over the rest of t >= %g s, "
                    "for PID and SFC (SMCs shown for contrast)" % (t0, t1, RISE_RATIO, CONVERGED_FROM),
            "evidence": "mean average error near %.1f s: %s" % (SINGULAR_T, "; ".join(parts)),
            "numbers": numbers, "flags": flags}


CLAIMS = (
    ("a", "All four controllers reach the regulation target in about 0.3 s.", _claim_a),
    ("b", "PID and SFC overshoot.", _claim_b),
    ("c", "The SMCs' peak inputs are about a tenth of the linear controllers'.", _claim_c),
    ("d", "Under disturbance and mass uncertainty PID and SFC miss the target while both SMCs hold.", _claim_d),
    ("e", "In tracking the CV-SMC has the lowest error once converged and needs far less control effort "
          "than the RV-SMC.", _claim_e),
    ("f", "The linear controllers' error rises near t = 4.7 s, close to the singular configuration.", _claim_f),
)


def evaluate(runs):
    """The claims table: list of {id, claim, scope, rule, evidence, numbers, flags, verdict}."""
    tab = Table(runs)
    out = []
    for cid, text, fn in CLAIMS:
        try:
            res = fn(tab)
            res["verdict"] = verdict(res["flags"])
        except _Missing as exc:
            res = {"scope": "", "rule": "", "evidence": str(exc),
                   "numbers": {}, "flags": [], "verdict": "not evaluated"}
        res.update(id=cid, claim=text)
        out.append(res)
    return out
