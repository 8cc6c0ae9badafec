"""A scenario as a diagram of FMUs only: trajectory, (sensor noise,) controller, plant.

`harness run` drives the loop with signals it computes itself (numpy
references, noise arrays); a tool without our harness has only FMUs. This
module gives the same scenario's closed loop with its signals as FMUs
(harness.core.closed_loop, sources "fmus"), the form that SSP export
(`harness.interop.ssp`) writes and that every engine, ours included, can run.
"""

import numpy as np

from ..core import run as _run, scenario as scn
from ..core.closed_loop import LoopError, check_fmu, project_fmu
from ..cosim.diagram import ConfigError, Diagram
from ..cosim.master import Master
from ..fmus import locations

__all__ = ["Diagram", "SystemError", "check_fmu", "from_scenario", "master", "project_fmu", "run"]


class SystemError(ValueError):  # noqa: A001 - the module's own error, named for its domain
    """The scenario cannot be expressed as FMUs (or they are missing or stale)."""


def from_scenario(source, sets=()):
    """The Diagram of a scenario (TOML path, built-in name or dict) with FMU signal sources, checked as
    `harness run` checks it."""
    try:
        prepared = _run.Prepared(source, sets)
        diagram = prepared.diagram("fmus")
    except (scn.ScenarioError, _run.RunError, LoopError) as exc:
        raise SystemError(str(exc)) from None
    diagram.name = diagram.name or str(source)
    return diagram


def master(diagram, ordering="jacobi"):
    """A harness Master of the diagram (components in the diagram's order)."""
    return Master(diagram, ordering=ordering, native_dir=locations.native_dir())


def run(diagram, ordering="jacobi"):
    """Run the diagram in the harness; {"time": array, "comp.var": array} at every communication point.

    Raises SystemError naming the FMU and time if a component fails.
    """
    with master(diagram, ordering) as m:
        try:
            result = m.run()
        except ConfigError as exc:
            raise SystemError(str(exc)) from None
    if result.status != "ok":
        raise SystemError("%s: %s" % (diagram.name, result.reason))
    return dict({"time": np.asarray(result.time)}, **result.signals())

