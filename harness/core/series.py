"""Per-window aggregates of a run's full-rate signals, and reading a saved run back.

A campaign stores each run's time series decimated (timeseries.csv), but a
sampled sliding-mode law chatters from one 0.1 ms step to the next: a
decimated torque shows one phase of a period-2 cycle and hides the
chattering. So the campaign also writes envelope.csv, computed from every
sample: the time axis cut into windows of W steps (about ENVELOPE_ROWS
windows per run), and per window the min / max / mean of the torques and
the sliding surfaces, the mean and max of the thesis's error and effort
measures (for the 3-link arm also the range of theta3 and the mean and max
of the controller's null_speed), and their running integrals (trapezoid rule over every sample,
so the last value of a running integral is the run's KPI).

Row i of envelope.csv belongs to the window [k_i, k_{i+1}) of sample
indices; its `time` is t at k_i and its `cum_*` columns the integral from
the start up to t_{k_i}. The last row is the last sample alone.
"""

import csv
import functools
import io
import json
from pathlib import Path

import numpy as np

from . import arms, kpis

ENVELOPE_ROWS = 1000
ENVELOPE_FILE = "envelope.csv"

# TCP sliding surface components (x, y) [m] per controller diagnostic naming.
SIGMA_COLUMNS = (("sigma_re", "sigma_im"), ("sigma1", "sigma2"))


def window_steps(n_rows):
    """Samples per envelope window for a run of n_rows samples: even, so that the mean of a
    period-2 chattering cycle (a sampled sliding mode's) is its centre, not one of its phases."""
    w = max(1, -(-(n_rows - 1) // ENVELOPE_ROWS))
    return w + (w % 2)


def envelope(table, arm, window=None):
    """Window aggregates of a run table (column -> full-rate array) of an arm's run
    (harness.core.arms.Arm: its self-motion joint, if redundant); dict of arrays."""
    t = np.asarray(table["time"], dtype=float)
    n = len(t)
    if n == 0:
        return {}
    w = window or window_steps(n)
    idx = np.arange(0, n, w)
    if idx[-1] != n - 1:
        idx = np.append(idx, n - 1)
    counts = np.diff(np.append(idx, n)).astype(float)

    def mn(a):
        return np.minimum.reduceat(a, idx)

    def mx(a):
        return np.maximum.reduceat(a, idx)

    def mean(a):
        return np.add.reduceat(a, idx) / counts

    from scipy.integrate import cumulative_trapezoid  # here: the report's processes need not load scipy

    out = {"time": t[idx]}
    taus = [(name, np.asarray(table[name], float)) for name in TORQUES if name in table]
    for name, a in taus:
        out[name + "_min"], out[name + "_max"], out[name + "_mean"] = mn(a), mx(a), mean(a)
    uinf = kpis.uinf(*(a for _, a in taus))
    # the TCP's error per axis: x, y (planar arms), and z for the spatial arm
    errs = [np.abs(np.asarray(table[c], float) - np.asarray(table[c + "_ref"], float))
            for c in ("x", "y", "z") if c in table and c + "_ref" in table]
    eavg = sum(errs) / len(errs)
    einf = functools.reduce(np.maximum, errs)
    e2 = sum(e * e for e in errs)
    out["uinf_max"], out["uinf_mean"] = mx(uinf), mean(uinf)
    out["eavg_max"], out["eavg_mean"] = mx(eavg), mean(eavg)
    out["e2_mean"] = mean(e2)
    out["cum_eavg"] = cumulative_trapezoid(eavg, t, initial=0.0)[idx]
    out["cum_einf"] = cumulative_trapezoid(einf, t, initial=0.0)[idx]
    out["cum_uinf"] = cumulative_trapezoid(uinf, t, initial=0.0)[idx]
    joint = arm.self_motion   # a redundant arm's self-motion: how far its joint goes, how fast the null space moves
    if joint is not None and joint in table:
        a = np.asarray(table[joint], float)
        out[joint + "_min"], out[joint + "_max"] = mn(a), mx(a)
    if "null_speed" in table:
        a = np.asarray(table["null_speed"], float)
        out["null_speed_max"], out["null_speed_mean"] = mx(a), mean(a)
    for cx, cy in SIGMA_COLUMNS:
        if cx in table and cy in table:
            sx, sy = np.asarray(table[cx], float), np.asarray(table[cy], float)
            mod = np.hypot(sx, sy)
            out["sigx_min"], out["sigx_max"], out["sigx_mean"] = mn(sx), mx(sx), mean(sx)
            out["sigy_min"], out["sigy_max"], out["sigy_mean"] = mn(sy), mx(sy), mean(sy)
            out["smod_min"], out["smod_max"], out["smod_mean"] = mn(mod), mx(mod), mean(mod)
            break
    return out


def envelope_csv(env):
    """The envelope as CSV text (9 significant digits: plotting data, not KPIs)."""
    names = list(env)
    lines = [",".join(names)]
    cols = [env[k] for k in names]
    for row in zip(*cols):
        lines.append(",".join("%.9g" % v for v in row))
    return "\n".join(lines) + "\n"


def read_csv_columns(path):
    """A numeric CSV with a header row -> {column: float array}; None if missing, empty or unreadable.

    Unreadable: rows that are not numbers or not as wide as the header (a file cut short
    by a lost worker). The report then treats the run as having no such data.
    """
    path = Path(path)
    if not path.is_file():
        return None
    with open(path, newline="") as f:
        header = f.readline().strip().split(",")
        if not header or header == [""]:
            return None
        body = f.read()
    if not body.strip():  # a header only: a run that stopped before its first stored row
        return {h: np.zeros(0) for h in header}
    try:
        data = np.loadtxt(io.StringIO(body), delimiter=",", ndmin=2)
    except ValueError:
        return None
    if data.shape[1] != len(header):
        return None
    return {h: data[:, i] for i, h in enumerate(header)}


# The columns series.envelope reads.
TORQUES = tuple("tau%d" % i for i in range(1, 7))   # those a run has (2-link: tau1, tau2; UR5: six)
ENVELOPE_INPUTS = ("time", "x", "y", "x_ref", "y_ref", "tau1", "tau2")  # and tau3.. and z if the arm has them


class RunData:
    """One saved run: its axes, kpis.json and (lazily) its time series and envelope.

    Tests may build one directly with `timeseries=` / `envelope=` / `scenario=` dicts instead of a path.
    """

    def __init__(self, run_id, axes, report, path=None, timeseries=None, envelope=None, scenario=None):
        self.id = run_id
        self.axes = dict(axes)
        self.report = report or {}
        self.path = Path(path) if path is not None else None
        for name, value in (("timeseries", timeseries), ("envelope", envelope), ("scenario", scenario)):
            if value is not None:
                self.__dict__[name] = value

    @property
    def status(self):
        return self.report.get("status", "missing")

    @property
    def ok(self):
        return self.status == "ok"

    @property
    def reason(self):
        return self.report.get("reason", "")

    @property
    def kpis(self):
        return self.report.get("kpis") or {}

    def __getitem__(self, axis):
        return self.axes[axis]

    @functools.cached_property
    def timeseries(self):
        if self.path is None:
            return None
        return read_csv_columns(self.path / "timeseries.csv")

    @functools.cached_property
    def envelope(self):
        """The stored envelope; else one computed from the (decimated) time series."""
        env = read_csv_columns(self.path / ENVELOPE_FILE) if self.path is not None else None
        ts = self.timeseries
        if (env is None and ts is not None and all(c in ts for c in ENVELOPE_INPUTS)
                and len(ts["time"]) > 1):
            env = envelope(ts, arms.describe(self.scenario), window=1)
        return env

    @functools.cached_property
    def scenario(self):
        if self.path is None or not (self.path / "scenario.toml").is_file():
            return {}
        import tomllib
        return tomllib.loads((self.path / "scenario.toml").read_text())


def load_run(path, run_id, axes):
    """RunData of a run folder (kpis.json required)."""
    path = Path(path)
    report = json.loads((path / "kpis.json").read_text())
    return RunData(run_id, axes, report, path)


def rows_csv(columns, rows):
    """CSV text of rows (dicts); None -> empty cell; floats in shortest round-trip form."""
    def cell(v):
        if v is None:
            return ""
        if isinstance(v, float):
            return repr(v)
        return str(v)

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for r in rows:
        w.writerow([cell(r.get(c)) for c in columns])
    return buf.getvalue()
