"""The FMI co-simulation state machine, as the standards define it, and what pythonfmu lets an FMU answer.

An independent model for tests/plant/test_fmi_calls.py: which call is legal in which state
(FMI 2.0 section 4.2.4, the table of "State Machine of Calling Sequence from Master to Slave";
FMI 3.0 section 4.3, the co-simulation state machine), which variable may be set when, and,
in REFUSAL, what counts as "refused" for each function given the statuses pythonfmu 0.7.0's and
pythonfmu3 0.3.4's C++ wrappers can return at all.

States (one name for both versions): "instantiated", "init" (Initialization Mode), "step"
(FMI 2.0 stepComplete, FMI 3.0 Step Mode), "terminated", "error" (a call was refused: FMI 2.0's
error state; FMI 3.0: "If a function returns fmi3Error, it is possible to restore a previously
retrieved FMU state by calling fmi3SetFMUState. Otherwise fmi3FreeInstance or fmi3Reset must
be called"). "start" is no instance at all.
"""

ALLOWED, FORBIDDEN, GRAY = "allowed", "forbidden", "gray"

STATES = ("instantiated", "init", "step", "terminated", "error")

_ANY = set(STATES)
_GET = {"init", "step", "terminated", "error"}
_SET = {"instantiated", "init", "step"}

# function -> (FMI 2.0 states where it is allowed, FMI 3.0 states where it is allowed)
_TABLE = {
    "setup_experiment": ({"instantiated"}, None),          # FMI 3.0 has none: enter_init takes the times
    "enter_init": ({"instantiated"}, {"instantiated"}),
    "exit_init": ({"init"}, {"init"}),
    "do_step": ({"step"}, {"step"}),
    "terminate": ({"step"}, {"step"}),                     # and stepFailed / StepDiscarded
    "reset": (_ANY, _ANY),
    "get": (_GET, _GET),
    "set": (_SET, _SET),
    "get_state": (_ANY, _ANY),
    "set_state": (_ANY, _ANY),
    "serialize": (_ANY, _ANY),
    "deserialize": (_ANY, _ANY),
}

# Where the standards leave it open (or the two readings of a refusal part), the test makes no
# call: FMI 3.0 allows no getter in Step Discarded but says nothing of Terminated for setters
# (the Reference FMUs allow fmi3SetFloat64 there, FMI 2.0 does not).
_GRAY = {(3, "set", "terminated")}


def allowed(version, function, state):
    """ALLOWED, FORBIDDEN or GRAY: may `function` be called in `state` (standard's table)?"""
    if (version, function, state) in _GRAY:
        return GRAY
    states = _TABLE[function][version - 2]
    if states is None:
        return FORBIDDEN
    return ALLOWED if state in states else FORBIDDEN


def after_refusal(version, function, underlying):
    """In the error state, entered from `underlying`: ALLOWED, FORBIDDEN or GRAY.

    A call legal in both the error state and the state before the refusal is legal; a call
    illegal in both is illegal; where the two readings differ (a getter after a refusal in
    Instantiated, a doStep after an fmi3Error that the FMU did not latch) the test makes no call.
    """
    in_error = allowed(version, function, "error")
    before = allowed(version, function, underlying)
    if GRAY in (in_error, before) or in_error != before:
        return GRAY
    return in_error


def settable(version, state, causality, variability):
    """May a variable of this causality and variability be set in `state` (ALLOWED/FORBIDDEN/GRAY)?

    FMI 2.0 table footnotes (1)-(3), FMI 3.0 the same rules: before and in initialization the
    variables with initial = exact (our parameters) and the inputs; in Step Mode only the inputs
    and the tunable parameters. Never an output, a calculated parameter, a constant or the
    independent variable.
    """
    where = allowed(version, "set", state)
    if where != ALLOWED:
        return where
    if causality == "input":
        return ALLOWED
    if causality == "parameter" and variability in ("fixed", "tunable"):
        return ALLOWED if state != "step" or variability == "tunable" else FORBIDDEN
    return FORBIDDEN


# What each function's binary can answer (pythonfmu 0.7.0 pythonfmu-export, pythonfmu3 0.3.4
# pythonfmu-export/src/cppfmu/fmi_functions.cpp and pythonfmu/PySlaveInstance.cpp, and probed):
# every function calls its Python method; a Python exception becomes Fatal; a normal return is
# OK, except doStep: FMI 2.0 maps a false result to fmi2Discard, FMI 3.0 takes any status from
# the result's `status` (Fmi3StepResult). No other function can return Error, so there a
# refusal is its substitute: the call answers OK and logs at Error; a refused getter of a
# Float64 answers NaN (no made-up number); a refused set also latches the instance, whose next
# doStep is refused (fmi2Discard / fmi3Discard), so that what was not taken cannot go unnoticed.
# This is the table of docs/fmus.md, "What a misused FMU answers".
#
# After any refusal the standards put the instance in their error state, where going on is the
# importer's misuse (FMI 2.0: only get, reset, free and FMU-state calls; FMI 3.0: "restore a
# previously retrieved FMU state ... Otherwise fmi3FreeInstance or fmi3Reset must be called").
# The test makes no such call, except the doStep after a latched set, which must be refused.
OK, WARNING, DISCARD, ERROR, FATAL = range(5)

# (version, function) -> (statuses that count as "refused", whether the refusal latches)
REFUSAL = {
    (2, "do_step"): ({DISCARD}, False),           # fmi2Error is out of the binary's reach
    (3, "do_step"): ({ERROR}, False),
    (2, "set"): ({OK, WARNING}, True),
    (3, "set"): ({OK, WARNING}, True),
}
SUBSTITUTE = ({OK, WARNING}, False)                # every other function, both versions: logged only
# The doStep after a latched refusal: the documented Discard (FMI 3.0 with terminateSimulation);
# fmi3Error, the standard's answer, is a refusal too.
LATCHED_STEP = {2: {DISCARD}, 3: {DISCARD, ERROR}}


def refusal(version, function):
    """(statuses counting as refused, whether the refusal latches the instance)."""
    return REFUSAL.get((version, function), SUBSTITUTE)
