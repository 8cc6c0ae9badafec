"""The time-series figures (harness.report.time_figures) over data that is missing, empty or not finite:
no exception, no empty plot. A figure with nothing to draw returns None and writes no file; one with
some data draws it and says "no data" on the panels (log axes) that have none; the `drawn` fixture
(conftest.py) records what each saved figure shows."""

import math

import numpy as np
import pytest

from harness.core import arms, series
from harness.core.series import RunData
from harness.report import time_figures


def _table(n=201, exact=False):
    """A full-rate run table: the TCP approaching a fixed target, torques decaying (all zero if exact)."""
    t = np.linspace(0.0, 0.2, n)
    x_ref, y_ref = np.full(n, 0.0866), np.full(n, 0.25)
    decay = 0.0 if exact else 1.0
    x = x_ref - decay * 0.05 * np.exp(-t / 0.05)
    y = y_ref - decay * 0.03 * np.exp(-t / 0.05)
    tau = decay * 20 * np.exp(-t / 0.05) * np.cos(300 * t)
    return {"time": t, "x": x, "y": y, "x_ref": x_ref, "y_ref": y_ref, "tau1": tau, "tau2": -tau,
            "sigma_re": x - x_ref, "sigma_im": y - y_ref}


def _with_nonfinite(table):
    out = {k: v.copy() for k, v in table.items()}
    for k in ("x", "tau1", "sigma_re"):
        out[k][120:] = np.nan
    out["y"][150] = math.inf
    out["tau2"][160] = -math.inf
    return out


def _one_row(table):
    return {k: v[:1] for k, v in table.items()}


def _run(controller, table, status="ok", envelope="compute"):
    if envelope == "compute":
        envelope = series.envelope(table, arms.planar(2)) if table and len(table["time"]) else {}
    return RunData("regulation/ideal/" + controller, {"problem": "regulation", "variant": "ideal",
                                                      "controller": controller},
                   {"status": status, "reason": "", "failed_at": 0.12 if status != "ok" else None},
                   timeseries=table, envelope=envelope)


EMPTY_CASES = {  # a group's runs whose data no figure can draw
    "no files": [_run("cv_smc", None, "error", envelope=None), _run("pid", None, "failed", envelope=None)],
    "no rows": [_run("cv_smc", {k: np.zeros(0) for k in _table()}, "failed")],
    "one row": [_run("cv_smc", _one_row(_table()), "failed"), _run("pid", _one_row(_table()), "failed")],
    "all NaN time": [_run("cv_smc", dict(_table(), time=np.full(201, np.nan)), "failed", envelope={})],
    "missing columns": [_run("cv_smc", {"time": np.linspace(0, 1, 5)}, "failed", envelope={})],
}
FIGURES = time_figures.FIGURES


@pytest.mark.parametrize("case", list(EMPTY_CASES))
@pytest.mark.parametrize("kind", list(FIGURES))
def test_time_series_figure_without_data_is_not_drawn(case, kind, tmp_path, drawn):
    path = tmp_path / ("%s.png" % kind)
    assert FIGURES[kind](EMPTY_CASES[case], "regulation, ideal", str(path)) is None
    assert not path.exists() and not drawn


DATA_CASES = {
    "normal": lambda: [_run("cv_smc", _table()), _run("pid", _table())],
    "non-finite tail": lambda: [_run("cv_smc", _with_nonfinite(_table()), "failed"), _run("pid", _table())],
    "only a failed run": lambda: [_run("cv_smc", _with_nonfinite(_table()), "failed"),
                                  _run("pid", None, "error", envelope=None)],
    "exact (zero error and torque)": lambda: [_run("cv_smc", _table(exact=True))],
    "two rows": lambda: [_run("cv_smc", {k: v[:2] for k, v in _table().items()})],
}


@pytest.mark.parametrize("case", list(DATA_CASES))
@pytest.mark.parametrize("kind", list(FIGURES))
def test_time_series_figure_draws_the_data_there_is(case, kind, tmp_path, drawn, png_ok):
    path = str(tmp_path / ("%s.png" % kind))
    assert FIGURES[kind](DATA_CASES[case](), "regulation, ideal", path) == path
    png_ok(path)
    (fig,) = drawn
    if case == "exact (zero error and torque)" and kind == "kpis":
        # the average error is 0 throughout: its log panel says so instead of an empty log axis
        assert fig["yscales"][0] == "linear"
        assert any("no positive value" in t for t in fig["texts"])
    if case in ("non-finite tail", "only a failed run") and kind in ("response", "inputs"):
        assert any("FAILED at t = 0.12 s" in t for t in fig["texts"])


def test_failed_note_shows_the_status_as_saved(tmp_path, drawn):
    runs = [_run("cv_smc", _table()), _run("pid", _table(), status="error")]
    runs[1].report["failed_at"] = None
    time_figures.fig_response(runs, "t", str(tmp_path / "r.png"))
    assert "PID ERROR" in drawn[0]["texts"]
