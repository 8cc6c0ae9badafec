"""Get and set of variable values (pythonfmu calls these for every fmi2Get/Set, pythonfmu3 for
fmi3Get/Set), checked against the FMI state and the variables' declarations, with a fast path
for the master's per-step calls.

A setter call that is not allowed (the wrong state, an unknown value reference or one of
another type, an output, the independent variable, a fixed parameter after initialization,
FMI 3.0: a value count that is not the reference count) changes nothing: the base logs
each reason at Error and latches the instance, since neither binary lets a setter answer
Error (the next doStep discards). A non-finite value is rejected alone, the rest of the call
taken. A getter call that is not allowed logs the Error and returns NaN for every Real
(FMI 2.0) / Float64 (FMI 3.0); 0, False and "" for the other types, which have no NaN.
"""

import operator

from . import fmi_states
from .fmi_version import FMI_VERSION

FMI3 = FMI_VERSION == "3.0"
_NAN = float("nan")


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


def _filled(values):
    """How many leading slots of a list the binary filled: pythonfmu3 0.3.4's SetString makes a
    list of nvr slots and fills nValues of them, and touching an empty (NULL) slot crashes the
    process, so the slots are read as pointers (CPython's list layout: the item array follows
    the variable-size object header of three words)."""
    import ctypes

    n = len(values)
    if n == 0:
        return 0
    word = ctypes.sizeof(ctypes.c_void_p)
    items = ctypes.cast(ctypes.c_void_p.from_address(id(values) + 3 * word).value, ctypes.POINTER(ctypes.c_void_p))
    for i in range(n):
        if items[i] is None:
            return i
    return n


def _article(kind):
    return "an" if kind[0] in "AEIOU" else "a"


class ValueAccess:
    """The value-access hooks of pythonfmu's (pythonfmu3's) slave, for FmuSlave."""

    def _setter_refusals(self, kind, vrs, values, names):
        """The reasons a set call of `kind` ("real", "integer", ...) is refused: [] when allowed."""
        state = self._state
        message = fmi_states.refusal("set", state, self._function("set", kind))
        if message is not None:
            return [message]
        if len(values) != len(vrs):
            return ["%d values for %d value references" % (len(values), len(vrs))]
        reasons = []
        type_name = fmi_states.function("set", kind)[len("fmi2Set"):]
        for vr, value in zip(vrs, values):
            name = names.get(vr)
            if name is None:
                reasons.append("value reference %d is not %s %s variable" % (vr, _article(type_name), type_name))
            elif vr in self._readonly:
                reasons.append("%s is %s: an importer cannot set it (got %r)" % (*self._readonly[vr], value))
            elif state == fmi_states.STEP and vr in self._fixed:
                reasons.append("%s is a fixed parameter: it can only be set before exitInitializationMode "
                               "(got %r)" % (name, value))
        return reasons

    def _refuse_set(self, kind, reasons):
        name = self._function("set", kind)
        for reason in reasons:
            self.fail(reason if reason.startswith(name) else "%s: %s (state: %s)" % (name, reason, self._state))

    def set_real(self, vrs, values):
        # Fast path for the master's per-step call: the same list of input references as
        # last time, in step mode (the cache is dropped on every change of state), all
        # values finite (one sum catches any NaN or inf). Everything else takes the
        # checked path below.
        if vrs == self._fast_set_vrs:
            total = sum(values)
            if total - total == 0.0:
                try:
                    self._fast_set(self, values)
                    return
                except ValueError:  # FMI 3.0: a value count that is not the reference count
                    pass
        names = self._real_names
        reasons = self._setter_refusals("real", vrs, values, names)
        if reasons:
            return self._refuse_set("real", reasons)
        stepping = self._state == fmi_states.STEP
        params = False
        inputs_only = stepping
        for vr, value in zip(vrs, values):
            name = names[vr]
            if value - value != 0.0:  # NaN or +-inf, without a call
                self.fail("%s = %r is not finite; value rejected" % (name, value))
                inputs_only = False
                continue
            if vr in self._parameter_vrs:
                inputs_only = False
                params = True
            setattr(self, name, value)
        if inputs_only and self._error is None:
            self._fast_set_vrs = list(vrs)
            self._fast_set = attribute_setter([names[vr] for vr in vrs])
        if params or not stepping:  # in initialization, inputs move the initial outputs too
            self.parameters_changed()

    def _read(self, vrs, names, kind, missing):
        """Values of `vrs` through one C-level getter, cached per kind for the same list."""
        cached = self._fast_get.get(kind)
        if cached is None or vrs != cached[0] or not self._readable:
            message = fmi_states.refusal("get", self._state, self._function("get", kind))
            unknown = [vr for vr in vrs if vr not in names]
            if message is None and unknown:
                type_name = fmi_states.function("get", kind)[len("fmi2Get"):]
                message = "%s: value reference(s) %s are not %s variables (state: %s)" % (
                    self._function("get", kind), unknown, type_name, self._state)
            if message is not None:
                self.refuse(message)
                return [missing] * len(vrs)
            cached = (list(vrs), operator.attrgetter(*[names[vr] for vr in vrs]) if vrs else None)
            self._fast_get[kind] = cached
        if len(vrs) == 1:
            return [cached[1](self)]
        return list(cached[1](self)) if vrs else []

    def get_real(self, vrs):
        # The master asks for the same outputs every step.
        return self._read(vrs, self._real_names, "real", _NAN)

    def set_boolean(self, vrs, values):
        reasons = self._setter_refusals("Boolean", vrs, values, self._bool_names)
        if reasons:
            return self._refuse_set("Boolean", reasons)
        for vr, value in zip(vrs, values):
            setattr(self, self._bool_names[vr], bool(value))

    def get_boolean(self, vrs):
        # Boolean attributes hold bools: declared so, stored by set_boolean as bool(value).
        return self._read(vrs, self._bool_names, "Boolean", False)

    def _set_parameters(self, kind, vrs, values, names, convert):
        """Set String or Integer values (checked: state, kind, allowed values, fixed after init)."""
        reasons = self._setter_refusals(kind, vrs, values, names)
        for vr, value in zip(vrs, values):
            allowed = self._declared.choices.get(names.get(vr))
            if allowed is not None and value not in allowed:
                reasons.append("%s = %r is not one of %s" % (names[vr], value, ", ".join(map(repr, allowed))))
        if reasons:
            return self._refuse_set(kind, reasons)
        params = False
        for vr, value in zip(vrs, values):
            params = params or vr in self._parameter_vrs
            setattr(self, names[vr], convert(value))
        if params:
            self.parameters_changed()

    def set_string(self, vrs, values):
        if FMI3:
            filled = _filled(values)
            if filled != len(values):
                return self._refuse_set("String", ["%d values for %d value references" % (filled, len(vrs))])
        self._set_parameters("String", vrs, values, self._string_names, str)

    def get_string(self, vrs):
        names = self._string_names
        got = self._read(vrs, names, "String", "")   # checks state and kinds (a KeyError would be Fatal)
        return [str(v) for v in got]

    def get_integer(self, vrs):
        return self._read(vrs, self._int_names, "integer", 0)

    def set_integer(self, vrs, values):
        self._set_parameters("integer", vrs, values, self._int_names, int)

    # pythonfmu3 (FMI 3.0) calls the same hooks by the FMI 3.0 type names
    get_float64, set_float64 = get_real, set_real
    get_int32, set_int32 = get_integer, set_integer

    if FMI3:
        # No variable of these types: a call is an error to report, not (pythonfmu3's
        # TypeError) fmi3Fatal.
        def _no_such(self, call, vrs, kind):
            report = self.fail if call == "set" else self.refuse   # a set not taken latches, as above
            report("%s: value reference(s) %s are not %s variables (this FMU has none; state: %s)"
                   % (self._function(call, kind), list(vrs), kind, self._state))

        def get_int64(self, vrs):
            self._no_such("get", vrs, "Int64")
            return [0] * len(vrs)

        def set_int64(self, vrs, values):
            self._no_such("set", vrs, "Int64")

        def get_uint64(self, vrs):
            import ctypes  # the binary reads .value of each item

            self._no_such("get", vrs, "UInt64")
            return [ctypes.c_uint64(0) for _ in vrs]

        def set_uint64(self, vrs, values):
            self._no_such("set", vrs, "UInt64")
