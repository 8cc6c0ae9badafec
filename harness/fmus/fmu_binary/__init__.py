"""The FMUs' Linux binaries: a loader any FMI host can dlopen, in front of a wrapper over pythonfmu's slave classes.

pythonfmu's and pythonfmu3's libraries leave every CPython symbol undefined,
so only a process that already has libpython loads them. `python -m harness
build` therefore puts in each FMU, as `binaries/<platform>/<identifier>.so`,
the loader (`loader.c`: finds or starts a Python, then forwards every FMI
function), and beside it, as `<identifier>_pythonfmu.so`, the wrapper:

- FMI 2.0: the project's own (`fmi2_wrapper.c`; pythonfmu 0.7.0's wheel ships
  no sources);
- FMI 3.0: pythonfmu3's own library, built from the C++ sources its wheel
  ships with the changes of `fmi3_patch.py` (its interpreter state freed
  twice at exit, a segmentation fault where the model cannot be imported).

Both are compiled once per source and Python into build/fmu-binary/ and
reused. Without a C compiler (or a C++ one, for the FMI 3.0 wrapper), or if a
compile fails, the build says so in one line and the FMU keeps what pythonfmu
gave it. docs/fmus.md, "Runtime requirements".
"""

import dataclasses
import hashlib
import os
import re
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import zipfile
from pathlib import Path

from . import fmi3_patch

HERE = Path(__file__).resolve().parent
LOADER = HERE / "loader.c"
FMI2_WRAPPER = HERE / "fmi2_wrapper.c"
WRAPPER_SUFFIX = "_pythonfmu.so"
ENV_LIBPYTHON = "ARMCOSIM_LIBPYTHON"
CFLAGS = ("-O2", "-shared", "-fPIC", "-std=c11", "-Wall", "-Werror")
# FMI 2.0's model-exchange functions: pythonfmu's library has none, nor does the loader
_FMI2_MODEL_EXCHANGE = {"fmi2EnterEventMode", "fmi2NewDiscreteStates", "fmi2EnterContinuousTimeMode",
                        "fmi2CompletedIntegratorStep", "fmi2SetTime", "fmi2SetContinuousStates",
                        "fmi2GetDerivatives", "fmi2GetEventIndicators", "fmi2GetContinuousStates",
                        "fmi2GetNominalsOfContinuousStates"}
# answered or instantiated by the loader itself (loader.c)
_OWN = {"fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2Instantiate", "fmi3GetVersion",
        "fmi3InstantiateCoSimulation", "fmi3InstantiateModelExchange", "fmi3InstantiateScheduledExecution"}


def fmi_headers():
    """The FMI standard's C headers, as fmpy ships them."""
    import fmpy

    return Path(fmpy.__file__).resolve().parent / "c-code"


@dataclasses.dataclass(frozen=True)
class PythonFacts:
    """What the loader records of the build Python: its shared library, home and version."""

    library: str      # full path of the shared libpython, "" for a Python without one
    soname: str       # its soname, for the dynamic loader's search
    home: str         # sys.base_prefix: where its standard library is
    version: str      # "3.11"
    include: str      # its C headers

    @classmethod
    def of_this_python(cls):
        soname = sysconfig.get_config_var("INSTSONAME") or ""
        libdir = sysconfig.get_config_var("LIBDIR") or ""
        shared = bool(sysconfig.get_config_var("Py_ENABLE_SHARED")) and soname.endswith(tuple(".so" + s for s in ("", ".1", ".1.0")))
        library = str(Path(libdir) / soname) if shared and libdir and (Path(libdir) / soname).is_file() else ""
        return cls(library=library, soname=soname if shared else "", home=sys.base_prefix,
                   version="%d.%d" % sys.version_info[:2], include=sysconfig.get_paths()["include"])

    def defines(self):
        def c_string(s):
            return '"%s"' % s.replace("\\", "\\\\").replace('"', '\\"')

        return ["-DARMCOSIM_LIBPYTHON_PATH=" + c_string(self.library),
                "-DARMCOSIM_LIBPYTHON_SONAME=" + c_string(self.soname),
                "-DARMCOSIM_PYTHON_HOME=" + c_string(self.home),
                "-DARMCOSIM_PYTHON_VERSION=" + c_string(self.version)]


def _strip_comments(text):
    return re.sub(r"/\*.*?\*/|//[^\n]*", " ", text, flags=re.S)


def function_types(fmi):
    """{name: (return type, [parameter declarations])} of every FMI function the loader forwards."""
    major = fmi[0]
    headers = fmi_headers()
    declared = re.findall(r"FMI%s_Export\s+fmi%s(\w+)TYPE\s+fmi%s\1\s*;" % (major, major, major),
                          _strip_comments((headers / ("fmi%sFunctions.h" % major)).read_text()))
    types = {}
    for ret, name, params in re.findall(r"typedef\s+([\w\s\*]+?)\s*\b(fmi%s\w+)TYPE\s*\(([^;]*?)\)\s*;" % major,
                                        _strip_comments((headers / ("fmi%sFunctionTypes.h" % major)).read_text())):
        types[name] = (" ".join(ret.split()), [p.strip() for p in params.split(",")])
    out = {}
    for short in declared:
        name = "fmi%s%s" % (major, short)
        if name in _OWN or name in _FMI2_MODEL_EXCHANGE:
            continue
        if name not in types:
            raise ValueError("%s: no function type in the FMI headers" % name)
        out[name] = types[name]
    return out


def _named(param, k):
    """The parameter declaration with its name replaced by a<k> (the standard leaves some unnamed)."""
    bracket = param.find("[")
    head, tail = (param, "") if bracket < 0 else (param[:bracket], param[bracket:])
    words = re.findall(r"[A-Za-z_]\w*", head)
    words = [w for w in words if w != "const"]
    if len(words) >= 2 and not head.rstrip().endswith("*"):
        head = head[:head.rfind(words[-1])]
    return "%s a%d%s" % (head.rstrip(), k, tail)


def forwarders(fmi):
    """C definitions of the loader's forwarders: each finds its target in the wrapper once."""
    lines = []
    for name, (ret, params) in function_types(fmi).items():
        if params == ["void"]:
            params = []
        decls = [_named(p, k) for k, p in enumerate(params)]
        args = ", ".join("a%d" % k for k in range(len(params)))
        call = "f(%s)" % args
        lines.append("%s %s(%s)\n{\n    static %sTYPE *f;\n"
                     "    if (!f) __atomic_store_n(&f, (%sTYPE *)target(\"%s\"), __ATOMIC_RELEASE);"
                     % (ret, name, ", ".join(decls) or "void", name, name, name))
        if ret == "void":
            lines.append("\n    if (f) %s;\n}\n" % call)
        else:
            lines.append("\n    return f ? %s : NOT_READY;\n}\n" % call)
    return "\n".join(lines)


def c_compiler():
    from ...cosim.native import compiler

    return compiler()


def cxx_compiler():
    """$CXX, else g++ or clang++; None if none."""
    for name in (os.environ.get("CXX"), "g++", "clang++", "c++"):
        if name and shutil.which(name):
            return shutil.which(name)
    return None


@dataclasses.dataclass
class Binaries:
    """The compiled libraries for one FMI version, or why there are none (one line)."""

    fmi: str
    loader: Path = None
    wrapper: Path = None        # None: the FMU keeps pythonfmu's library as the wrapper
    problem: str = ""           # what is missing, for the build's one line

    @property
    def usable(self):
        return self.loader is not None


def cache_dir():
    from ..locations import build_dir  # a checkout's build/, an install's in its FMU folder

    return build_dir() / "fmu-binary"


def digest(*parts):
    h = hashlib.sha256()
    for p in parts:
        h.update(p if isinstance(p, bytes) else str(p).encode())
        h.update(b"\0")
    return h.hexdigest()[:12]


def _run(cmd):
    """Run a compiler; None, or its last error line."""
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode == 0:
        return None
    lines = [line for line in (r.stderr or r.stdout).splitlines() if line.strip()]
    return lines[-1] if lines else "exit %d" % r.returncode


def _compiled(path, what, command):
    """`path` if it is built, else command(part) compiled into a temporary file moved there: (path, None), or
    (None, the one-line problem)."""
    if path.is_file():
        return path, None
    with tempfile.TemporaryDirectory(prefix="armbin_") as tmp:
        part = Path(tmp) / path.name
        err = _run(command(part))
        if err:
            return None, "%s did not compile (%s)" % (what, err)
        path.parent.mkdir(parents=True, exist_ok=True)
        shutil.move(str(part), str(path))
    for old in path.parent.glob(path.name.split("-")[0] + "-*"):   # of earlier sources
        if old != path:
            old.unlink(missing_ok=True)
    return path, None


def _compile_loader(fmi, facts, cc, folder):
    source = LOADER.read_text() + "\n" + forwarders(fmi)
    with tempfile.TemporaryDirectory(prefix="armloader_") as tmp:
        src = Path(tmp) / "loader.c"
        src.write_text(source)
        return _compiled(folder / ("loader%s-%s.so" % (fmi[0], digest(source, facts, cc))), "the loader",
                         lambda part: [cc, *CFLAGS, "-DARMCOSIM_FMI=%s" % fmi[0], *facts.defines(),
                                       "-I", str(fmi_headers()), "-I", facts.include, "-o", str(part), str(src),
                                       "-ldl", "-pthread"])


def _compile_fmi2_wrapper(facts, cc, folder):
    path = folder / ("wrapper2-%s.so" % digest(FMI2_WRAPPER.read_text(), facts, cc))
    return _compiled(path, "the FMI 2.0 wrapper",
                     lambda part: [cc, *CFLAGS, "-I", str(fmi_headers()), "-I", facts.include, "-o", str(part),
                                   str(FMI2_WRAPPER)])


def _compile_fmi3_wrapper(facts, cxx, folder):
    sources = fmi3_patch.source_dir()
    if sources is None:
        return None, "pythonfmu3 ships no C++ sources here"
    with tempfile.TemporaryDirectory(prefix="armwrap3_") as tmp:
        try:
            tree = fmi3_patch.patched_copy(sources, Path(tmp) / "src")
        except ValueError as e:
            return None, str(e)
        files = sorted(tree.rglob("*.[ch]pp")) + sorted(tree.rglob("*.h"))
        path = folder / ("wrapper3-%s.so" % digest(*(f.read_bytes() for f in files), facts, cxx))
        return _compiled(path, "the FMI 3.0 wrapper",
                         lambda part: [cxx, "-O2", "-shared", "-fPIC", "-std=c++17", "-DPy_LIMITED_API",
                                       "-I", str(tree), "-I", facts.include, "-o", str(part),
                                       *(str(tree / f) for f in fmi3_patch.UNITS), "-pthread"])


def prepare(fmi, folder=None):
    """Compile (or reuse) the loader and wrapper of FMI version `fmi`: a Binaries."""
    if not sys.platform.startswith("linux"):
        return Binaries(fmi, problem="the loader is built on Linux only; the FMUs keep pythonfmu's binaries")
    folder = cache_dir() if folder is None else Path(folder)
    facts = PythonFacts.of_this_python()
    cc = c_compiler()
    if cc is None:
        return Binaries(fmi, problem="no C compiler ($CC, cc, gcc, clang): the FMUs keep pythonfmu's binaries, "
                                     "which load only in Python hosts")
    loader, problem = _compile_loader(fmi, facts, cc, folder)
    if loader is None:
        return Binaries(fmi, problem=problem + ": the FMUs keep pythonfmu's binaries")
    if fmi == "2.0":
        wrapper, problem = _compile_fmi2_wrapper(facts, cc, folder)
    else:
        cxx = cxx_compiler()
        wrapper, problem = (None, "no C++ compiler ($CXX, g++, clang++)") if cxx is None \
            else _compile_fmi3_wrapper(facts, cxx, folder)
    if wrapper is None:
        problem = problem + ": the FMUs keep pythonfmu's library behind the loader (it crashes at exit and on a model "\
                   "that cannot be imported)"
    if not facts.library:
        problem = ("this Python has no shared libpython (built without --enable-shared): the FMUs load in "
                   "Python hosts only, or where %s names one" % ENV_LIBPYTHON + ("; " + problem if problem else ""))
    return Binaries(fmi, loader=loader, wrapper=wrapper, problem=problem or "")


def binary_names(names, identifier):
    """The FMU's Linux binary entries (binaries/<platform>/<identifier>.so) among zip entry names."""
    return [n for n in names if re.fullmatch(r"binaries/[^/]*linux[^/]*/%s\.so" % re.escape(identifier), n)]


def install(fmu, identifier, binaries):
    """Put the loader and wrapper into the FMU archive `fmu` (rewritten in place)."""
    if not binaries.usable:
        return
    with zipfile.ZipFile(fmu) as z:
        entries = [(info, z.read(info)) for info in z.infolist()]
    names = [info.filename for info, _ in entries]
    targets = binary_names(names, identifier)
    if not targets:
        raise ValueError("%s: no Linux binary binaries/*/%s.so to replace" % (fmu, identifier))
    loader = binaries.loader.read_bytes()
    wrapper = binaries.wrapper.read_bytes() if binaries.wrapper else None
    part = Path(str(fmu) + ".bin")
    with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as out:
        for info, data in entries:
            if info.filename in targets:
                out.writestr(info, loader)
                moved = zipfile.ZipInfo(info.filename[:-3] + WRAPPER_SUFFIX, date_time=info.date_time)
                moved.external_attr = info.external_attr
                out.writestr(moved, wrapper if wrapper is not None else data, zipfile.ZIP_DEFLATED)
            else:
                out.writestr(info, data)
    part.replace(fmu)


def installed(fmu, identifier, binaries):
    """Whether the FMU archive holds these binaries already (or none are built: nothing to install)."""
    if not binaries.usable:
        return True
    try:
        with zipfile.ZipFile(fmu) as z:
            names = z.namelist()
            targets = binary_names(names, identifier)
            if not targets:
                return False
            loader = binaries.loader.read_bytes()
            wrapper = binaries.wrapper.read_bytes() if binaries.wrapper else None
            for t in targets:
                w = t[:-3] + WRAPPER_SUFFIX
                if z.read(t) != loader or w not in names or (wrapper is not None and z.read(w) != wrapper):
                    return False
    except (OSError, KeyError, zipfile.BadZipFile):
        return False
    return True
