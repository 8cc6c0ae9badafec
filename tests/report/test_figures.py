"""The KPI figures (harness.report.figures) over values that are missing, zero or not finite: no
exception, no empty plot. A figure with nothing to draw returns None and writes no file; one with
some data draws it and says "no data" on the panels (log axes) that have none; the `drawn` fixture
(conftest.py) records what each saved figure shows."""

import math

import pytest

from harness.core.kpis import finite
from harness.report import figures
from harness.report.plotting import BOX_KPIS, KPI_INFO, NO_DATA

MISSING = object()  # the KPI key is absent from kpis.json
KINDS = {"None": None, "zero": 0.0, "negative zero": -0.0, "nan": math.nan, "inf": math.inf,
         "-inf": -math.inf, "missing": MISSING}
NO_POSITIVE = list(KINDS)  # none of the kinds is a positive finite value: nothing for a log bar


def _row(variant, controller, status="ok", value=1.0, sample=None):
    """A summary row (harness.studies.results.summary_rows) whose every KPI is `value` (absent if MISSING)."""
    row = {"run": "regulation/%s/%s" % (variant, controller), "problem": "regulation", "variant": variant,
           "controller": controller, "status": status, "reason": "" if status == "ok" else "diverged"}
    if sample is not None:
        row["sample"] = sample
    if value is not MISSING:
        row.update(dict.fromkeys(KPI_INFO, value))
    return row


@pytest.mark.parametrize("kind", NO_POSITIVE)
def test_overview_without_a_positive_value_is_not_drawn(kind, tmp_path, drawn):
    rows = [_row("ideal", c, value=KINDS[kind]) for c in ("cv_smc", "pid")]
    rows += [_row("ideal", "sfc", "failed", value=None), _row("ideal", "rv_smc", "error", value=None)]
    path = tmp_path / "overview.png"
    assert figures.fig_overview(rows, "regulation", ["ideal"], ["cv_smc", "rv_smc", "sfc", "pid"], str(path)) is None
    assert not path.exists() and not drawn


@pytest.mark.parametrize("kind", NO_POSITIVE)
def test_overview_draws_what_has_a_value_and_labels_the_rest(kind, tmp_path, drawn, png_ok):
    rows = [_row("ideal", "cv_smc", value=2.0), _row("ideal", "pid", value=KINDS[kind]),
            _row("ideal", "sfc", "failed", value=None), _row("ideal", "rv_smc", "error", value=None),
            _row("disturbance", "cv_smc", value=KINDS[kind])]
    path = str(tmp_path / "overview.png")
    assert figures.fig_overview(rows, "regulation", ["ideal", "disturbance"],
                                ["cv_smc", "rv_smc", "sfc", "pid"], path) == path
    png_ok(path)
    (fig,) = drawn
    assert fig["yscales"] == ["log"] * 4
    texts = fig["texts"]
    # each panel: the statuses as saved, and the PID value that has no bar on a log axis
    assert texts.count("failed") == 4 and texts.count("error") == 4
    expected = "0" if KINDS[kind] == 0.0 else NO_DATA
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
def test_box_plots(kind, tmp_path, drawn, png_ok):
    value = KINDS[kind]
    every = lambda row: True  # noqa: E731
    rows = [_row("ideal", c, value=value, sample=i) for c in ("cv_smc", "pid") for i in range(3)]
    rows.append(_row("ideal", "cv_smc", "error", value=None, sample=3))
    path = str(tmp_path / "box.png")
    drawn_path = figures.fig_box(rows, "regulation, ideal", ["cv_smc", "pid"], path, every)
    if finite(value) is None:
        assert drawn_path is None and not drawn   # no value anywhere: no figure
        return
    assert drawn_path == path                     # zeros are values: a box at 0, on a linear axis
    png_ok(path)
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
    scales = dict(zip(BOX_KPIS, drawn[0]["yscales"]))
    assert scales["settling_time"] == "linear" and scales["int_avg_error"] == "log"
    assert drawn[0]["texts"].count(NO_DATA) == 1
