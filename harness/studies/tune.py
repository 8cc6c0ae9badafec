"""Tuning every controller to one settling time: the thesis's method (chapter 5), as a command.

The thesis tunes "all the gains of each strategy to have approximately the
same settling time for the worst initial condition" (0.3 s in regulation,
0.25 s in tracking). Here the one knob is the time scale a of the
controller's gains (harness.core.gains): for each controller, find a such that
the settling time of |z| (the `settling_time` KPI) from the worse of the
problem's two starts (the `ideal` variant's and the `initial` one's) is the
target within TOLERANCE.

The search (harness.studies.tune_search: a sweep of a on a log grid, then bisection in a
bracket) says which time scales to run next; each round of it runs here, all of it in parallel
on the campaign backend (local pool or Dask). An evaluation whose run failed or errored is kept
(tune.csv).

Writes DIR/tuned.toml (one table per problem and controller: time_scale,
every tunable parameter as set but the torque limit, what was measured), DIR/tune.csv (every run
of every evaluation) and each run's files under DIR/runs/ (as a campaign's);
`python -m harness tune` adds DIR/tune-<problem>.png (harness.report.figures.fig_tune).
"""

import csv
import io
import json
import math
import sys
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path

from ..core import kpis as kpi_mod
from ..core import scenario as scn
from ..core import arms, thesis, ur5_study
from .campaign import Campaign
from .campaign_file import CampaignError, normalize, read_definition
from .tune_search import GRID, STARTS, TOLERANCE, Evaluation, RunOutcome, Search

TARGETS = {"regulation": 0.3, "tracking": 0.25}   # s, the thesis's (chapter 5)
# s, the UR5's (a campaign of matrix = "spatial"): the tool pose settled, position and orientation
# (harness.core.pose_kpis' bands); docs/study.md, "In three dimensions"
SPATIAL_TARGETS = ur5_study.TARGETS
STORE_DECIMATION = 10                             # runs' stored time series at 1 ms, as the thesis campaign's
# tune.csv: what a row is (one run of one evaluation), then its KPIs, the searched one first
RUN_COLUMNS = ("problem", "controller", "start", "time_scale", "status", "reason")
CSV_COLUMNS = RUN_COLUMNS + ("settling_time",) + tuple(k for k in kpi_mod.NAMES if k != "settling_time")


class TuneError(ValueError):
    """Bad input to the tuner (one line)."""


def arm_of(study):
    """The arm of a study's matrix (a normalized campaign, or None for the thesis's; harness.core.arms)."""
    return arms.of_matrix(None if study is None else study.get("matrix"))


def targets_of(study):
    """The settling time targets [s] by problem of a study: the thesis's, or the UR5's."""
    return arm_of(study).pick(planar=TARGETS, spatial=SPATIAL_TARGETS)


def _check(problems, controllers, target, study=None):
    known = thesis.CONTROLLERS if study is None else tuple(c["name"] for c in study["controllers"])
    for p in problems:
        if p not in thesis.PROBLEMS:
            raise TuneError("problem %r is not one of %s" % (p, ", ".join(thesis.PROBLEMS)))
        if study is not None and p not in study["problems"]:
            raise TuneError("problem %r is not one of campaign %s's (%s)" % (p, study["name"],
                                                                          ", ".join(study["problems"])))
    if len(set(problems)) != len(problems) or not problems:
        raise TuneError("name each problem once: %s" % ", ".join(problems))
    where = "" if study is None else " of campaign %s" % study["name"]
    for c in controllers:
        if c not in known:
            raise TuneError("controller %r is not one%s of %s" % (c, where, ", ".join(known)))
    if not controllers or len(set(controllers)) != len(controllers):
        raise TuneError("--controllers: name each controller once, from %s" % ", ".join(known))
    if target is not None and (isinstance(target, bool) or not isinstance(target, (int, float))
                               or not math.isfinite(target) or target <= 0):
        raise TuneError("--target = %r must be a positive number of seconds" % (target,))


def _campaign(search, points, sets, study=None):
    """A campaign of one controller's evaluations at `points`: both starts, a sweep of time_scale.

    study: a normalized campaign whose controller, starts and `set` the evaluations take
    (its gains file aside: the tuner starts from the gains the campaign sets on top of the thesis's).
    """
    raw = {"name": "tune", "problems": [search.problem], "variants": list(STARTS),
           "controllers": [search.controller], "store_decimation": STORE_DECIMATION,
           "sweep": [{"key": "controller.time_scale", "values": [float(a) for a in points],
                      "name": "time_scale"}]}
    base_dir = Path.cwd()
    if study is not None and "matrix" in study:
        raw["matrix"] = study["matrix"]
    if study is not None:
        base_dir = Path(study["dir"])
        raw["set"] = list(study["set"])
        ctrl = next(c for c in study["controllers"] if c["name"] == search.controller)
        raw["controller"] = {ctrl["name"]: {"from": ctrl["from"], "set": ctrl["set"]}}
        raw["variant"] = {v["name"]: {"from": v["from"], "set": v["set"]} for v in study["variants"]
                          if v["name"] in STARTS}
        raw["variant"].update({v: {} for v in STARTS if v not in raw["variant"]})
    try:
        return Campaign(normalize(raw, base_dir, "tune"), "tune", sets)
    except CampaignError as exc:
        raise TuneError(str(exc)) from None


def study_of(name):
    """The normalized definition of a campaign to tune the controllers of (a built-in name or a file)."""
    try:
        raw, base_dir, _, stem = read_definition(name)
        spec = normalize(raw, base_dir, stem)
    except CampaignError as exc:
        raise TuneError("--campaign: %s" % exc) from None
    if spec["base"] is not None:
        raise TuneError("--campaign %s: its runs come from a scenario file (base = ...); the tuner tunes "
                        "campaigns of the thesis matrix, whose ideal and initial starts it uses" % name)
    return spec


def _outcome(result, error):
    """The RunOutcome of a backend's answer for one run."""
    if error is not None:
        return RunOutcome("error", error, {}, {})
    report = json.loads(result["files"]["kpis.json"])
    sc = tomllib.loads(result["files"]["scenario.toml"].decode()) if "scenario.toml" in result["files"] else {}
    return RunOutcome(report.get("status"), report.get("reason", ""), report.get("kpis") or {},
                      sc.get("controller", {}))


@dataclass
class Tuning:
    """What a tune did: the tuned.toml table of each (problem, controller), the searches behind
    them (for the figures), and its cost."""

    entries: dict        # (problem, controller) -> the tuned.toml table (entry())
    searches: list       # the Search of each, problems outer, controllers inner
    wall_s: float
    runs: int
    rounds: int
    backend: str         # the backend's describe()


def tune(problems, out_dir, target=None, controllers=None, jobs=None, scheduler=None, sets=(),
         log=None, campaign=None, run_timeout=None):
    """Tune each controller on each problem; writes DIR/tuned.toml and DIR/tune.csv.

    controllers: default the thesis's four, or with `campaign` (a built-in name or a
    campaign file) that campaign's, run as it runs them (its `set`, its controllers'
    and its ideal and initial variants' `set`: `[plant] links = 3`, a d_null, ...).
    run_timeout: each run's wall-time limit in s (default: campaign_run.run_limit's).
    Returns a Tuning: {(problem, controller): entry} as written into tuned.toml, the searches, the cost.
    """
    from . import backends
    from .campaign_run import run_limit, write_run

    study = None if campaign is None else study_of(campaign)
    if controllers is None:
        controllers = thesis.CONTROLLERS if study is None else [c["name"] for c in study["controllers"]]
    problems, controllers = list(problems), list(controllers)
    _check(problems, controllers, target, study)
    for s in sets:
        try:
            section, key, _ = scn.parse_set(s)
        except scn.ScenarioError as exc:
            raise TuneError(str(exc)) from None
        if (section, key) == ("controller", "time_scale"):
            raise TuneError("--set %s: the tuner sets controller.time_scale itself" % s)
    log = log or (lambda msg: print(msg, file=sys.stderr, flush=True))
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    targets = targets_of(study)
    searches = [Search(p, c, targets[p] if target is None else float(target)) for p in problems for c in controllers]
    backend = backends.make(jobs=jobs, scheduler=scheduler)
    todo = {id(s): list(GRID) for s in searches}
    rounds = runs = 0
    while todo:
        rounds += 1
        tasks, blobs, owner = [], {}, {}
        for s in searches:
            if id(s) not in todo:
                continue
            camp = _campaign(s, todo[id(s)], sets, study)
            blobs.update(camp.blobs)
            for t in camp.tasks:   # ids: <problem>/<start>/<controller>/time_scale=<a>
                owner[t["id"]] = (s, t)
                tasks.append(t)
        limits = {t["id"]: run_limit(t, run_timeout) for t in tasks}
        for run_id, result, error in backend.run(sorted(tasks, key=lambda t: -t["steps"]), blobs, work_dir=out,
                                                 limits=limits):
            s, task = owner[run_id]
            a, start = task["axes"]["time_scale"], task["axes"]["variant"]
            s.evaluations.setdefault(a, Evaluation(a)).runs[start] = _outcome(result, error)
            if result is not None:
                write_run(out, run_id, result["files"], replace=True)
            runs += 1
        todo = {}
        for s in searches:
            points = s.next_points()
            if points:
                todo[id(s)] = points
        log("tune round %d: %d runs so far; %s" % (rounds, runs, ", ".join(
            "%s/%s %s" % (s.problem, s.controller, "done" if s.done else "%d points" % len(todo[id(s)]))
            for s in searches)))
    entries = {(s.problem, s.controller): entry(s) for s in searches}
    write_outputs(out, searches, entries, csv_columns(study))
    return Tuning(entries, searches, time.perf_counter() - t0, runs, rounds, backend.describe())


def entry(search):
    """The tuned.toml table of one search."""
    best = search.best()
    n = len(search.evaluations)
    if best is None:
        return {"time_scale": None, "target": search.target, "evaluations": n,
                "status": "not reached: no evaluation ran ok (see tune.csv)"}
    ts, worst_start = best.worst
    run = best.runs[worst_start]
    gains = {k: v for k, v in run.controller.items() if k in _tunable(run.controller)}
    out = {"time_scale": best.time_scale}
    out.update(gains)
    out.update(settling_time=ts, worst_start=worst_start, target=search.target)
    for s in STARTS:
        out["settling_time_" + s] = best.settling(s)
    out["evaluations"] = n
    if search.hit(best):
        out["status"] = "ok"
    else:
        out["status"] = ("not reached: the closest is a = %.6g with a settling time of %s from its %s start "
                         "(target %g s +- %g %%)" % (best.time_scale, _seconds(ts), worst_start, search.target,
                                                      100 * TOLERANCE))
    return out


def _seconds(ts):
    return "never (no settling)" if ts == math.inf else "%.4g s" % ts


def _tunable(controller):
    """The names of a resolved [controller] table's gains: the time-scaled ones and the rest
    of the FMU's tunable parameters (eps), read from its model description; not the torque limit
    (tau_max, tau_max1..), the hardware's: a gains file that set it would take a preset's motor
    limit to every run of a campaign, exact hardware's too."""
    from ..cosim import model_info

    path = scn.find_fmu(controller["fmu"], Path.cwd())
    return [name for name, p in model_info.parameters(path).items()
            if p.variability == "tunable" and not name.startswith("tau_max")]


def csv_columns(study=None):
    """tune.csv's columns: CSV_COLUMNS, with a UR5 study's pose KPIs (harness.core.pose_kpis)."""
    arm = arm_of(study)
    spatial = RUN_COLUMNS + ("settling_time",) + tuple(k for k in arm.kpi_names() if k != "settling_time")
    return arm.pick(planar=CSV_COLUMNS, spatial=spatial)


def write_outputs(out, searches, entries, columns=CSV_COLUMNS):
    """DIR/tuned.toml and DIR/tune.csv (the figures: harness.report.figures.fig_tune)."""
    import tomli_w

    doc = {}
    for (problem, controller), e in entries.items():
        doc.setdefault(problem, {})[controller] = {k: (v if v != math.inf else "never") for k, v in e.items()
                                                  if v is not None}
    header = ("# Gains tuned by `python -m harness tune` to one settling time from the worst start\n"
              "# (time_scale: the factor on the thesis's gains; every tunable parameter as set but tau_max).\n")
    (out / "tuned.toml").write_text(header + tomli_w.dumps(doc))
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for s in searches:
        for a in sorted(s.evaluations):
            for start in STARTS:
                run = s.evaluations[a].runs.get(start)
                if run is None:
                    continue
                row = [s.problem, s.controller, start, repr(a), run.status, run.reason or ""]
                row += ["" if run.kpis.get(k) is None else repr(run.kpis[k]) for k in columns[len(RUN_COLUMNS):]]
                w.writerow(row)
    (out / "tune.csv").write_text(buf.getvalue())
