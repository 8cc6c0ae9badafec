"""Raw FMI calls on a built FMU instance (either version), returning the status instead of raising.

FMPy's FMU2Slave / FMU3Slave raise above a warning; these call the binary's functions through
ctypes, so a test reads exactly what the FMU answers.
"""

import ctypes
from ctypes import byref, c_bool, c_char_p, c_double, c_int, c_size_t, c_uint, c_void_p

OK, WARNING, DISCARD, ERROR, FATAL = range(5)


class Raw:
    """The FMI functions of one instance (fmu_slave.Slave or fmu3_slave.Slave3)."""

    def __init__(self, slave, version):
        self.slave, self.version = slave, version
        self.prefix = "fmi%d" % version

    def _fn(self, name):
        f = self.slave.fmu.dll[self.prefix + name]
        f.restype = c_int
        return f

    def _c(self):
        return c_void_p(self.slave.fmu.component)

    def call(self, name):
        """A function of the instance alone: ExitInitializationMode, Terminate."""
        return self._fn(name)(self._c())

    def enter(self):
        if self.version == 2:
            return self.call("EnterInitializationMode")
        return self._fn("EnterInitializationMode")(self._c(), c_bool(False), c_double(0.0), c_double(0.0),
                                                   c_bool(False), c_double(0.0))

    def do_step(self, t, h):
        if self.version == 2:
            return self._fn("DoStep")(self._c(), c_double(t), c_double(h), c_int(1))
        flags = [c_bool() for _ in range(3)]
        last = c_double()
        return self._fn("DoStep")(self._c(), c_double(t), c_double(h), c_bool(True), *map(byref, flags), byref(last))

    def _count(self, n):
        return (c_size_t(n),) if self.version == 3 else ()

    def get_real(self, vrs):
        out = (c_double * len(vrs))()
        name = "GetReal" if self.version == 2 else "GetFloat64"
        status = self._fn(name)(self._c(), (c_uint * len(vrs))(*vrs), c_size_t(len(vrs)), out, *self._count(len(vrs)))
        return status, list(out)

    def set_real(self, vrs, values, n_values=None):
        name = "SetReal" if self.version == 2 else "SetFloat64"
        n = len(values) if n_values is None else n_values
        return self._fn(name)(self._c(), (c_uint * len(vrs))(*vrs), c_size_t(len(vrs)),
                              (c_double * max(len(values), 1))(*values), *self._count(n))

    def set_integer(self, vrs, values):
        name = "SetInteger" if self.version == 2 else "SetInt32"
        kind = c_int if self.version == 2 else ctypes.c_int32
        return self._fn(name)(self._c(), (c_uint * len(vrs))(*vrs), c_size_t(len(vrs)),
                              (kind * len(values))(*values), *self._count(len(values)))

    def set_string(self, vrs, values):
        return self._fn("SetString")(self._c(), (c_uint * len(vrs))(*vrs), c_size_t(len(vrs)),
                                     (c_char_p * len(values))(*[v.encode() for v in values]),
                                     *self._count(len(values)))

    def deserialize(self, data):
        """(status, state) of DeSerialize of `data`; then set_state(state)."""
        name = "DeSerializeFMUstate" if self.version == 2 else "DeserializeFMUState"
        state = c_void_p()
        buffer = ctypes.create_string_buffer(data, size=len(data))
        return self._fn(name)(self._c(), buffer, c_size_t(len(data)), byref(state)), state

    def set_state(self, state):
        return self._fn("SetFMUstate" if self.version == 2 else "SetFMUState")(self._c(), state)

    def free_state(self, state):
        return self._fn("FreeFMUstate" if self.version == 2 else "FreeFMUState")(self._c(), byref(state))
