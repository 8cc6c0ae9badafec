"""The report's hardware sections: a short rate sweep and a short preset campaign, end to end."""

import json

import pytest

from harness import cli
from harness.report import hardware

SHORT = """
name = "%(name)s"
problems = ["regulation"]
variants = ["ideal"]
controllers = ["cv_smc", "pid_unstable"]
set = ["simulation.stop=0.05"]

[controller.pid_unstable]       # positive feedback on joint 1: diverges, a result shown with its reason
from = "pid"
set = ["controller.Kp1=-1e6"]

[[sweep]]
key = "%(key)s"
name = "%(axis)s"
values = %(values)s
"""


def _campaign(tmp_path, name, key, axis, values):
    path = tmp_path / (name + ".toml")
    path.write_text(SHORT % {"name": name, "key": key, "axis": axis, "values": values})
    out = tmp_path / name
    cli.main(["campaign", str(path), "--out", str(out), "--jobs", "1", "--quiet"])
    return out


def test_slope_of_a_power_law():
    assert hardware.slope([(1e-4, 2e-8), (1e-3, 2e-6), (1e-2, 2e-4)]) == pytest.approx(2.0)
    assert hardware.slope([(1e-3, 1.0), (1e-3, 2.0)]) is None
    assert hardware.slope([(1e-3, 1.0), (2e-3, 0.0)]) is None  # a zero has no logarithm: one point left


def test_a_short_rate_sweep_reports_its_figure_slopes_and_failures(tmp_path, fmu_dir, png_ok):
    out = _campaign(tmp_path, "rates", "controller.step", "step", "[1e-4, 1e-3]")
    md = (out / "report.md").read_text()
    assert "## The controller's rate" in md and "Fitted slopes" in md
    png = out / "figures" / "rates-regulation-ideal.png"
    assert png.is_file() and "rates-regulation-ideal.png" in md
    png_ok(png)
    assert "(failed)" in md  # the diverging PID: a result, with its status ...
    assert "regulation/ideal/pid_unstable" in md.split("## The controller's rate")[1]  # ... and its reason


def test_a_short_preset_campaign_has_a_table_per_preset(tmp_path, fmu_dir):
    out = _campaign(tmp_path, "presets", "hardware.preset", "preset", '["exact", "lab", "industrial"]')
    md = (out / "report.md").read_text()
    assert "### lab, regulation" in md and "### industrial, regulation" in md and "### exact, regulation" in md
    assert "saturated_time [s]" in md
    # the claims per preset: this short campaign lacks most of the matrix, so each says which run it needs
    assert "### The thesis's claims per preset, the thesis's gains" in md
    per = json.loads((out / "claims_presets.json").read_text())
    assert list(per) == ["exact", "lab", "industrial"]
    assert {c["verdict"] for cs in per.values() for c in cs} == {"not evaluated"}
    assert "| lab | (a) | not evaluated | not evaluated | Not evaluated here: needs run regulation/ideal/rv_smc" in md
