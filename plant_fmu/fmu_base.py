"""Thin base for this project's pythonfmu slaves: declare once, report errors.

A subclass declares its variables with `declare`, keeps their values as
plain attributes, and implements `refresh` (recompute outputs from the
current state and parameters) and `step`. This base supplies what pythonfmu
leaves out: units, InitialUnknowns, fast value access, and FMI-style error
reporting.

Errors: pythonfmu turns any Python exception into fmi2Fatal (the instance is
then unusable, for every FMU of the process) and a False `do_step` into
fmi2Discard. So no method here raises. A non-finite value is logged at
once, with the variable's name and value, at status fmi2Error, and not
taken; an invalid parameter (a non-positive mass, say) is kept but, unless
corrected before, reported the same way when initialization ends. Either
latches the instance into error: every later doStep returns fmi2Discard
and leaves the outputs at their last finite values.

FMU state (fmi2Get/SetFMUstate, serialization): the values of every declared
variable, the base's own bookkeeping (error latch, phase, warnings given) and
the attributes a subclass names in STATE, as plain JSON-able values; after a
restore, `rebuild` recomputes what derives from parameters.
"""

import math
import operator

from pythonfmu import Fmi2Slave
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Causality, Fmi2Initial, Fmi2Status, Fmi2Variability
from pythonfmu.variables import Boolean, Integer, Real, String

__all__ = ["ArmSlave", "DefaultExperiment", "Fmi2Status", "attribute_setter", "PROJECT"]

# Model-level attributes of every modelDescription.xml (tests/test_fmu_base.py checks the
# version against pyproject.toml).
PROJECT = {
    "author": "arm-cosim developers",
    "version": "0.1.0",
    "license": "MIT",
    "copyright": "Copyright (c) 2026 arm-cosim developers",
}

_CAUSALITY = {
    "input": Fmi2Causality.input,
    "output": Fmi2Causality.output,
    "parameter": Fmi2Causality.parameter,
}
_TYPES = {float: Real, bool: Boolean, int: Integer, str: String}
ANNOTATION_TOOL = "arm-cosim"  # the Tool name of this project's annotations in modelDescription.xml
_INF = math.inf

# SI decomposition of the unit atoms used here (FMI 2.0 BaseUnit exponents).
_ATOMS = {"kg": {"kg": 1}, "m": {"m": 1}, "s": {"s": 1}, "rad": {"rad": 1},
          "N": {"kg": 1, "m": 1, "s": -2}}


def base_unit(unit):
    """SI exponents of a unit string such as "N.m.s/rad" or "rad/(m.s2)"."""
    num, _, den = unit.partition("/")
    exps = {}
    for sign, part in ((1, num), (-1, den.strip("()"))):
        for token in filter(None, part.split(".")):
            if token == "1":
                continue
            atom = token.rstrip("0123456789")
            power = int(token[len(atom):] or 1)
            for base, e in _ATOMS[atom].items():
                exps[base] = exps.get(base, 0) + sign * power * e
    return {k: v for k, v in exps.items() if v}


def angle_origin(joint):
    """What joint `joint`'s angle (1-based) is measured from, for variable descriptions."""
    return "from +x" if joint == 1 else "relative to link %d" % (joint - 1)


def attribute_setter(names):
    """store(obj, values): one unpacking assignment of values into obj's attributes `names`.

    On the per-step paths this is about three times faster than setattr by name
    or updating __dict__; the names are the FMU's own declared identifiers.
    """
    if not names:
        return lambda obj, values: None
    target = ", ".join("obj." + name for name in names)
    namespace = {}
    exec("def store(obj, values):\n    %s, = values\n" % target, namespace)
    return namespace["store"]


class ArmSlave(Fmi2Slave):
    """Base slave: variables from declarations, values as attributes."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._units = {}            # name -> unit, written into the XML
        self._real_names = {}       # value reference -> attribute name
        self._bool_names = {}
        self._string_names = {}
        self._int_names = {}
        self._mins = {}             # name -> physical lower bound, written into the XML
        self._initial_deps = {}     # output name -> names it depends on in initialization
        self._fixed = set()         # value references of fixed parameters
        self._parameter_vrs = set()
        self._choices = {}          # String parameter -> allowed values
        self._time_exponents = {}   # gain -> n: it scales by a^n for a loop run a times faster
        self._error = None          # latched error message
        self._stepping = False      # True after exitInitializationMode
        self._warned = set()
        self._fast_set_vrs = None   # see set_real / _read
        self._fast_set = None
        self._fast_get = {}         # kind -> (value references, getter)

    # --- declaration ------------------------------------------------------

    def declare(self, name, causality, start, unit=None, description=None,
                variability=None, choices=None, minimum=None, depends=None, time_exponent=None):
        """Declare one variable and set its attribute to `start`.

        causality: "input" | "output" | "parameter"; the type follows
        `start` (float -> Real, bool -> Boolean, int -> Integer, str -> String).
        Parameters default to fixed variability, outputs to continuous
        (Boolean outputs: discrete). minimum: physical lower bound (XML
        `min`). choices (String parameters): the allowed values, refused by
        set_string and listed in the model description (`tool_annotation`).
        time_exponent (gains): n such that the gain scales by a^n when the
        closed loop is to run a times faster; written into the model
        description (`tool_annotation`) for an importer's tuning.
        depends (outputs): the inputs and parameters the output's initial
        value depends on (default: all of them).
        """
        kind = _TYPES[type(start)]
        setattr(self, name, start)
        if causality == "parameter":
            variability = variability or "fixed"
        elif kind is Real:
            variability = variability or "continuous"
        else:
            variability = variability or "discrete"
        initial = Fmi2Initial.calculated if causality == "output" else None
        var = kind(name, causality=_CAUSALITY[causality], description=description,
                   variability=Fmi2Variability[variability], initial=initial)
        self.register_variable(var)
        vr = var.value_reference
        {Real: self._real_names, Boolean: self._bool_names, Integer: self._int_names,
         String: self._string_names}[kind][vr] = name
        if minimum is not None:
            self._mins[name] = minimum
        if depends is not None:
            self._initial_deps[name] = tuple(depends)
        if unit is not None:
            self._units[name] = unit
        if causality == "parameter":
            self._parameter_vrs.add(vr)
            if variability == "fixed":
                self._fixed.add(vr)
        if choices is not None:
            self._choices[name] = tuple(choices)
        if time_exponent is not None:
            self._time_exponents[name] = int(time_exponent)
        return var

    # --- hooks for subclasses ---------------------------------------------

    def refresh(self):
        """Recompute outputs from state and parameters; return False if invalid."""
        return True

    def step(self, t, h):
        """Advance over [t, t + h]; return False after logging an error."""
        raise NotImplementedError

    def validate(self):
        """Return an error message for invalid parameters, or None."""
        return None

    # --- error reporting --------------------------------------------------

    def fail(self, message):
        """Log an fmi2Error message and latch the instance into error."""
        if self._error is None:
            self._error = message
        self.log(message, Fmi2Status.error)
        return False

    def _refuse_fixed(self, name, value):
        self.fail("%s is a fixed parameter: it can only be set before "
                  "exitInitializationMode (got %r)" % (name, value))

    def warn_once(self, key, message):
        """Log a warning the first time `key` is seen in this episode."""
        if key not in self._warned:
            self._warned.add(key)
            self.log(message, Fmi2Status.warning)

    def _parameters_changed(self):
        """Values changed: refresh outputs if the parameters are valid.

        Before exitInitializationMode an invalid value may still be
        corrected by a later set, so it is only reported (and latched)
        when initialization ends.
        """
        message = self.validate()
        if message is not None:
            return self.fail(message) if self._stepping else False
        return self.refresh()

    # --- FMI life cycle -----------------------------------------------------

    def exit_initialization_mode(self):
        if self._error is None:
            message = self.validate()
            if message is not None:
                self.fail(message)
            else:
                self.refresh()
        self._stepping = True

    def do_step(self, current_time, step_size):
        if self._error is not None:
            self.log("%s: not stepping after an earlier error: %s"
                     % (self.instance_name, self._error), Fmi2Status.error)
            return False
        if not 0.0 < step_size < _INF:  # also false for NaN
            return self.fail("communication step size %r is not a positive finite number" % step_size)
        try:
            return self.step(current_time, step_size)
        except Exception as exc:  # never let pythonfmu turn it into fmi2Fatal
            return self.fail("%s: doStep from t = %.9g s failed: %s: %s"
                             % (self.instance_name, current_time, type(exc).__name__, exc))

    # --- value access (pythonfmu calls these for every fmi2Get/Set) -----------

    def set_real(self, vrs, values):
        # Fast path for the master's per-step call: the same list of input
        # references as last time, all values finite (one sum catches any
        # NaN or inf). Everything else takes the checked path below.
        if vrs == self._fast_set_vrs:
            total = sum(values)
            if total - total == 0.0:
                self._fast_set(self, values)
                return
        names = self._real_names
        params = False
        inputs_only = self._stepping
        for vr, value in zip(vrs, values):
            name = names.get(vr)
            if name is None:
                self.fail("value reference %d is not a Real variable" % vr)
                inputs_only = False
                continue
            if value - value != 0.0:  # NaN or +-inf, without a call
                self.fail("%s = %r is not finite; value rejected" % (name, value))
                inputs_only = False
                continue
            if vr in self._parameter_vrs:
                inputs_only = False
                if self._stepping and vr in self._fixed:
                    self._refuse_fixed(name, value)
                    continue
                params = True
            setattr(self, name, value)
        if inputs_only and self._error is None:
            self._fast_set_vrs = list(vrs)
            self._fast_set = attribute_setter([names[vr] for vr in vrs])
        if params or not self._stepping:  # in initialization, inputs move the initial outputs too
            self._parameters_changed()

    def _read(self, vrs, names, kind, zero):
        """Values of `vrs` through one C-level getter, cached per kind for the same list."""
        cached = self._fast_get.get(kind)
        if cached is None or vrs != cached[0]:
            unknown = [vr for vr in vrs if vr not in names]
            if unknown:
                self.fail("value reference(s) %s are not %s variables" % (unknown, kind))
                return [zero] * len(vrs)
            cached = (list(vrs), operator.attrgetter(*[names[vr] for vr in vrs]) if vrs else None)
            self._fast_get[kind] = cached
        if len(vrs) == 1:
            return [cached[1](self)]
        return list(cached[1](self)) if vrs else []

    def get_real(self, vrs):
        # The master asks for the same outputs every step.
        return self._read(vrs, self._real_names, "Real", 0.0)

    def set_boolean(self, vrs, values):
        for vr, value in zip(vrs, values):
            name = self._bool_names.get(vr)
            if name is None:
                self.fail("value reference %d is not a Boolean variable" % vr)
                continue
            setattr(self, name, bool(value))

    def get_boolean(self, vrs):
        # Boolean attributes hold bools: declared so, stored by set_boolean as bool(value).
        return self._read(vrs, self._bool_names, "Boolean", False)

    def _set_parameters(self, vrs, values, names, kind, convert):
        """Set String or Integer parameters (checked: kind, allowed values, fixed after init)."""
        params = False
        for vr, value in zip(vrs, values):
            name = names.get(vr)
            if name is None:
                self.fail("value reference %d is not a%s %s variable" % (vr, "n" * (kind[0] in "AEIOU"), kind))
                continue
            allowed = self._choices.get(name)
            if allowed is not None and value not in allowed:
                self.fail("%s = %r is not one of %s" % (name, value, ", ".join(map(repr, allowed))))
                continue
            if self._stepping and vr in self._fixed:
                self._refuse_fixed(name, value)
                continue
            params = params or vr in self._parameter_vrs
            setattr(self, name, convert(value))
        if params:
            self._parameters_changed()

    def set_string(self, vrs, values):
        self._set_parameters(vrs, values, self._string_names, "String", str)

    def get_string(self, vrs):
        names = self._string_names
        return [str(getattr(self, names[vr])) for vr in vrs]

    def get_integer(self, vrs):
        return self._read(vrs, self._int_names, "Integer", 0)

    def set_integer(self, vrs, values):
        self._set_parameters(vrs, values, self._int_names, "Integer", int)

    # --- FMU state ------------------------------------------------------------

    STATE = ()  # names of internal attributes that belong to the FMU state

    def rebuild(self):
        """After a state restore: recompute what derives from the parameters."""

    def _get_fmu_state(self):
        names = {**self._real_names, **self._bool_names, **self._int_names, **self._string_names}
        return {
            "variables": {name: getattr(self, name) for name in names.values()},
            "internal": {name: _plain(getattr(self, name)) for name in self.STATE},
            "base": {"error": self._error, "stepping": self._stepping,
                     "warned": [list(k) if isinstance(k, tuple) else k for k in self._warned]},
        }

    def _set_fmu_state(self, state):
        try:
            for name, value in state["variables"].items():
                setattr(self, name, value)
            for name in self.STATE:
                setattr(self, name, _plain(state["internal"][name], tuples=True))
            base = state["base"]
            self._error, self._stepping = base["error"], base["stepping"]
            self._warned = {tuple(k) if isinstance(k, list) else k for k in base["warned"]}
            self.rebuild()
        except Exception as exc:  # a foreign or corrupt state: report, never fmi2Fatal
            self.fail("%s: cannot restore this FMU state (%s: %s)" % (self.instance_name, type(exc).__name__, exc))

    # --- model description ----------------------------------------------------

    def to_xml(self, model_options=dict()):
        """pythonfmu's XML plus what a tool vendor expects of a model description.

        Adds: author, version, license; units with their SI base units; `min`
        of physical parameters; the allowed values of String parameters
        declared with `choices` and the time exponents of gains (see
        `tool_annotation`); FMU-state
        capabilities; Outputs (no direct feedthrough: every output is set by
        doStep, or in initialization) and InitialUnknowns with their
        dependencies.
        """
        from xml.etree.ElementTree import Element, SubElement

        root = super().to_xml(model_options)
        for key, value in PROJECT.items():
            root.set(key, value)
        cosim = root.find("CoSimulation")
        cosim.set("canGetAndSetFMUstate", "true")
        cosim.set("canSerializeFMUstate", "true")
        index = {}  # name -> 1-based index
        for i, node in enumerate(root.iter("ScalarVariable"), start=1):
            name = node.get("name")
            index[name] = i
            real = node.find("Real")
            if real is not None and name in self._units:
                real.set("unit", self._units[name])
            if real is not None and name in self._mins:
                real.set("min", repr(float(self._mins[name])))
            if name in self._choices or name in self._time_exponents:
                node.append(tool_annotation(self._choices.get(name), self._time_exponents.get(name)))
        if self._units:
            defs = Element("UnitDefinitions")
            for unit in sorted(set(self._units.values())):
                exps = base_unit(unit)
                node = SubElement(defs, "Unit", name=unit)
                SubElement(node, "BaseUnit", {k: str(v) for k, v in sorted(exps.items())})
            root.insert(list(root).index(cosim) + 1, defs)
        known = [v.name for v in self.vars.values()
                 if v.causality in (Fmi2Causality.input, Fmi2Causality.parameter)]
        structure = root.find("ModelStructure")
        for old in list(structure):
            structure.remove(old)
        outputs = [v.name for v in self.vars.values() if v.causality == Fmi2Causality.output]
        if outputs:
            node = SubElement(structure, "Outputs")
            for name in outputs:
                SubElement(node, "Unknown", index=str(index[name]), dependencies="")
            node = SubElement(structure, "InitialUnknowns")
            for name in outputs:
                deps = self._initial_deps.get(name, known)
                SubElement(node, "Unknown", index=str(index[name]),
                           dependencies=" ".join(str(i) for i in sorted(index[d] for d in deps)))
        return root


def tool_annotation(choices=None, time_exponent=None):
    """The <Annotations> element of a ScalarVariable: its allowed String values, its time exponent.

    FMI 2.0 has no enumeration of String values and no notion of a gain's
    time scaling, but lets a ScalarVariable carry tool annotations after its
    type element (fmi2ScalarVariable.xsd, `Annotations` of type
    fmi2Annotation); other tools ignore them. So an importer can refuse an
    unknown choice before instantiating, and scale a controller's gains to
    make its loop a times faster (gain * a^exponent):

        <Annotations><Tool name="arm-cosim">
            <Choices><Item value="simplified"/><Item value="equivalent"/></Choices>
            <TimeScaling exponent="2"/>
        </Tool></Annotations>
    """
    from xml.etree.ElementTree import Element, SubElement

    node = Element("Annotations")
    tool = SubElement(node, "Tool", name=ANNOTATION_TOOL)
    if choices is not None:
        listing = SubElement(tool, "Choices")
        for value in choices:
            SubElement(listing, "Item", value=value)
    if time_exponent is not None:
        SubElement(tool, "TimeScaling", exponent=str(int(time_exponent)))
    return node


def _plain(value, tuples=False):
    """A JSON-able copy of an internal attribute (tuples -> lists), or back (lists -> tuples)."""
    if isinstance(value, (list, tuple)):
        items = [_plain(v, tuples) for v in value]
        return tuple(items) if tuples else items
    return value
