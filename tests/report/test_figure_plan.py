"""The figure plan (harness.report.figure_plan): which figures a campaign gets and where, and figure jobs
drawn from run folders on disk."""

import json

import pytest

from harness.core.series import RunData
from harness.report import figure_plan
from harness.report.grouping import Grouping

BASE = ["problem", "variant", "controller"]


def _run(tmp_path, problem, variant, controller, sample=None, saved=True):
    axes = {"problem": problem, "variant": variant, "controller": controller}
    if sample is not None:
        axes["sample"] = sample
    rid = "/".join(str(v) for v in axes.values())
    return RunData(rid, axes, {"status": "ok"}, path=tmp_path / rid if saved else None, envelope={})


def _plan(tmp_path, runs, axes=BASE):
    meta = {"axes": axes, "spec": None}
    rows = [dict(r.axes, run=r.id, status=r.status) for r in runs]
    problems = list(dict.fromkeys(r.axes["problem"] for r in runs))
    controllers = list(dict.fromkeys(r.axes["controller"] for r in runs))
    return figure_plan.plan(meta, rows, Grouping(runs, meta), problems, controllers, tmp_path)


def test_each_group_gets_its_time_series_figures_each_problem_its_bars_and_arm(tmp_path):
    runs = [_run(tmp_path, "regulation", v, c) for v in ("ideal", "noise") for c in ("cv_smc", "pid")]
    runs += [_run(tmp_path, "tracking", "ideal", "pid"), _run(tmp_path, "tracking", "noise", "sfc", saved=False)]
    plan = _plan(tmp_path, runs)
    kinds = {key: [kind for kind, _, _, _ in figs] for key, figs in plan.group_figs.items()}
    # the sliding surfaces only where a sliding-mode controller ran
    assert kinds == {("regulation", "ideal"): ["response", "inputs", "surfaces", "kpis"],
                     ("regulation", "noise"): ["response", "inputs", "surfaces", "kpis"],
                     ("tracking", "ideal"): ["response", "inputs", "kpis"],
                     ("tracking", "noise"): ["response", "inputs", "kpis"]}
    assert plan.group_figs[("regulation", "noise")][0][1] == tmp_path / "regulation-noise-response.png"
    # a group whose runs have no folder has its figures listed (the page says why they are left out), no job
    assert not [j for j in plan.jobs if j.title == "tracking, noise"]
    assert sorted(j.kind for j in plan.jobs) == sorted(["response", "inputs", "surfaces", "kpis"] * 2 +
                                                          ["response", "inputs", "kpis"] + ["overview"] * 2 +
                                                          ["snapshots"] * 2)
    assert plan.overview == {p: tmp_path / ("%s-overview.png" % p) for p in ("regulation", "tracking")}
    assert {p: path.name for p, (path, _) in plan.snapshots.items()} == {
        "regulation": "regulation-ideal-arm.png", "tracking": "tracking-ideal-arm.png"}
    assert plan.boxes == {}


def test_a_monte_carlo_campaign_gets_box_plots_and_no_bars(tmp_path):
    runs = [_run(tmp_path, "regulation", "random", c, sample=i) for c in ("rv_smc", "pid") for i in range(3)]
    plan = _plan(tmp_path, runs, BASE + ["sample"])
    assert plan.overview == {}
    assert plan.boxes == {("regulation", "random"): tmp_path / "regulation-random-montecarlo.png"}
    (box,) = [j for j in plan.jobs if j.kind == "box"]
    assert box.match == {"problem": "regulation", "variant": "random"} and box.controllers == ["rv_smc", "pid"]
    # the time series show sample 0
    assert [rid for rid, _, _ in plan.jobs[0].runs] == ["regulation/random/rv_smc/0", "regulation/random/pid/0"]


def test_an_unknown_figure_kind_is_an_error():
    with pytest.raises(ValueError, match="unknown figure kind"):
        figure_plan.render(figure_plan.FigureJob("pie", "pie.png"))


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
        job = figure_plan.FigureJob(kind, path, "t", runs=[
            ("regulation/ideal/pid", {"problem": "regulation", "variant": "ideal", "controller": "pid"}, str(d))])
        assert figure_plan.render(job) == (path if has_data else None)
    assert len(drawn) == (3 if has_data else 0)


def test_a_spatial_campaign_gets_its_pose_torques_and_one_3d_arm_per_run(tmp_path):
    runs = [_run(tmp_path, p, v, c) for p in ("regulation", "tracking") for v in ("ideal", "noise")
            for c in ("cv_smc", "rv_smc")]
    for r in runs:
        r.__dict__["scenario"] = {"plant": {"model": "ur5"}}
    plan = _plan(tmp_path, runs)
    assert {key: [kind for kind, _, _, _ in figs] for key, figs in plan.group_figs.items()} == {
        key: ["pose", "torques"] for key in plan.group_figs}
    assert plan.snapshots == {}   # no planar stick figures of a spatial arm
    assert {p: [path.name for path, _ in arms] for p, arms in plan.arms3d.items()} == {
        p: ["%s-ideal-%s-arm3d.png" % (p, c) for c in ("cv_smc", "rv_smc")] for p in ("regulation", "tracking")}
    jobs = [j for j in plan.jobs if j.kind == "snapshots3d"]
    assert [len(j.runs) for j in jobs] == [1] * 4   # one figure per run
    assert sorted({j.kind for j in plan.jobs}) == ["pose", "snapshots3d", "torques"]   # no planar KPI bars


def test_3d_and_pose_jobs_draw_from_a_saved_spatial_run(tmp_path, drawn):
    from support import ur5_table

    d = ur5_table.save_run(tmp_path / "run", ur5_table.table(stop=0.4))
    axes = {"problem": "tracking", "variant": "ideal", "controller": "cv_smc"}
    for kind in ("snapshots3d", "pose", "torques"):
        path = str(tmp_path / ("%s.png" % kind))
        job = figure_plan.FigureJob(kind, path, "t", runs=[("tracking/ideal/cv_smc", axes, str(d))])
        assert figure_plan.render(job) == path
    assert len(drawn) == 3
    planar = _folder(tmp_path, "planar", HEADER + "0,0.1,0.2,0.1,0.25,1,2\n0.1,0.1,0.21,0.1,0.25,1,2\n")
    job = figure_plan.FigureJob("snapshots3d", str(tmp_path / "none.png"), "t", runs=[("r", axes, str(planar))])
    assert figure_plan.render(job) is None
