"""A built FMI 3.0 FMU instance driven through fmpy's FMU3Slave, for the FMU tests.

The interface of fmu_slave.Slave (set / get of Float64 by name, step, errors, close), so
a loop written for one drives either version; `do_step` returns fmi3DoStep's status and
outputs instead of raising.
"""

import tempfile
from ctypes import byref

from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave, fmi3Boolean, fmi3Float64

OK, WARNING, DISCARD, ERROR, FATAL = range(5)
H = 1e-4  # the thesis communication step, s

_UNZIPPED = {}


def unzipped(path):
    """(model description, extracted folder) of an FMU, extracted once per session."""
    path = str(path)
    if path not in _UNZIPPED:
        _UNZIPPED[path] = (read_model_description(path), extract(path, tempfile.mkdtemp()))
    return _UNZIPPED[path]


class Slave3:
    """One instance of a built FMI 3.0 FMU through fmpy's FMU3Slave, with its log captured."""

    def __init__(self, fmu3_dir, identifier, strings=None, params=None, inputs=None, initialize=True,
                 start_time=0.0, instance_name=None, enter=True):
        md, unzip = unzipped(fmu3_dir / (identifier + ".fmu"))
        assert md.fmiVersion == "3.0"
        self.md = md
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.messages = []

        def logger(env, status, category, message):
            self.messages.append((status, message.decode("utf-8", "replace")))

        self.fmu = FMU3Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier,
                             instanceName=instance_name or identifier)
        self.fmu.instantiate(loggingOn=True, logMessage=logger)   # fmpy keeps the callback alive
        if not enter:   # left instantiated
            return
        self.fmu.enterInitializationMode(startTime=start_time)
        for name, value in (strings or {}).items():
            self.fmu.setString([self.vr[name]], [value])
        self.set(**(params or {}))
        self.set(**(inputs or {}))
        if initialize:
            self.fmu.exitInitializationMode()

    def set(self, **values):
        if values:
            self.fmu.setFloat64([self.vr[n] for n in values], [float(v) for v in values.values()])

    def get(self, *names):
        return self.fmu.getFloat64([self.vr[n] for n in names])

    def singular(self):
        return bool(self.fmu.getBoolean([self.vr["singular"]])[0])

    def step(self, t, h=H):
        self.fmu.doStep(t, h)   # fmpy raises FMICallException above fmi3Warning

    def do_step(self, t, h=H):
        """Raw fmi3DoStep: (status, terminateSimulation, lastSuccessfulTime)."""
        event, terminate, early, last = fmi3Boolean(), fmi3Boolean(), fmi3Boolean(), fmi3Float64()
        status = self.fmu._functions["fmi3DoStep"](self.fmu.component, t, h, fmi3Boolean(True), byref(event),
                                                    byref(terminate), byref(early), byref(last))
        return status, bool(terminate.value), last.value

    def errors(self):
        return [m for s, m in self.messages if s >= ERROR]

    def warnings(self):
        return [m for s, m in self.messages if s == WARNING]

    def close(self):
        self.fmu.terminate()
        self.fmu.fmi3FreeInstance(self.fmu.component)   # not freeInstance: that also unloads the library
