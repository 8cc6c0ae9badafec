"""A co-simulation diagram: FMU components wired output -> input by variable name, on a fixed step.

Each component declares its FMU and start values; a connection wires one
component's Real output to another's Real input, optionally with additive
noise; the inputs nothing connects may be driven by external signals
(one value per communication point). A component steps every `factor` base
steps (docs/models.md, "Multi-rate co-simulation"). `check` is the one wiring check, made
from the FMUs' model descriptions before anything is instantiated: the
master, SSP export and the engines all rely on it.
"""

import dataclasses

import numpy as np

from .model_info import ModelError, ModelInfo, value_type


class ConfigError(ValueError):
    """The diagram is wired wrongly (unknown component or variable, bad signal); one line."""


@dataclasses.dataclass
class Component:
    """An FMU instance of the diagram: name, FMU file, start values, recorded outputs, and its
    communication step as a multiple `factor` of the diagram's base step."""

    name: str
    path: object
    parameters: dict = dataclasses.field(default_factory=dict)
    outputs: list = None        # Real outputs to record; default: all Real outputs
    bool_outputs: list = None   # Boolean outputs, read at stored rows; default: all
    factor: int = 1             # steps at base steps k with k % factor == 0, over factor * step [s]


@dataclasses.dataclass
class Connection:
    """src "comp.var" -> dst "comp.var"; optional additive noise, one value per communication point."""

    src: str
    dst: str
    noise: object = None


def n_steps(start, stop, step):
    """The number of fixed steps of `step` [s] from start to stop [s]."""
    return int(round((stop - start) / step))


WHOLE = 1e-9  # relative round-off within which a ratio of times counts as a whole number


def factor(what, step, base, span):
    """The multiple of the base step [s] that a component's communication step [s] is.

    ConfigError (one line, naming both steps) unless step is positive, at most the
    run's span [s] and a whole multiple of base within WHOLE relative round-off.
    """
    if not (isinstance(step, (int, float)) and step > 0 and step <= span * (1 + WHOLE)):
        raise ConfigError("%s = %r must be positive and at most the run's %r s (base step %r s)"
                          % (what, step, span, base))
    ratio = step / base
    d = int(round(ratio))
    if d < 1 or abs(ratio - d) > WHOLE * ratio:
        raise ConfigError("%s = %r is not a whole multiple of the base step [simulation] step = %r (ratio %.12g)"
                          % (what, step, base, ratio))
    return d


@dataclasses.dataclass
class Diagram:
    """Components and connections on a fixed-step experiment [s]; external: {"comp.var": values per point}."""

    name: str
    components: list
    connections: list
    start: float
    stop: float
    step: float
    external: dict = dataclasses.field(default_factory=dict)

    @property
    def n_steps(self):
        return n_steps(self.start, self.stop, self.step)

    def component(self, name):
        return next(c for c in self.components if c.name == name)

    def check(self):
        """Raise ConfigError (one line) unless every name, wire, signal and start value is right."""
        names = [c.name for c in self.components]
        if len(set(names)) != len(names):
            raise ConfigError("component names must be unique: %s" % ", ".join(names))
        if not self.step > 0:
            raise ConfigError("step must be positive, got %r" % self.step)
        for c in self.components:
            if not (isinstance(c.factor, int) and c.factor >= 1):
                raise ConfigError("%s: factor must be an integer >= 1, got %r" % (c.name, c.factor))
        infos = {c.name: _info(c) for c in self.components}
        driven = set()
        for con in self.connections:
            _lookup(infos, con.src, "output")
            _lookup(infos, con.dst, "input")
            if con.dst in driven:
                raise ConfigError("input %s is driven twice" % con.dst)
            driven.add(con.dst)
        for ref in self.external:
            _lookup(infos, ref, "input")
            if ref in driven:
                raise ConfigError("input %s is both connected and driven by a signal" % ref)
        for c in self.components:
            variables = infos[c.name].variables
            for name in c.parameters:
                v = variables.get(name)
                if v is None:
                    raise ConfigError("%s (%s) has no variable %r" % (c.name, infos[c.name].path.name, name))
                if v.causality not in ("parameter", "input"):
                    raise ConfigError("%s.%s is %s; only parameters and inputs take start values"
                                      % (c.name, name, _a(v.causality)))
        self._check_signals()

    def _check_signals(self):
        rows = (self.n_steps + 1,)
        for ref, values in self.external.items():
            values = np.asarray(values, dtype=float)
            if values.shape != rows:
                raise ConfigError("signal for %s has shape %s, expected (%d,)" % (ref, values.shape, rows[0]))
            if not np.isfinite(values).all():
                raise ConfigError("signal for %s is not finite everywhere" % ref)
        for con in self.connections:
            if con.noise is not None and np.shape(con.noise) != rows:
                raise ConfigError("noise for %s has shape %s, expected (%d,)"
                                  % (con.dst, np.shape(con.noise), rows[0]))


def split(ref):
    """("comp", "var") of "comp.var"."""
    comp, dot, var = ref.partition(".")
    if not dot:
        raise ConfigError("%r is not of the form component.variable" % ref)
    return comp, var


def _a(word):
    """'an input', 'a parameter'."""
    return ("an " if word[:1] in "aeiou" else "a ") + word


def _info(component):
    try:
        return ModelInfo.of(component.path)
    except FileNotFoundError:
        raise ConfigError("%s: FMU file not found: %s" % (component.name, component.path)) from None
    except ModelError as exc:
        raise ConfigError("%s: %s" % (component.name, exc)) from None


def _lookup(infos, ref, causality):
    comp, var = split(ref)
    if comp not in infos:
        raise ConfigError("unknown component %r in %r (have %s)" % (comp, ref, ", ".join(infos)))
    v = infos[comp].variables.get(var)
    if v is None:
        raise ConfigError("%s (%s) has no variable %r" % (comp, infos[comp].path.name, var))
    if v.causality != causality:
        raise ConfigError("%s is %s, not %s" % (ref, _a(v.causality), _a(causality)))
    if value_type(v) != "Real":
        raise ConfigError("%s is %s; only Real signals can be wired" % (ref, v.type))


__all__ = ["Component", "Connection", "ConfigError", "Diagram", "WHOLE", "factor", "n_steps", "split"]
