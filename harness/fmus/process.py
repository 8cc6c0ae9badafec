"""How a process that loaded the project's FMUs ends: normally, unless pythonfmu's own libraries are in it."""

import atexit
import os
import sys
import zipfile
from pathlib import Path

from ..cosim.fmi import extracted_folders
from .fmu_binary import WRAPPER_SUFFIX
from .locations import output_root


def pythonfmu_binaries_loaded():
    """Whether this process may hold FMU libraries that are pythonfmu's own, without the project's loader.

    Those are a build's without a C compiler (docs/fmus.md, "Runtime
    requirements"): pythonfmu 0.7.0's and pythonfmu3's libraries keep the
    embedded interpreter's state in a static std::shared_ptr whose static
    destructor frees it at exit before the library's destructor function
    (`finalizePythonInterpreter`) frees it again, which can abort a finished
    process ("corrupted double-linked list", exit code 134). The project's
    FMUs carry `binaries/<platform>/<identifier>_pythonfmu.so` beside the
    loader; the extracted FMUs of this process are checked, and where it
    extracted none (another engine loaded them), the built plant FMU.
    """
    folders = extracted_folders()
    if folders:
        return any(not any(Path(f).glob("binaries/*/*" + WRAPPER_SUFFIX)) for f in folders)
    try:
        with zipfile.ZipFile(output_root() / "Manipulator.fmu") as z:
            return not any(n.endswith(WRAPPER_SUFFIX) for n in z.namelist())
    except (OSError, zipfile.BadZipFile):
        return False


def exit_process(code=0):
    """End the process with exit code `code` (an int, None for 0, or a message: printed, 1).

    Normally, as any program; only where pythonfmu's own FMU libraries may be
    loaded (`pythonfmu_binaries_loaded`), by os._exit after Python's atexit
    handlers, past their exit-time double free.
    """
    if code is None:
        code = 0
    elif not isinstance(code, int):
        print(code, file=sys.stderr)
        code = 1
    if not pythonfmu_binaries_loaded():
        sys.exit(code)
    try:
        atexit._run_exitfuncs()
    finally:
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except Exception:
                pass
        os._exit(code)
