"""What an FMU's model description says, read once per FMU file per process.

`ModelInfo.of(path)` parses an FMU's modelDescription.xml with FMPy, and the
project's own annotations beside it, the first time a file version is asked
for (a rebuilt FMU is read again); the scenario checks, the instances of
harness.cosim.fmi, the diagram's wiring check and SSP export all share that
one reading. Shared: do not modify what it returns.

The project's annotations (a ScalarVariable's
<Annotations><Tool name="arm-cosim">, written by fmu_runtime.model_description)
carry what FMI has no attribute for: the allowed values of a String parameter
(<Choices><Item value=.../>) and a gain's time exponent (<TimeScaling exponent="n"/>).
"""

import dataclasses
import functools
import zipfile
from pathlib import Path
from xml.etree import ElementTree

from fmu_runtime.model_description import ANNOTATION_TOOL  # the annotations' one home: the format's writer

from .kinds import TEXT, Choice, Kind, as_toml, is_integer, is_number, key_problem

INT32 = (-2 ** 31, 2 ** 31 - 1)  # fmi2Integer is a C int

# The value types of FMI 3.0 by the FMI 2.0 names the harness uses (what a variable holds, for messages
# and wiring): a Float64 is a Real, an Int32 an Integer.
VALUE_TYPES = {"Float64": "Real", "Float32": "Real", "Int32": "Integer", "Int64": "Integer",
               "Int16": "Integer", "Int8": "Integer", "UInt32": "Integer", "UInt64": "Integer",
               "UInt16": "Integer", "UInt8": "Integer"}


def value_type(variable):
    """A model variable's type by its FMI 2.0 name: Real, Integer, Enumeration, Boolean or String."""
    return VALUE_TYPES.get(variable.type, variable.type)


class ModelError(ValueError):
    """The file is not an FMU this harness can run (no model description, not co-simulation)."""


@dataclasses.dataclass(frozen=True)
class Parameter:
    """A parameter as an FMU's model description declares it."""

    name: str
    type: str            # Real, Integer, Enumeration, Boolean, String
    fmu: str             # the FMU's file name, for messages
    start: object = None   # the start value, typed (None if the FMU gives none)
    minimum: float = None
    maximum: float = None
    choices: tuple = None  # allowed String values, from the FMU's annotation
    time_exponent: int = None  # a gain's n: it scales by a^n for a loop a times faster (annotation)
    variability: str = None    # fixed or tunable

    def declaration(self):
        """How the FMU declares it, for messages: 'CvSmc.fmu: Real, min = 0'."""
        parts = [self.type]
        if self.minimum is not None:
            parts.append("min = %s" % as_toml(self.minimum))
        if self.maximum is not None:
            parts.append("max = %s" % as_toml(self.maximum))
        return "%s: %s" % (self.fmu, ", ".join(parts))

    def kind(self):
        """The Kind (or Choice) of this parameter's values."""
        if self.type == "String":
            return Choice(self.choices) if self.choices is not None else TEXT
        if self.type == "Boolean":
            return Kind("true or false", lambda v: isinstance(v, bool))
        lo, hi = self.minimum, self.maximum
        if self.type == "Real":
            return Kind("a finite number" + _bounds(lo, hi),
                        lambda v: is_number(v) and (lo is None or v >= lo) and (hi is None or v <= hi))
        lo = INT32[0] if lo is None else max(lo, INT32[0])
        hi = INT32[1] if hi is None else min(hi, INT32[1])
        return Kind("an integer" + _bounds(lo, hi), lambda v: is_integer(v) and lo <= v <= hi)

    def problem(self, section, value):
        """The refusal of value for this parameter, or None."""
        return key_problem(section, self.name, value, self.kind(), " (%s)" % self.declaration())


def _bounds(lo, hi):
    if lo is not None and hi is not None:
        return " in [%s, %s]" % (as_toml(lo), as_toml(hi))
    if lo is not None:
        return " >= %s" % as_toml(lo)
    if hi is not None:
        return " <= %s" % as_toml(hi)
    return ""


def _start(variable):
    """A variable's start value as its type's Python value, or None."""
    text = variable.start
    if text is None:
        return None
    kind = value_type(variable)
    if kind == "Real":
        return float(text)
    if kind == "Boolean":
        return text in (True, "true", "1")
    if kind in ("Integer", "Enumeration"):
        return int(text)
    return str(text)


def _bound(variable, attribute):
    """A variable's min or max as a number (its own, else its declared type's), or None."""
    text = getattr(variable, attribute, None)
    if text is None and variable.declaredType is not None:
        text = getattr(variable.declaredType, attribute, None)
    if text is None:
        return None
    return int(text) if value_type(variable) in ("Integer", "Enumeration") else float(text)


def _annotations(root):
    """{variable name: {"choices": (...), "time_exponent": n}} from the project's annotations of a
    parsed modelDescription.xml (fmpy does not read them)."""
    out = {}
    # FMI 2.0: ScalarVariable/Annotations/Tool[@name]; FMI 3.0: <Float64 ...>/Annotations/Annotation[@type]
    model_variables = root.find("ModelVariables")
    variables = root.iter("ScalarVariable") if root.get("fmiVersion", "").startswith("2") else \
        (list(model_variables) if model_variables is not None else [])
    for variable in variables:
        tools = [t for t in variable.findall("Annotations/Tool") if t.get("name") == ANNOTATION_TOOL]
        tools += [t for t in variable.findall("Annotations/Annotation") if t.get("type") == ANNOTATION_TOOL]
        for tool in tools:
            entry = out.setdefault(variable.get("name"), {})
            listing = tool.find("Choices")
            if listing is not None:
                entry["choices"] = tuple(item.get("value") for item in listing.findall("Item"))
            scaling = tool.find("TimeScaling")
            if scaling is not None:
                entry["time_exponent"] = int(scaling.get("exponent"))
    return out


class ModelInfo:
    """One FMU file's model description: FMPy's reading (`md`), its variables by name, its parameters
    typed (`parameters`: {name: Parameter}), its FMI version (2 or 3)."""

    def __init__(self, path):
        from fmpy import read_model_description

        self.path = Path(path)
        try:
            with zipfile.ZipFile(self.path) as archive:
                root = ElementTree.fromstring(archive.read("modelDescription.xml"))
            self.md = read_model_description(str(self.path))
        except (OSError, KeyError, zipfile.BadZipFile, ElementTree.ParseError) as exc:
            raise ModelError("%s is not an FMU with a readable modelDescription.xml: %s" % (self.path, exc)) from None
        self.version = 3 if str(self.md.fmiVersion).startswith("3") else 2
        self.variables = {v.name: v for v in self.md.modelVariables}
        notes = _annotations(root)
        self.parameters = {}
        for v in self.md.modelVariables:
            if v.causality == "parameter":
                note = notes.get(v.name, {})
                self.parameters[v.name] = Parameter(
                    v.name, value_type(v), self.path.name, _start(v), _bound(v, "min"), _bound(v, "max"),
                    note.get("choices"), note.get("time_exponent"), v.variability)

    @staticmethod
    def of(path):
        """The ModelInfo of an FMU file, read once per file version (path, mtime, size) per process."""
        path = Path(path).resolve()
        stat = path.stat()
        return _read(str(path), stat.st_mtime_ns, stat.st_size)

    @property
    def co_simulation(self):
        """The co-simulation interface, or None for a model-exchange-only FMU."""
        return self.md.coSimulation

    def named(self, causality, kind=None):
        """Names of the variables of a causality (and value type, e.g. "Real"), in model-description order."""
        return [v.name for v in self.md.modelVariables
                if v.causality == causality and (kind is None or value_type(v) == kind)]

    def torques(self, causality):
        """The joint torques tau1, tau2, ... of a causality (input: a plant, output: a controller)."""
        return tuple(n for n in self.named(causality, "Real") if n[:3] == "tau" and n[3:].isdigit())


@functools.lru_cache(maxsize=64)
def _read(path, _mtime, _size):
    return ModelInfo(path)


def parameters(fmu_path):
    """{name: Parameter} of an FMU file's parameters (ModelInfo.of(fmu_path).parameters)."""
    return ModelInfo.of(fmu_path).parameters


__all__ = ["ANNOTATION_TOOL", "ModelError", "ModelInfo", "Parameter", "parameters", "value_type", "VALUE_TYPES"]
