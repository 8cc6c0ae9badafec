"""The tuner's search: which time scales a of one controller's gains to run next, from the
settling times of the ones run so far (harness.studies.tune runs them and writes the results).

Settling time is not monotone in a (an overshoot can cross the band's
edge), so the search is: a sweep of a on a log grid (GRID), then bisection (in
log a) inside the bracket with the smallest a whose ends lie on either side
of the target, the gentlest gains that reach it. While no bracket is found,
the search closes in on the point nearest the target from its side (halving
the gaps to its neighbours, or growing the grid past an edge), where a
non-monotone curve may dip across the target between two grid points. An evaluation whose run
failed or errored is left out of the brackets; a bisection point that fails
is replaced by the bracket's third points, and a bracket with FAIL_LIMIT
failures inside is given up for the next. Without any bracket the
controller's status is "not reached" with the closest a found.
"""

import math
from dataclasses import dataclass, field
from typing import NamedTuple

from ..core import kpis as kpi_mod

STARTS = ("ideal", "initial")                     # the two starts of each problem
TOLERANCE = 0.02                                  # relative, on the settling time
GRID = tuple(2.0 ** (k / 2.0) for k in range(-4, 5))   # 0.25 ... 4, steps of sqrt(2)
A_RANGE = (2.0 ** -6, 2.0 ** 6)                   # how far the grid may grow
MAX_EVALUATIONS = 30                              # per controller and problem
FAIL_LIMIT = 3                                    # failed points in a bracket before it is given up
MIN_RATIO = 1.0 + 1e-4                            # a bracket narrower than this is not split again


class RunOutcome(NamedTuple):
    """What the tuner keeps of one run: its kpis.json's status, reason and KPIs, and its resolved
    scenario's [controller] table (the gains tuned.toml reports)."""

    status: str
    reason: str
    kpis: dict
    controller: dict


@dataclass
class Evaluation:
    """One time scale of one controller: a run from each start."""

    time_scale: float
    runs: dict = field(default_factory=dict)   # start -> RunOutcome

    def settling(self, start):
        """The start's settling time [s]; inf if it never settled; None if the run was not ok."""
        run = self.runs.get(start)
        if run is None or run.status != "ok":
            return None
        ts = kpi_mod.finite(run.kpis.get("settling_time"))
        return math.inf if ts is None else ts

    @property
    def ok(self):
        return all(self.settling(s) is not None for s in STARTS)

    @property
    def worst(self):
        """(settling time [s], start) of the worse start; None if a run was not ok."""
        if not self.ok:
            return None
        return max((self.settling(s), s) for s in STARTS)


class Search:
    """The search of one controller's time scale on one problem."""

    def __init__(self, problem, controller, target):
        self.problem, self.controller, self.target = problem, controller, target
        self.evaluations = {}   # time scale -> Evaluation
        self.done = False

    def hit(self, ev):
        return ev.ok and abs(ev.worst[0] - self.target) <= TOLERANCE * self.target

    def usable(self):
        return sorted((a, ev) for a, ev in self.evaluations.items() if ev.ok)

    def _brackets(self):
        """Adjacent usable points on either side of the target, smallest a first."""
        pts = self.usable()
        out = []
        for (a0, e0), (a1, e1) in zip(pts, pts[1:]):
            if (e0.worst[0] - self.target) * (e1.worst[0] - self.target) < 0:
                failed = sum(1 for a, ev in self.evaluations.items() if a0 < a < a1 and not ev.ok)
                if failed < FAIL_LIMIT and a1 / a0 > MIN_RATIO:
                    out.append((a0, a1, failed))
        return out

    def next_points(self):
        """The time scales to evaluate next; [] when the search is over."""
        if self.done or any(self.hit(ev) for ev in self.evaluations.values()) \
                or len(self.evaluations) >= MAX_EVALUATIONS:
            self.done = True
            return []
        brackets = self._brackets()
        if brackets:
            a0, a1, failed = brackets[0]
            if failed == 0:
                points = [math.sqrt(a0 * a1)]
            else:  # the midpoint failed: its third points (then thirds of thirds) instead
                k = 3 ** failed
                points = [a0 * (a1 / a0) ** (i / k) for i in range(1, k) if i % 3]
            points = [a for a in points if a not in self.evaluations][:2]
            if points:
                return points
        points = self._explore()
        if points:
            return points
        self.done = True
        return []

    def _explore(self):
        """Without a bracket: close in on the usable point nearest the target from its side (the
        fastest settling if all are too slow, the slowest if all are too fast), halving the gaps to
        its evaluated neighbours (failed ones included) or growing the grid past an edge. A
        non-monotone curve can dip across the target between two points on the same side."""
        usable = self.usable()
        if not usable:
            return []
        slow = all(ev.worst[0] > self.target for _, ev in usable)
        pick = min if slow else max
        a = pick(usable, key=lambda p: (p[1].worst[0], -p[0]))[0]  # ties: the faster when slow, and back
        below = [x for x in self.evaluations if x < a]
        above = [x for x in self.evaluations if x > a]
        points = [math.sqrt(a * max(below)) if below else a / 2, math.sqrt(a * min(above)) if above else a * 2]
        return [x for x in points if A_RANGE[0] <= x <= A_RANGE[1] and x not in self.evaluations
                and max(x / a, a / x) > MIN_RATIO]

    def best(self):
        """The usable evaluation closest to the target (the first hit in the chosen bracket if any)."""
        usable = self.usable()
        if not usable:
            return None
        return min(usable, key=lambda p: (abs(p[1].worst[0] - self.target), p[0]))[1]
