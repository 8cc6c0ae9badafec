"""How the report groups a campaign's runs: figure groups and the KPI tables' columns.

A figure group is a problem and variant, and the values of the campaign's other axes that split it
(a sweep over a plant parameter, say), holding the runs of every controller. Not splitting: the
controller (every controller is drawn in each group), a Monte Carlo sample or draw (the time-series
figures show sample 0, the box plots every sample) and the fronts' time scale (the time series show
the tuned point, time_scale = 1). The KPI tables have a column per variant and the same axes.
"""

import re

from . import fronts

BASE_AXES = ("problem", "variant", "controller")


def slug(key):
    """A file-name part of a group key: characters other than letters, digits and _.=+- become _."""
    return re.sub(r"[^A-Za-z0-9_.=+-]+", "_", "-".join(str(k) for k in key))


def _is_draw(meta, axis):
    spec = meta.get("spec") or {}
    mc = spec.get("monte_carlo") or {}
    return any(d["name"] == axis for d in mc.get("draws", []))


class Grouping:
    """The campaign's figure groups and the axes that split them beyond problem and variant.

    axes: the splitting axes, in the campaign's order; groups: {(problem, variant, value of each
    axis): [runs]}, in the order of the runs.
    """

    def __init__(self, runs, meta):
        scale = fronts.axis(meta)  # a fronts campaign: time series of the tuned point only
        self.axes = [a for a in meta["axes"] if a not in BASE_AXES and a != "sample" and a != scale
                     and not _is_draw(meta, a)]
        self.groups = {}
        for r in runs:
            if "sample" in r.axes and r.axes["sample"] != 0:
                continue
            if scale is not None and r.axes.get(scale) != 1.0:
                continue
            key = (r.axes["problem"], r.axes["variant"]) + tuple(r.axes.get(a) for a in self.axes)
            self.groups.setdefault(key, []).append(r)

    def title(self, key):
        """A group's title: "problem, variant, axis = value, ..."."""
        problem, variant = key[:2]
        text = "%s, %s" % (problem, variant)
        for a, v in zip(self.axes, key[2:]):
            text += ", %s = %s" % (a, v)
        return text

    def match(self, key):
        """{axis: value} that a summary row of the group has."""
        match = {"problem": key[0], "variant": key[1]}
        match.update(dict(zip(self.axes, key[2:])))
        return match

    def column(self, row):
        """The KPI-table column of a summary row: (variant, value of each axis)."""
        return (row["variant"],) + tuple(row.get(a) for a in self.axes)

    def column_label(self, column):
        """A KPI-table column's header: "variant, axis=value, ..."."""
        text = str(column[0])
        for a, v in zip(self.axes, column[1:]):
            text += ", %s=%s" % (a, v)
        return text
