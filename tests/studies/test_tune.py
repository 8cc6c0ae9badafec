"""The tuner: its search on synthetic settling-time curves, and on the real loops."""

import json
import math
import subprocess
import sys
import tomllib

import pytest

from harness.studies import campaign, campaign_run, tune, tune_search
from harness.studies.campaign_file import GAINS_DIR

TUNED = GAINS_DIR / "thesis-tuned-gains.toml"
REDUNDANT = GAINS_DIR / "redundant-gains.toml"


def _search(curve, target=0.3, fail=lambda a: False):
    """Run a Search against a synthetic worst-start settling curve T(a); returns it when done."""
    s = tune_search.Search("regulation", "pid", target)
    points = list(tune_search.GRID)
    while points:
        for a in points:
            ev = tune_search.Evaluation(a)
            for start in tune.STARTS:
                if fail(a):
                    ev.runs[start] = tune_search.RunOutcome("failed", "synthetic", {}, {})
                else:
                    t = curve(a) * (1.0 if start == "ideal" else 0.9)
                    kpis = {"settling_time": None if t == math.inf else t}
                    ev.runs[start] = tune_search.RunOutcome("ok", "", kpis, {})
            s.evaluations[a] = ev
        points = s.next_points()
    return s


def test_bisection_reaches_the_target_on_a_smooth_curve():
    s = _search(lambda a: 0.2 / a)
    best = s.best()
    assert s.hit(best) and best.worst[1] == "ideal"
    assert abs(best.time_scale - 0.2 / 0.3) / (0.2 / 0.3) < 0.03
    assert len(s.evaluations) <= len(tune_search.GRID) + 8


def test_non_monotone_curve_takes_the_gentlest_bracket():
    # T dips below the target around a = 0.5 and comes back above it before its last crossing
    def curve(a):
        return 0.2 / a - 0.25 * math.exp(-((math.log(a / 0.5)) / 0.1) ** 2)
    assert curve(0.5) < 0.3 < curve(0.6) and curve(0.7) < 0.3
    s = _search(curve)
    best = s.best()
    assert s.hit(best) and best.time_scale < 0.5   # the first crossing, not the one near a = 0.67


def test_a_jump_across_the_band_is_not_reached():
    # settling time jumps over the target band (a peak leaves the band at a = 0.6): no a within 2 %
    s = _search(lambda a: 0.45 if a < 0.6 else 0.2)
    e = tune.entry(s)
    assert e["status"].startswith("not reached: the closest is a = ")
    assert e["settling_time"] in (0.45, 0.2) and abs(e["time_scale"] - 0.6) < 0.01


def test_failed_midpoints_are_worked_around():
    bad = set()

    def fail(a):  # the first bisection midpoint fails
        if not bad and a not in tune_search.GRID:
            bad.add(a)
        return a in bad
    s = _search(lambda a: 0.2 / a, fail=fail)
    assert bad and not s.evaluations[next(iter(bad))].ok
    assert s.hit(s.best())


def test_unreachable_target_is_not_reached_with_the_closest():
    s = _search(lambda a: 0.5 + 0.0 * a)   # never faster than 0.5 s
    e = tune.entry(s)
    assert e["status"].startswith("not reached") and "closest" in e["status"]
    assert max(s.evaluations) == tune_search.A_RANGE[1]  # the grid grew as far as allowed


def test_never_settling_counts_as_slow():
    s = _search(lambda a: math.inf if a < 0.5 else 0.25 / a)
    assert s.hit(s.best()) and 0.8 < s.best().time_scale < 0.86


@pytest.mark.parametrize("args, text", [
    (["tune", "regulation", "--target", "0"], "--target"),
    (["tune", "regulation", "--target", "nan"], "--target"),
    (["tune", "regulation", "--target", "-0.3"], "--target"),
    (["tune", "hovering"], "problem 'hovering'"),
    (["tune", "regulation", "--controllers", "pid,lqr"], "controller 'lqr'"),
    (["tune", "regulation", "--set", "controller.time_scale=0"], "time_scale"),
    (["tune", "regulation", "--campaign", "redundant", "--controllers", "pid"],
     "controller 'pid' is not one of campaign redundant of cv_smc, rv_smc"),
    (["tune", "regulation", "--campaign", "no-such"], "--campaign: no campaign 'no-such'"),
])
def test_bad_input_one_line_exit_2(tmp_path, args, text, fmu_dir):
    res = subprocess.run([sys.executable, "-m", "harness", *args, "--out", str(tmp_path / "o")],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 2, res.stderr
    assert res.stderr.count("\n") == 1 and text in res.stderr and "Traceback" not in res.stderr


def test_a_campaigns_controllers_are_tuned_as_it_runs_them(tmp_path, fmu_dir):
    """--campaign: the evaluations take the campaign's set, its controller's set and its starts."""
    study = tune.study_of("redundant")
    for controller, d_null in (("cv_smc", 1.0), ("rv_smc", 20.0)):
        camp = tune._campaign(tune_search.Search("tracking", controller, 0.25), [0.5, 2.0], [], study)
        assert [t["id"] for t in camp.tasks] == ["tracking/%s/%s/time_scale=%s" % (v, controller, a)
                                                for v in tune.STARTS for a in ("0.5", "2.0")]
        for t in camp.tasks:
            sc = t["scenario"]    # resolved, as run resolves it: the gains time scaled from their base
            a = t["axes"]["time_scale"]
            assert sc["plant"]["links"] == 3 and sc["controller"]["base_gains"]["d_null"] == d_null
            assert sc["controller"]["d_null"] == d_null * a and sc["controller"]["time_scale"] == a
            assert sc["controller"]["fmu"] == {"cv_smc": "CvSmc3.fmu", "rv_smc": "RvSmc3.fmu"}[controller]
            assert sc["plant"]["fmu"] == "Manipulator3.fmu"
    # a campaign of a scenario file has no ideal and initial starts to tune from
    base = tmp_path / "s.toml"
    base.write_text('[controller]\ntype = "pid"\n')
    (tmp_path / "c.toml").write_text('base = "s.toml"\n')
    with pytest.raises(tune.TuneError, match="tunes campaigns of the thesis matrix"):
        tune.study_of(str(tmp_path / "c.toml"))


def test_tuned_gains_come_after_the_controllers_set_so_a_run_is_as_tuned(tmp_path, fmu_dir):
    """A gains file tuned with a controller's set (d_null = 1, time scaled to a x 1) is not undone by it."""
    gains = tmp_path / "g.toml"
    gains.write_text("[regulation.cv_smc]\nlam = 0.1\nk = 200.0\neps = 0.0\nd_null = 0.5\ntau_max = 0.0\n")
    spec = tmp_path / "c.toml"
    spec.write_text('problems = ["regulation"]\nvariants = ["ideal"]\ncontrollers = ["cv_smc"]\n'
                    'set = ["plant.links=3"]\ngains = "g.toml"\n'
                    '[controller.cv_smc]\nset = ["controller.d_null=1.0", "controller.eps=0.001"]\n')
    (task,) = campaign.load(spec).tasks
    ctrl = task["scenario"]["controller"]
    assert (ctrl["lam"], ctrl["k"], ctrl["d_null"], ctrl["eps"]) == (0.1, 200.0, 0.5, 0.0)


def test_tune_regulation_pid_and_sfc(tmp_path, fmu_dir):
    res = subprocess.run([sys.executable, "-m", "harness", "tune", "regulation", "--controllers", "pid,sfc",
                          "--out", "t"], capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    doc = tomllib.loads((tmp_path / "t" / "tuned.toml").read_text())
    for c in ("pid", "sfc"):
        e = doc["regulation"][c]
        assert e["status"] == "ok" and abs(e["settling_time"] - 0.3) <= 0.02 * 0.3
        assert e["settling_time"] == max(e["settling_time_ideal"], e["settling_time_initial"])
        assert e["worst_start"] in ("ideal", "initial")
    rows = (tmp_path / "t" / "tune.csv").read_text().splitlines()
    assert rows[0].startswith("problem,controller,start,time_scale,status,reason,settling_time,int_avg_error")
    assert len(rows) - 1 == 2 * (doc["regulation"]["pid"]["evaluations"] + doc["regulation"]["sfc"]["evaluations"])
    assert (tmp_path / "t" / "tune-regulation.png").stat().st_size > 10000


def test_shipped_tuned_gains_settle_on_target_from_the_worst_start(tmp_path, fmu_dir):
    """Each controller of the shipped thesis-tuned gains, run on its own from both starts,
    settles in the target +- 2 % from the worse one."""
    doc = tomllib.loads(TUNED.read_text())
    spec = tmp_path / "check.toml"
    spec.write_text('name = "check"\nvariants = ["ideal", "initial"]\ngains = "%s"\n' % TUNED)
    out = tmp_path / "out"
    campaign_run.run_campaign(campaign.load(spec), out, jobs=2, progress=False)
    summary = json.loads((out / "summary.json").read_text())
    rows = {(r["problem"], r["variant"], r["controller"]): r for r in summary["runs"]}
    for problem, table in doc.items():
        for controller, e in table.items():
            worst = max(rows[(problem, s, controller)]["settling_time"] for s in tune.STARTS)
            assert abs(worst - tune.TARGETS[problem]) <= tune.TOLERANCE * tune.TARGETS[problem], \
                (problem, controller, worst)
            assert worst == e["settling_time"]


def test_shipped_redundant_gains_settle_on_target_from_the_worst_start(tmp_path, fmu_dir):
    """The redundant campaign's gains file is the tuner's output: each 3-link controller, run from
    both starts as the campaign runs it, settles in the target +- 2 % from the worse one."""
    doc = tomllib.loads(REDUNDANT.read_text())
    camp = campaign.load("redundant")
    tasks = [t for t in camp.tasks if t["axes"]["variant"] in tune.STARTS]
    assert len(tasks) == 8
    camp.tasks = tasks
    out = tmp_path / "out"
    campaign_run.run_campaign(camp, out, jobs=2, progress=False)
    rows = {(r["problem"], r["variant"], r["controller"]): r
            for r in json.loads((out / "summary.json").read_text())["runs"]}
    for problem, table in doc.items():
        for controller, e in table.items():
            assert e["status"] == "ok"
            worst = max(rows[(problem, s, controller)]["settling_time"] for s in tune.STARTS)
            assert worst == e["settling_time"], (problem, controller, worst)
            assert abs(worst - tune.TARGETS[problem]) <= tune.TOLERANCE * tune.TARGETS[problem]


def test_a_dip_between_two_slow_points_is_found():
    # the tracking RV-SMC's shape: settling falls with a, then the chattering offset leaves the
    # band for good (settling near the end of the run): the target lies inside the last gap
    def curve(a):
        return 0.327 * (0.5 / a) ** 3 if a < 0.62 else 7.3
    assert curve(0.5) > 0.25 and curve(0.7071) > 0.25 and curve(0.6) < 0.25
    s = _search(curve, target=0.25)
    assert s.hit(s.best()) and 0.5 < s.best().time_scale < 0.62


def test_a_spatial_campaign_is_tuned_to_the_ur5s_targets_with_its_matrix_and_pose_kpis(fmu_dir):
    from harness.core import joint_limits, pose_kpis, ur5_study

    study = tune.study_of("spatial")
    assert tune.targets_of(study) == ur5_study.TARGETS and tune.targets_of(None) == tune.TARGETS
    camp = tune._campaign(tune_search.Search("regulation", "rv_smc", 0.6), [1.0, 2.0], (), study)
    assert {t["id"] for t in camp.tasks} == {"regulation/%s/rv_smc/time_scale=%s" % (v, a)
                                             for v in ("ideal", "initial") for a in ("1.0", "2.0")}
    assert all(t["scenario"]["plant"]["model"] == "ur5" for t in camp.tasks)
    columns = tune.csv_columns(study)
    head = len(tune.RUN_COLUMNS) + 1   # the run's columns, then the settling time the search reads
    assert columns[:head] == tune.CSV_COLUMNS[:head] == tune.RUN_COLUMNS + ("settling_time",)
    assert "rms_angle_after_transient" in columns
    assert set(columns[head:]) == (set(pose_kpis.NAMES) | set(joint_limits.NAMES)) - {"settling_time"}
    assert tune.csv_columns(None) == tune.CSV_COLUMNS
