"""A generic fixed-step FMI 2.0 / 3.0 co-simulation master over a harness.cosim.diagram.Diagram.

Two orderings (harness.cosim.choices.ORDERINGS):

* "gauss-seidel" (default, the sampled-data loop): at t_k each component,
  in diagram order, takes its inputs, steps over [t_k, t_k + h] and
  publishes its outputs before the next one runs. A controller listed
  before the plant thus computes tau_k from y(t_k) and the plant integrates
  with tau_k held.
* "jacobi": at t_k every component takes the outputs all published at t_k,
  then all step.

A component of factor d (harness.cosim.diagram.Component.factor; a
scenario's `[controller] step`) steps at every d-th base step only, over d
base steps, its outputs held in between; Jacobi then transfers values as
libcosim's fixed-step algorithm does (docs/models.md, "Multi-rate
co-simulation").

Where each signal sits in the record row is harness.cosim.plan's. Two
stepping loops run the plan, the same FMI calls in the same order on the
same array, so with the same results bit for bit: harness.cosim.native's C
loop (when built; the default) and harness.cosim.python_loop
(`loop`, ARMCOSIM_LOOP). Components may be FMI 2.0 or 3.0 FMUs
(harness.cosim.fmi.Instance), mixed.
"""

import dataclasses
import gc

import numpy as np

from . import choices, native, plan as _plan, python_loop
from .diagram import ConfigError, split
from .fmi import FmuError, Instance
from .model_info import value_type


@dataclasses.dataclass
class Result:
    columns: list           # "comp.var" per record column
    kinds: list             # harness.cosim.plan.Column per record column
    record: np.ndarray      # (rows, columns) at every communication point, rows completed
    bool_columns: list
    bool_record: np.ndarray  # (rows, bool columns); -1 where not read
    time: np.ndarray
    status: str = "ok"
    reason: str = ""
    failed_at: float = None
    messages: dict = None   # component -> [(status, text)] of its FMU log
    loop: str = None        # the stepping loop that ran: "native" or "python" (harness.cosim.native)

    def signals(self):
        """{"comp.var": column} of the components' outputs and the external signals (not the noisy copies)."""
        return {name: self.record[:, j] for j, (name, kind) in enumerate(zip(self.columns, self.kinds))
                if kind is not _plan.Column.NOISY}


class Master:
    """Load, wire and step a Diagram's FMU components; see the module docstring."""

    def __init__(self, diagram, ordering="gauss-seidel", loop="auto", native_dir=None):
        """native_dir: the folder of the native loop's library (harness.cosim.native; None: the Python
        loop only, and loop = "native" is refused)."""
        if ordering not in choices.ORDERINGS:
            raise ConfigError("ordering %r is not one of %s" % (ordering, ", ".join(choices.ORDERINGS)))
        if loop not in choices.LOOPS:
            raise ConfigError("loop %r is not one of %s" % (loop, ", ".join(choices.LOOPS)))
        self.diagram = diagram
        self.ordering = ordering
        self.loop = loop
        self.native_dir = native_dir
        self.loop_ran = None   # "native" or "python", once run() chose
        self.instances = {}

    # --- life cycle ---------------------------------------------------------

    def load(self):
        """Check the diagram and instantiate every component (idempotent)."""
        if not self.instances:
            self.diagram.check()
        for c in self.diagram.components:
            if c.name not in self.instances:
                self.instances[c.name] = Instance(c.path, c.name)

    def close(self):
        for inst in self.instances.values():
            inst.close()
        self.instances.clear()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # --- the plan -----------------------------------------------------------------

    def plan(self):
        """The harness.cosim.plan.Plan of the loaded diagram."""
        d = self.diagram

        def real_outputs(name):
            return [v.name for v in self.instances[name].md.modelVariables
                    if v.causality == "output" and value_type(v) == "Real"]

        return _plan.layout(d.components, d.connections, d.external, self.ordering, real_outputs)

    def _bool_columns(self):
        out = []
        for c in self.diagram.components:
            inst = self.instances[c.name]
            names = c.bool_outputs if c.bool_outputs is not None else [
                v.name for v in inst.md.modelVariables if v.causality == "output" and value_type(v) == "Boolean"]
            out += [(c.name, n) for n in names]
        return out

    def stepping(self, plan, decimation=1):
        """Load, fill the record with the external signals, initialize every component, and return
        the harness.cosim.plan.Stepping a loop runs (the bench drives it too)."""
        d = self.diagram
        self.load()
        rows = d.n_steps + 1
        rec = np.zeros((rows, len(plan.columns)))
        for ref, values in d.external.items():
            rec[:, plan.index[ref]] = np.asarray(values, dtype=float)
        bool_cols = self._bool_columns()
        brec = np.full((rows, len(bool_cols)), -1, dtype=np.int8)
        shifts = {p.name: p.shift for p in plan.components}
        bools = [_plan.BoolRead(self.instances[c], self.instances[c].vr(n), j, shifts[c])
                 for j, (c, n) in enumerate(bool_cols)]
        logs = [self.instances[c].messages for c in dict.fromkeys(c for c, _ in bool_cols)]
        self._initialize(plan, rec)
        wirings = [_plan.wiring(p, self.instances[p.name], rec) for p in plan.components]
        return _plan.Stepping(wirings, rec, brec, bools, logs, d.start, d.step, d.n_steps, decimation,
                              self.ordering == "jacobi")

    # --- run ----------------------------------------------------------------------

    def run(self, decimation=1, on_progress=None):
        """Initialize and step the diagram's n_steps; returns a Result (never raises on FMU failure)."""
        d = self.diagram
        try:
            self.loop_ran = native.choose(self.loop, self.native_dir)
        except native.NativeError as exc:
            raise ConfigError(str(exc)) from None
        self.load()
        plan = self.plan()
        time = d.start + d.step * np.arange(d.n_steps + 1)
        gc_was_enabled = gc.isenabled()
        s = None
        try:
            s = self.stepping(plan, decimation)
            gc.disable()  # the loop makes no reference cycles; collections would only cost time
            if self.loop_ran == "native":
                done = self._native_loop(s, on_progress)
            else:
                done = python_loop.run(s, self._fail, on_progress)
            status, reason, failed_at = "ok", "", None
        except FmuError as exc:
            done = getattr(exc, "rows_done", 0)
            status, reason, failed_at = "failed", str(exc), exc.time
        finally:
            if gc_was_enabled:
                gc.enable()
        bool_cols = ["%s.%s" % bc for bc in self._bool_columns()]
        if s is None:  # failed in initialization: nothing recorded
            rec = np.zeros((d.n_steps + 1, len(plan.columns)))
            brec = np.full((d.n_steps + 1, len(bool_cols)), -1, dtype=np.int8)
        else:
            rec, brec = s.rec, s.brec
        result = Result(plan.columns, plan.kinds, rec, bool_cols, brec, time, status, reason, failed_at,
                        loop=self.loop_ran)
        if result.status == "ok":
            done = min(done, self._first_bad_row(result, done))
        result.messages = {name: list(inst.messages) for name, inst in self.instances.items()}
        result.record = rec[:done]
        result.bool_record = brec[:done]
        result.time = time[:done]
        return result

    @staticmethod
    def _first_bad_row(result, done):
        """Mark the result failed at its first non-finite value; the rows complete before it."""
        bad = ~np.isfinite(result.record)
        if not bad.any():
            return done
        first = int(np.argmax(bad.any(axis=1)))
        cname = result.columns[int(np.argmax(bad[first]))]
        result.status = "failed"
        result.reason = "%s is not finite at t = %.6g s" % (cname, result.time[first])
        result.failed_at = float(result.time[first])
        return first

    def _initialize(self, plan, rec):
        d = self.diagram
        for c in d.components:
            inst = self.instances[c.name]
            inst.initialize(d.start)
            inst.set_values(c.parameters)
        for p in plan.components:  # external signals at t_0
            self.instances[p.name].set_values(
                {i.var: float(rec[0, i.column]) for i in p.inputs if i.source is _plan.Source.SIGNAL})
        # Connected inputs at t_0, in two passes (enough for a plant -> controller loop),
        # so outputs read before the first step are consistent (Jacobi reads them).
        for _ in range(2):
            for con in d.connections:
                s, sv = split(con.src)
                dst, dv = split(con.dst)
                value = self.instances[s].get_reals([sv])[0]
                if con.noise is not None:
                    value += float(con.noise[0])
                self.instances[dst].set_values({dv: value})
        for c in d.components:
            self.instances[c.name].exit_initialization()
        for p in plan.components:
            if p.outputs:
                vals = self.instances[p.name].get_reals(p.outputs)
                if p.shift == 1:
                    rec[0, p.out_column:p.out_column + len(vals)] = vals

    def _fail(self, inst, shift, what, status, k, t):
        """Raise the FmuError of a failed call at step k (t [s]), with how many rows are complete."""
        exc = FmuError(inst.name, what, status, t, [m for s, m in inst.messages if s > 1] or
                       [m for s, m in inst.messages])
        # Row k is complete unless a component publishing into it (a sampled
        # controller, Gauss-Seidel) failed before it did.
        exc.rows_done = k + 1 if (self.ordering == "jacobi" or shift == 1) else k
        raise exc

    def _native_loop(self, s, on_progress):
        """harness.cosim.native's C loop, in blocks of python_loop.CHECK_EVERY steps with the Python loop's
        checks between."""
        loop = native.Loop(s, native.library(self.native_dir))
        n_steps, rec, every = s.n_steps, s.rec, python_loop.CHECK_EVERY
        k = 0
        while k <= n_steps:
            k_to = min((k // every + 1) * every, n_steps) + 1  # through the next checked step
            rc = loop.run(k, k_to)
            if rc == native.FAILED:
                kf, index, what, status = loop.failure()
                w = s.wirings[index]
                self._fail(w.inst, w.shift, what, status, kf, s.t0 + kf * s.h)
            if rc == native.END:
                return n_steps + 1
            k = k_to - 1
            if k % every == 0 and k:
                if on_progress is not None:
                    on_progress(k, n_steps)
                if not np.isfinite(rec[k - every:k + 1]).all():
                    return k + 1  # the caller pinpoints the first bad row
            k += 1
        return n_steps + 1


__all__ = ["ConfigError", "Master", "Result"]
