"""Thin base for this project's pythonfmu slaves: declare once, report errors.

A subclass declares its variables with `declare`, keeps their values as
plain attributes, and implements `rebuild` (recompute what derives from the
parameters), `refresh` (recompute outputs from the current state and
parameters) and `step`. This base supplies what pythonfmu leaves out: units,
InitialUnknowns, fast value access, FMI-style error reporting, and the check
of every declared bound (fmu_runtime.bounds), after which a subclass's
`rules` check only what ties several parameters together.

Derived state has one contract: whenever parameters are taken (a valid set before,
in or, for tunable ones, after initialization, and the end of initialization) the
base calls `rebuild` and then `refresh`; after every restore of an FMU state,
`rebuild` (fmu_runtime.fmu_state). So nothing derived from parameters outlives them.

One model class, two FMI versions: the FMU's copy of `fmi_version` (written
by harness.fmus.build) says which standard it is built for, and this base
builds on pythonfmu's Fmi2Slave (FMI 2.0) or pythonfmu3's Fmi3Slave (FMI
3.0). A model's variables, units, descriptions, defaults and checks are
declared once, in its class, whatever the version. What differs is only
what the standards make differ, all of it here: the variable classes
(Real / Float64, Integer / Int32), the value-access hooks the binary calls
(get_real / get_float64, ...), FMI 3.0's independent variable `time`, the
doStep result (FMI 3.0: fmi3Discard with terminateSimulation set, see
`do_step`); the model description's differences are fmu_runtime.model_description's,
which `to_xml` calls.

Errors: pythonfmu turns any Python exception into fmi2Fatal and a False
`do_step` into fmi2Discard (pythonfmu3 likewise: fmi3Fatal, fmi3Discard;
and a do_step result with status Error into fmi3Error). So no method here
raises. A non-finite value is logged at once, with the variable's name and
value, at status Error, and not taken; an invalid parameter (a non-positive
mass, say) is kept but, unless corrected before, reported the same way when
initialization ends. Either latches the instance into error: every later
doStep returns Discard and leaves the outputs at their last finite values.

Calls the standard forbids (fmu_runtime.fmi_states: the state machine;
fmu_runtime.value_access: which variable may be set when) are refused, logged
at Error with the function and the state; what each answers, as far as the
binaries allow: docs/fmus.md, "What a misused FMU answers". The FMU state
and its serialization: fmu_runtime.fmu_state.
"""

import math

from . import bounds, fmi_states, model_description
from .fmi_states import INITIALIZATION, INSTANTIATED, STEP, TERMINATED
from .fmi_version import FMI_VERSION
from .fmu_state import FmuStateAccess
from .value_access import ValueAccess, attribute_setter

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

__all__ = ["Bound", "FmuSlave", "DefaultExperiment", "Status", "attribute_setter"]

Bound = bounds.Bound

_CAUSALITY = {
    "input": Causality.input,
    "output": Causality.output,
    "parameter": Causality.parameter,
}
_TYPES = {float: Real, bool: Boolean, int: Integer, str: String}
_INF = math.inf
# How far a doStep's currentCommunicationPoint may be from the FMU's time (the previous
# doStep's t + h, or the start time), relative to max(1 s, |t|): the FMU takes its time
# from the importer's own t + h, so no sum of steps accumulates on this side; an importer
# computing t as start + k h, or as a running sum, is within a few ulps of it.
TIME_TOLERANCE = 1e-9


class FmuSlave(ValueAccess, FmuStateAccess, _Slave):
    """Base slave: variables from declarations, values as attributes, the FMI state machine."""

    STATES = fmi_states.STATES
    _function = staticmethod(fmi_states.function)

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
        self._state = INSTANTIATED  # the FMI state (fmu_runtime.fmi_states)
        self._stepping = False      # in step mode or terminated: past exitInitializationMode
        self._readable = False      # getters allowed in this state
        self._warned = set()
        self._fast_set_vrs = None   # see set_real / _read
        self._fast_set = None
        self._fast_get = {}         # kind -> (value references, getter)
        self._readonly = {}         # value reference -> (name, what it is), of what an importer cannot set
        self._bounds = []           # (name, minimum, Bound, choices) of every parameter, in declaration order
        # t + h after each doStep(t, h); the start time before. FMI 2.0: fmi2SetupExperiment's
        # (pythonfmu passes it on with fmi2EnterInitializationMode); FMI 3.0: pythonfmu3 0.3.4
        # does not pass it on, so the first doStep's currentCommunicationPoint is taken as it.
        self._now = 0.0
        self._clock_known = False
        if FMI3:
            # FMI 3.0 requires exactly one independent variable. It is the first variable
            # (value reference 0, as in the standard's examples), so the value references of
            # the declared variables are those of the FMI 2.0 FMU plus one.
            var = Real("time", causality=Causality.independent, variability=Variability.continuous,
                       description="independent variable: simulation time (t + h after doStep(t, h))")
            self.register_variable(var)
            self._real_names[var.value_reference] = "_now"
            self._readonly[var.value_reference] = ("time", "the independent variable")
            self._declared.units["time"] = "s"

    # --- declaration ------------------------------------------------------

    BOUNDS = {}   # parameter name -> Bound: how its declared bounds are checked (fmu_runtime.bounds)

    def declare(self, name, causality, start, unit=None, description=None,
                variability=None, choices=None, minimum=None, depends=None, time_exponent=None, bound=None):
        """Declare one variable and set its attribute to `start`.

        causality: "input" | "output" | "parameter"; the type follows
        `start` (float -> Real, bool -> Boolean, int -> Integer, str -> String).
        Parameters default to fixed variability, outputs to continuous
        (Boolean outputs: discrete). minimum: physical lower bound (XML
        `min`). choices (String parameters): the allowed values, refused by
        set_string and listed in the model description (model_description.tool_annotation).
        bound (parameters): how the minimum is checked beyond FMI's inclusive `min` (strict, an
        upper bound, the message, the choice it holds under: fmu_runtime.bounds.Bound); default
        the class's BOUNDS entry of `name`, of the first class in the MRO that has one.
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
            self._bounds.append((name, minimum, bound or self._bound_of(name), choices and tuple(choices)))
            self._parameter_vrs.add(vr)
            if variability == "fixed":
                self._fixed.add(vr)
        if causality == "output":
            self._readonly[vr] = (name, "an output")
        elif variability == "constant":
            self._readonly[vr] = (name, "a constant")
        if choices is not None:
            declared.choices[name] = tuple(choices)
        if time_exponent is not None:
            declared.time_exponents[name] = int(time_exponent)
        return var

    @classmethod
    def _bound_of(cls, name):
        for klass in cls.__mro__:
            bound = vars(klass).get("BOUNDS", {}).get(name)
            if bound is not None:
                return bound
        return bounds.FREE

    # --- hooks for subclasses ---------------------------------------------

    def rebuild(self):
        """Recompute everything derived from the parameters (they are valid): a model, a shape
        function, cached options. The base calls it whenever parameters were taken (the
        declared ones, set before or in initialization or tunable ones later) and after every
        restore of an FMU state, before `refresh`; nothing else derives from the parameters."""

    def refresh(self):
        """Recompute outputs from state and parameters (rebuilt); return False if invalid."""
        return True

    def step(self, t, h):
        """Advance over [t, t + h]; return False after logging an error."""
        raise NotImplementedError

    def rules(self):
        """An error message for parameters that break a rule tying several together, or None
        (each one's own bounds are checked before, by `validate`)."""
        return None

    def validate(self):
        """An error message for invalid parameters, or None: every declared bound, in declaration
        order (fmu_runtime.bounds), then the model's `rules`."""
        for name, minimum, bound, choices in self._bounds:
            if bound.when is not None and getattr(self, bound.when[0]) not in bound.when[1]:
                continue
            message = bounds.refusal(name, getattr(self, name), minimum, bound, choices)
            if message is not None:
                return message
        return self.rules()

    # --- error reporting --------------------------------------------------

    def fail(self, message):
        """Log an Error message (fmi2Error, fmi3Error) and latch the instance into error."""
        if self._error is None:
            self._error = message
        self.log(message, Status.error)
        return False

    def refuse(self, message):
        """Log a refused call at Error; nothing changes, nothing is latched."""
        self.log(message, Status.error)
        return False

    def warn_once(self, key, message):
        """Log a warning the first time `key` is seen in this episode."""
        if key not in self._warned:
            self._warned.add(key)
            self.log(message, Status.warning)

    def parameters_changed(self):
        """Values changed: rebuild and refresh outputs if the parameters are valid.

        Before exitInitializationMode an invalid value may still be
        corrected by a later set, so it is only reported (and latched)
        when initialization ends.
        """
        message = self.validate()
        if message is not None:
            return self.fail(message) if self._stepping else False
        self.rebuild()
        return self.refresh()

    # --- FMI life cycle (the state machine: fmu_runtime.fmi_states) -----------------

    def _enter(self, state):
        """Move to FMI state `state`; the fast paths are dropped (they hold for one state)."""
        self._state = state
        self._stepping = state in (STEP, TERMINATED)
        self._readable = state in fmi_states.ALLOWED["get"]
        self._fast_set_vrs = None
        self._fast_get = {}

    def _allowed(self, call):
        """True if `call` is allowed in the current state; else the refusal is logged."""
        message = fmi_states.refusal(call, self._state)
        return True if message is None else self.refuse(message)

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        if self._allowed("SetupExperiment"):
            self._now, self._clock_known = float(start_time), True

    def enter_initialization_mode(self):
        if self._allowed("EnterInitializationMode"):
            self._enter(INITIALIZATION)

    def exit_initialization_mode(self):
        if not self._allowed("ExitInitializationMode"):
            return
        if self._error is None:
            message = self.validate()
            if message is not None:
                self.fail(message)
            else:
                self.rebuild()
                self.refresh()
        self._enter(STEP)

    def terminate(self):
        if self._allowed("Terminate"):
            self._enter(TERMINATED)

    def do_step(self, current_time, step_size):
        """doStep(t, h): the subclass's step, once the state and the arguments are right.

        A refused call (the wrong state, a step size that is not positive and finite, a t
        that is not the FMU's time) changes nothing: fmi3Error, FMI 2.0 fmi2Discard (the
        most pythonfmu allows). A latched instance answers Discard (FMI 3.0: with
        terminateSimulation) and leaves the outputs at their last finite values, those
        at t, the lastSuccessfulTime pythonfmu3 reports with fmi3Discard. An importer may
        still restore an earlier FMU state, which clears the latch.
        """
        if self._state != STEP:
            return self._refuse_step(fmi_states.refusal("DoStep", self._state))
        if self._error is not None:
            self.log("%s: not stepping after an earlier error: %s"
                     % (self.instance_name, self._error), Status.error)
            return _STEP_REFUSED
        if not 0.0 < step_size < _INF:  # also false for NaN
            return self._refuse_step("communication step size %r is not a positive finite number" % step_size)
        now = self._now
        if current_time != now and self._clock_known:
            if not abs(current_time - now) <= TIME_TOLERANCE * max(1.0, abs(now)):  # also for NaN
                return self._refuse_step("currentCommunicationPoint %r s is not this FMU's time %r s "
                                         "(the last doStep's t + h, or the start time)" % (current_time, now))
        try:
            ok = self.step(current_time, step_size)
        except Exception as exc:  # never let pythonfmu turn it into fmi2Fatal
            ok = self.fail("%s: doStep from t = %.9g s failed: %s: %s"
                           % (self.instance_name, current_time, type(exc).__name__, exc))
        if ok:
            self._now, self._clock_known = current_time + step_size, True
            return True
        return _STEP_REFUSED

    def _refuse_step(self, message):
        name = self._function("DoStep")
        if not message.startswith(name):
            message = "%s: %s (state: %s)" % (name, message, self._state)
        self.refuse(message)
        return _CALL_REFUSED

    # --- model description ----------------------------------------------------

    def to_xml(self, model_options=dict()):
        """pythonfmu's (pythonfmu3's) XML completed with the declarations (fmu_runtime.model_description)."""
        # pythonfmu reads the start values through the getters, which the FMI state machine
        # refuses in instantiated: the builder reads them as in initialization mode
        state = self._state
        self._enter(INITIALIZATION)
        try:
            xml = super().to_xml(model_options)
        finally:
            self._enter(state)
        return model_description.complete(xml, self._declared, FMI_VERSION)


_STEP_REFUSED = Fmi3StepResult(status=Status.discard, terminateSimulation=True) if FMI3 else False
# a doStep call refused (wrong state or argument): fmi3Error, nothing changed; FMI 2.0: pythonfmu
# maps a False do_step to fmi2Discard and has no way to answer fmi2Error
_CALL_REFUSED = Fmi3StepResult(status=Status.error, terminateSimulation=False) if FMI3 else False

