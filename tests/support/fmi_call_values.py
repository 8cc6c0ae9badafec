"""The value and FMU-state rules of the call-sequence machine (support.fmi_calls.Calls).

Set and get of every type with random value references (a declared variable, an unknown one,
one of another type) and values (the start value, a random finite one, a non-finite one, a
String outside its choices), FMI 3.0's value count differing from the reference count (setters); get,
set, free, serialize and deserialize of FMU states, including bytes no FMU wrote, a truncated
state and another FMU's state.
"""

import math

from hypothesis import strategies as st
from hypothesis.stateful import precondition, rule

from support import fmi_standard as std

_KIND = {"Real": "real", "Float64": "real", "Integer": "integer", "Int32": "integer",
         "Boolean": "boolean", "String": "string"}
_GARBAGE = b"\x00\xff{not an FMU state"
_KEEP_STATES = 4


class ValueRules:
    """Mixin: rules that set and get values."""

    def _of_kind(self, kind):
        return [v for v in self.variables if _KIND[v.type] == kind]

    def _other_kind_vr(self, kind):
        others = [v for v in self.variables if _KIND[v.type] != kind and v.causality != "independent"]
        return others[0].valueReference if others else None

    def _set_expect(self, var, value_class):
        """(expect, kind, value) of setting a declared variable."""
        phase = self._phase()
        where = std.settable(self.raw.version, phase, var.causality, var.variability)
        if self.state == "error":
            if where == std.ALLOWED:
                return std.GRAY, None, None      # legal before the refusal, not after it
            where = std.FORBIDDEN
        start = var.start
        if where == std.GRAY:
            return std.GRAY, None, None
        if where == std.FORBIDDEN:
            if var.causality == "parameter" and phase == "step":
                label = "set:fixed_after_init"
            elif var.causality in ("output", "independent", "calculatedParameter", "local"):
                label = "set:" + var.causality
            else:
                label = "set@%s" % phase
            return std.FORBIDDEN, label, _typed(var, start)
        choices = self.choices.get(var.name)
        if value_class == "bad" and _KIND[var.type] == "real":
            return std.FORBIDDEN, "set:non_finite", None
        if value_class == "bad" and choices:
            return std.FORBIDDEN, "set:bad_choice", "no-such-" + choices[0]
        if value_class == "random" and var.causality == "input" and phase == "step":
            return std.ALLOWED, "set", None
        return std.ALLOWED, "set", _typed(var, start)

    @precondition(lambda self: self.state != "start")
    @rule(data=st.data())
    def set_value(self, data):
        kind = data.draw(st.sampled_from(["real", "real", "integer", "boolean", "string"]), "kind")
        own = self._of_kind(kind)
        # a value count other than the reference count: not for Strings, whose list pythonfmu3 0.3.4
        # makes as long as the references and fills with the values (fewer: a NULL the FMU's Python
        # code reads, a segmentation fault in any FMU)
        nvr = self.raw.version == 3 and bool(own) and kind != "string"
        target = data.draw(st.sampled_from(["var"] * 4 * bool(own) + ["unknown", "wrong_type"] + ["nvr"] * nvr),
                           "target")
        value_class = data.draw(st.sampled_from(["start", "random", "bad"]), "value")
        n_values = None
        if target in ("var", "nvr"):
            var = self.by_name[data.draw(st.sampled_from([v.name for v in own]), "variable")]
            expect, label, value = self._set_expect(var, value_class)
            if expect == std.GRAY:
                return
            if value is None:
                value = (data.draw(st.floats(-1e3, 1e3), "x") if label == "set"
                         else data.draw(st.sampled_from([math.nan, math.inf, -math.inf]), "bad"))
            vr = var.valueReference
            if target == "nvr":
                if expect == std.ALLOWED:
                    expect, label = std.FORBIDDEN, "set:nvr_mismatch"
                n_values = data.draw(st.sampled_from([0, 2]), "n_values")
        else:
            if self._judge("set") == std.GRAY:
                return
            vr = self.unknown_vr if target == "unknown" else self._other_kind_vr(kind)
            if vr is None:
                return
            expect, label = std.FORBIDDEN, "set:" + target
            value = {"real": 1.0, "integer": 1, "boolean": 1, "string": "x"}[kind]
        legal = expect == std.ALLOWED
        _, _, refused = self._call(label, "legal" if legal else "illegal", self.raw.set, kind, [vr], [value],
                                   n_values, function="set")
        if refused is None:
            return
        if legal and vr in [v.valueReference for v in self.variables if v.variability == "tunable"] \
                and self._phase() == "step":
            self.fresh = False      # a tunable parameter moves the outputs (refresh) until the next step
        self._check_outputs(*self._read_outputs(), after=("a refused " if refused else "a legal ") + label)

    @precondition(lambda self: self.state != "start")
    @rule(data=st.data())
    def get_value(self, data):
        kind = data.draw(st.sampled_from(["real", "real", "integer", "boolean", "string"]), "kind")
        own = self._of_kind(kind)
        # no value count differing from the reference count: pythonfmu3 passes only the references
        # to the FMU's getter, and reads past the list it returns for a larger count
        target = data.draw(st.sampled_from(["var"] * 4 * bool(own) + ["unknown", "wrong_type"]), "target")
        where = self._judge("get")
        if where == std.GRAY:
            return
        if target == "var":
            names = data.draw(st.lists(st.sampled_from([v.name for v in own]), min_size=1, max_size=4), "variables")
            vrs = [self.by_name[n].valueReference for n in names]
            label = "get" if where == std.ALLOWED else "get@%s" % self._phase()
        else:
            vrs = [self.unknown_vr if target == "unknown" else self._other_kind_vr(kind)]
            if vrs[0] is None:
                return
            label = "get:" + target if where == std.ALLOWED else "get@%s" % self._phase()
        legal = label == "get"
        status, values, refused = self._call(label, "legal" if legal else "illegal", self.raw.get, kind, vrs,
                                             function="get")
        if refused is None:
            return
        if legal:
            self._check_outputs(vrs, values, after="a get")
        elif kind == "real" and not all(math.isnan(x) for x in values):
            self._violation("made-up number from a refused getter", label, status, len(self.raw.log))


class StateRules:
    """Mixin: rules on FMU states (get, set, free, serialize, deserialize)."""

    @precondition(lambda self: self.state not in ("start", "error"))
    @rule()
    def save_state(self):
        if self._judge("get_state") != std.ALLOWED:
            return
        _, handle, refused = self._call("get_state", "legal", self.raw.get_state)
        if refused is None:
            return
        self.saved.append([handle, self.state, self.k, self.fresh])
        if len(self.saved) > _KEEP_STATES:
            self._call("free_state", "legal", self.raw.free_state, self.saved.pop(0)[0])

    @precondition(lambda self: self.state != "start" and self.saved)
    @rule(pick=st.integers(0, _KEEP_STATES - 1))
    def restore_state(self, pick):
        handle, phase, k, fresh = self.saved[pick % len(self.saved)]
        if phase != self._phase():
            return    # restoring another phase's state: the standards leave the state machine's state open
        _, _, refused = self._call("set_state", "legal", self.raw.set_state, handle)
        if refused is None:
            return
        self.state, self.underlying, self.latched, self.k, self.fresh = phase, None, False, k, fresh
        self._check_outputs(*self._read_outputs(), after="a restored FMU state")

    @precondition(lambda self: self.state != "start" and self.saved)
    @rule(pick=st.integers(0, _KEEP_STATES - 1))
    def serialize_round_trip(self, pick):
        entry = self.saved[pick % len(self.saved)]
        _, data, refused = self._call("serialize", "legal", self.raw.serialize, entry[0])
        if refused is None:
            return
        _, handle, refused = self._call("deserialize", "legal", self.raw.deserialize, data)
        if refused is None:
            return
        self.saved.append([handle] + entry[1:])
        if len(self.saved) > _KEEP_STATES:
            self._call("free_state", "legal", self.raw.free_state, self.saved.pop(0)[0])

    @precondition(lambda self: self.state != "start")
    @rule(variant=st.sampled_from(["garbage", "truncated", "foreign", "empty"]))
    def restore_bad_bytes(self, variant):
        data = {"garbage": _GARBAGE, "foreign": self.foreign, "empty": b""}.get(variant)
        if variant == "truncated":
            data = self.own_bytes[: len(self.own_bytes) // 2]

        def deserialize_and_set():
            mark = len(self.raw.log)
            status, handle = self.raw.deserialize(data)
            if status < std.FATAL and not any(s >= std.ERROR for s, _ in self.raw.log[mark:]):
                status = max(status, self.raw.set_state(handle))
            if status < std.FATAL:
                self.raw.free_state(handle)
            return status

        _, _, refused = self._call("state_bytes:" + variant, "illegal", deserialize_and_set, function="deserialize")
        if refused:
            self._check_outputs(*self._read_outputs(), after="refused state bytes (%s)" % variant)


def _typed(var, value):
    """A start value as the setter of the variable's type takes it."""
    kind = _KIND[var.type]
    if value is None:                       # an output: no start value
        value = {"real": 0.0, "integer": 0, "boolean": 0, "string": ""}[kind]
    if kind == "real":
        return float(value)
    if kind == "integer":
        return int(value)
    if kind == "boolean":
        return int(value in (True, "true", 1))
    return str(value)
