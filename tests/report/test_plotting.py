"""What the report's figures share (harness.report.plotting): styles and labels, the run tables made safe
to draw, log axes only with a positive value, and saving with plain log tick labels."""

import math

import numpy as np

from harness.core.series import RunData
from harness.report import plotting


def test_styles_labels_and_the_thesis_order():
    assert plotting.label("cv_smc") == "CV-SMC" and plotting.label("mine") == "mine"
    assert plotting.style("pid") == plotting.STYLE["pid"] and plotting.style("pid") is not plotting.STYLE["pid"]
    assert plotting.style("a", 0)["color"] != plotting.style("b", 1)["color"]
    runs = [RunData(c, {"controller": c}, {}) for c in ("zeta", "pid", "alpha", "cv_smc", "sfc", "rv_smc")]
    assert [r.id for r in plotting.ordered(runs)] == ["cv_smc", "rv_smc", "sfc", "pid", "alpha", "zeta"]


def test_tables_with_values_that_are_not_finite():
    table = {"time": [0.0, math.nan, 0.2], "x": [1.0, math.inf, -math.inf]}
    clean = plotting.clean(table)
    assert np.isnan(clean["x"][1:]).all() and clean["x"][0] == 1.0
    assert plotting.usable(table, ("x",)) and not plotting.usable(table, ("x",), rows=3)
    assert not plotting.usable(table, ("y",)) and not plotting.usable(None, ())
    assert plotting.finite_range([math.nan, 2.0], np.array([-1.0, math.inf])) == (-1.0, 2.0)
    assert plotting.finite_range([math.nan]) is None and plotting.finite_range() is None


def test_log_axis_only_with_a_positive_value_and_plain_tick_labels(tmp_path):
    plt = plotting.pyplot()
    fig, (a, b) = plt.subplots(1, 2)
    assert not plotting.log_y(a, [np.array([0.0, -1.0, math.nan])])
    assert a.get_yscale() == "linear" and "no positive value" in a.texts[0].get_text()
    b.plot([1, 2], [1e-3, 1e3])
    assert plotting.log_y(b, [np.array([0.0, 1e-3, 1e3])]) and b.get_yscale() == "log"
    path = tmp_path / "f.png"
    plotting.save(fig, path)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    labels = [t.get_text() for t in b.get_yticklabels() if t.get_text()]
    assert labels and all("$" not in t for t in labels)   # "%g", not mathtext
