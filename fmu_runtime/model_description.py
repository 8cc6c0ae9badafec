"""The model description every FMU of this project ships: pythonfmu's XML, completed.

pythonfmu (FMI 2.0) and pythonfmu3 (FMI 3.0) write the variables, their
types, causalities, descriptions and starts. This module adds what a tool
vendor expects of a model description, in either version's elements: author,
version, license; FMU-state capabilities; units with their SI base units;
`min` of physical parameters; the allowed values of String parameters and
the time exponents of gains (tool annotations, see `tool_annotation`);
Outputs (no direct feedthrough: every output is set by doStep, or in
initialization) and InitialUnknowns with their dependencies.

One walk over the variables (`complete`) with a small emitter per FMI
version for what the standards spell differently: ScalarVariable elements
referenced by 1-based index and <Tool name=...> annotations in 2.0, typed
elements referenced by value reference and <Annotation type=...> in 3.0.
"""

from xml.etree.ElementTree import Element, SubElement

from .fmi_version import FMI_VERSION

__all__ = ["ANNOTATION_TOOL", "PROJECT", "Declarations", "base_unit", "complete", "tool_annotation"]

ANNOTATION_TOOL = "arm-cosim"  # the tool's name on this project's annotations in modelDescription.xml

# Model-level attributes of every modelDescription.xml (tests/runtime/test_model_description.py
# checks the version against pyproject.toml).
PROJECT = {
    "author": "arm-cosim developers",
    "version": "0.1.0",
    "license": "MIT",
    "copyright": "Copyright (c) 2026 arm-cosim developers",
}

# SI decomposition of the unit atoms used here (FMI 2.0 BaseUnit exponents).
_ATOMS = {"kg": {"kg": 1}, "m": {"m": 1}, "s": {"s": 1}, "rad": {"rad": 1},
          "N": {"kg": 1, "m": 1, "s": -2}, "Hz": {"s": -1}}


def base_unit(unit):
    """SI exponents of a unit string such as "N.m.s/rad" or "rad/(m.s2)"."""
    num, _, den = unit.partition("/")
    exps = {}
    for sign, part in ((1, num), (-1, den.strip("()"))):
        for token in filter(None, part.split(".")):
            if token == "1":
                continue
            atom = token.rstrip("0123456789")
            power = int(token[len(atom):] or 1)
            for base, e in _ATOMS[atom].items():
                exps[base] = exps.get(base, 0) + sign * power * e
    return {k: v for k, v in exps.items() if v}


class Declarations:
    """What a slave declares beyond pythonfmu's variables, by variable name.

    units (unit strings), minimums (physical lower bounds), choices (the
    allowed values of String parameters), time_exponents (gains: n such that
    the gain scales by a^n for a loop run a times faster), initial_deps (an
    output's initial value depends on these names; default: every input and
    parameter).
    """

    __slots__ = ("units", "minimums", "choices", "time_exponents", "initial_deps")

    def __init__(self):
        self.units, self.minimums, self.choices, self.time_exponents, self.initial_deps = {}, {}, {}, {}, {}


class _Fmi2:
    """FMI 2.0: ScalarVariable elements, referenced by 1-based index (fmi2ModelDescription.xsd)."""

    capabilities = (("canGetAndSetFMUstate", "true"), ("canSerializeFMUstate", "true"))
    tool = ("Tool", "name")

    @staticmethod
    def variables(root):
        """(reference, element, the element carrying unit and min or None) of each variable."""
        return ((i, node, node.find("Real")) for i, node in enumerate(root.iter("ScalarVariable"), start=1))

    @staticmethod
    def integer(node):
        """The element carrying an Integer variable's min, or None."""
        return node.find("Integer")

    @staticmethod
    def annotate(node, annotations):
        node.append(annotations)  # fmi2ScalarVariable: Annotations after the type element

    @staticmethod
    def structure(structure, outputs, initial):
        if outputs:
            node = SubElement(structure, "Outputs")
            for ref in outputs:
                SubElement(node, "Unknown", index=str(ref), dependencies="")
            node = SubElement(structure, "InitialUnknowns")
            for ref, deps in initial:
                SubElement(node, "Unknown", index=str(ref), dependencies=deps)


class _Fmi3:
    """FMI 3.0: typed variable elements, referenced by value reference (fmi3ModelDescription.xsd)."""

    # pythonfmu3 0.3.4 writes another option's value (false) for the last one; our FMUs take any step
    capabilities = (("canGetAndSetFMUState", "true"), ("canSerializeFMUState", "true"),
                    ("canHandleVariableCommunicationStepSize", "true"))
    tool = ("Annotation", "type")

    @staticmethod
    def variables(root):
        return ((int(node.get("valueReference")), node, node if node.tag == "Float64" else None)
                for node in root.find("ModelVariables"))

    @staticmethod
    def integer(node):
        return node if node.tag == "Int32" else None

    @staticmethod
    def annotate(node, annotations):
        node.insert(0, annotations)  # fmi3AbstractVariable: Annotations come first, before Dimension or Start

    @staticmethod
    def structure(structure, outputs, initial):
        for ref in outputs:
            SubElement(structure, "Output", valueReference=str(ref), dependencies="")
        for ref, deps in initial:
            SubElement(structure, "InitialUnknown", valueReference=str(ref), dependencies=deps)


_EMITTERS = {"2.0": _Fmi2, "3.0": _Fmi3}


def complete(root, declared, fmi_version=FMI_VERSION):
    """Complete pythonfmu's (pythonfmu3's) model description `root` with Declarations `declared`; returns root."""
    emit = _EMITTERS[fmi_version]
    for key, value in PROJECT.items():
        root.set(key, value)
    cosim = root.find("CoSimulation")
    for key, value in emit.capabilities:
        cosim.set(key, value)
    refs, known, outputs = {}, [], []
    for ref, node, typed in emit.variables(root):
        name = node.get("name")
        refs[name] = ref
        causality = node.get("causality")
        if causality in ("input", "parameter"):
            known.append(name)
        elif causality == "output":
            outputs.append(name)
        if typed is not None and name in declared.units:
            typed.set("unit", declared.units[name])
        if name in declared.minimums:
            _set_minimum(typed, emit.integer(node), declared.minimums[name])
        if name in declared.choices or name in declared.time_exponents:
            emit.annotate(node, tool_annotation(declared.choices.get(name), declared.time_exponents.get(name),
                                                fmi_version))
    _unit_definitions(root, cosim, declared.units)
    structure = root.find("ModelStructure")
    for old in list(structure):
        structure.remove(old)
    initial = [(refs[name], " ".join(str(r) for r in sorted(refs[d] for d in declared.initial_deps.get(name, known))))
               for name in outputs]
    emit.structure(structure, [refs[name] for name in outputs], initial)
    return root


def _set_minimum(real, integer, minimum):
    """Write `min` on a Real (Float64) as a float, on an Integer (Int32) as an integer."""
    if real is not None:
        real.set("min", repr(float(minimum)))
    elif integer is not None:
        integer.set("min", str(int(minimum)))


def _unit_definitions(root, cosim, units):
    """<UnitDefinitions> of every unit used, with its SI BaseUnit, right after CoSimulation."""
    if units:
        defs = Element("UnitDefinitions")
        for unit in sorted(set(units.values())):
            node = SubElement(defs, "Unit", name=unit)
            SubElement(node, "BaseUnit", {k: str(v) for k, v in sorted(base_unit(unit).items())})
        root.insert(list(root).index(cosim) + 1, defs)


def tool_annotation(choices=None, time_exponent=None, fmi_version=FMI_VERSION):
    """The <Annotations> element of a variable: its allowed String values, its time exponent.

    FMI has no enumeration of String values and no notion of a gain's
    time scaling, but lets a variable carry tool annotations; other tools
    ignore them. So an importer can refuse an unknown choice before
    instantiating, and scale a controller's gains to make its loop a times
    faster (gain * a^exponent). FMI 2.0 (fmi2ScalarVariable.xsd, `Annotations`
    of type fmi2Annotation, after the type element of a ScalarVariable):

        <Annotations><Tool name="arm-cosim">
            <Choices><Item value="simplified"/><Item value="equivalent"/></Choices>
            <TimeScaling exponent="2"/>
        </Tool></Annotations>

    FMI 3.0 (fmi3Annotation.xsd, the first child of the variable's element):
    the same content in <Annotations><Annotation type="arm-cosim">...</Annotation></Annotations>.
    """
    tag, key = _EMITTERS[fmi_version].tool
    node = Element("Annotations")
    tool = SubElement(node, tag, {key: ANNOTATION_TOOL})
    if choices is not None:
        listing = SubElement(tool, "Choices")
        for value in choices:
            SubElement(listing, "Item", value=value)
    if time_exponent is not None:
        SubElement(tool, "TimeScaling", exponent=str(int(time_exponent)))
    return node
