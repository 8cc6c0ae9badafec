"""pythonfmu3's FMI 3.0 library, from the C++ sources its wheel ships, with its faults mended.

Each change replaces one exact piece of pythonfmu3 0.3.4's text; if a piece is not
found exactly once (another pythonfmu3), nothing is patched and the build says so.

1. The interpreter state's owner. The library keeps it in a namespace-scope
   `std::shared_ptr<PyState>`, whose destructor is registered with atexit when
   the library loads; at exit that destructor frees the state, and then the
   library's destructor function `finalizePythonInterpreter` assigns to the
   destroyed pointer and frees it again (valgrind: "Invalid read ... inside a
   block of size 128 free'd"). Owned through a pointer that no static
   destructor frees, the state is released once, by `finalizePythonInterpreter`.
2. A model that cannot be imported. The constructor prints the Python error,
   which clears it, so `handle_py_exception` found no error, did not throw, and
   the constructor went on to `PyObject_GetAttr(NULL, ...)`: a segmentation
   fault in fmi3InstantiateCoSimulation. The error is no longer printed, and
   `handle_py_exception` throws whether or not an error is pending (it is called
   only where a Python call returned NULL).
3. `pClass_` had no initial value, and the error path above releases it.
4. A module without an Fmi3Slave class threw with the GIL still held.
5. The reason of a Python exception is logged on one line ("what: Error(...)"), not two.
"""

from pathlib import Path
import shutil

UNITS = ("cppfmu/cppfmu_cs.cpp", "cppfmu/fmi_functions.cpp", "pythonfmu/PySlaveInstance.cpp")

CHANGES = (
    ("pythonfmu/PySlaveInstance.cpp",
     "    std::shared_ptr<pythonfmu::PyState> pyState{};",
     "    // owned through a pointer no static destructor frees: finalizePythonInterpreter releases it once\n"
     "    std::shared_ptr<pythonfmu::PyState>& pyState = *new std::shared_ptr<pythonfmu::PyState>();"),
    ("pythonfmu/PySlaveInstance.cpp",
     "            PyErr_Print();\n            handle_py_exception(\"[ctor] PyImport_ImportModule\", gilState);",
     "            handle_py_exception(\"[ctor] PyImport_ImportModule\", gilState);"),
    ("pythonfmu/PySlaveInstance.cpp",
     "    auto err = PyErr_Occurred();\n    if (err != nullptr) {",
     "    auto err = PyErr_Occurred();\n"
     "    if (err == nullptr) {\n"
     "        PyGILState_Release(gilState);\n"
     "        throw cppfmu::FatalError((\"Fatal py exception encountered: \" + what + \": no Python error set\").c_str());\n"
     "    }\n"
     "    {"),
    ("pythonfmu/PySlaveInstance.cpp",
     "            cleanPyObject();\n            throw cppfmu::FatalError(\"Unable to find class extending Fmi3SlaveBase!\");",
     "            cleanPyObject();\n            PyGILState_Release(gilState);\n"
     "            throw cppfmu::FatalError(\"Unable to find class extending Fmi3SlaveBase!\");"),
    ("pythonfmu/PySlaveInstance.cpp",
     "        oss << what << \"\\n\";",
     "        oss << what << \": \";"),
    ("pythonfmu/PySlaveInstance.hpp",
     "    PyObject* pClass_;",
     "    PyObject* pClass_{};"),
)


def source_dir():
    """pythonfmu3's shipped `pythonfmu-export/src`, or None."""
    try:
        import pythonfmu3
    except ImportError:
        return None
    src = Path(pythonfmu3.__file__).resolve().parent / "pythonfmu-export" / "src"
    return src if all((src / u).is_file() for u in UNITS) else None


def patched_copy(src, dest):
    """Copy the source tree `src` to `dest` with CHANGES applied; returns dest. ValueError if one does not fit."""
    shutil.copytree(src, dest)
    for rel, old, new in CHANGES:
        path = Path(dest) / rel
        text = path.read_text()
        if text.count(old) != 1:
            raise ValueError("pythonfmu3's %s is not the one this build mends (%r found %d times)"
                             % (rel, old.strip().splitlines()[0][:50], text.count(old)))
        path.write_text(text.replace(old, new))
    return Path(dest)
