"""Raw FMI calls on one built FMU, either version, through FMPy's loaded library: every status comes back.

FMPy's FMU2Slave / FMU3Slave wrappers raise on a status above Warning; the call-sequence test
needs the status itself, the values a refused getter leaves, and the messages logged during
each call, so it calls the C functions FMPy has declared (`fmu.dll.fmi2DoStep`, ...). `trace`
(a file, line-buffered) records every call before it is made, so a crash names its last call.
"""

import ctypes
from ctypes import byref, c_bool, c_char_p, c_double, c_int, c_int32, c_size_t, c_uint32, c_void_p

from fmpy.fmi2 import (FMU2Slave, calloc, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, free)
from fmpy.fmi3 import FMU3Slave

from support.fmu3_slave import unzipped

ERROR = 3
# kind -> (FMI 2.0 type name, C type), (FMI 3.0 type name, C type)
KINDS = {
    "real": (("Real", c_double), ("Float64", c_double)),
    "integer": (("Integer", c_int), ("Int32", c_int32)),
    "boolean": (("Boolean", c_int), ("Boolean", c_bool)),
    "string": (("String", c_char_p), ("String", c_char_p)),
}


class RawFMU:
    """One FMU's library and at most one instance of it, called function by function."""

    def __init__(self, path, trace=None):
        self.md, unzip = unzipped(path)
        self.version = 3 if str(self.md.fmiVersion).startswith("3") else 2
        self.log = []          # (status, message) of every message any instance logged
        self.calls = 0
        self.trace = trace
        args = dict(guid=self.md.guid, unzipDirectory=unzip,
                    modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName="calls")
        if self.version == 2:
            self.fmu = FMU2Slave(**args)
            self._cb = fmi2CallbackFunctions()
            self._keep = (fmi2CallbackLoggerTYPE(lambda env, inst, status, cat, msg: self._logged(status, msg)),
                          fmi2CallbackAllocateMemoryTYPE(calloc), fmi2CallbackFreeMemoryTYPE(free))
            self._cb.logger, self._cb.allocateMemory, self._cb.freeMemory = self._keep
        else:
            self.fmu = FMU3Slave(**args)
        self.prefix = "fmi%d" % self.version

    def _logged(self, status, message):
        self.log.append((int(status), message.decode("utf-8", "replace")))

    def _note(self, text):
        self.calls += 1
        if self.trace is not None:
            self.trace.write(text + "\n")

    def _c(self, name, *args):
        self._note("%s%s" % (name, tuple(_shown(a) for a in args)))
        return int(getattr(self.fmu.dll, self.prefix + name)(self.fmu.component, *args))

    # --- life cycle ---

    def instantiate(self):
        self._note("instantiate")
        if self.version == 2:
            self.fmu.instantiate(callbacks=self._cb, loggingOn=True)
        else:
            self.fmu.instantiate(loggingOn=True, logMessage=lambda env, status, cat, msg: self._logged(status, msg))

    def free_instance(self):
        self._note("FreeInstance")
        getattr(self.fmu.dll, self.prefix + "FreeInstance")(self.fmu.component)
        self.fmu.component = None

    def setup_experiment(self, t0):
        return self._c("SetupExperiment", c_int(0), c_double(0.0), c_double(t0), c_int(0), c_double(0.0))

    def enter_init(self, t0):
        if self.version == 2:
            return self._c("EnterInitializationMode")
        return self._c("EnterInitializationMode", c_bool(False), c_double(0.0), c_double(t0), c_bool(False),
                       c_double(0.0))

    def exit_init(self):
        return self._c("ExitInitializationMode")

    def terminate(self):
        return self._c("Terminate")

    def reset(self):
        return self._c("Reset")

    def do_step(self, t, h):
        if self.version == 2:
            return self._c("DoStep", c_double(t), c_double(h), c_int(0))
        flags, last = [c_bool() for _ in range(3)], c_double()
        return self._c("DoStep", c_double(t), c_double(h), c_bool(False), *[byref(f) for f in flags], byref(last))

    # --- values ---

    def _array(self, kind, n):
        return (KINDS[kind][self.version - 2][1] * max(n, 1))()

    def get(self, kind, vrs, n_values=None):
        """(status, values) of fmiGet<kind>; n_values (FMI 3.0) may differ from len(vrs)."""
        name, _ = KINDS[kind][self.version - 2]
        n = len(vrs) if n_values is None else n_values
        refs = (c_uint32 * max(len(vrs), 1))(*vrs)
        values = self._array(kind, max(n, len(vrs)))
        if kind == "real":
            for i in range(len(values)):
                values[i] = 12345.678   # a value the FMU did not write stays visible
        extra = () if self.version == 2 else (c_size_t(n),)
        status = self._c("Get" + name, refs, c_size_t(len(vrs)), values, *extra)
        out = list(values[:len(vrs)])
        if kind == "string":
            out = [v.decode("utf-8", "replace") if v is not None else None for v in out]
        return status, out

    def set(self, kind, vrs, values, n_values=None):
        name, _ = KINDS[kind][self.version - 2]
        n = len(values) if n_values is None else n_values
        refs = (c_uint32 * max(len(vrs), 1))(*vrs)
        array = self._array(kind, max(n, len(values)))
        for i, v in enumerate(values):
            array[i] = v.encode() if kind == "string" else v
        for i in range(len(values), len(array)):   # a longer nValues reads these
            if kind == "string":
                array[i] = b""
        extra = () if self.version == 2 else (c_size_t(n),)
        return self._c("Set" + name, refs, c_size_t(len(vrs)), array, *extra)

    # --- FMU state ---

    def _state_name(self, name):
        return name if self.version == 2 else name.replace("FMUstate", "FMUState").replace("DeSerialize",
                                                                                          "Deserialize")

    def _bytes(self, data):
        """A C byte array holding data (fmi2Byte is char, fmi3Byte uint8_t)."""
        if self.version == 2:
            return ctypes.create_string_buffer(data, max(len(data), 1))
        return (ctypes.c_uint8 * max(len(data), 1)).from_buffer_copy(data or b"\0")

    def get_state(self):
        state = c_void_p()
        return self._c(self._state_name("GetFMUstate"), byref(state)), state

    def set_state(self, state):
        return self._c(self._state_name("SetFMUstate"), state)

    def free_state(self, state):
        return self._c(self._state_name("FreeFMUstate"), byref(state))

    def serialize(self, state):
        size = c_size_t()
        status = self._c(self._state_name("SerializedFMUstateSize"), state, byref(size))
        if status > 1:
            return status, b""
        buffer = self._bytes(b"\0" * size.value)
        status = self._c(self._state_name("SerializeFMUstate"), state, buffer, size)
        return status, bytes(buffer)[:size.value]

    def deserialize(self, data):
        state = c_void_p()
        buffer = self._bytes(data)
        return self._c(self._state_name("DeSerializeFMUstate"), buffer, c_size_t(len(data)), byref(state)), state


def _shown(arg):
    """A call argument as the trace shows it."""
    if isinstance(arg, ctypes.Array):
        return list(arg)[:8]
    return getattr(arg, "value", "&")
