"""The harness set beside the engines of `harness.interop.engines`: configured as fmpy.ssp starts, and timed.

`harness_fmpy_convention` is the harness's reference for fmpy.ssp, which
starts every connection at 0; `time_harness` times its stepping loop on an
archive, as harness.interop.engine_cli times the others'.
"""

import os
import time as _time

import numpy as np

from ..fmus import locations
from .engines import EngineError, fmpy_parameter_set


# --- the harness configured as an engine ----------------------------------------------------------------

def harness_fmpy_convention(system):
    """The harness's Jacobi run of `system` with every connection at 0 for the first step, as fmpy.ssp does.

    Each connection gets an additive signal (`Connection.noise`, one value
    per row) of minus its source's initial output at row 0 and 0 after, so
    the first step's inputs are exactly 0. The initial outputs are those of
    this very configuration (a controller's initial torque depends on the
    zero inputs it then sees), found by 0-step runs until they repeat.
    Returns the dict of `harness.interop.system.run`.
    """
    import dataclasses

    from . import system as hs
    from ..cosim.master import Master

    zero_at = {}

    def configured(rows):
        cons = []
        for con in system.connections:
            offset = np.zeros(rows)
            offset[0] = -zero_at.get(con.src, 0.0)
            cons.append(dataclasses.replace(con, noise=offset))
        return cons

    for _ in range(5):
        first = dataclasses.replace(system, connections=configured(1), stop=system.start)
        with Master(first, ordering="jacobi", native_dir=locations.native_dir()) as m:
            res = m.run()
        if res.status != "ok":
            raise EngineError("harness: %s" % res.reason)
        row0 = dict(zip(res.columns, res.record[0]))
        new = {con.src: float(row0[con.src]) for con in system.connections}
        if new == zero_at:
            break
        zero_at = new
    else:
        raise EngineError("harness: the initial outputs with zero inputs do not settle")
    return hs.run(dataclasses.replace(system, connections=configured(system.n_steps + 1)), "jacobi")


# --- timing ---------------------------------------------------------------------------------------------

def time_harness(ssp_path, start, step, n):
    """Microseconds per step of the harness's stepping loop (harness.cosim.master, Jacobi) on an archive's own
    FMUs and start values, wired as `harness.interop.system` would wire them (here rebuilt from the SSD)."""
    import tempfile

    from ..cosim.master import Master

    with tempfile.TemporaryDirectory(prefix="armcosim-ssp-") as folder:
        stamps = []
        diagram = _diagram_of_archive(ssp_path, folder, start, step, n)
        with Master(diagram, ordering="jacobi", native_dir=locations.native_dir()) as m:
            res = m.run(on_progress=lambda k, _: stamps.append((k, _time.perf_counter())))
    if res.status != "ok":
        raise EngineError("harness: %s" % res.reason)
    if len(stamps) < 2:
        raise EngineError("harness: give at least 2000 steps to time")
    (k0, t0), (k1, t1) = stamps[0], stamps[-1]
    return 1e6 * (t1 - t0) / (k1 - k0)


def _diagram_of_archive(ssp_path, folder, start, step, n_steps):
    """The harness.cosim.diagram.Diagram of an archive, n_steps of step [s] from start, each component at
    the factor of its step size hint; its files are extracted into folder."""
    import zipfile

    from fmpy.ssp.ssd import find_components, get_connections, read_ssd

    from ..cosim.diagram import Component, Connection, Diagram, factor
    from .ssp import step_hints

    with zipfile.ZipFile(ssp_path) as z:
        z.extractall(folder)
    pset = [(p.name.partition("."), p.value) for p in fmpy_parameter_set(ssp_path).parameters]
    hints = step_hints(ssp_path)
    system = read_ssd(str(ssp_path)).system
    comps = [Component(c.name, os.path.join(folder, c.source),
                       {var: value for (comp, _, var), value in pset if comp == c.name},
                       factor=factor(c.name, hints[c.name], step, n_steps * step) if c.name in hints else 1)
             for c in find_components(system)]
    cons = [Connection("%s.%s" % (a.parent.name, a.name), "%s.%s" % (b.parent.name, b.name))
            for a, b in get_connections(system)]
    return Diagram(str(ssp_path), comps, cons, start, start + n_steps * step, step)
