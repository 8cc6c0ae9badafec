"""Figures over data that is missing, empty, zero or not finite: no exception, no empty plot.

A figure with nothing to draw returns None and writes no file; one with some data draws it and
says "no data" on the panels (log axes) that have none.
"""

import json
import math

import numpy as np
import pytest

from harness.report import figures
from harness.core import series
from harness.core.series import RunData

MISSING = object()  # the KPI key is absent from kpis.json
KINDS = {"None": None, "zero": 0.0, "negative zero": -0.0, "nan": math.nan, "inf": math.inf,
         "-inf": -math.inf, "missing": MISSING}
NO_POSITIVE = list(KINDS)  # none of the kinds is a positive finite value: nothing for a log bar


@pytest.fixture
def drawn(monkeypatch):
    """Records, per saved figure, the texts on its axes and the y scale of each axis."""
    saved = []
    real = figures.save

    def spy(fig, path):
        saved.append({"path": path, "texts": [t.get_text() for ax in fig.axes for t in ax.texts],
                      "yscales": [ax.get_yscale() for ax in fig.axes]})
        real(fig, path)

    monkeypatch.setattr(figures, "save", spy)
    return saved


def _row(variant, controller, status="ok", value=1.0, sample=None):
    """A summary row (harness.studies.results.summary_rows) whose every KPI is `value` (absent if MISSING)."""
    row = {"run": "regulation/%s/%s" % (variant, controller), "problem": "regulation", "variant": variant,
           "controller": controller, "status": status, "reason": "" if status == "ok" else "diverged"}
    if sample is not None:
        row["sample"] = sample
    if value is not MISSING:
        row.update(dict.fromkeys(figures.KPI_INFO, value))
    return row


def _png_ok(path):
    from PIL import Image

    img = Image.open(path)
    img.load()
    assert np.asarray(img.convert("L"), dtype=float).std() > 5


# --- KPI bars and box plots ----------------------------------------------------------------------

@pytest.mark.parametrize("kind", NO_POSITIVE)
def test_overview_without_a_positive_value_is_not_drawn(kind, tmp_path, drawn):
    rows = [_row("ideal", c, value=KINDS[kind]) for c in ("cv_smc", "pid")]
    rows += [_row("ideal", "sfc", "failed", value=None), _row("ideal", "rv_smc", "error", value=None)]
    path = tmp_path / "overview.png"
    assert figures.fig_overview(rows, "regulation", ["ideal"], ["cv_smc", "rv_smc", "sfc", "pid"], str(path)) is None
    assert not path.exists() and not drawn


@pytest.mark.parametrize("kind", NO_POSITIVE)
def test_overview_draws_what_has_a_value_and_labels_the_rest(kind, tmp_path, drawn):
    rows = [_row("ideal", "cv_smc", value=2.0), _row("ideal", "pid", value=KINDS[kind]),
            _row("ideal", "sfc", "failed", value=None), _row("ideal", "rv_smc", "error", value=None),
            _row("disturbance", "cv_smc", value=KINDS[kind])]
    path = str(tmp_path / "overview.png")
    assert figures.fig_overview(rows, "regulation", ["ideal", "disturbance"],
                                ["cv_smc", "rv_smc", "sfc", "pid"], path) == path
    _png_ok(path)
    (fig,) = drawn
    assert fig["yscales"] == ["log"] * 4
    texts = fig["texts"]
    # each panel: the statuses as saved, and the PID value that has no bar on a log axis
    assert texts.count("failed") == 4 and texts.count("error") == 4
    expected = "0" if KINDS[kind] == 0.0 else figures.NO_DATA
    assert texts.count(expected) == 4 * 2  # PID ideal and CV-SMC disturbance, in each panel


def test_overview_panel_without_value_says_no_data(tmp_path, drawn):
    # only int_uinf has a value: the other three panels stay linear and say so
    row = _row("ideal", "pid", value=None)
    row["int_uinf"] = 3.0
    path = str(tmp_path / "overview.png")
    assert figures.fig_overview([row], "regulation", ["ideal"], ["pid"], path) == path
    (fig,) = drawn
    panels = dict(zip(figures.OVERVIEW_KPIS, fig["yscales"]))
    assert panels == {"int_avg_error": "linear", "int_uinf": "log", "max_uinf": "linear", "final_error": "linear"}
    assert sum("no positive value" in t for t in fig["texts"]) == 3


@pytest.mark.parametrize("kind", NO_POSITIVE)
def test_box_plots(kind, tmp_path, drawn):
    value = KINDS[kind]
    every = lambda row: True  # noqa: E731
    rows = [_row("ideal", c, value=value, sample=i) for c in ("cv_smc", "pid") for i in range(3)]
    rows.append(_row("ideal", "cv_smc", "error", value=None, sample=3))
    path = str(tmp_path / "box.png")
    drawn_path = figures.fig_box(rows, "regulation, ideal", ["cv_smc", "pid"], path, every)
    if figures.finite(value) is None:
        assert drawn_path is None and not drawn   # no value anywhere: no figure
        return
    assert drawn_path == path                     # zeros are values: a box at 0, on a linear axis
    _png_ok(path)
    assert set(drawn[0]["yscales"]) == {"linear"}
    # add spread positive values to one controller: its panels go log only where every value is positive
    rows += [_row("ideal", "sfc", value=v, sample=i) for i, v in enumerate((1.0, 1e3))]
    drawn.clear()
    figures.fig_box(rows, "regulation, ideal", ["cv_smc", "pid", "sfc"], path, every)
    assert set(drawn[0]["yscales"]) == {"linear"}  # the zeros keep every panel linear


def test_box_plots_with_a_kpi_missing_everywhere(tmp_path, drawn):
    rows = [_row("ideal", "pid", value=v, sample=i) for i, v in enumerate((1.0, 100.0, 30.0))]
    for r in rows:
        r["settling_time"] = None
    path = str(tmp_path / "box.png")
    assert figures.fig_box(rows, "t", ["pid"], path, lambda r: True) == path
    scales = dict(zip(figures.BOX_KPIS, drawn[0]["yscales"]))
    assert scales["settling_time"] == "linear" and scales["int_avg_error"] == "log"
    assert drawn[0]["texts"].count(figures.NO_DATA) == 1


# --- time-series figures -------------------------------------------------------------------------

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
        envelope = series.envelope(table) if table and len(table["time"]) else {}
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
FIGURES = {"response": figures.fig_response, "inputs": figures.fig_inputs, "surfaces": figures.fig_surfaces,
           "kpis": figures.fig_kpi_curves}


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
def test_time_series_figure_draws_the_data_there_is(case, kind, tmp_path, drawn):
    path = str(tmp_path / ("%s.png" % kind))
    assert FIGURES[kind](DATA_CASES[case](), "regulation, ideal", path) == path
    _png_ok(path)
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
    figures.fig_response(runs, "t", str(tmp_path / "r.png"))
    assert "PID ERROR" in drawn[0]["texts"]


# --- from run folders on disk --------------------------------------------------------------------

def _folder(root, name, timeseries=None):
    d = root / name
    d.mkdir()
    (d / "kpis.json").write_text(json.dumps({"status": "failed", "reason": "x", "kpis": {}}))
    if timeseries is not None:
        (d / "timeseries.csv").write_text(timeseries)
    return d


HEADER = "time,x,y,x_ref,y_ref,tau1,tau2\n"
FOLDERS = {  # timeseries.csv text (None: no file) -> whether a response figure has something to draw
    "kpis.json only": (None, False),
    "empty file": ("", False),
    "header only": (HEADER, False),
    "one row": (HEADER + "0,0.1,0.2,0.1,0.25,1,2\n", False),
    "cut short": (HEADER + "0,0.1,0.2,0.1,0.25,1,2\n0.1,0.1,0.2\n", False),
    "not numbers": (HEADER + "0,a,b,c,d,e,f\n", False),
    "nan and inf": (HEADER + "0,0.1,0.2,0.1,0.25,1,2\n0.1,nan,inf,0.1,0.25,-inf,2\n0.2,0.1,0.2,0.1,0.25,1,2\n",
                    True),
    "two rows": (HEADER + "0,0.1,0.2,0.1,0.25,1,2\n0.1,0.1,0.21,0.1,0.25,1,2\n", True),
}


@pytest.mark.parametrize("case", list(FOLDERS))
def test_render_from_run_folders(case, tmp_path, drawn):
    text, has_data = FOLDERS[case]
    d = _folder(tmp_path, "run", text)
    for kind in ("response", "inputs", "kpis"):
        path = str(tmp_path / ("%s.png" % kind))
        job = {"kind": kind, "runs": [("regulation/ideal/pid", {"problem": "regulation", "variant": "ideal",
                                                                 "controller": "pid"}, str(d))],
               "title": "t", "path": path}
        assert figures.render(job) == (path if has_data else None)
    assert len(drawn) == (3 if has_data else 0)
