"""A built FMU instance driven through fmpy's FMU2Slave, for the FMU tests."""

import tempfile

from fmpy import extract, read_model_description
from fmpy.fmi2 import (FMU2Slave, calloc, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, free)

WARNING, ERROR = 1, 3
H = 1e-4  # the thesis communication step, s

_UNZIPPED = {}


class Slave:
    """One instance of a built FMU through fmpy's FMU2Slave, with its log captured."""

    def __init__(self, fmu_dir, identifier, strings=None, params=None, inputs=None, initialize=True,
                 start_time=0.0, enter=True):
        path = str(fmu_dir / (identifier + ".fmu"))
        if path not in _UNZIPPED:
            _UNZIPPED[path] = (read_model_description(path), extract(path, tempfile.mkdtemp()))
        md, unzip = _UNZIPPED[path]
        self.md = md
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.messages = []

        def logger(env, instance, status, category, message):
            self.messages.append((status, message.decode("utf-8", "replace")))

        self._cb = fmi2CallbackFunctions()
        self._log = fmi2CallbackLoggerTYPE(logger)
        self._alloc, self._free = fmi2CallbackAllocateMemoryTYPE(calloc), fmi2CallbackFreeMemoryTYPE(free)
        self._cb.logger, self._cb.allocateMemory, self._cb.freeMemory = self._log, self._alloc, self._free
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=identifier)
        self.fmu.instantiate(callbacks=self._cb, loggingOn=True)
        self.fmu.setupExperiment(startTime=start_time)
        if not enter:   # left instantiated
            return
        self.fmu.enterInitializationMode()
        for name, value in (strings or {}).items():
            self.fmu.setString([self.vr[name]], [value])
        self.set(**(params or {}))
        self.set(**(inputs or {}))
        if initialize:
            self.fmu.exitInitializationMode()

    def set(self, **values):
        if values:
            self.fmu.setReal([self.vr[n] for n in values], [float(v) for v in values.values()])

    def get(self, *names):
        return self.fmu.getReal([self.vr[n] for n in names])

    def singular(self):
        return bool(self.fmu.getBoolean([self.vr["singular"]])[0])

    def step(self, t, h=H):
        self.fmu.doStep(t, h)

    def errors(self):
        return [m for s, m in self.messages if s >= ERROR]

    def warnings(self):
        return [m for s, m in self.messages if s == WARNING]

    def close(self):
        self.fmu.terminate()
        self.fmu.fmi2FreeInstance(self.fmu.component)
