"""FMI 2.0 and 3.0 co-simulation instances, through fmpy, with a fast call path.

fmpy loads and instantiates the FMU; the master's hot loop then calls the
same shared library's fmi2SetReal / fmi2DoStep / fmi2GetReal through
`ctypes.PyDLL` handles, which keep the GIL across the call. pythonfmu FMUs
re-acquire the GIL on every call, so a `CDLL` call (GIL released, then
taken back inside the FMU) costs a thread hand-off that PyDLL avoids; for
FMUs written in C it makes no difference.
"""

import atexit
import ctypes
import hashlib
import multiprocessing.util
import os
import shutil
import tempfile
from ctypes import POINTER, byref, c_double, c_int, c_uint, c_void_p, c_size_t
from pathlib import Path

from .model_info import ModelInfo, value_type

STATUS = ("ok", "warning", "discard", "error", "fatal", "pending")
_EXTRACTED = {}
_ROUTES = {}  # instance name -> its message list (see the logger in Instance)


class Log(list):
    """An instance's log messages, [(status, text)], with their count in a C long (`count`), which the
    native loop (harness.cosim.native) reads to see that a component logged. Only append adds to it."""

    def __init__(self):
        super().__init__()
        self.count = ctypes.c_long(0)

    def append(self, item):
        super().append(item)
        self.count.value += 1


class FmuError(Exception):
    """An FMU call failed; carries the instance name, time and log messages."""

    def __init__(self, instance, what, status, time=None, messages=()):
        self.instance, self.what, self.status, self.time = instance, what, status, time
        self.messages = list(messages)
        detail = "; ".join(self.messages[-3:]) or "no log message"
        at = "" if time is None else " at t = %.6g s" % time
        super().__init__("%s: %s returned %s%s: %s" % (instance, what, STATUS[status] if 0 <= status < 6
                                                      else status, at, detail))


def extracted_folders():
    """The folders this process extracted FMUs into (one per FMU file and content)."""
    return list(_EXTRACTED.values())


def uri_verbatim(path):
    """True if an absolute path stands in a file:// URI unescaped (no space, no non-ASCII, ...).

    fmpy passes an FMU's resources folder as `Path.as_uri()`, percent-encoded;
    pythonfmu 0.7.0 strips `file://` but does not decode `%xx`, so an FMU
    extracted under such a path cannot find its resources (seen here: a
    segmentation fault in fmi2Instantiate under "/tmp/sp ace/").
    """
    path = Path(path)
    return path.is_absolute() and path.as_uri() == "file://" + str(path)


def extraction_root():
    """The folder that holds this process's FMU extractions: the temporary folder, made
    absolute, or where its path would need URI escaping, the first of $TMPDIR, /tmp,
    /var/tmp that does not."""
    candidates = [tempfile.gettempdir(), os.environ.get("TMPDIR"), "/tmp", "/var/tmp"]
    for c in candidates:
        if c and uri_verbatim(Path(c).resolve()) and os.access(c, os.W_OK | os.X_OK):
            return Path(c).resolve()
    raise OSError("no writable temporary folder whose path needs no URI escaping (tried %s): "
                  "pythonfmu FMUs cannot load from a path with spaces or non-ASCII characters; "
                  "set TMPDIR to one" % ", ".join(repr(c) for c in candidates if c))


def process_dir():
    """This process's folder of extracted FMUs, removed when the process exits."""
    path = extraction_root() / ("armcosim-%d" % os.getpid())
    if not path.is_dir():
        path.mkdir(parents=True, exist_ok=True)
        atexit.register(shutil.rmtree, path, True)
        # Pool workers leave by os._exit, past atexit; multiprocessing's own exit hook runs.
        multiprocessing.util.Finalize(None, shutil.rmtree, args=(path, True), exitpriority=0)
    return path


def _extract(path):
    """Extract an FMU once per process (keyed by path and content hash)."""
    from fmpy import extract

    path = Path(path).resolve()
    key = (str(path), path.stat().st_mtime_ns, path.stat().st_size)
    if key not in _EXTRACTED:
        digest = hashlib.sha256(path.read_bytes()).hexdigest()[:16]
        target = process_dir() / (path.stem + "-" + digest)
        if not target.is_dir():
            partial = Path(tempfile.mkdtemp(prefix=".part-", dir=target.parent))
            extract(str(path), str(partial))
            try:
                partial.rename(target)
            except OSError:
                shutil.rmtree(partial, ignore_errors=True)
        _EXTRACTED[key] = str(target)
    return _EXTRACTED[key]


# The calls of the hot loop by what they do, per FMI version.
HOT = {2: {"set_real": "fmi2SetReal", "get_real": "fmi2GetReal", "do_step": "fmi2DoStep",
           "get_boolean": "fmi2GetBoolean"},
       3: {"set_real": "fmi3SetFloat64", "get_real": "fmi3GetFloat64", "do_step": "fmi3DoStep",
           "get_boolean": "fmi3GetBoolean"}}


class Instance:
    """One FMU instance (FMI 2.0 or 3.0 co-simulation): variables by name, captured log, raw FMI calls.

    The two versions differ here only where the standards do: the function names
    (HOT), FMI 3.0's value count after every value array and its doStep's four
    out-arguments, its C bool Booleans, and how an instance is made. `version` says which.
    """

    def __init__(self, path, name):
        self.path, self.name = Path(path), name
        if not self.path.is_file():
            raise FileNotFoundError("FMU file not found: %s" % self.path)
        self.info = ModelInfo.of(self.path)
        self.md = self.info.md
        if self.md.coSimulation is None:
            raise ValueError("%s is not a co-simulation FMU" % self.path)
        self.version = self.info.version
        self.variables = self.info.variables
        self.messages = Log()
        _ROUTES[name] = self.messages
        self._live = False
        unzip = _extract(self.path)
        if self.version == 3:
            self._instantiate3(unzip)
        else:
            self._instantiate2(unzip)
        self._live = True
        lib = ctypes.PyDLL(self.fmu.dll._name)
        self.component = self.fmu.component
        if not isinstance(self.component, int):
            self.component = ctypes.cast(self.component, c_void_p).value
        self._lib = lib
        names = HOT[self.version]
        # Value arrays go as plain addresses (c_void_p), so the master can point
        # straight into its record array without building ctypes objects.
        count = [c_size_t] if self.version == 3 else []
        self.get_real_raw = self._fn(lib, names["get_real"], [c_void_p, POINTER(c_uint), c_size_t, c_void_p] + count)
        self.get_bool_raw = self._fn(lib, names["get_boolean"], [c_void_p, POINTER(c_uint), c_size_t, c_void_p] + count)
        self.do_step_raw = self._fn(lib, names["do_step"], [c_void_p, c_double, c_double, c_int] if self.version == 2
                                    else [c_void_p, c_double, c_double, ctypes.c_bool] + [c_void_p] * 4)

    def _instantiate2(self, unzip):
        from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

        name = self.name
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=unzip,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=name)

        def logger(env, instance, status, category, message):
            # pythonfmu 0.7.0 calls the logger of whichever instance it holds, not
            # always this one's; the instance name it passes routes the message.
            text = message.decode("utf-8", "replace") if message else ""
            key = instance.decode("utf-8", "replace") if instance else name
            _ROUTES.get(key, self.messages).append((status, text))

        self._logger = fmi2CallbackLoggerTYPE(logger)
        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = self._logger
        from fmpy.fmi2 import calloc, free, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE
        self._alloc = fmi2CallbackAllocateMemoryTYPE(calloc)
        self._free = fmi2CallbackFreeMemoryTYPE(free)
        self._callbacks.allocateMemory = self._alloc
        self._callbacks.freeMemory = self._free
        try:
            from fmpy.logging import addLoggerProxy
            addLoggerProxy(byref(self._callbacks))
        except Exception:  # the proxy only formats printf varargs; messages still arrive
            pass
        self.fmu.instantiate(callbacks=self._callbacks, loggingOn=True)

    def _instantiate3(self, unzip):
        from fmpy.fmi3 import FMU3Slave

        self.fmu = FMU3Slave(guid=self.md.instantiationToken, unzipDirectory=unzip,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=self.name)
        messages = self.messages

        def logger(env, status, category, message):
            # FMI 3.0's callback names no instance; pythonfmu3 logs through each instance's own.
            messages.append((status, message.decode("utf-8", "replace") if message else ""))

        self.fmu.instantiate(loggingOn=True, logMessage=logger)

    def hot(self, what):
        """A fresh pointer to the FMI function that does `what` (HOT: set_real, get_real, do_step,
        get_boolean) without argtypes, for the master's loop.

        The caller passes ctypes objects of the exact C types (c_void_p,
        c_size_t, c_double, c_int, arrays); nothing is converted.
        """
        f = self._lib[HOT[self.version][what]]  # indexing makes a new function object; attribute access shares one
        f.restype = c_int
        return f

    def address(self, what):
        """The address of the FMI function that does `what` (HOT) in the FMU's library, for the native loop."""
        return ctypes.cast(self._lib[HOT[self.version][what]], c_void_p).value

    @staticmethod
    def _fn(lib, name, argtypes):
        f = getattr(lib, name)
        f.argtypes = argtypes
        f.restype = c_int
        return f

    # --- variables --------------------------------------------------------

    def var(self, name):
        try:
            return self.variables[name]
        except KeyError:
            raise KeyError("%s (%s) has no variable %r" % (self.name, self.path.name, name)) from None

    def vr(self, name):
        return self.var(name).valueReference

    # --- calls with status checks (set-up path, not the hot loop) ----------

    def check(self, status, what, time=None):
        if status > 1:  # warning is fine; discard, error, fatal are not
            raise FmuError(self.name, what, status, time, [m for s, m in self.messages if s > 0])
        return status

    def set_values(self, values):
        """Set variables by name, each with the setter of its type."""
        for name, value in values.items():
            v = self.var(name)
            kind = value_type(v)
            if kind == "Real":
                if isinstance(value, (bool, str)):
                    raise TypeError("%s.%s is Real, got %r" % (self.name, name, value))
                st = self._set(kind, v, (c_double * 1)(float(value)))
            elif kind in ("Integer", "Enumeration"):
                st = self._set_int(v, int(value))
            elif kind == "Boolean":
                st = self._set(kind, v, ((ctypes.c_bool if self.version == 3 else ctypes.c_int) * 1)(bool(value)))
            elif kind == "String":
                st = self._set(kind, v, (ctypes.c_char_p * 1)(str(value).encode("utf-8")))
            else:
                raise TypeError("%s.%s has unsupported type %s" % (self.name, name, v.type))
            self.check(st, "setting %s = %r" % (name, value))

    _SETTERS = {2: {"Real": "fmi2SetReal", "Integer": "fmi2SetInteger", "Enumeration": "fmi2SetInteger",
                    "Boolean": "fmi2SetBoolean", "String": "fmi2SetString"},
                3: {"Real": "fmi3SetFloat64", "Boolean": "fmi3SetBoolean", "String": "fmi3SetString"}}

    def _set(self, kind, variable, array):
        """One value through the raw setter of its type (FMI 3.0: with its value count); the status."""
        f = self._lib[self._SETTERS[self.version][kind]]
        f.restype = c_int
        vr = (c_uint * 1)(variable.valueReference)
        args = (c_void_p(self.component), vr, c_size_t(1), array) + ((c_size_t(1),) if self.version == 3 else ())
        return f(*args)

    def _set_int(self, variable, value):
        """An integer value: fmi2SetInteger, or FMI 3.0's setter of the variable's width."""
        if self.version == 2:
            return self._set("Integer", variable, (ctypes.c_int * 1)(value))
        ctype = {"Int64": ctypes.c_int64, "Enumeration": ctypes.c_int64, "Int32": ctypes.c_int32,
                 "Int16": ctypes.c_int16, "Int8": ctypes.c_int8, "UInt64": ctypes.c_uint64,
                 "UInt32": ctypes.c_uint32, "UInt16": ctypes.c_uint16, "UInt8": ctypes.c_uint8}[variable.type]
        f = self._lib["fmi3Set" + ("Int64" if variable.type == "Enumeration" else variable.type)]
        f.restype = c_int
        return f(c_void_p(self.component), (c_uint * 1)(variable.valueReference), c_size_t(1),
                 (ctype * 1)(value), c_size_t(1))

    def initialize(self, start_time):
        f = self.fmu
        if self.version == 3:
            enter = self._lib["fmi3EnterInitializationMode"]
            enter.restype = c_int
            self.check(enter(c_void_p(self.component), ctypes.c_bool(False), c_double(0.0), c_double(start_time),
                             ctypes.c_bool(False), c_double(0.0)), "fmi3EnterInitializationMode")
            return
        self.check(f.fmi2SetupExperiment(self.component, 0, 0.0, start_time, 0, 0.0), "fmi2SetupExperiment")
        self.check(f.fmi2EnterInitializationMode(self.component), "fmi2EnterInitializationMode")

    def exit_initialization(self):
        name = "fmi%dExitInitializationMode" % self.version
        f = self._lib[name]
        f.restype = c_int
        self.check(f(c_void_p(self.component)), name)

    def get_reals(self, names):
        vrs = (c_uint * len(names))(*[self.vr(n) for n in names])
        out = (c_double * len(names))()
        count = (len(names),) if self.version == 3 else ()
        self.check(self.get_real_raw(self.component, vrs, len(names), out, *count), HOT[self.version]["get_real"])
        return list(out)

    def close(self):
        """Terminate and free; safe to call more than once, never raises."""
        if not self._live:
            return
        self._live = False
        if _ROUTES.get(self.name) is self.messages:
            del _ROUTES[self.name]
        for call in ("fmi%dTerminate" % self.version, "fmi%dFreeInstance" % self.version):
            try:
                f = self._lib[call]
                f(c_void_p(self.component))
            except Exception:
                pass
        try:
            self.fmu.freeLibrary()
        except Exception:
            pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

