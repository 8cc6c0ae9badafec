"""The master's plan: where every signal of a diagram sits in the record row, and how each
component reads its inputs and writes its outputs there.

All signals of one communication point live in one row of a record array
(time along rows). A component's inputs are read straight from their
sources' columns whenever the layout lets them be one contiguous run of the
row (the usual case, arranged here), so the hot loop does no copying: the
FMU's getter writes into the row and its setter reads from it.

Row k holds, for each component, the outputs valid over [t_k, t_k+1): for a
component that feeds a later one in the same step (a sampled controller,
Gauss-Seidel) that is what it published after stepping from t_k (shift 0);
for the others (a plant) what it published at t_k, i.e. after the previous
step (shift 1).

A component of factor d > 1 steps at rows k % d == 0 only, over d base steps;
in the rows between, its outputs and noisy inputs are copied from the row
before (held), and a Jacobi input whose source's and target's factors are not
multiples of each other reads the row of their last common point
(docs/models.md, "Multi-rate co-simulation").
"""

import dataclasses
import enum
import math
from ctypes import c_uint

import numpy as np

from .diagram import split


class Source(enum.Enum):
    """What drives a component's input."""

    SIGNAL = "signal"   # an external signal, in a column of its own
    WIRE = "wire"       # another component's output, read from that output's column
    NOISY = "noisy"     # a wire plus noise, in a column of its own: row[own] = row[source] + noise[k]


class Column(enum.Enum):
    """What a record column holds."""

    OUTPUT = "output"   # a component's output ("plant.theta1")
    SIGNAL = "signal"   # an external signal at the input it drives ("controller.x_ref")
    NOISY = "noisy"     # the noisy value a wired input receives ("controller.theta1")


@dataclasses.dataclass(frozen=True)
class Input:
    """One input as the loops set it: the column it reads, this row (0) or the row before (-1),
    of row k - k % align."""

    var: str
    source: Source
    column: int
    row_offset: int
    align: int = 1


@dataclasses.dataclass(frozen=True)
class Noise:
    """A noisy wire: row[column] = row[source + row_offset rows] + values[k], source of row k - k % align."""

    column: int
    source: int
    row_offset: int
    values: np.ndarray
    align: int = 1


@dataclasses.dataclass
class ComponentPlan:
    """How one component sits in the row."""

    name: str
    inputs: list       # [Input], in the order they are set
    direct: bool       # the inputs are one contiguous run of this row, from inputs[0].column
    noise: list        # [Noise]
    outputs: list      # the Real outputs it publishes, in the order of their columns
    out_column: int    # the first output's column (None without outputs)
    shift: int         # 1: publishes into the next row (a plant); 0: into this one (a sampled controller)
    factor: int = 1    # steps at rows k % factor == 0, over factor base steps


@dataclasses.dataclass
class Plan:
    """The record row's columns ("comp.var" and what each holds) and each component's plan, in diagram order."""

    columns: list
    kinds: list        # Column per column
    index: dict        # "comp.var" -> column
    components: list   # [ComponentPlan]

    def of(self, name):
        return next(p for p in self.components if p.name == name)


def layout(components, connections, external, ordering, real_outputs):
    """The Plan of a diagram's parts; real_outputs(name) lists a component's Real outputs."""
    order = {c.name: i for i, c in enumerate(components)}
    factor = {c.name: c.factor for c in components}
    outputs = {c.name: list(c.outputs) if c.outputs is not None else list(real_outputs(c.name)) for c in components}
    feeds_later = {c.name: False for c in components}
    into = {c.name: [] for c in components}  # dst comp -> [(dst var, Source, connection or signal name)]
    for con in connections:
        s, sv = split(con.src)
        d, dv = split(con.dst)
        if sv not in outputs[s]:
            outputs[s].append(sv)
        if ordering == "gauss-seidel" and order[s] < order[d]:
            feeds_later[s] = True
        into[d].append((dv, Source.NOISY if con.noise is not None else Source.WIRE, con))
    for ref in external:
        d, dv = split(ref)
        into[d].append((dv, Source.SIGNAL, ref))
    # Jacobi: nothing feeds a later component within a step, so every shift is 1.
    shift = {n: (0 if feeds_later[n] else 1) for n in feeds_later}
    columns, kinds, index = [], [], {}

    def place(name, kind):
        index[name] = len(columns)
        columns.append(name)
        kinds.append(kind)

    order_in = {}
    for c in components:
        entries = into[c.name]
        own = [e for e in entries if e[1] is not Source.WIRE]
        wired = [e for e in entries if e[1] is Source.WIRE]
        sources = {split(con.src)[0] for _, _, con in wired}
        s = next(iter(sources)) if len(sources) == 1 else None
        if s is not None and not any(("%s.%s" % (s, o)) in index for o in outputs[s]):
            fed = [split(con.src)[1] for _, _, con in wired]
            outputs[s] = [o for o in outputs[s] if o not in fed] + fed
            for o in outputs[s]:        # the source's block ends with what feeds c ...
                place("%s.%s" % (s, o), Column.OUTPUT)
            order_in[c.name] = wired + own
        else:
            order_in[c.name] = own + wired
        for v, kind, _ in own:          # ... and c's own inputs follow it
            place("%s.%s" % (c.name, v), Column.SIGNAL if kind is Source.SIGNAL else Column.NOISY)
    for c in components:
        if outputs[c.name] and "%s.%s" % (c.name, outputs[c.name][0]) not in index:
            for o in outputs[c.name]:
                place("%s.%s" % (c.name, o), Column.OUTPUT)

    def row_offset(src_comp, dst_comp):
        # A source that steps later in this step and publishes into the same row
        # (a sampled controller feeding an earlier component) is read from the row before.
        return 0 if order[src_comp] < order[dst_comp] or shift[src_comp] == 1 else -1

    plans = []
    for c in components:
        inputs, noise = [], []
        for v, kind, payload in order_in[c.name]:
            own = index.get("%s.%s" % (c.name, v))
            if kind is Source.SIGNAL:
                inputs.append(Input(v, kind, own, 0))
                continue
            offset = row_offset(split(payload.src)[0], c.name)
            every = _align(ordering, factor[split(payload.src)[0]], factor[c.name])
            if kind is Source.NOISY:
                inputs.append(Input(v, kind, own, 0))
                noise.append(Noise(own, index[payload.src], offset, np.asarray(payload.noise, dtype=float), every))
            else:
                inputs.append(Input(v, kind, index[payload.src], offset, every))
        direct = (bool(inputs) and all(i.row_offset == 0 and i.align == 1 for i in inputs) and
                  [i.column for i in inputs] == list(range(inputs[0].column, inputs[0].column + len(inputs))))
        out = outputs[c.name]
        plans.append(ComponentPlan(c.name, inputs, direct, noise, out,
                                   index["%s.%s" % (c.name, out[0])] if out else None, shift[c.name],
                                   factor[c.name]))
    return Plan(columns, kinds, index, plans)


def _align(ordering, d_src, d_dst):
    """The `align` of an input of factor d_dst fed by a source of factor d_src: Jacobi transfers a
    value at the multiples of lcm(d_src, d_dst), which the held rows show unless neither factor
    is a multiple of the other (docs/models.md, "Multi-rate co-simulation")."""
    common = math.lcm(d_src, d_dst)
    return common if ordering == "jacobi" and common != max(d_src, d_dst) else 1


@dataclasses.dataclass
class Wiring:
    """One component's plan as both stepping loops take it: offsets in doubles from the row's start
    (a source stepping later is read from the row before), value references as C arrays."""

    inst: object          # harness.cosim.fmi.Instance
    comp: int             # its fmi2Component / fmi3Instance
    shift: int            # as ComponentPlan.shift
    n_in: int             # inputs set each step
    in_vrs: object        # their value references (c_uint array)
    direct: bool          # the inputs are one contiguous run of the row, from in_rel
    in_rel: int
    gather: list          # else (input index, offset, align) each, read in row k - k % align
    noisy: list           # (destination offset, source offset, noise per row, align):
                          # row[dst] = row[src] + noise[k], src in row k - k % align
    n_out: int
    out_vrs: object
    out_rel: int          # the outputs' first column, plus shift * factor rows
    factor: int = 1       # steps at rows k % factor == 0, over factor base steps
    lead: int = 1         # shift * factor: the rows ahead its outputs land in
    hold: list = ()       # the columns copied from the row before in rows where it does not step


def wiring(plan, inst, rec):
    """The Wiring of a component's plan on the record array rec (rows, columns)."""
    ncol = rec.shape[1]
    n_in = len(plan.inputs)
    # Inputs driven by a constant signal were set in initialization; when they
    # end the input list, the per-step setter call leaves them out.
    while n_in and plan.inputs[n_in - 1].source is Source.SIGNAL and \
            np.ptp(rec[:, plan.inputs[n_in - 1].column]) == 0.0:
        n_in -= 1
    n_out = len(plan.outputs)
    return Wiring(
        inst=inst, comp=inst.component, shift=plan.shift, n_in=n_in,
        in_vrs=(c_uint * max(n_in, 1))(*[inst.vr(i.var) for i in plan.inputs[:n_in]]),
        direct=plan.direct, in_rel=plan.inputs[0].column if plan.direct else None,
        gather=[(j, i.column + i.row_offset * ncol, i.align) for j, i in enumerate(plan.inputs[:n_in])],
        noisy=[(n.column, n.source + n.row_offset * ncol, np.ascontiguousarray(n.values, dtype=float), n.align)
               for n in plan.noise],
        n_out=n_out, out_vrs=(c_uint * max(n_out, 1))(*[inst.vr(v) for v in plan.outputs]),
        out_rel=plan.out_column + plan.shift * plan.factor * ncol if n_out else None,
        factor=plan.factor, lead=plan.shift * plan.factor,
        hold=[] if plan.factor == 1 else
        list(range(plan.out_column, plan.out_column + n_out) if n_out else []) + [n.column for n in plan.noise])


@dataclasses.dataclass(frozen=True)
class BoolRead:
    """A Boolean output read into the Boolean record: its instance, value reference, column and shift."""

    inst: object
    vr: int
    column: int
    shift: int


@dataclasses.dataclass
class Stepping:
    """Everything a stepping loop takes: the wirings, the record arrays, the Boolean reads and the steps."""

    wirings: list      # [Wiring], in diagram order
    rec: np.ndarray    # (n_steps + 1, columns) float64, C order
    brec: np.ndarray   # (n_steps + 1, Boolean columns) int8; -1 where not read
    bools: list        # [BoolRead]
    logs: list         # the harness.cosim.fmi.Log of each component with Booleans
    t0: float          # [s]
    h: float           # the communication step [s]
    n_steps: int
    decimation: int    # Booleans are read at rows k % decimation == 0 (and the last, and wherever an FMU logged)
    jacobi: bool

    @property
    def multirate(self):
        """Whether some component steps less often than every base step."""
        return any(w.factor > 1 for w in self.wirings)


__all__ = ["BoolRead", "Column", "Stepping", "ComponentPlan", "Input", "Noise", "Plan", "Source", "Wiring", "layout", "wiring"]
