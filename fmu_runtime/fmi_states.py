"""The FMI co-simulation state machine every FMU keeps: which call is allowed in which state.

The states are those of the standards (FMI 2.0, section 4.2.4, "State Machine of Calling
Sequence from Master to Slave"; FMI 3.0, section 4.2, the co-simulation state machine)
as far as a pythonfmu / pythonfmu3 FMU sees them: the calls their binaries pass on to
Python. A call that the table does not allow in the current state changes nothing: the
base logs it at Error, naming the function and the state, and answers with the worst
status the binary lets it give (docs/fmus.md, "What a misused FMU answers").

Not here, because the binaries answer them without asking Python: fmi2SetupExperiment
before fmi2EnterInitializationMode (pythonfmu 0.7.0 keeps its arguments and passes them on
with fmi2EnterInitializationMode), fmi2FreeInstance, fmi2SetDebugLogging, the status
inquiries, fmi3EnterConfigurationMode, fmi3EnterStepMode and fmi3EnterEventMode. fmi2Reset
and fmi3Reset make a new Python instance, in state instantiated.
"""

from .fmi_version import FMI_VERSION

INSTANTIATED = "instantiated"
INITIALIZATION = "initialization mode"
STEP = "step mode"
TERMINATED = "terminated"
STATES = (INSTANTIATED, INITIALIZATION, STEP, TERMINATED)

_PREFIX = "fmi3" if FMI_VERSION == "3.0" else "fmi2"
_TYPE_NAMES = ({"real": "Float64", "integer": "Int32"} if FMI_VERSION == "3.0"
               else {"real": "Real", "integer": "Integer"})


def function(call, kind=None):
    """The FMI function name of `call` in this FMU's version, e.g. ("set", "real") -> fmi2SetReal."""
    if kind is not None:
        kind = _TYPE_NAMES.get(kind, kind)
        return "%s%s%s" % (_PREFIX, call.capitalize(), kind)
    return _PREFIX + call


# call -> the states it is allowed in (both versions agree for the calls Python sees)
ALLOWED = {
    "SetupExperiment": (INSTANTIATED,),
    "EnterInitializationMode": (INSTANTIATED,),
    "ExitInitializationMode": (INITIALIZATION,),
    "DoStep": (STEP,),
    "Terminate": (STEP,),
    # setters: which variables, per state, is the base's (value_access): in instantiated and
    # initialization mode parameters and inputs, in step mode inputs and tunable parameters
    "set": (INSTANTIATED, INITIALIZATION, STEP),
    # getters: FMI 2.0 table: not in instantiated (no values are computed yet); FMI 3.0 likewise
    "get": (INITIALIZATION, STEP, TERMINATED),
}

# what a call in the wrong state is told: the call that makes it allowed
_WHEN = {
    INSTANTIATED: "before %sExitInitializationMode" % _PREFIX,
    INITIALIZATION: "before %sExitInitializationMode" % _PREFIX,
    STEP: "after %sExitInitializationMode" % _PREFIX,
    TERMINATED: "after %sTerminate" % _PREFIX,
}
_WHEN_ENTER = {
    INSTANTIATED: "before %sEnterInitializationMode" % _PREFIX,
    INITIALIZATION: "twice: the instance is in initialization mode",
    STEP: "after %sExitInitializationMode" % _PREFIX,
    TERMINATED: "after %sTerminate" % _PREFIX,
}


def refusal(call, state, name=None):
    """The message for `call` in `state` if the table does not allow it, else None.

    name: the FMI function's name as the message says it (default: the version's name of call).
    """
    if state in ALLOWED[call]:
        return None
    name = name or function(call)
    if call == "ExitInitializationMode":
        when = _WHEN_ENTER[state]
    elif call in ("DoStep", "Terminate") and state == INITIALIZATION:
        when = "before %sExitInitializationMode" % _PREFIX
    elif call == "get" and state == INSTANTIATED:
        when = "before %sEnterInitializationMode" % _PREFIX
    elif call in ("EnterInitializationMode", "SetupExperiment") and state == INITIALIZATION:
        when = "twice"
    else:
        when = _WHEN[state]
    return "%s: not allowed %s (state: %s)" % (name, when, state)
