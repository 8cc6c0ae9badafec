"""Error-effort fronts: Pareto flags, fronts.csv, and a small swept campaign's report."""

import itertools
import random

import pytest

from harness import api
from harness.studies import campaign
from harness.report import fronts, page as report


def _front_by_sorting(points):
    """An independent Pareto front by a sweep: a point is dominated exactly when some point that
    sorts strictly before it (by error, then effort) has an effort lower or equal to its own."""
    best_before = {}
    best = float("inf")
    for p in sorted(set(points)):
        best_before[p] = best
        best = min(best, p[1])
    return [not best_before[p] <= p[1] for p in points]


@pytest.mark.parametrize("seed", range(20))
def test_pareto_flags_equal_an_independent_front(seed):
    rng = random.Random(seed)
    pts = [(rng.choice([1.0, 2.0, 3.0, rng.random()]), rng.choice([1.0, 2.0, rng.random()]))
           for _ in range(rng.randint(1, 30))]
    assert fronts.pareto_flags(pts) == _front_by_sorting(pts)


def test_dominance_needs_one_strictly_lower():
    assert fronts.dominates((1, 1), (1, 2)) and fronts.dominates((1, 1), (2, 1))
    assert not fronts.dominates((1, 1), (1, 1))        # equal points: neither dominates
    assert not fronts.dominates((1, 3), (2, 2))
    assert fronts.pareto_flags([(1, 1), (1, 1), (2, 2)]) == [True, True, False]


def _row(problem, variant, controller, a, err, eff, status="ok"):
    return {"problem": problem, "variant": variant, "controller": controller, "time_scale": a,
            "status": status, "settling_time": 0.3, "int_avg_error": err, "int_uinf": eff, "max_uinf": 10.0}


def test_rows_group_by_problem_and_variant_and_skip_what_is_no_point():
    rows = [_row("regulation", "ideal", "pid", 1.0, 1.0, 1.0), _row("regulation", "ideal", "sfc", 1.0, 0.5, 0.5),
            _row("regulation", "disturbance", "pid", 1.0, 1.0, 1.0),   # alone in its group: on its front
            _row("regulation", "ideal", "cv_smc", 1.0, 0.1, 0.1, status="failed"),
            _row("regulation", "ideal", "rv_smc", 1.0, None, 0.1), _row("regulation", "ideal", "rv_smc", 2.0,
                                                                       float("nan"), 0.1)]
    out = fronts.rows(rows, "time_scale")
    assert [(r["variant"], r["controller"], r["pareto"]) for r in out] == [
        ("ideal", "pid", False), ("ideal", "sfc", True), ("disturbance", "pid", True)]


SWEPT = """
name = "swept"
problems = ["regulation"]
variants = ["ideal", "disturbance"]
controllers = ["pid", "sfc"]
set = ["simulation.stop=0.4"]
store_decimation = 10

[[sweep]]
key = "controller.time_scale"
name = "time_scale"
values = [0.7, 1.0, 1.4]
"""


def test_swept_campaign_writes_fronts_and_its_flags_recompute(tmp_path, fmu_dir):
    spec = tmp_path / "swept.toml"
    spec.write_text(SWEPT)
    out = tmp_path / "out"
    res = api.run_campaign(campaign.load(spec), out, jobs=2, progress=False)
    assert res["ok"] == 12
    rows = fronts.read_csv(out / "fronts.csv")
    assert len(rows) == 12
    assert list(rows[0]) == list(fronts.COLUMNS)
    for key, group in itertools.groupby(rows, key=lambda r: (r["problem"], r["variant"])):
        group = list(group)
        pts = [(r["int_avg_error"], r["int_uinf"]) for r in group]
        assert [r["pareto"] for r in group] == _front_by_sorting(pts), key
        assert any(r["pareto"] for r in group)
    # faster gains: less error, more effort, for each controller
    for c in ("pid", "sfc"):
        mine = sorted((r["time_scale"], r["int_avg_error"], r["int_uinf"]) for r in rows
                      if r["controller"] == c and r["variant"] == "ideal")
        assert [m[1] for m in mine] == sorted((m[1] for m in mine), reverse=True)
        assert [m[2] for m in mine] == sorted(m[2] for m in mine)
    md = (out / "report.md").read_text()
    assert "## Error-effort fronts" in md and "on the front" in md
    for v in ("ideal", "disturbance"):
        assert (out / "figures" / ("fronts-regulation-%s.png" % v)).stat().st_size > 10000
    # the time-series figures show the tuned point only, not every time scale
    assert not [p for p in (out / "figures").glob("*.png") if "time_scale" in p.name]
    # the report says which controllers are on each front, and the figures exist
    assert report.build(out)["md"] == out / "report.md"
