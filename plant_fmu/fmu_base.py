"""Thin base for this project's pythonfmu slaves: declare once, report errors.

A subclass declares its variables with `declare`, keeps their values as
plain attributes, and implements `refresh` (recompute outputs from the
current state and parameters) and `step`. This base supplies what pythonfmu
leaves out: units, InitialUnknowns, fast value access, and FMI-style error
reporting.

One model class, two FMI versions: the FMU's copy of `fmi_version` (written
by harness.core.build) says which standard it is built for, and this base
builds on pythonfmu's Fmi2Slave (FMI 2.0) or pythonfmu3's Fmi3Slave (FMI
3.0). A model's variables, units, descriptions, defaults and checks are
declared once, in its class, whatever the version. What differs is only
what the standards make differ, all of it here: the variable classes
(Real / Float64, Integer / Int32), the value-access hooks the binary calls
(get_real / get_float64, ...), FMI 3.0's independent variable `time`, the
doStep result (FMI 3.0: fmi3Discard with terminateSimulation set, see
`do_step`); the model description's differences are plant_fmu.model_description's,
which `to_xml` calls.

Errors: pythonfmu turns any Python exception into fmi2Fatal (the instance is
then unusable, for every FMU of the process) and a False `do_step` into
fmi2Discard (pythonfmu3 likewise: fmi3Fatal, fmi3Discard). So no method here
raises. A non-finite value is logged at once, with the variable's name and
value, at status Error, and not taken; an invalid parameter (a non-positive
mass, say) is kept but, unless corrected before, reported the same way when
initialization ends. Either latches the instance into error: every later
doStep returns Discard and leaves the outputs at their last finite values.

FMU state (Get/SetFMUstate, serialization): the values of every declared
variable, the base's own bookkeeping (error latch, phase, warnings given) and
the attributes a subclass names in STATE, as plain JSON-able values; after a
restore, `rebuild` recomputes what derives from parameters.
"""

import math
import operator

from . import model_description
from .fmi_version import FMI_VERSION

FMI3 = FMI_VERSION == "3.0"
if FMI3:
    from pythonfmu3 import Fmi3Slave as _Slave
    from pythonfmu3 import Fmi3StepResult
    from pythonfmu3.default_experiment import DefaultExperiment
    from pythonfmu3.enums import Fmi3Causality as Causality
    from pythonfmu3.enums import Fmi3Initial as Initial
    from pythonfmu3.enums import Fmi3Status as Status
    from pythonfmu3.enums import Fmi3Variability as Variability
    from pythonfmu3.variables import Boolean, String
    from pythonfmu3.variables import Float64 as Real
    from pythonfmu3.variables import Int32 as Integer
else:
    from pythonfmu import Fmi2Slave as _Slave
    from pythonfmu.default_experiment import DefaultExperiment
    from pythonfmu.enums import Fmi2Causality as Causality
    from pythonfmu.enums import Fmi2Initial as Initial
    from pythonfmu.enums import Fmi2Status as Status
    from pythonfmu.enums import Fmi2Variability as Variability
    from pythonfmu.variables import Boolean, Integer, Real, String

__all__ = ["ArmSlave", "DefaultExperiment", "Status", "angle_origin", "attribute_setter"]

_CAUSALITY = {
    "input": Causality.input,
    "output": Causality.output,
    "parameter": Causality.parameter,
}
_TYPES = {float: Real, bool: Boolean, int: Integer, str: String}
# the standard's names of the types, for messages
_REAL, _INTEGER = ("Float64", "Int32") if FMI3 else ("Real", "Integer")
_INF = math.inf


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


class ArmSlave(_Slave):
    """Base slave: variables from declarations, values as attributes."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        if FMI3:
            # pythonfmu3's base sets these on the instance (to None), which would hide the
            # subclass's class attributes (pythonfmu reads the class's)
            self.description = getattr(type(self), "description", None)
            self.default_experiment = getattr(type(self), "default_experiment", None)
        self._declared = model_description.Declarations()   # units, minima, choices, ...: for the XML
        self._real_names = {}       # value reference -> attribute name
        self._bool_names = {}
        self._string_names = {}
        self._int_names = {}
        self._fixed = set()         # value references of fixed parameters
        self._parameter_vrs = set()
        self._error = None          # latched error message
        self._stepping = False      # True after exitInitializationMode
        self._warned = set()
        self._fast_set_vrs = None   # see set_real / _read
        self._fast_set = None
        self._fast_get = {}         # kind -> (value references, getter)
        self._readonly = {}         # value reference -> name, of what an importer cannot set
        if FMI3:
            # FMI 3.0 requires exactly one independent variable. It is the first variable
            # (value reference 0, as in the standard's examples), so the value references of
            # the declared variables are those of the FMI 2.0 FMU plus one.
            self._now = 0.0  # t + h after each doStep(t, h); 0 before (pythonfmu3 0.3.4 does not pass the start time)
            var = Real("time", causality=Causality.independent, variability=Variability.continuous,
                       description="independent variable: simulation time (t + h after doStep(t, h))")
            self.register_variable(var)
            self._real_names[var.value_reference] = "_now"
            self._readonly[var.value_reference] = "time"
            self._declared.units["time"] = "s"

    # --- declaration ------------------------------------------------------

    def declare(self, name, causality, start, unit=None, description=None,
                variability=None, choices=None, minimum=None, depends=None, time_exponent=None):
        """Declare one variable and set its attribute to `start`.

        causality: "input" | "output" | "parameter"; the type follows
        `start` (float -> Real, bool -> Boolean, int -> Integer, str -> String).
        Parameters default to fixed variability, outputs to continuous
        (Boolean outputs: discrete). minimum: physical lower bound (XML
        `min`). choices (String parameters): the allowed values, refused by
        set_string and listed in the model description (model_description.tool_annotation).
        time_exponent (gains): n such that the gain scales by a^n when the
        closed loop is to run a times faster; written into the model
        description (model_description.tool_annotation) for an importer's tuning.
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
        initial = Initial.calculated if causality == "output" else None
        var = kind(name, causality=_CAUSALITY[causality], description=description,
                   variability=Variability[variability], initial=initial)
        self.register_variable(var)
        vr = var.value_reference
        {Real: self._real_names, Boolean: self._bool_names, Integer: self._int_names,
         String: self._string_names}[kind][vr] = name
        declared = self._declared
        if minimum is not None:
            declared.minimums[name] = minimum
        if depends is not None:
            declared.initial_deps[name] = tuple(depends)
        if unit is not None:
            declared.units[name] = unit
        if causality == "parameter":
            self._parameter_vrs.add(vr)
            if variability == "fixed":
                self._fixed.add(vr)
        if choices is not None:
            declared.choices[name] = tuple(choices)
        if time_exponent is not None:
            declared.time_exponents[name] = int(time_exponent)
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
        """Log an Error message (fmi2Error, fmi3Error) and latch the instance into error."""
        if self._error is None:
            self._error = message
        self.log(message, Status.error)
        return False

    def _refuse_fixed(self, name, value):
        self.fail("%s is a fixed parameter: it can only be set before "
                  "exitInitializationMode (got %r)" % (name, value))

    def warn_once(self, key, message):
        """Log a warning the first time `key` is seen in this episode."""
        if key not in self._warned:
            self._warned.add(key)
            self.log(message, Status.warning)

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
                     % (self.instance_name, self._error), Status.error)
            return False
        if not 0.0 < step_size < _INF:  # also false for NaN
            return self.fail("communication step size %r is not a positive finite number" % step_size)
        try:
            return self.step(current_time, step_size)
        except Exception as exc:  # never let pythonfmu turn it into fmi2Fatal
            return self.fail("%s: doStep from t = %.9g s failed: %s: %s"
                             % (self.instance_name, current_time, type(exc).__name__, exc))

    if FMI3:
        _do_step = do_step

        def do_step(self, current_time, step_size):
            """FMI 3.0: the same step; a failure is fmi3Discard with terminateSimulation = true.

            The outputs hold the last finite values, those at current_time, which is the
            lastSuccessfulTime pythonfmu3 reports with fmi3Discard; terminateSimulation says
            that this instance, latched in error, will not step on (FMI 2.0 has no such
            output: its importer would ask fmi2GetBooleanStatus(fmi2Terminated)). An importer
            may still restore an earlier FMU state, which clears the latch.
            """
            if self._do_step(current_time, step_size):
                self._now = current_time + step_size
                return True
            return _STEP_REFUSED

    # --- value access (pythonfmu calls these for every fmi2Get/Set, pythonfmu3 for fmi3Get/Set) ---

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
                self.fail("value reference %d is not a %s variable" % (vr, _REAL))
                inputs_only = False
                continue
            if vr in self._readonly:
                self.fail("%s is the independent variable: an importer cannot set it (got %r)"
                          % (self._readonly[vr], value))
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
        return self._read(vrs, self._real_names, _REAL, 0.0)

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
            allowed = self._declared.choices.get(name)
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
        unknown = [vr for vr in vrs if vr not in names]
        if unknown:  # a KeyError here would be fmi2Fatal
            self.fail("value reference(s) %s are not String variables" % unknown)
            return [""] * len(vrs)
        return [str(getattr(self, names[vr])) for vr in vrs]

    def get_integer(self, vrs):
        return self._read(vrs, self._int_names, _INTEGER, 0)

    def set_integer(self, vrs, values):
        self._set_parameters(vrs, values, self._int_names, _INTEGER, int)

    # pythonfmu3 (FMI 3.0) calls the same hooks by the FMI 3.0 type names
    get_float64, set_float64 = get_real, set_real
    get_int32, set_int32 = get_integer, set_integer

    if FMI3:
        # No variable of these types: a call is an error to report, not (pythonfmu3's
        # TypeError) fmi3Fatal.
        def _no_such(self, vrs, kind):
            self.fail("value reference(s) %s are not %s variables (this FMU has none)" % (list(vrs), kind))

        def get_int64(self, vrs):
            self._no_such(vrs, "Int64")
            return [0] * len(vrs)

        def set_int64(self, vrs, values):
            self._no_such(vrs, "Int64")

        def get_uint64(self, vrs):
            import ctypes  # the binary reads .value of each item

            self._no_such(vrs, "UInt64")
            return [ctypes.c_uint64(0) for _ in vrs]

        def set_uint64(self, vrs, values):
            self._no_such(vrs, "UInt64")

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
        """pythonfmu's (pythonfmu3's) XML completed with the declarations (plant_fmu.model_description)."""
        return model_description.complete(super().to_xml(model_options), self._declared, FMI_VERSION)


_STEP_REFUSED = Fmi3StepResult(status=Status.discard, terminateSimulation=True) if FMI3 else False


def _plain(value, tuples=False):
    """A JSON-able copy of an internal attribute (tuples -> lists), or back (lists -> tuples)."""
    if isinstance(value, (list, tuple)):
        items = [_plain(v, tuples) for v in value]
        return tuple(items) if tuples else items
    return value
