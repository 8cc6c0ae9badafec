"""How the report groups runs (harness.report.grouping): which axes split the figure groups and the KPI
tables' columns, which runs a group's time-series figures show, and the titles, columns and file names."""

import itertools

from harness.core.series import RunData
from harness.report.grouping import Grouping, slug

AXES = ["problem", "variant", "controller", "m2", "sample", "m1", "time_scale"]
META = {"axes": AXES, "spec": {"sweeps": [{"key": "plant.m2", "name": "m2"},
                                          {"key": "controller.time_scale", "name": "time_scale"}],
                               "monte_carlo": {"samples": 2, "draws": [{"key": "plant.m1", "name": "m1"}]}}}


def _runs():
    out = []
    for variant, controller, m2, sample, a in itertools.product(("ideal", "noise"), ("cv_smc", "pid"), (0.5, 1.5),
                                                                (0, 1), (0.5, 1.0)):
        axes = dict(problem="regulation", variant=variant, controller=controller, m2=m2, sample=sample,
                    m1=1.0 + sample, time_scale=a)
        out.append(RunData("/".join(str(v) for v in axes.values()), axes, {"status": "ok"}))
    return out


def test_a_sweep_splits_the_groups_a_sample_a_draw_and_the_time_scale_do_not():
    grouping = Grouping(_runs(), META)
    assert grouping.axes == ["m2"]
    assert list(grouping.groups) == [("regulation", v, m2) for v in ("ideal", "noise") for m2 in (0.5, 1.5)]
    for members in grouping.groups.values():   # every controller, of sample 0 at the tuned time scale
        assert [r.axes["controller"] for r in members] == ["cv_smc", "pid"]
        assert all(r.axes["sample"] == 0 and r.axes["time_scale"] == 1.0 for r in members)


def test_titles_matches_and_columns_name_the_splitting_axes():
    grouping = Grouping(_runs(), META)
    key = ("regulation", "noise", 1.5)
    assert grouping.title(key) == "regulation, noise, m2 = 1.5"
    assert grouping.match(key) == {"problem": "regulation", "variant": "noise", "m2": 1.5}
    row = {"problem": "regulation", "variant": "noise", "controller": "pid", "m2": 1.5, "sample": 1}
    assert grouping.column(row) == ("noise", 1.5)
    assert grouping.column_label(grouping.column(row)) == "noise, m2=1.5"


def test_without_other_axes_a_group_is_a_problem_and_variant():
    runs = [RunData("tracking/ideal/%s" % c, {"problem": "tracking", "variant": "ideal", "controller": c}, {})
            for c in ("rv_smc", "sfc")]
    grouping = Grouping(runs, {"axes": ["problem", "variant", "controller"], "spec": None})
    assert grouping.axes == [] and list(grouping.groups) == [("tracking", "ideal")]
    assert grouping.title(("tracking", "ideal")) == "tracking, ideal"
    assert grouping.column_label(grouping.column({"variant": "ideal"})) == "ideal"


def test_slug_keeps_file_names_plain():
    assert slug(("regulation", "ideal", 0.5)) == "regulation-ideal-0.5"
    assert slug(("a b", "c/d", "x=1+2")) == "a_b-c_d-x=1+2"
