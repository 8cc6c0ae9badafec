"""A generic fixed-step FMI 2.0 / 3.0 co-simulation master.

Components (FMU instances) are wired output -> input by variable name;
other inputs are driven by precomputed external signals. Two orderings:

* "gauss-seidel" (default, the sampled-data loop): at t_k each component,
  in list order, takes its inputs, steps over [t_k, t_k + h] and publishes
  its outputs before the next one runs. A controller listed before the
  plant thus computes tau_k from y(t_k) and the plant integrates with
  tau_k held.
* "jacobi": at t_k every component takes the outputs all published at t_k,
  then all step.

All signals of one communication point live in one row of a record array
(time along rows). Inputs read their source's column directly whenever
the layout lets a component's inputs be one contiguous run of the row
(the usual case, arranged below), so the hot loop does no copying:
fmi2GetReal writes into the row and fmi2SetReal reads from it.

Row k holds, for each component, the outputs valid over [t_k, t_k+1):
for a component that feeds a later one in the same step (a sampled
controller) that is what it published after stepping from t_k; for the
others (a plant) what it published at t_k, i.e. after the previous step.

Two stepping loops run it, the same FMI calls in the same order on the same
array, so with the same results bit for bit: harness.core.native's C loop
(when built; the default) and the Python loop below (`loop`, ARMCOSIM_LOOP).
Components may be FMI 2.0 or 3.0 FMUs (harness.core.fmi.Instance), mixed.
"""

import dataclasses
import gc
from ctypes import byref, c_bool, c_double, c_int, c_size_t, c_uint, c_void_p

import numpy as np

from . import native
from .fmi import HOT, FmuError, Instance, value_type

ORDERINGS = ("gauss-seidel", "jacobi")
_CHECK_EVERY = 1000  # steps between finiteness checks of the record


@dataclasses.dataclass
class Component:
    """An FMU instance of the diagram: name, FMU file, start values, recorded outputs."""

    name: str
    path: object
    parameters: dict = dataclasses.field(default_factory=dict)
    outputs: list = None        # Real outputs to record; default: all Real outputs
    bool_outputs: list = None   # Boolean outputs, read at stored rows; default: all


@dataclasses.dataclass
class Connection:
    """src "comp.var" -> dst "comp.var"; optional additive noise, one value per row."""

    src: str
    dst: str
    noise: object = None


@dataclasses.dataclass
class Result:
    columns: list           # "comp.var" per record column
    record: np.ndarray      # (rows, columns) at every communication point, rows completed
    bool_columns: list
    bool_record: np.ndarray  # (rows, bool columns); -1 where not read
    time: np.ndarray
    status: str = "ok"
    reason: str = ""
    failed_at: float = None
    messages: dict = None   # component -> [(status, text)] of its FMU log
    loop: str = None        # the stepping loop that ran: "native" or "python" (harness.core.native)


@dataclasses.dataclass
class Wiring:
    """How one component's inputs and outputs sit in the record row (offsets in doubles from the row's
    start; a source stepping later is read from the row before), as both loops use it."""

    inst: object          # harness.core.fmi.Instance
    comp: int             # its fmi2Component / fmi3Instance
    shift: int            # 1: publishes into the next row (a plant); 0: into this one (a sampled controller)
    n_in: int             # inputs set each step
    in_vrs: object        # their value references (c_uint array)
    direct: bool          # the inputs are one contiguous run of the row, from in_rel
    in_rel: int
    gather: list          # else (input index, offset) each
    noisy: list           # (destination offset, source offset, noise per row): row[dst] = row[src] + noise[k]
    n_out: int
    out_vrs: object
    out_rel: int          # the outputs' first column, plus shift rows


class ConfigError(ValueError):
    """The diagram is wired wrongly (unknown component or variable, bad signal)."""


def _split(ref):
    comp, dot, var = ref.partition(".")
    if not dot:
        raise ConfigError("%r is not of the form component.variable" % ref)
    return comp, var


class Master:
    """Load, wire and step FMU components; see the module docstring."""

    def __init__(self, components, connections=(), external=None, ordering="gauss-seidel", loop="auto"):
        if ordering not in ORDERINGS:
            raise ConfigError("ordering %r is not one of %s" % (ordering, ", ".join(ORDERINGS)))
        if loop not in native.LOOPS:
            raise ConfigError("loop %r is not one of %s" % (loop, ", ".join(native.LOOPS)))
        self.loop = loop
        self.loop_ran = None   # "native" or "python", once run() chose
        self.components = list(components)
        self.connections = list(connections)
        self.external = dict(external or {})
        self.ordering = ordering
        self.instances = {}

    # --- life cycle ---------------------------------------------------------

    def load(self):
        """Instantiate every component (idempotent)."""
        names = [c.name for c in self.components]
        if len(set(names)) != len(names):
            raise ConfigError("component names must be unique: %s" % names)
        for c in self.components:
            if c.name not in self.instances:
                self.instances[c.name] = Instance(c.path, c.name)
        self._check_wiring()

    def close(self):
        for inst in self.instances.values():
            inst.close()
        self.instances.clear()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _lookup(self, ref, causality):
        comp, var = _split(ref)
        if comp not in self.instances:
            raise ConfigError("unknown component %r in %r (have %s)" % (comp, ref, ", ".join(self.instances)))
        inst = self.instances[comp]
        v = inst.variables.get(var)
        if v is None:
            raise ConfigError("%s (%s) has no variable %r" % (comp, inst.path.name, var))
        if v.causality != causality:
            raise ConfigError("%s is a %s, not an %s" % (ref, v.causality, causality))
        if value_type(v) != "Real":
            raise ConfigError("%s is %s; only Real signals can be wired" % (ref, v.type))
        return comp, var

    def _check_wiring(self):
        driven = {}
        for con in self.connections:
            self._lookup(con.src, "output")
            self._lookup(con.dst, "input")
            if con.dst in driven:
                raise ConfigError("input %s is driven twice" % con.dst)
            driven[con.dst] = con
        for ref in self.external:
            self._lookup(ref, "input")
            if ref in driven:
                raise ConfigError("input %s is both connected and driven by a signal" % ref)
        for c in self.components:
            inst = self.instances[c.name]
            for name, value in c.parameters.items():
                v = inst.variables.get(name)
                if v is None:
                    raise ConfigError("%s (%s) has no variable %r" % (c.name, inst.path.name, name))
                if v.causality not in ("parameter", "input"):
                    raise ConfigError("%s.%s is an %s; only parameters and inputs take start values"
                                      % (c.name, name, v.causality))

    # --- layout -----------------------------------------------------------------

    def _layout(self):
        """Columns of the record row and, per component, how its inputs are read."""
        comps = self.components
        order = {c.name: i for i, c in enumerate(comps)}
        outputs = {}
        for c in comps:
            inst = self.instances[c.name]
            reals = [v.name for v in inst.md.modelVariables if v.causality == "output" and value_type(v) == "Real"]
            outputs[c.name] = list(c.outputs) if c.outputs is not None else reals
        feeds_later = {c.name: False for c in comps}
        into = {c.name: [] for c in comps}  # dst comp -> [(dst var, kind, payload)]
        for con in self.connections:
            s, sv = _split(con.src)
            d, dv = _split(con.dst)
            if sv not in outputs[s]:
                outputs[s].append(sv)
            if self.ordering == "gauss-seidel" and order[s] < order[d]:
                feeds_later[s] = True
            into[d].append((dv, "noisy" if con.noise is not None else "alias", con))
        for ref in self.external:
            d, dv = _split(ref)
            into[d].append((dv, "ext", ref))
        # Jacobi: nothing feeds a later component within a step, so every shift is 1.
        shift = {n: (0 if feeds_later[n] else 1) for n in feeds_later}

        columns, col = [], {}

        def place(name):
            col[name] = len(columns)
            columns.append(name)

        plans = {}
        for c in comps:
            entries = into[c.name]
            own = [(v, k, p) for v, k, p in entries if k != "alias"]
            alias = [(v, k, p) for v, k, p in entries if k == "alias"]
            sources = {_split(p.src)[0] for _, _, p in alias}
            s = next(iter(sources)) if len(sources) == 1 else None
            if s is not None and not any(("%s.%s" % (s, o)) in col for o in outputs[s]):
                fed = [_split(p.src)[1] for _, _, p in alias]
                outputs[s] = [o for o in outputs[s] if o not in fed] + fed
                for o in outputs[s]:        # the source's block ends with what feeds c ...
                    place("%s.%s" % (s, o))
                order_in = [v for v, _, _ in alias] + [v for v, _, _ in own]
            else:
                order_in = [v for v, _, _ in own] + [v for v, _, _ in alias]
            for v, k, p in own:             # ... and c's own inputs follow it
                place("%s.%s" % (c.name, v) if k == "ext" else "%s.%s~noisy" % (c.name, v))
            plans[c.name] = {"inputs": order_in, "entries": {v: (k, p) for v, k, p in entries}}
        for c in comps:
            if outputs[c.name] and "%s.%s" % (c.name, outputs[c.name][0]) not in col:
                for o in outputs[c.name]:
                    place("%s.%s" % (c.name, o))
        def row_offset(src_comp, dst_comp):
            # A source that steps later in this step and publishes into the same row
            # (a sampled controller feeding an earlier component) is read from the row before.
            return 0 if order[src_comp] < order[dst_comp] or shift[src_comp] == 1 else -1

        for c in comps:
            plan = plans[c.name]
            srcs, noisy = [], []  # per input: (column, row offset); noisy: (its column, source's, offset, noise)
            for v in plan["inputs"]:
                k, p = plan["entries"][v]
                if k == "ext":
                    srcs.append((col["%s.%s" % (c.name, v)], 0))
                    continue
                offset = row_offset(_split(p.src)[0], c.name)
                if k == "noisy":
                    own = col["%s.%s~noisy" % (c.name, v)]
                    srcs.append((own, 0))
                    noisy.append((own, col[p.src], offset, np.asarray(p.noise, dtype=float)))
                else:
                    srcs.append((col[p.src], offset))
            plan["srcs"] = srcs
            plan["direct"] = (bool(srcs) and all(off == 0 for _, off in srcs) and
                              [s for s, _ in srcs] == list(range(srcs[0][0], srcs[0][0] + len(srcs))))
            plan["noisy"] = noisy
            plan["outputs"] = outputs[c.name]
            plan["out_col"] = col["%s.%s" % (c.name, outputs[c.name][0])] if outputs[c.name] else None
            plan["shift"] = shift[c.name]
        return columns, col, plans

    # --- run ----------------------------------------------------------------------

    def run(self, start, step, n_steps, decimation=1, on_progress=None):
        """Initialize and step n_steps times; returns a Result (never raises on FMU failure)."""
        if not step > 0:
            raise ConfigError("step must be positive, got %r" % step)
        try:
            self.loop_ran = native.choose(self.loop)
        except native.NativeError as exc:
            raise ConfigError(str(exc)) from None
        self.load()
        columns, col, plans = self._layout()
        rows = n_steps + 1
        ncol = len(columns)
        rec = np.zeros((rows, ncol))
        time = start + step * np.arange(rows)
        for ref, values in self.external.items():
            values = np.asarray(values, dtype=float)
            if values.shape != (rows,):
                raise ConfigError("signal for %s has shape %s, expected (%d,)" % (ref, values.shape, rows))
            if not np.isfinite(values).all():
                raise ConfigError("signal for %s is not finite everywhere" % ref)
            rec[:, col[ref]] = values
        for con in self.connections:
            if con.noise is not None and np.shape(con.noise) != (rows,):
                raise ConfigError("noise for %s has shape %s, expected (%d,)" % (con.dst, np.shape(con.noise), rows))
        bool_cols = []
        for c in self.components:
            inst = self.instances[c.name]
            names = c.bool_outputs if c.bool_outputs is not None else [
                v.name for v in inst.md.modelVariables if v.causality == "output" and value_type(v) == "Boolean"]
            bool_cols += [(c.name, n) for n in names]
        brec = np.full((rows, len(bool_cols)), -1, dtype=np.int8)
        result = Result(columns, rec, ["%s.%s" % bc for bc in bool_cols], brec, time, loop=self.loop_ran)
        gc_was_enabled = gc.isenabled()
        try:
            self._initialize(start, plans, rec, col)
            gc.disable()  # the loop makes no reference cycles; collections would only cost time
            done = self._loop(start, step, n_steps, decimation, plans, rec, brec, bool_cols, on_progress)
        except FmuError as exc:
            done = getattr(exc, "rows_done", 0)
            result.status, result.reason = "failed", str(exc)
            result.failed_at = exc.time
        finally:
            if gc_was_enabled:
                gc.enable()
        if result.status == "ok":
            bad = ~np.isfinite(rec)
            if bad.any():
                first = int(np.argmax(bad.any(axis=1)))
                done = min(done, first)
                cname = columns[int(np.argmax(bad[first]))]
                result.status = "failed"
                result.reason = "%s is not finite at t = %.6g s" % (cname, time[first])
                result.failed_at = float(time[first])
        result.messages = {name: list(inst.messages) for name, inst in self.instances.items()}
        result.record = rec[:done]
        result.bool_record = brec[:done]
        result.time = time[:done]
        return result

    def native_floor(self, start, step, n_steps, block, decimation=1):
        """µs per step of the native loop's floor (native_loop.c arm_floor: the same FMI calls, no
        harness logic) per block of `block` steps, after the same initialization (bench)."""
        import time

        self.load()
        columns, col, plans = self._layout()
        rec = np.zeros((n_steps + 1, len(columns)))
        for ref, values in self.external.items():
            rec[:, col[ref]] = values
        self._initialize(start, plans, rec, col)
        bool_cols = [(c.name, v.name) for c in self.components for v in self.instances[c.name].md.modelVariables
                     if v.causality == "output" and value_type(v) == "Boolean"]
        bools, logs = self._bool_reads(plans, bool_cols)
        brec = np.zeros((n_steps + 1, max(len(bools), 1)), dtype=np.int8)
        wirings = [self._wiring(c, plans[c.name], rec) for c in self.components]
        loop = native.Loop(wirings, rec, brec, bools, logs, start, step, n_steps, decimation, False)
        out = []
        for k in range(0, n_steps - block + 1, block):
            t0 = time.perf_counter()
            loop.floor(k, k + block)
            out.append((time.perf_counter() - t0) / block * 1e6)
        return out

    def _initialize(self, start, plans, rec, col):
        for c in self.components:
            inst = self.instances[c.name]
            inst.initialize(start)
            inst.set_values(c.parameters)
        for c in self.components:  # external signals at t_0
            plan = plans[c.name]
            self.instances[c.name].set_values(
                {v: float(rec[0, src]) for v, (src, _) in zip(plan["inputs"], plan["srcs"])
                 if plan["entries"][v][0] == "ext"})
        # Connected inputs at t_0, in two passes (enough for a plant -> controller loop),
        # so outputs read before the first step are consistent (Jacobi reads them).
        for _ in range(2):
            for con in self.connections:
                s, sv = _split(con.src)
                d, dv = _split(con.dst)
                value = self.instances[s].get_reals([sv])[0]
                if con.noise is not None:
                    value += float(con.noise[0])
                self.instances[d].set_values({dv: value})
        for c in self.components:
            self.instances[c.name].exit_initialization()
        for c in self.components:
            plan = plans[c.name]
            if plan["outputs"]:
                vals = self.instances[c.name].get_reals(plan["outputs"])
                if plan["shift"] == 1:
                    rec[0, plan["out_col"]:plan["out_col"] + len(vals)] = vals

    def _wiring(self, c, plan, rec):
        """Where component c's inputs and outputs sit in the record row (Wiring), for either loop."""
        inst = self.instances[c.name]
        ncol = rec.shape[1]
        n_in = len(plan["inputs"])
        # Inputs driven by a constant signal were set in initialization; when they
        # end the input list, the per-step fmi2SetReal leaves them out.
        while n_in and plan["entries"][plan["inputs"][n_in - 1]][0] == "ext" and \
                np.ptp(rec[:, plan["srcs"][n_in - 1][0]]) == 0.0:
            n_in -= 1
        n_out = len(plan["outputs"])
        shift = plan["shift"]
        return Wiring(
            inst=inst, comp=inst.component, shift=shift, n_in=n_in,
            in_vrs=(c_uint * max(n_in, 1))(*[inst.vr(v) for v in plan["inputs"][:n_in]]),
            direct=plan["direct"], in_rel=plan["srcs"][0][0] if plan["direct"] else None,
            gather=[(i, src + off * ncol) for i, (src, off) in enumerate(plan["srcs"][:n_in])],
            noisy=[(dst, src + off * ncol, np.ascontiguousarray(noise, dtype=float))
                   for dst, src, off, noise in plan["noisy"]],
            n_out=n_out, out_vrs=(c_uint * max(n_out, 1))(*[inst.vr(v) for v in plan["outputs"]]),
            out_rel=plan["out_col"] + shift * ncol if n_out else None)

    def _fail(self, inst, shift, what, status, k, t):
        """Raise the FmuError of a failed call at step k (t [s]), with how many rows are complete."""
        exc = FmuError(inst.name, what, status, t, [m for s, m in inst.messages if s > 1] or
                       [m for s, m in inst.messages])
        # Row k is complete unless a component publishing into it (a sampled
        # controller, Gauss-Seidel) failed before it did.
        exc.rows_done = k + 1 if (self.ordering == "jacobi" or shift == 1) else k
        raise exc

    def _bool_reads(self, plans, bool_cols):
        """(instance, value reference, column, shift) of each Boolean output, and the logs of their components."""
        reads = [(self.instances[cname], self.instances[cname].vr(name), j, plans[cname]["shift"])
                 for j, (cname, name) in enumerate(bool_cols)]
        logs = [self.instances[cname].messages for cname in dict.fromkeys(c for c, _ in bool_cols)]
        return reads, logs

    def _loop(self, t0, h, n_steps, decimation, plans, rec, brec, bool_cols, on_progress):
        """Step n_steps times in the loop self.loop names; returns the number of complete rows. Raises FmuError."""
        wirings = [self._wiring(c, plans[c.name], rec) for c in self.components]
        bools, logs = self._bool_reads(plans, bool_cols)
        if self.loop_ran == "native":
            return self._native_loop(t0, h, n_steps, decimation, wirings, rec, brec, bools, logs, on_progress)
        return self._python_loop(t0, h, n_steps, decimation, wirings, rec, brec, bools, logs, on_progress)

    def _native_loop(self, t0, h, n_steps, decimation, wirings, rec, brec, bools, logs, on_progress):
        """harness.core.native's C loop, in blocks of _CHECK_EVERY steps with the Python loop's checks between."""
        loop = native.Loop(wirings, rec, brec, bools, logs, t0, h, n_steps, decimation, self.ordering == "jacobi")
        k = 0
        while k <= n_steps:
            k_to = min((k // _CHECK_EVERY + 1) * _CHECK_EVERY, n_steps) + 1  # through the next checked step
            rc = loop.run(k, k_to)
            if rc == native.FAILED:
                kf, index, what, status = loop.failure()
                self._fail(wirings[index].inst, wirings[index].shift, what, status, kf, t0 + kf * h)
            if rc == native.END:
                return n_steps + 1
            k = k_to - 1
            if k % _CHECK_EVERY == 0 and k:
                if on_progress is not None:
                    on_progress(k, n_steps)
                if not np.isfinite(rec[k - _CHECK_EVERY:k + 1]).all():
                    return k + 1  # the caller pinpoints the first bad row
            k += 1
        return n_steps + 1

    def _python_loop(self, t0, h, n_steps, decimation, wirings, rec, brec, bools, logs, on_progress):
        """The loop in Python: the reference the native loop equals bit for bit."""
        ncol = rec.shape[1]
        flat = rec.reshape(-1)
        addr = flat.ctypes.data  # rec is C-contiguous and outlives the loop
        mv = memoryview(flat)
        jacobi = self.ordering == "jacobi"
        # ctypes converts arguments through argtypes at about 0.7 us a call on this
        # machine; the hot calls instead take ready-made ctypes objects (pointers
        # and times updated in place), through function pointers without argtypes.
        t_c, h_c, true_c = c_double(t0), c_double(h), c_int(1)
        fail = self._fail

        def component(w):
            """(set_inputs, do_step, get_outputs, shift) closures of one component."""
            inst, n_in, in_vrs, shift = w.inst, w.n_in, w.in_vrs, w.shift
            comp = c_void_p(w.comp)
            set_real, get_real, do_step = inst.hot("set_real"), inst.hot("get_real"), inst.hot("do_step")
            names = HOT[inst.version]
            n_in_c, in_ptr, scratch = c_size_t(n_in), c_void_p(), (c_double * max(n_in, 1))()
            direct, gather = w.direct, w.gather
            in_off = addr + w.in_rel * 8 if direct else None
            noisy = [(dst, src, noise.tolist()) for dst, src, noise in w.noisy]
            n_out, out_vrs = w.n_out, w.out_vrs
            n_out_c, out_ptr = c_size_t(n_out), c_void_p()
            out_off = addr + w.out_rel * 8 if n_out else None
            # The arguments of each call, made once: the pointers in them move in place. FMI 3.0
            # passes a value count after each array and takes four out-arguments in doStep.
            v3 = inst.version == 3
            set_args = (comp, in_vrs, n_in_c, in_ptr if direct else scratch) + ((n_in_c,) if v3 else ())
            get_args = (comp, out_vrs, n_out_c, out_ptr) + ((n_out_c,) if v3 else ())
            step_args = (comp, t_c, h_c) + ((c_bool(True),) + tuple(byref(c_bool()) for _ in range(3))
                                            + (byref(c_double()),) if v3 else (true_c,))

            def set_inputs(k, base, t):
                if not n_in:
                    return
                for dst, src, noise in noisy:
                    mv[base + dst] = mv[base + src] + noise[k]
                if direct:
                    in_ptr.value = in_off + base * 8
                else:
                    for i, src in gather:
                        scratch[i] = mv[base + src]
                st = set_real(*set_args)
                if st > 1:
                    fail(inst, shift, names["set_real"], st, k, t)

            def step(k, t):
                st = do_step(*step_args)
                if st > 1:
                    fail(inst, shift, names["do_step"], st, k, t)

            def get_outputs(k, base, t):
                if n_out:
                    out_ptr.value = out_off + base * 8
                    st = get_real(*get_args)
                    if st > 1:
                        fail(inst, shift, names["get_real"], st, k, t)

            return set_inputs, step, get_outputs, shift

        comps = [component(w) for w in wirings]
        bval, bval3 = c_int(), c_bool()   # an fmi2Boolean is an int, an fmi3Boolean a C bool
        bool_reads = [(inst.get_bool_raw, (inst.component, (c_uint * 1)(vr), 1) +
                       ((byref(bval3), 1) if inst.version == 3 else (byref(bval),)),
                       bval3 if inst.version == 3 else bval, j, shift)
                      for inst, vr, j, shift in bools]
        # Booleans are read at stored rows, and also at any step in which a
        # component logged: a guard's warning marks the first guarded sample.
        seen = sum(map(len, logs))
        log = logs[0] if len(logs) == 1 else None
        n_logged = (lambda: len(log)) if log is not None else (lambda: sum(map(len, logs)))

        def read_bools(k):
            for get_bool, args, value, j, shift in bool_reads:
                if k + shift <= n_steps and get_bool(*args) < 2:
                    brec[k + shift, j] = 1 if value.value else 0

        for k in range(n_steps + 1):
            t = t0 + k * h
            t_c.value = t
            base = k * ncol
            last = k == n_steps
            if jacobi:
                if last:
                    break
                for set_inputs, _, _, _ in comps:
                    set_inputs(k, base, t)
                for _, step, _, _ in comps:
                    step(k, t)
                for _, _, get_outputs, _ in comps:
                    get_outputs(k, base, t)
                if bool_reads and (k % decimation == 0 or k == n_steps - 1 or n_logged() != seen):
                    read_bools(k)
                    seen = n_logged()
            else:
                for set_inputs, step, get_outputs, shift in comps:
                    if last and shift == 1:
                        continue  # a plant's state at t_N is already in the last row
                    set_inputs(k, base, t)
                    step(k, t)
                    get_outputs(k, base, t)
                if bool_reads and (k % decimation == 0 or last or n_logged() != seen):
                    read_bools(k)
                    seen = n_logged()
            if k % _CHECK_EVERY == 0 and k:
                if on_progress is not None:
                    on_progress(k, n_steps)
                block = rec[k - _CHECK_EVERY:k + 1]
                if not np.isfinite(block).all():
                    return k + 1  # the caller pinpoints the first bad row
        return n_steps + 1
