"""The report's figures planned and drawn: which PNGs a campaign gets (per group, per problem, the
Monte Carlo box plots), the jobs that draw them, and the drawing, in worker processes.

Per group (harness.report.grouping): the TCP response, the torques, both SMCs' sliding surfaces (in a
group with a sliding-mode run) and the thesis's KPI curves (harness.report.time_figures); per problem of
a campaign without splitting axes, the arm at a few instants (harness.report.arm) and, without Monte
Carlo samples, the KPI bars (harness.report.figures); per group of a Monte Carlo campaign, its box plots.
A group of spatial (UR5) runs (harness.report.ur5_section) has its tool pose and six torques instead
(harness.report.pose_figures), and its problem the arm in 3-D per run (harness.report.arm3d).
"""

import os
from dataclasses import dataclass, field
from typing import NamedTuple

from . import arm, arm3d, figures, pose_figures, time_figures, ur5_section
from .grouping import slug
from .plotting import ordered


GROUP_FIGURES = (  # kind, caption, the data it needs (said when no run of a group has it)
    ("response", "TCP x(t), y(t), |z|(t) against the reference, the error |e|(t) and the planar path",
     "a stored time series"),
    ("inputs", "control inputs tau1, tau2", "torque window statistics (envelope.csv)"),
    ("surfaces", "sliding surfaces of both SMCs: components and modulus from every sample; the sigma "
                 "plane from the stored samples (every n-th step: a period-2 chattering cycle shows "
                 "there as one of its two phases)", "sliding-surface window statistics of an SMC run"),
    ("kpis", "the thesis's KPI curves: average error and ||u||_inf over time and their running "
             "integrals", "error and effort window statistics (envelope.csv)"),
)


SPATIAL_GROUP_FIGURES = (  # a group of spatial (UR5) runs: harness.report.pose_figures
    ("pose", "tool point x(t), y(t), z(t) against the reference; the position error |p - p_d| and the "
             "orientation error 2 acos|eta| (log); ||u||_inf (window mean and max of every sample where the "
             "envelope has the six torques, else the stored samples)", "a stored time series of the tool pose"),
    ("torques", "the six joint torques: window mean in its min-max band, every sample (or the stored samples "
                "of a run without window statistics)", "a stored torque"),
)


def _wants_surfaces(members):
    """Whether a group has a sliding-mode run (or one whose envelope has sliding surfaces)."""
    return any(r.axes["controller"] in ("cv_smc", "rv_smc") or
               (r.envelope is not None and "smod_mean" in r.envelope) for r in members if r.path is not None)


@dataclass(frozen=True)
class FigureJob:
    """One PNG to draw, all a worker process needs to draw it (it is pickled to one).

    kind: the figure (GROUP_FIGURES', SPATIAL_GROUP_FIGURES', "snapshots", "snapshots3d",
    "overview" or "box"); runs: [(id, axes, folder)] of the saved runs a figure of runs reads;
    rows: the summary rows the KPI bars and box plots read, with the bars' problem, variants
    and controllers, and the box plots' match (axis -> value of the group's rows).
    """

    kind: str
    path: str
    title: str = ""
    runs: list = field(default_factory=list)
    rows: list = field(default_factory=list)
    problem: str = None
    variants: list = field(default_factory=list)
    controllers: list = field(default_factory=list)
    match: dict = None


class GroupFigure(NamedTuple):
    """A group's figure on the page: drawn, or listed as left out for want of data."""

    kind: str
    path: object       # Path of the PNG
    caption: str
    needs: str         # the data it needs, said when no run of the group has it


@dataclass
class Plan:
    """The figure jobs (FigureJob, a worker draws each) and where each PNG goes on the page.

    group_figs: group key -> [GroupFigure]; overview: problem -> path of
    its KPI bars; snapshots: problem -> (path, caption) of the arm; arms3d: problem -> [(path, caption)]
    of the spatial arm, one per run; boxes: group key -> path.
    """

    jobs: list
    group_figs: dict
    overview: dict = field(default_factory=dict)
    snapshots: dict = field(default_factory=dict)
    arms3d: dict = field(default_factory=dict)
    boxes: dict = field(default_factory=dict)


def plan(meta, rows, grouping, problems, controllers, fig_dir):
    """The Plan of a campaign (meta: campaign.json, rows: its summary rows), PNGs in fig_dir."""
    jobs_list, group_figs = _plan_groups(grouping, fig_dir)
    out = Plan(jobs_list, group_figs)
    only_spatial = bool(grouping.groups) and all(ur5_section.is_spatial_group(m) for m in grouping.groups.values())
    if not grouping.axes and "sample" not in meta["axes"] and not only_spatial:   # bars of the planar KPIs
        more, out.overview = _plan_overviews(rows, problems, controllers, fig_dir)
        out.jobs += more
    more, out.snapshots = _plan_snapshots(grouping, fig_dir)
    out.jobs += more
    more, out.arms3d = _plan_arms3d(grouping, fig_dir)
    out.jobs += more
    if "sample" in meta["axes"]:
        more, out.boxes = _plan_boxes(rows, grouping, controllers, fig_dir)
        out.jobs += more
    return out


def _plan_groups(grouping, fig_dir):
    """Figure jobs of the (problem, variant, ...) groups, and per group [GroupFigure]."""
    jobs_list, group_figs = [], {}
    for key, members in grouping.groups.items():
        title = grouping.title(key)
        # runs without a folder (an error before it was made, or not run) have nothing to draw
        job_runs = [(r.id, r.axes, str(r.path)) for r in members if r.path is not None]
        figs = []
        for kind, caption, needs in SPATIAL_GROUP_FIGURES if ur5_section.is_spatial_group(members) else GROUP_FIGURES:
            if kind == "surfaces" and not _wants_surfaces(members):
                continue
            path = fig_dir / ("%s-%s.png" % (slug(key), kind))
            if job_runs:
                jobs_list.append(FigureJob(kind, str(path), title, runs=job_runs))
            figs.append(GroupFigure(kind, path, "%s: %s." % (title, caption), needs))
        group_figs[key] = figs
    return jobs_list, group_figs


def _plan_snapshots(grouping, fig_dir):
    """Stick-figure jobs (harness.report.arm): per problem, the arm of each controller's run of its
    first variant (ideal in the thesis's order) at a few instants; problem -> (path, caption)."""
    jobs_list, snapshots = [], {}
    for key, members in grouping.groups.items():
        if grouping.axes or key[0] in snapshots or ur5_section.is_spatial_group(members):
            continue
        job_runs = [(r.id, r.axes, str(r.path)) for r in ordered(members) if r.path is not None]
        if not job_runs:
            continue
        path = fig_dir / ("%s-arm.png" % slug(key))
        title = grouping.title(key)
        jobs_list.append(FigureJob("snapshots", str(path), title, runs=job_runs))
        snapshots[key[0]] = (path, "%s: the arm at five instants over the reference (thin grey) and the TCP "
                                   "path, one panel per controller; darker = later." % title)
    return jobs_list, snapshots


def _plan_arms3d(grouping, fig_dir):
    """3-D arm jobs (harness.report.arm3d) of a campaign's spatial runs: per problem, one figure per
    controller's run of its first variant; problem -> [(path, caption)]."""
    jobs_list, arms = [], {}
    for key, members in grouping.groups.items():
        if grouping.axes or key[0] in arms or not ur5_section.is_spatial_group(members):
            continue
        arms[key[0]] = []
        for r in ordered(members):
            if r.path is None:
                continue
            path = fig_dir / ("%s-%s-arm3d.png" % (slug(key), slug((r.axes["controller"],))))
            title = "%s, %s" % (grouping.title(key), ur5_section.label(r.axes["controller"]))
            jobs_list.append(FigureJob("snapshots3d", str(path), title, runs=[(r.id, r.axes, str(r.path))]))
            arms[key[0]].append((path, "%s: the arm at five instants over the reference (thin grey) and the tool "
                                       "path, with the tool frame's axes (x red, y green, z blue); darker = later."
                                 % title))
    return jobs_list, arms


def _plan_overviews(rows, problems, controllers, fig_dir):
    """Figure jobs of the per-problem KPI bars, and problem -> path."""
    jobs_list, overview = [], {}
    for p in problems:
        path = fig_dir / ("%s-overview.png" % slug((p,)))
        variants = list(dict.fromkeys(r["variant"] for r in rows if r["problem"] == p))
        jobs_list.append(FigureJob("overview", str(path), rows=rows, problem=p, variants=variants,
                                   controllers=controllers))
        overview[p] = path
    return jobs_list, overview


def _plan_boxes(rows, grouping, controllers, fig_dir):
    """Figure jobs of the Monte Carlo box plots, and group key -> path."""
    jobs_list, boxes = [], {}
    for key in grouping.groups:
        path = fig_dir / ("%s-montecarlo.png" % slug(key))
        jobs_list.append(FigureJob("box", str(path), grouping.title(key), rows=rows, controllers=controllers,
                                   match=grouping.match(key)))
        boxes[key] = path
    return jobs_list, boxes


def render(job):
    """Draw one FigureJob; returns its path, or None if it had no data."""
    kind = job.kind
    if kind == "snapshots":
        return arm.fig_run_snapshots(job)
    if kind == "snapshots3d":
        return arm3d.fig_run_snapshots(job)
    if kind in pose_figures.FIGURES:
        return pose_figures.FIGURES[kind](time_figures.load(job.runs), job.title, job.path)
    if kind in time_figures.FIGURES:
        return time_figures.FIGURES[kind](time_figures.load(job.runs), job.title, job.path)
    if kind == "overview":
        return figures.fig_overview(job.rows, job.problem, job.variants, job.controllers, job.path)
    if kind == "box":
        keys = job.match
        return figures.fig_box(job.rows, job.title, job.controllers, job.path,
                               lambda row: all(row.get(a) == v for a, v in keys.items()))
    raise ValueError("unknown figure kind %r" % kind)


def draw(jobs_list, jobs):
    """Draw the figure jobs (in a process pool if jobs > 1); returns the paths (str) of those drawn."""
    n = min(jobs or os.cpu_count() or 1, len(jobs_list))
    if n <= 1:
        return {p for p in map(render, jobs_list) if p is not None}
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    from ..studies.backends import init_worker

    # heavy jobs first, so the pool ends together
    heavy_first = sorted(jobs_list, key=lambda j: -len(j.runs))
    with ProcessPoolExecutor(n, mp_context=multiprocessing.get_context("spawn"), initializer=init_worker) as pool:
        return {p for p in pool.map(render, heavy_first) if p is not None}
