"""The FMU state (fmi2GetFMUstate / fmi3GetFMUState, serialized too): what it holds, and a
restore that refuses anything that is not a state of this FMU.

A state is the values of every declared variable, the base's own bookkeeping (the FMI
state, the time, the error latch, the warnings given) and the attributes a subclass names
in STATE, as plain JSON-able values, under a header naming the FMU (its model identifier),
its build (the private package harness.fmus.build ships it under, "_<identifier>_<digest>",
whose digest hashes every shipped file; "source" when run from the source tree), its FMI
version and the format version. Serialized, it is that JSON, UTF-8. What derives from the
parameters is not in it: a restore rebuilds it from the restored parameters (the base's
`rebuild`), so a state restored into an instance that had other parameters is the saved one.

pythonfmu (pythonfmu3) calls `_fmu_state_from_bytes` on the class, with no instance to
report to, and turns any exception there into fmi2Fatal (fmi3Fatal). So bytes that do not
parse become a refused state, not an exception; `_set_fmu_state` of a refused or foreign
state logs an Error naming why and leaves the instance as it was.
"""

import json

from .fmi_version import FMI_VERSION

FORMAT = 1
_PACKAGE = __name__.split(".")[0]   # "_<identifier>_<digest>" inside an FMU, "fmu_runtime" in the source tree
BUILD = _PACKAGE if _PACKAGE.startswith("_") else "source"
_REFUSED = "refused"                # key of a state that failed to deserialize


def header(model_identifier):
    """What a state of this FMU says it is."""
    return {"fmu": model_identifier, "build": BUILD, "fmi": FMI_VERSION, "format": FORMAT}


def from_bytes(data):
    """A state dict from serialized bytes, or {"refused": reason}: never raises."""
    try:
        state = json.loads(bytes(data).decode("utf-8"))
    except Exception as exc:  # truncated, garbage, empty: refused when set
        return {_REFUSED: "not a serialized FMU state (%s: %s; %d bytes)" % (type(exc).__name__, exc, len(data))}
    if not isinstance(state, dict):
        return {_REFUSED: "not a serialized FMU state (a JSON %s)" % type(state).__name__}
    return state


def mismatch(state, model_identifier):
    """Why `state` is not a state of this FMU and build, or None."""
    if not isinstance(state, dict):
        return "not an FMU state of this FMU (a %s)" % type(state).__name__
    if _REFUSED in state:
        return state[_REFUSED]
    got = state.get("header")
    if not isinstance(got, dict):
        return "the state has no header naming its FMU and build"
    want = header(model_identifier)
    for key, what in (("fmu", "FMU"), ("fmi", "FMI version"), ("format", "format version"), ("build", "build")):
        if got.get(key) != want[key]:
            return "the state is of %s %r, this instance's is %r" % (what, got.get(key), want[key])
    return None


def plain(value, tuples=False):
    """A JSON-able copy of an internal attribute (tuples -> lists), or back (lists -> tuples)."""
    if isinstance(value, (list, tuple)):
        items = [plain(v, tuples) for v in value]
        return tuple(items) if tuples else items
    return value


class FmuStateAccess:
    """The FMU state hooks of pythonfmu's (pythonfmu3's) slave, for FmuSlave."""

    STATE = ()  # names of internal attributes that belong to the FMU state

    def _variable_names(self):
        return {**self._real_names, **self._bool_names, **self._int_names, **self._string_names}

    def _get_fmu_state(self):
        return {
            "header": header(type(self).__name__),
            "variables": {name: getattr(self, name) for name in self._variable_names().values()},
            "internal": {name: plain(getattr(self, name)) for name in self.STATE},
            "base": {"error": self._error, "state": self._state, "now": self._now, "clock": self._clock_known,
                     "warned": [list(k) if isinstance(k, tuple) else k for k in self._warned]},
        }

    def _set_fmu_state(self, state):
        why = mismatch(state, type(self).__name__)
        if why is None:
            why = self._restore(state)
        if why is not None:
            self.refuse("%s: cannot restore this FMU state: %s; the instance keeps its own"
                        % (self._function("SetFMUstate" if FMI_VERSION == "2.0" else "SetFMUState"), why))

    def _restore(self, state):
        """Take a state whose header matched; None, or why not (then nothing changed)."""
        saved = self._get_fmu_state()
        try:
            variables, internal, base = state["variables"], state["internal"], state["base"]
            if set(variables) != set(self._variable_names().values()) or set(internal) != set(self.STATE):
                return "its variables are not this FMU's"
            if base["state"] not in self.STATES:
                return "its FMI state %r is not one of %s" % (base["state"], ", ".join(self.STATES))
            self._apply(variables, internal, base)
            self._derive()
        except Exception as exc:  # a corrupt state of the right header: undo, report, never fmi2Fatal
            self._apply(saved["variables"], saved["internal"], saved["base"])
            self._derive()
            return "%s: %s" % (type(exc).__name__, exc)
        return None

    def _derive(self):
        # the restored parameters' derived state (the base's rebuild hook); parameters that are
        # invalid belong to a latched instance, which steps no more until a valid state comes
        if self.validate() is None:
            self.rebuild()

    def _apply(self, variables, internal, base):
        for name, value in variables.items():
            setattr(self, name, value)
        for name in self.STATE:
            setattr(self, name, plain(internal[name], tuples=True))
        self._error, self._now, self._clock_known = base["error"], float(base["now"]), bool(base["clock"])
        self._enter(self.STATES[self.STATES.index(base["state"])])   # the module's own string
        self._warned = {tuple(k) if isinstance(k, list) else k for k in base["warned"]}

    @staticmethod
    def _fmu_state_to_bytes(state):
        return json.dumps(state).encode("utf-8")

    @staticmethod
    def _fmu_state_from_bytes(data):
        return from_bytes(data)
