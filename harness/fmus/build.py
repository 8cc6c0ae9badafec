"""Build the project's FMUs with pythonfmu, each under names unique to its build.

Every pythonfmu FMU of a process shares one interpreter and one
`sys.modules`, so two FMUs that shipped a module `physics` would both run
whichever loaded first. Each FMU therefore ships the project's runtime
packages under a private top-level package `_<identifier>_<digest>`, where
digest hashes every shipped file (and the pythonfmu version): FMUs of
different builds, or different FMUs of one build, never share a module.
Inside that package the source tree is copied as is, with its absolute
imports of `fmu_runtime` / `plant_fmu` / `controller_fmus` rewritten to the private name.
What an FMU ships is derived from its slave module's imports (`shipped_files`).

Every FMU is built twice from the same model class: as an FMI 2.0
co-simulation FMU with pythonfmu (`fmus/<Name>.fmu`) and as an FMI 3.0 one
with pythonfmu3 (`fmus/fmi3/<Name>.fmu`). The two differ in the builder, the
entry-point stub (the class each builder's loader looks for) and one
shipped line: the FMI 3.0 FMU's copy of `fmu_runtime/fmi_version.py` says
FMI_VERSION = "3.0", from which `fmu_runtime.fmu_base` builds on pythonfmu3.
Their private names differ too (`_<identifier>_fmi3_<digest>`), so both
versions of an FMU load side by side in one process.

An arm of a chain table (plant_fmu.chain_table) has three FMUs made from data, not
from a source file per arm (`arm_specs`, `build_arm`): the plant <Name> (plant_fmu.arm),
<Name>QuatSmc and <Name>RvSmc (controller_fmus.arm_smc; the RV-SMC only for n >= 6).
Each ships the table as plant_fmu/arm_chain.json in its private package (part of the
digest) and its stub builds the class from it (ARM_STUB). They are built once per table
content: fmus/arms/<Name>-<hash>/ and fmus/fmi3/arms/<Name>-<hash>/, hash =
chain_table.content_hash(table), so `arms/<Name>-<hash>/<Name>.fmu` names an arm's plant
under either version's folder and two tables of one name never share a folder.
"""

import ast
import dataclasses
import functools
import hashlib
import re
import shutil
import sys
import tempfile
import zipfile
from pathlib import Path

from ..cosim import choices
from . import fmu_binary
from ..cosim.choices import fmi_label
from .locations import output_root, shown

ROOT = Path(__file__).resolve().parents[2]  # harness/fmus/build.py -> the sources: a checkout, or site-packages
FMI_VERSIONS = tuple(fmi_label(v) for v in choices.FMI_VERSIONS)  # every FMU is built for both: "2.0", "3.0"
FMI3_SUBDIR = "fmi3"           # FMI 3.0 FMUs: fmus/fmi3/<Name>.fmu
VERSION_MODULE = "fmu_runtime/fmi_version.py"   # shipped in every FMU; says which version it is
_VERSION_LINE = re.compile(r'^FMI_VERSION = "2\.0"$', re.M)
RUNTIME_PACKAGES = ("fmu_runtime", "plant_fmu", "controller_fmus")
_IMPORT = re.compile(r"^(\s*)(from|import)\s+(%s)\b" % "|".join(RUNTIME_PACKAGES), re.M)


@dataclasses.dataclass(frozen=True)
class FmuSpec:
    """One FMU: its model identifier, the class implementing it, the files it ships."""

    identifier: str
    module: str            # dotted module of the slave class, e.g. "plant_fmu.manipulator"
    files: tuple           # source files (relative to ROOT) shipped in the FMU: shipped_files(module)
    # an arm's FMU (arm_specs): its folder under the version's FMU folder ("arms/<Name>-<hash>"), the
    # chain table's canonical JSON it ships (at ARM_TABLE) and the module's function its stub calls
    folder: str = ""
    table: str = None
    factory: str = None

    @property
    def name(self):
        """The FMU's path relative to its version's folder: "<Name>.fmu", "arms/<Name>-<hash>/<Name>.fmu"."""
        return "%s%s.fmu" % (self.folder + "/" if self.folder else "", self.identifier)

    @property
    def path(self):
        """The FMI 2.0 FMU."""
        return output_root() / self.name

    def path_for(self, fmi="2.0"):
        """The FMU of FMI version `fmi` ("2.0": fmus/<Name>.fmu, "3.0": fmus/fmi3/<Name>.fmu)."""
        return self.path if fmi == "2.0" else fmu_dir(fmi) / self.name


# Files a module reads at run time beside its imports (shipped with it).
DATA = {"controller_fmus/trajectory.py": ("controller_fmus/reference_table.csv",)}


def project_imports(rel):
    """The project modules (paths relative to ROOT) that the module file `rel` imports, anywhere in it."""
    package = rel.split("/")[:-1]
    out = set()
    for node in ast.walk(ast.parse((ROOT / rel).read_text())):
        if isinstance(node, ast.ImportFrom):
            base = package[:len(package) - node.level + 1] if node.level else []
            parts = base + (node.module.split(".") if node.module else [])
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.Import):
            parts, names = None, [alias.name for alias in node.names]
            for name in names:
                out.update(_module_files(name.split(".")))
            continue
        else:
            continue
        if not parts or parts[0] not in RUNTIME_PACKAGES:
            continue
        out.update(_module_files(parts))
        for name in names:   # `from package import module`
            if (ROOT / Path(*parts) / (name + ".py")).is_file():
                out.update(_module_files(parts + [name]))
    return out


def _module_files(parts):
    """The file of module `parts` (a list of names) and the __init__.py of each package above it."""
    if parts[0] not in RUNTIME_PACKAGES:
        return set()
    out = {"/".join(parts[:i]) + "/__init__.py" for i in range(1, len(parts))}
    module = "/".join(parts) + ".py"
    if (ROOT / module).is_file():
        out.add(module)
    elif (ROOT / "/".join(parts) / "__init__.py").is_file():
        out.add("/".join(parts) + "/__init__.py")
    return out


@functools.lru_cache(maxsize=None)   # the sources a process builds from do not change under it
def shipped_files(module):
    """The files an FMU of the slave module `module` ("plant_fmu.ur5") ships: the module and every
    project module it imports, transitively, with their packages' __init__.py and their DATA.

    Derived from the imports, so that an FMU ships exactly what it runs (the UR5 plant no planar
    physics); sorted, so that the digest does not depend on the walk's order.
    """
    todo = sorted(_module_files(module.split(".")))
    seen = set()
    while todo:
        rel = todo.pop()
        if rel in seen:
            continue
        seen.add(rel)
        todo.extend(sorted(project_imports(rel) - seen))
    seen.add(VERSION_MODULE)   # the base reads it; the FMI 3.0 build rewrites it
    for rel in sorted(seen):
        seen.update(DATA.get(rel, ()))
    return tuple(sorted(seen))


def _spec(identifier, module):
    return FmuSpec(identifier, module, shipped_files(module))


SPECS = [
    _spec("Manipulator", "plant_fmu.manipulator"),
    _spec("Manipulator3", "plant_fmu.manipulator3"),
    _spec("Ur5", "plant_fmu.ur5"),
    _spec("CvSmc", "controller_fmus.cv_smc"),
    _spec("RvSmc", "controller_fmus.rv_smc"),
    _spec("CvSmc3", "controller_fmus.cv_smc3"),
    _spec("RvSmc3", "controller_fmus.rv_smc3"),
    _spec("Sfc", "controller_fmus.sfc"),
    _spec("Pid", "controller_fmus.pid"),
    _spec("Trajectory", "controller_fmus.trajectory"),
    _spec("SensorNoise", "plant_fmu.sensor_noise"),
    _spec("Encoder", "plant_fmu.encoder"),
    _spec("Encoder3", "plant_fmu.encoder"),
    _spec("Actuator", "plant_fmu.actuator"),
    _spec("Actuator3", "plant_fmu.actuator"),
    _spec("Encoder6", "plant_fmu.encoder"),
    _spec("Encoder7", "plant_fmu.encoder"),
    _spec("Actuator6", "plant_fmu.actuator"),
    _spec("Actuator7", "plant_fmu.actuator"),
    _spec("QuatSmc", "controller_fmus.quat_smc"),
    _spec("RvSmc6", "controller_fmus.rv_smc6"),
    _spec("PoseTrajectory", "controller_fmus.pose_trajectory"),
]


# The slave module pythonfmu loads. Its loader wants a line "class <Name>(Fmi2Slave):",
# and with pythonfmu 0.7.0 an FMU whose class has no __init__ of its own crashes the
# process on the second fmi2Instantiate after a fmi2FreeInstance (seen here; a test
# instantiates and frees each FMU repeatedly), so the stub defines one.
STUB = '''"""pythonfmu entry point of the {cls} FMU, build {digest} (generated by harness.fmus.build)."""
from {pkg}.{module} import {cls} as Fmi2Slave


class {cls}(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
'''

# The FMI 3.0 entry point: pythonfmu3's loader wants "class <Name>(Fmi3Slave):".
STUB3 = '''"""pythonfmu3 entry point of the {cls} FMI 3.0 FMU, build {digest} (generated by harness.fmus.build)."""
from {pkg}.{module} import {cls} as Fmi3Slave


class {cls}(Fmi3Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
'''


# An arm FMU's entry point: the class is made from the chain table the FMU ships (plant_fmu.arm_table);
# the line "class <Name>(Fmi2Slave):" is still there for pythonfmu's loader (pythonfmu3's: Fmi3Slave).
ARM_STUB = '''"""{tool} entry point of the {cls} arm FMU{version}, build {digest} (generated by harness.fmus.build)."""
from {pkg}.{module} import {factory} as _factory

{base} = _factory("{cls}")


class {cls}({base}):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
'''
ARM_TABLE = "plant_fmu/arm_chain.json"   # where an arm FMU ships its table (plant_fmu.arm_table.FILE)
ARMS_SUBDIR = "arms"
# an arm's FMUs: (identifier suffix, module, factory); the RV-SMC only where rv_smc_buildable allows
ARM_FMUS = (("", "plant_fmu.arm", "shipped_class"),
            ("QuatSmc", "controller_fmus.arm_smc", "shipped_quat_smc"),
            ("RvSmc", "controller_fmus.arm_smc", "shipped_rv_smc"))


def arm_folder(table):
    """The folder of a chain table's FMUs relative to a version's FMU folder: "arms/<Name>-<hash>"."""
    from plant_fmu import chain_table

    return "%s/%s-%s" % (ARMS_SUBDIR, table["name"], chain_table.content_hash(table))


def arm_specs(table):
    """The FmuSpecs of a chain table's arm (checked): the plant <Name>, <Name>QuatSmc and, for an arm
    of at least 6 joints, <Name>RvSmc (fewer: rv_smc_skipped says why)."""
    from plant_fmu import chain_table

    text = chain_table.dumps(table)
    folder = arm_folder(table)
    skip_rv = rv_smc_skipped(table) is not None
    return [FmuSpec(table["name"] + suffix, module, shipped_files(module), folder, text, factory)
            for suffix, module, factory in ARM_FMUS if not (suffix == "RvSmc" and skip_rv)]


def rv_smc_skipped(table):
    """None if the chain table's arm gets an RV-SMC FMU, else why not (controller_fmus.arm_smc.RV_SMC_TOO_FEW)."""
    from controller_fmus import arm_smc

    return arm_smc.rv_smc_buildable(table)


def build_arm(table, versions=FMI_VERSIONS, force=False, out=print):
    """Build a chain table's arm FMUs (arm_specs) for each FMI version in `versions`, skipping those
    already current; returns their paths (fmus/arms/<Name>-<hash>/..., fmus/fmi3/arms/...)."""
    return _build_specs(arm_specs(table), versions, force, out)


def arm_fmus(fmi="2.0"):
    """The arm FMUs built under the version's FMU folder (fmus/arms/*/*.fmu, fmus/fmi3/arms/...), sorted."""
    return sorted((fmu_dir(fmi) / ARMS_SUBDIR).glob("*/*.fmu"))


def fmu_dir(fmi="2.0"):
    """Where the FMUs of FMI version `fmi` are built and found: the FMU folder (fmus/), its fmi3/."""
    return output_root() if fmi == "2.0" else output_root() / FMI3_SUBDIR


def _check_version(fmi):
    if fmi not in FMI_VERSIONS:
        raise ValueError("FMI version %r: this project builds %s" % (fmi, ", ".join(FMI_VERSIONS)))


def version_module(fmi="2.0"):
    """The text of fmu_runtime/fmi_version.py as shipped in an FMU of version `fmi`."""
    _check_version(fmi)
    text = (ROOT / VERSION_MODULE).read_text()
    if fmi == "2.0":
        return text
    if len(_VERSION_LINE.findall(text)) != 1:
        raise ValueError('%s: expected one line FMI_VERSION = "2.0"' % VERSION_MODULE)
    return _VERSION_LINE.sub('FMI_VERSION = "%s"' % fmi, text)


def available_specs():
    """The specs whose source files exist (controllers land after the plant)."""
    return [s for s in SPECS if all((ROOT / f).is_file() for f in s.files)]


def digest(spec, fmi="2.0"):
    """Hash of everything the FMU ships: its files, its stub and the pythonfmu (pythonfmu3) version."""
    _check_version(fmi)
    if fmi == "2.0":
        import pythonfmu

        h = hashlib.sha256(("pythonfmu " + pythonfmu.__version__ + "\n").encode())
        h.update(spec.identifier.encode() + (STUB if spec.table is None else ARM_STUB).encode())
    else:
        import pythonfmu3

        h = hashlib.sha256(("pythonfmu3 " + pythonfmu3.__version__ + "\nFMI " + fmi + "\n").encode())
        h.update(spec.identifier.encode() + (STUB3 if spec.table is None else ARM_STUB).encode()
                 + version_module(fmi).encode())
    for rel in sorted(spec.files):
        h.update(rel.encode() + b"\0" + (ROOT / rel).read_bytes() + b"\0")
    if spec.table is not None:
        h.update(ARM_TABLE.encode() + b"\0" + spec.table.encode() + b"\0" + spec.factory.encode())
    return h.hexdigest()[:12]


def _infix(fmi):
    return "" if fmi == "2.0" else "fmi3_"


def private_package(spec, fmi="2.0"):
    return "_%s_%s%s" % (spec.identifier.lower(), _infix(fmi), digest(spec, fmi))


def slave_module(spec, fmi="2.0"):
    return "%s_%s%s" % (spec.identifier, _infix(fmi), digest(spec, fmi))


def built_module(path):
    """The slave module name recorded in a built FMU, or None."""
    try:
        with zipfile.ZipFile(path) as z:
            return z.read("resources/slavemodule.txt").decode().strip()
    except (OSError, KeyError, zipfile.BadZipFile):
        return None


def is_current(spec, fmi="2.0", binaries=None):
    """Whether the FMU is built from today's sources, with today's loader and wrapper (when they build)."""
    path = spec.path_for(fmi)
    if not (path.is_file() and built_module(path) == slave_module(spec, fmi)):
        return False
    return binaries is None or fmu_binary.installed(path, spec.identifier, binaries)


def _stage(spec, stage, fmi="2.0"):
    """Copy the shipped files into stage/<private package>/ and write the slave stub."""
    pkg = private_package(spec, fmi)
    (stage / pkg).mkdir()
    version = "" if fmi == "2.0" else " (FMI %s)" % fmi
    (stage / pkg / "__init__.py").write_text('"""Private copy of the project runtime, build %s%s."""\n'
                                              % (digest(spec, fmi), version))
    for rel in spec.files:
        text = version_module(fmi) if rel == VERSION_MODULE else (ROOT / rel).read_text()
        for match in _IMPORT.finditer(text):
            if match.group(2) == "import":
                raise ValueError("%s: use 'from %s... import ...', not 'import %s'"
                                 % (rel, match.group(3), match.group(3)))
        text = _IMPORT.sub(lambda m: "%sfrom %s.%s" % (m.group(1), pkg, m.group(3)), text)
        dest = stage / pkg / rel
        dest.parent.mkdir(parents=True, exist_ok=True)
        dest.write_text(text)
    stub = stage / (slave_module(spec, fmi) + ".py")
    if spec.table is not None:
        (stage / pkg / ARM_TABLE).write_text(spec.table)
        fmi2 = fmi == "2.0"
        stub.write_text(ARM_STUB.format(cls=spec.identifier, digest=digest(spec, fmi), pkg=pkg, module=spec.module,
                                        factory=spec.factory, tool="pythonfmu" if fmi2 else "pythonfmu3",
                                        version="" if fmi2 else " (FMI %s)" % fmi,
                                        base="Fmi2Slave" if fmi2 else "Fmi3Slave"))
        return stub, stage / pkg
    template = STUB if fmi == "2.0" else STUB3
    stub.write_text(template.format(cls=spec.identifier, digest=digest(spec, fmi), pkg=pkg, module=spec.module))
    return stub, stage / pkg


def build_one(spec, dest_dir=None, fmi="2.0", binaries=None):
    """Build one FMU of FMI version `fmi` into dest_dir (default fmus/, fmus/fmi3/); returns its path.

    binaries: the loader and wrapper to install (fmu_binary.prepare(fmi), the default).
    """
    _check_version(fmi)
    binaries = fmu_binary.prepare(fmi) if binaries is None else binaries
    if fmi == "2.0":
        from pythonfmu.builder import FmuBuilder
    else:
        from pythonfmu3.builder import FmuBuilder

    dest_dir = spec.path_for(fmi).parent if dest_dir is None else Path(dest_dir)
    dest_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="armfmu_") as tmp:
        stub, pkg_dir = _stage(spec, Path(tmp), fmi)
        saved_path = list(sys.path)
        try:
            out = FmuBuilder.build_FMU(stub, dest=Path(tmp) / "out", project_files=[pkg_dir])
            fmu_binary.install(out, spec.identifier, binaries)
        finally:
            sys.path[:] = saved_path
            for name in [m for m in sys.modules if m == stub.stem or m.startswith(pkg_dir.name)]:
                del sys.modules[name]
        target = dest_dir / (spec.identifier + ".fmu")
        partial = target.with_suffix(".fmu.part")
        shutil.copyfile(out, partial)
        partial.replace(target)  # atomic: an importer never sees half an FMU
    return target


def build_all(force=False, out=print, versions=("2.0",)):
    """Build every FMU whose sources changed, for each FMI version in `versions`; returns the paths.

    `python -m harness build` builds both versions (FMI_VERSIONS); the default here
    is the FMI 2.0 FMUs the harness runs.
    """
    return _build_specs(available_specs(), versions, force, out)


def _build_specs(specs, versions, force, out):
    paths = []
    for fmi in versions:
        _check_version(fmi)
        binaries = fmu_binary.prepare(fmi)
        if binaries.problem:
            out("FMI %s binaries: %s" % (fmi, binaries.problem))
        for spec in specs:
            path = spec.path_for(fmi)
            if not force and is_current(spec, fmi, binaries):
                out("up to date  %s" % shown(path, ROOT))
            else:
                if fmi == "2.0":
                    build_one(spec, binaries=binaries)
                else:
                    build_one(spec, fmi=fmi, binaries=binaries)
                out("built       %s  (build %s)" % (shown(path, ROOT), digest(spec, fmi)))
            paths.append(path)
    return paths
