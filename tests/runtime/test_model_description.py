"""The model descriptions (fmu_runtime/model_description.py's writing) of every FMU, both versions.

FMI 2.0: FMPy's validation; model-level attributes; a unit on every Real with its SI
base units; descriptions, variabilities and physical minima; Outputs and
InitialUnknowns with their dependencies. FMI 3.0: the same content as the FMI 2.0
FMU's (variables, types, descriptions, starts, units, min, tool annotations,
ModelStructure, model-level attributes) in FMI 3.0's elements. The 3-link plant:
its variables, and their agreement with the 2-link plant's.
"""

import re
import tomllib
import xml.etree.ElementTree as ET
import zipfile

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from harness.fmus import build
from support import chain_tables

# every FMU of the project, and the arm FMUs of the test tables (arms/<Name>-<hash>/<Identifier>)
ALL = [s.identifier for s in build.SPECS] + chain_tables.arm_names()
CONTROLLERS = ("CvSmc", "RvSmc", "Sfc", "Pid")
TYPE3 = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String"}

# SI exponents of every unit the FMUs use, written out by hand (independent of model_description.base_unit).
SI = {
    "kg": {"kg": 1}, "m": {"m": 1}, "s": {"s": 1}, "rad": {"rad": 1},
    "N": {"kg": 1, "m": 1, "s": -2}, "N.m": {"kg": 1, "m": 2, "s": -2},
    "N.m.s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1},
    "m/s": {"m": 1, "s": -1}, "m/s2": {"m": 1, "s": -2}, "rad/s": {"rad": 1, "s": -1},
    "1/s": {"s": -1}, "1/s2": {"s": -2}, "1/s3": {"s": -3},
    "rad.s": {"rad": 1, "s": 1}, "m.s": {"m": 1, "s": 1}, "m2": {"m": 2},
    "rad/(m.s2)": {"rad": 1, "m": -1, "s": -2}, "rad/(m.s3)": {"rad": 1, "m": -1, "s": -3},
    "Hz": {"s": -1}, "N.m/s": {"kg": 1, "m": 2, "s": -3}, "1": {},
    "rad/s2": {"rad": 1, "s": -2},
}
POSITIVE = {"Manipulator": ("m1", "m2", "l1", "l2", "max_step"),
            "Manipulator3": ("m1", "m2", "m3", "l1", "l2", "l3", "max_step"),
            "Ur5": ("max_step",),
            **{c: ("m1", "m2", "l1", "l2") for c in CONTROLLERS},
            "Trajectory": ("period",)}


def _root(directory, ident):
    with zipfile.ZipFile(directory / (ident + ".fmu")) as z:
        return ET.fromstring(z.read("modelDescription.xml"))


def _variables(root):
    """The ScalarVariable elements of an FMI 2.0 model description, in order."""
    return root.find("ModelVariables").findall("ScalarVariable")


def _vars2(root):
    return {v.get("name"): v for v in _variables(root)}


def _vars3(root):
    return {v.get("name"): v for v in root.find("ModelVariables")}


def _md(directory, ident):
    return read_model_description(str(directory / (ident + ".fmu")))


# --- FMI 2.0 ------------------------------------------------------------------------------

@pytest.mark.parametrize("ident", ALL)
def test_fmpy_validation_finds_no_problem(fmu_dir, ident):
    assert validate_fmu(str(fmu_dir / (ident + ".fmu"))) == []


@pytest.mark.parametrize("ident", ALL)
def test_model_level_attributes(fmu_dir, ident):
    root = _root(fmu_dir, ident)
    with open(build.ROOT / "pyproject.toml", "rb") as f:
        version = tomllib.load(f)["project"]["version"]
    assert root.get("version") == version
    for key in ("author", "license", "copyright", "description", "generationTool"):
        assert root.get(key), key
    assert len(root.get("description")) > 60  # says what the model is, not just its name
    de = root.find("DefaultExperiment")
    assert float(de.get("stepSize")) > 0 and float(de.get("stopTime")) > float(de.get("startTime"))
    cs = root.find("CoSimulation")
    assert cs.get("canGetAndSetFMUstate") == "true" and cs.get("canSerializeFMUstate") == "true"


@pytest.mark.parametrize("ident", ALL)
def test_units_on_every_real_with_si_base_units(fmu_dir, ident):
    root = _root(fmu_dir, ident)
    units = {u.get("name"): u for u in root.find("UnitDefinitions").findall("Unit")}
    for v in _variables(root):
        real = v.find("Real")
        if real is None:
            continue
        unit = real.get("unit")
        assert unit, "%s.%s has no unit" % (ident, v.get("name"))
        base = units[unit].find("BaseUnit")
        got = {k: int(x) for k, x in base.attrib.items() if k not in ("factor", "offset")}
        assert got == SI[unit], unit


@pytest.mark.parametrize("ident", ALL)
def test_descriptions_variabilities_and_physical_minimum(fmu_dir, ident):
    for v in _variables(_root(fmu_dir, ident)):
        name = v.get("name")
        assert v.get("description") and len(v.get("description")) > 5, name
        if v.get("causality") == "parameter":
            assert v.get("variability") in ("fixed", "tunable"), name
        typed = v[0]
        if name in POSITIVE.get(ident, ()):
            assert typed.get("min") == "0.0", name  # inclusive; validate refuses exactly 0
            assert float(typed.get("start")) > 0.0
        if typed.get("min") is not None:
            assert float(typed.get("start")) >= float(typed.get("min"))


@pytest.mark.parametrize("ident", ALL)
def test_model_structure_is_consistent(fmu_dir, ident):
    root = _root(fmu_dir, ident)
    variables = _variables(root)
    outputs = [i for i, v in enumerate(variables, 1) if v.get("causality") == "output"]
    knowns = {i for i, v in enumerate(variables, 1) if v.get("causality") in ("input", "parameter")}
    structure = root.find("ModelStructure")
    listed = structure.find("Outputs").findall("Unknown")
    assert [int(u.get("index")) for u in listed] == outputs
    assert all(u.get("dependencies") == "" for u in listed)  # no direct feedthrough in doStep
    initial = structure.find("InitialUnknowns").findall("Unknown")
    assert [int(u.get("index")) for u in initial] == outputs
    for u in initial:
        deps = [int(i) for i in u.get("dependencies").split()]
        assert deps == sorted(set(deps)) and set(deps) <= knowns
    if ident == "Manipulator":
        names = {i: v.get("name") for i, v in enumerate(variables, 1)}
        by_output = {names[int(u.get("index"))]: {names[int(i)] for i in u.get("dependencies").split()}
                     for u in initial}
        assert by_output["x"] == by_output["y"] == {"l1", "l2", "theta1_0", "theta2_0"}
        assert by_output["omega2"] == {"omega2_0"}


# --- FMI 3.0: what FMI 2.0 says, in FMI 3.0's elements ---------------------------------------

@pytest.mark.parametrize("ident", ALL)
def test_fmpy_validation_finds_no_problem_in_fmi3(fmu3_dir, ident):
    assert validate_fmu(str(fmu3_dir / (ident + ".fmu"))) == []


@pytest.mark.parametrize("ident", ALL)
def test_model_level_attributes_are_the_fmi2_fmus(fmu_dir, fmu3_dir, ident):
    r2, r3 = _root(fmu_dir, ident), _root(fmu3_dir, ident)
    assert r2.get("fmiVersion") == "2.0" and r3.get("fmiVersion") == "3.0"
    assert r3.get("generationTool").startswith("PythonFMU3 ")
    assert r3.get("instantiationToken")
    with open(build.ROOT / "pyproject.toml", "rb") as f:
        assert r3.get("version") == tomllib.load(f)["project"]["version"]
    for key in ("description", "author", "version", "license", "copyright", "modelName"):
        assert r3.get(key) and r3.get(key) == r2.get(key), key
    assert r3.find("DefaultExperiment").attrib == r2.find("DefaultExperiment").attrib
    cs = r3.find("CoSimulation")
    assert cs.get("modelIdentifier") == ident.rsplit("/", 1)[-1]     # an arm FMU's name has its folder
    for key in ("canGetAndSetFMUState", "canSerializeFMUState", "canHandleVariableCommunicationStepSize",
                "needsExecutionTool"):
        assert cs.get(key) == "true", key
    assert cs.get("canGetAndSetFMUstate") is None   # FMI 2.0's spelling


@pytest.mark.parametrize("ident", ALL)
def test_variables_are_the_fmi2_fmus_variables(fmu_dir, fmu3_dir, ident):
    v2, v3 = _vars2(_root(fmu_dir, ident)), _vars3(_root(fmu3_dir, ident))
    assert list(v3) == ["time"] + list(v2)     # the independent variable first, then the same order
    for name, sv in v2.items():
        typed, node = sv[0], v3[name]
        assert node.tag == TYPE3[typed.tag], name
        for key in ("causality", "variability", "initial", "description"):
            assert node.get(key) == sv.get(key), (name, key)
        # value references: those of FMI 2.0 plus one (time is 0)
        assert int(node.get("valueReference")) == int(sv.get("valueReference")) + 1, name
        if typed.tag == "String":
            starts = node.findall("Start")
            assert [s.get("value") for s in starts] == ([typed.get("start")] if typed.get("start") is not None else [])
        else:
            assert node.get("start") == typed.get("start"), name
        for key in ("unit", "min"):
            assert node.get(key) == typed.get(key), (name, key)


@pytest.mark.parametrize("ident", ALL)
def test_time_is_the_one_independent_variable(fmu3_dir, ident):
    md = _md(fmu3_dir, ident)
    independent = [v for v in md.modelVariables if v.causality == "independent"]
    assert len(independent) == 1
    (t,) = independent
    assert (t.name, t.valueReference, t.type, t.variability, t.unit, t.start) == (
        "time", 0, "Float64", "continuous", "s", None)


@pytest.mark.parametrize("ident", ALL)
def test_units_on_every_float64_as_in_fmi2_with_si_base_units(fmu_dir, fmu3_dir, ident):
    md2, md3 = _md(fmu_dir, ident), _md(fmu3_dir, ident)
    units2 = {v.name: v.unit for v in md2.modelVariables if v.type == "Real"}
    floats = [v for v in md3.modelVariables if v.type == "Float64" and v.causality != "independent"]
    assert {v.name for v in floats} == set(units2)
    for v in floats:
        assert v.causality in ("input", "output", "parameter")
        assert v.unit and v.unit == units2[v.name], v.name        # every Real has one in 2.0

    def base(md):
        out = {}
        for u in md.unitDefinitions:
            b = u.baseUnit
            out[u.name] = {k: getattr(b, k) for k in ("kg", "m", "s", "A", "K", "mol", "cd", "rad",
                                                     "factor", "offset")}
        return out

    b2, b3 = base(md2), base(md3)
    assert {u: b3[u] for u in b2} == b2
    assert set(b3) - set(b2) <= {"s"}                       # time's, if no other variable has it
    assert set(b3) == {v.unit for v in floats} | {"s"}


@pytest.mark.parametrize("ident", ALL)
def test_descriptions_and_min_as_in_fmi2(fmu_dir, fmu3_dir, ident):
    md2 = {v.name: v for v in _md(fmu_dir, ident).modelVariables}
    for v in _md(fmu3_dir, ident).modelVariables:
        assert v.description and len(v.description) > 5, v.name
        if v.name != "time":
            assert v.description == md2[v.name].description
            assert v.min == md2[v.name].min, v.name
            if v.min is not None:
                assert float(v.start) >= float(v.min)


def _annotation(node, tag, key):
    """The content of this project's tool annotation of a variable, or None."""
    annotations = node.find("Annotations")
    if annotations is None:
        return None
    (tool,) = [a for a in annotations if a.tag == tag and a.get(key) == "arm-cosim"]
    return [(c.tag, dict(c.attrib), [(g.tag, dict(g.attrib)) for g in c]) for c in tool]


@pytest.mark.parametrize("ident", ALL)
def test_tool_annotations_as_in_fmi2_in_fmi3s_place(fmu_dir, fmu3_dir, ident):
    v2, v3 = _vars2(_root(fmu_dir, ident)), _vars3(_root(fmu3_dir, ident))
    seen = 0
    for name, sv in v2.items():
        expected = _annotation(sv, "Tool", "name")
        got = _annotation(v3[name], "Annotation", "type")
        assert got == expected, name
        if got is not None:
            seen += 1
            assert v3[name][0].tag == "Annotations"   # fmi3AbstractVariable: the first child
    if ident in CONTROLLERS + ("CvSmc3", "RvSmc3", "Trajectory"):
        assert seen  # gains' TimeScaling, String Choices


@pytest.mark.parametrize("ident", ALL)
def test_model_structure_as_in_fmi2(fmu_dir, fmu3_dir, ident):
    root = _root(fmu3_dir, ident)
    structure = root.find("ModelStructure")
    vr = {v.get("name"): v.get("valueReference") for v in root.find("ModelVariables")}
    outputs = [n for n, v in _vars3(root).items() if v.get("causality") == "output"]
    assert [u.tag for u in structure] == ["Output"] * len(outputs) + ["InitialUnknown"] * len(outputs)
    assert [u.get("valueReference") for u in structure.findall("Output")] == [vr[n] for n in outputs]
    assert all(u.get("dependencies") == "" for u in structure.findall("Output"))   # no direct feedthrough
    initial = structure.findall("InitialUnknown")
    assert [u.get("valueReference") for u in initial] == [vr[n] for n in outputs]
    for u in initial:
        deps = [int(i) for i in u.get("dependencies").split()]
        assert deps == sorted(set(deps))

    def by_name(md):
        return {u.variable.name: sorted(d.name for d in u.dependencies) for u in md.initialUnknowns}

    md2, md3 = _md(fmu_dir, ident), _md(fmu3_dir, ident)
    assert [u.variable.name for u in md3.outputs] == [u.variable.name for u in md2.outputs] == outputs
    assert by_name(md3) == by_name(md2)
    if ident == "Manipulator":
        assert by_name(md3)["x"] == ["l1", "l2", "theta1_0", "theta2_0"]


# --- the 3-link plant ---------------------------------------------------------------------

JOINTS = (1, 2, 3)
MASSES, LENGTHS = (1.5, 1.0, 1.0), (0.1, 0.1, 0.1)    # the 3-link arm's defaults
STATE = ("theta1", "theta2", "theta3", "omega1", "omega2", "omega3")
OUTPUTS = STATE + ("x", "y")
TAUS = ("tau1", "tau2", "tau3", "tau_d1", "tau_d2", "tau_d3")


def test_model_description_lists_the_variables_with_units_descriptions_and_minima(fmu_dir):
    root = _root(fmu_dir, "Manipulator3")
    variables = _variables(root)
    by_name = {v.get("name"): v for v in variables}
    params = (["m%d" % i for i in JOINTS] + ["l%d" % i for i in JOINTS] + ["g"] + ["b%d" % i for i in JOINTS]
              + ["theta%d_0" % i for i in JOINTS] + ["omega%d_0" % i for i in JOINTS] + ["max_step"])
    assert [v.get("name") for v in variables] == params + list(TAUS) + list(OUTPUTS)
    for v in variables:
        name, real = v.get("name"), v.find("Real")
        assert real is not None and real.get("unit"), name            # a unit on every Real
        assert v.get("description") and len(v.get("description")) > 5, name
        causality = {"input": TAUS, "output": OUTPUTS}
        expected = next((c for c, names in causality.items() if name in names), "parameter")
        assert v.get("causality") == expected, name
        if expected == "parameter":
            assert v.get("variability") == ("tunable" if name == "max_step" else "fixed"), name
    minimum = [n for n in params if re.fullmatch(r"[mlb][123]|max_step", n)]
    assert len(minimum) == 10
    for name in params:
        real = by_name[name].find("Real")
        assert real.get("min") == ("0.0" if name in minimum else None), name
    starts = {n: float(by_name[n].find("Real").get("start")) for n in params}
    assert [starts["m%d" % i] for i in JOINTS] == list(MASSES)
    assert [starts["l%d" % i] for i in JOINTS] == list(LENGTHS)
    assert starts["g"] == 9.81 and starts["max_step"] == 1e-4
    assert "3-link" in root.get("description")


def test_units_and_descriptions_are_the_two_link_plants(fmu_dir):
    """Every 2-link variable has its 3-link namesake with the same unit, description, min,
    causality and variability; joint 3's variables read as joint 2's, one link further on."""
    three = _variables(_root(fmu_dir, "Manipulator3"))
    two = _variables(_root(fmu_dir, "Manipulator"))
    three = {v.get("name"): v for v in three}
    two = {v.get("name"): v for v in two}

    def signature(v):
        real = v.find("Real")
        return (v.get("description"), real.get("unit"), real.get("min"), v.get("causality"),
                v.get("variability"))

    for name, v in two.items():
        assert signature(three[name])[1:] == signature(v)[1:], name
        assert signature(three[name])[0] == signature(v)[0], name
    for name in three:
        if name in two:
            continue
        twin = name.replace("3", "2")
        assert twin in two, name
        text2, text3 = two[twin].get("description"), three[name].get("description")
        assert text3 == text2.replace("2", "3").replace("link 1", "link 2"), (name, text3)
        assert signature(three[name])[1:] == signature(two[twin])[1:], name


def test_initial_unknowns_dependencies(fmu_dir):
    root = _root(fmu_dir, "Manipulator3")
    variables = _variables(root)
    names = {i: v.get("name") for i, v in enumerate(variables, 1)}
    structure = root.find("ModelStructure")
    outputs = [names[int(u.get("index"))] for u in structure.find("Outputs").findall("Unknown")]
    assert outputs == list(OUTPUTS)
    assert all(u.get("dependencies") == "" for u in structure.find("Outputs").findall("Unknown"))
    deps = {names[int(u.get("index"))]: {names[int(i)] for i in u.get("dependencies").split()}
            for u in structure.find("InitialUnknowns").findall("Unknown")}
    assert list(deps) == list(OUTPUTS)
    tcp_deps = {"l1", "l2", "l3", "theta1_0", "theta2_0", "theta3_0"}
    assert deps["x"] == deps["y"] == tcp_deps
    for i in JOINTS:
        assert deps["theta%d" % i] == {"theta%d_0" % i}
        assert deps["omega%d" % i] == {"omega%d_0" % i}
