"""harness.studies.results: a campaign summary's KPI columns, the planar runs' and the UR5 runs'."""

from harness.core import kpis, pose_kpis, series
from harness.studies import results


def _run(name, names):
    return series.RunData(name, {"problem": "regulation"}, {"status": "ok", "kpis": {k: 1.0 for k in names}})


def test_the_ur5_runs_pose_kpis_follow_the_planar_columns_only_where_a_run_has_them():
    planar, ur5 = _run("a", kpis.NAMES), _run("b", pose_kpis.NAMES)
    assert results.kpi_names([planar]) == kpis.NAMES
    names = results.kpi_names([planar, ur5])
    assert names[:len(kpis.NAMES)] == kpis.NAMES
    assert set(names) == set(kpis.NAMES) | set(pose_kpis.NAMES) and len(names) == len(set(names))
    rows = results.summary_rows([planar, ur5], ["problem"])
    assert rows[1]["max_angle"] == 1.0 and rows[0]["max_angle"] is None and rows[1]["int_avg_error"] is None
