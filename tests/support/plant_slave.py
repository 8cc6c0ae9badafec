"""A plant FMU instance for the plant tests (tests/plant/test_manipulator.py, test_manipulator3.py):
FMPy's FMU2Slave with a capturing logger and calls that return the FMI status instead of raising."""

from ctypes import byref

import numpy as np
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions, \
    fmi2CallbackLoggerTYPE

OK, WARNING, DISCARD, ERROR, FATAL = range(5)


class Plant:
    """One FMU2Slave instance with a capturing logger and status-returning calls."""

    def __init__(self, md, unzipdir, name, outputs):
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.output_names = tuple(outputs)  # what outputs() reads by default
        self.log = []                       # (status, category, message)

        def logger(component, instance, status, category, message):
            self.log.append((status, (category or b"").decode(), (message or b"").decode()))

        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(logger)
        from fmpy import calloc, free
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        try:   # formats printf-style messages natively, as fmpy does for its default callbacks
            from fmpy.logging import addLoggerProxy
            addLoggerProxy(byref(cb))
        except Exception:   # pragma: no cover
            pass
        self._callbacks = cb                # keep the ctypes callbacks alive
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate(callbacks=cb, loggingOn=True)
        self.t = 0.0

    def set(self, **values):
        """setReal; returns the FMI status (FMPy raises above warning: catch it)."""
        try:
            self.fmu.setReal([self.vr[k] for k in values], list(values.values()))
            return OK
        except FMICallException as exc:
            return exc.status

    def get(self, *names):
        return self.fmu.getReal([self.vr[k] for k in names])

    def outputs(self, names=None):
        return np.array(self.get(*(self.output_names if names is None else names)))

    def enter(self):
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()

    def init(self, **values):
        self.enter()
        status = self.set(**values) if values else OK
        self.fmu.exitInitializationMode()
        return status

    def step(self, h):
        """Raw fmi2DoStep: returns the status instead of raising."""
        status = self.fmu._functions["fmi2DoStep"](self.fmu.component, self.t, h, 1)
        if status == OK:
            self.t += h
        return status

    def run(self, h, n):
        out = [self.outputs()]
        for k in range(n):
            assert self.step(h) == OK, self.log
            self.t = (k + 1) * h             # communication points k h, no accumulated rounding
            out.append(self.outputs())
        return np.array(out)

    def errors(self):
        return [m for s, _, m in self.log if s >= ERROR]

    def close(self):
        """terminate and free, once (a second fmi2Terminate on a freed instance would crash)."""
        if self.fmu is None:
            return
        fmu, self.fmu = self.fmu, None
        try:
            fmu.terminate()
        finally:
            fmu.freeInstance()
