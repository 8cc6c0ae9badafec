"""Export a `harness.cosim.diagram.Diagram` of FMUs as an SSP 1.0 archive, and check archives against the SSP schemas.

    python -m harness export-ssp SCENARIO OUT.ssp [--set section.key=value ...]

The archive (a zip, as SSP 1.0 specifies) holds

* `SystemStructure.ssd`: one system with a component per FMU instance
  (`type="application/x-fmu-sharedlibrary"`, `source="resources/<FMU>"`),
  its connectors, the connections, a `DefaultExperiment` (start, stop) and
  the fixed-step master as the Open Simulation Platform's annotation
  (`com.opensimulationplatform`: `osp:FixedStepAlgorithm baseStepSize`),
  the one standard way SSP 1.0 leaves for naming a master algorithm;
* for a component stepping at a multiple d of the base step
  (`harness.cosim.diagram.Component.factor`), the OSP annotation
  `osp:StepSizeHint value` = d h [s] (libcosim and Ecos read it; none at the
  base step, so a single-rate archive has none; docs/interop.md,
  "Multi-rate systems");
* `resources/<component>.ssv`: the component's start values (parameters,
  and the start values of inputs such as the plant's constant disturbance
  `tau_d1`, `tau_d2`), one parameter set named `PARAMETER_SET`, bound to the
  component by a `ParameterBinding`;
* `resources/<FMU>.fmu`: the FMUs, each once.

Connectors: every output, every parameter given a value, and the inputs
that a connection drives. An input that no connection drives is not a
connector: its value is the .ssv start value (FMPy's `fmpy.ssp` sets every
input connector from the connections at every step, 0 for an unconnected
one, which would overwrite such a start value).

Every connector's type is written out (libcosim refuses connectors without
one), a Real's with the FMU's unit, defined once in the SSD's Units from
the FMUs' unit definitions. The XML uses the prefixes ssd, ssc, ssv and osp: libcosim reads the
SSD through boost's property tree, which matches element names with their
prefixes. `validate` checks an archive's .ssd and .ssv files against the
SSP 1.0 XML schemas that FMPy ships (`fmpy/ssp/schema`), with lxml.
"""

import math
import zipfile
from pathlib import Path

from ..core.closed_loop import LoopError, check_fmu
from ..cosim.diagram import ConfigError
from ..cosim.model_info import ModelInfo, value_type

SSD_NAME = "SystemStructure.ssd"
PARAMETER_SET = "scenario"     # the name of every .ssv parameter set (Ecos applies a set by name)
OSP_ANNOTATION = "com.opensimulationplatform"
NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
}
_ZIP_DATE = (2020, 1, 1, 0, 0, 0)  # fixed member dates: the same system gives the same bytes


class SspError(ValueError):
    """The system cannot be exported (FMU missing or stale, a value of the wrong type)."""


def schema_dir():
    import fmpy

    return Path(fmpy.__file__).parent / "ssp" / "schema"


def _q(prefix, tag):
    return "{%s}%s" % (NS[prefix], tag)


# --- checks -------------------------------------------------------------------------------------

def check_fmus(system):
    """Each component's FMU exists, and a project FMU in fmus/ is built from the current sources."""
    for c in system.components:
        try:
            check_fmu(c.path)
        except LoopError as exc:
            raise SspError("component %s: %s" % (c.name, exc)) from None


def check_wiring(system):
    """The diagram's wiring and start values (harness.cosim.diagram's one check), and what an SSP cannot carry."""
    try:
        system.check()
    except ConfigError as exc:
        raise SspError(str(exc)) from None
    for con in system.connections:
        if con.noise is not None:
            raise SspError("connection %s -> %s carries harness noise, which an SSP cannot" % (con.src, con.dst))
    if system.external:
        raise SspError("inputs driven by harness signals (%s) cannot be carried by an SSP"
                       % ", ".join(system.external))


def _typed(comp, variable, value):
    """(ssv/ssc tag, XML text) of a start value for an FMU variable."""
    kind = value_type(variable)   # SSP 1.0's connector types are FMI 2.0's: a Float64 is a Real
    where = "%s.%s (%s)" % (comp, variable.name, kind)
    if kind == "Real":
        if isinstance(value, (bool, str)) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise SspError("%s: value %r is not a finite number" % (where, value))
        return "Real", repr(float(value))
    if kind == "Integer":
        if isinstance(value, bool) or not isinstance(value, int) and not (isinstance(value, float)
                                                                          and value.is_integer()):
            raise SspError("%s: value %r is not an integer" % (where, value))
        return "Integer", str(int(value))
    if kind == "Boolean":
        if not isinstance(value, (bool, int)):
            raise SspError("%s: value %r is not a Boolean" % (where, value))
        return "Boolean", "true" if value else "false"
    if kind == "String":
        if not isinstance(value, str):
            raise SspError("%s: value %r is not a string" % (where, value))
        return "String", value
    raise SspError("%s: variables of type %s are not exported" % (where, kind))


# --- writing ------------------------------------------------------------------------------------

def ssv_tree(values):
    """An ssv:ParameterSet element from [(name, tag, text)]."""
    from lxml import etree

    root = etree.Element(_q("ssv", "ParameterSet"), nsmap={"ssv": NS["ssv"], "ssc": NS["ssc"]},
                         version="1.0", name=PARAMETER_SET)
    params = etree.SubElement(root, _q("ssv", "Parameters"))
    for name, tag, text in values:
        p = etree.SubElement(params, _q("ssv", "Parameter"), name=name)
        etree.SubElement(p, _q("ssv", tag), value=text)
    return root


def build_documents(system):
    """The archive's XML documents and FMU files of a Diagram of FMUs.

    Returns (ssd element, {archive name: ssv element}, {archive name: FMU path}).
    """
    from lxml import etree

    check_wiring(system)
    fmus, models = _fmus(system)
    units = {}  # name -> the FMUs' BaseUnit, written once as an ssc:Unit
    for info in models.values():
        for u in info.md.unitDefinitions:
            if u.baseUnit is not None:
                units.setdefault(u.name, u.baseUnit)
    driven = {}
    for con in system.connections:
        driven.setdefault(con.dst.partition(".")[0], set()).add(con.dst.partition(".")[2])
    root = etree.Element(_q("ssd", "SystemStructureDescription"),
                         nsmap={k: NS[k] for k in ("ssd", "ssc", "ssv", "osp")},
                         version="1.0", name=system.name, generationTool="arm-cosim harness.interop.ssp")
    sysel = etree.SubElement(root, _q("ssd", "System"), name="system")
    elements = etree.SubElement(sysel, _q("ssd", "Elements"))
    ssvs = {}
    for c in system.components:
        ssv = _component(elements, c, models[c.name], driven.get(c.name, ()), units, system.step)
        if ssv is not None:
            ssvs["resources/%s.ssv" % c.name] = ssv
    conns = etree.SubElement(sysel, _q("ssd", "Connections")) if system.connections else None
    for con in system.connections:
        s, _, sv = con.src.partition(".")
        d, _, dv = con.dst.partition(".")
        etree.SubElement(conns, _q("ssd", "Connection"), startElement=s, startConnector=sv,
                         endElement=d, endConnector=dv)
    if units:
        _units(root, units)
    _experiment(root, system)
    return root, ssvs, fmus


def _fmus(system):
    """({archive name: FMU path}, {component: ModelInfo}), each FMU file once."""
    fmus, models = {}, {}
    for c in system.components:
        path = Path(c.path).resolve()
        member = "resources/" + path.name
        if member in fmus and fmus[member] != path:
            raise SspError("two different FMUs named %s" % path.name)
        fmus[member] = path
        models[c.name] = ModelInfo.of(path)
        if models[c.name].co_simulation is None:
            raise SspError("%s is not a co-simulation FMU" % path)
    return fmus, models


def _component(elements, c, info, driven, units, step):
    """Write component c's ssd:Component (connectors, parameter binding, step hint); its ssv:ParameterSet
    or None."""
    from lxml import etree

    comp = etree.SubElement(elements, _q("ssd", "Component"), name=c.name, type="application/x-fmu-sharedlibrary",
                            source="resources/" + Path(c.path).name, implementation="CoSimulation")
    values = [(name, *_typed(c.name, info.variables[name], value)) for name, value in c.parameters.items()]
    given = {name for name, _, _ in values}
    exposed = [v for v in info.md.modelVariables if value_type(v) in ("Real", "Integer", "Boolean", "String") and (
        v.causality == "output" or (v.causality == "input" and v.name in driven)
        or (v.causality == "parameter" and v.name in given))]
    connectors = etree.SubElement(comp, _q("ssd", "Connectors")) if exposed else None
    for v in exposed:
        el = etree.SubElement(connectors, _q("ssd", "Connector"), name=v.name, kind=v.causality)
        unit = getattr(v, "unit", None) or (v.declaredType.unit if v.declaredType else None)
        if value_type(v) == "Real" and unit in units:
            etree.SubElement(el, _q("ssc", "Real"), unit=unit)
        else:
            etree.SubElement(el, _q("ssc", value_type(v)))
    if values:
        bindings = etree.SubElement(comp, _q("ssd", "ParameterBindings"))
        etree.SubElement(bindings, _q("ssd", "ParameterBinding"), source="resources/%s.ssv" % c.name)
    if c.factor != 1:  # the schema puts a component's Annotations after its ParameterBindings
        ann = etree.SubElement(etree.SubElement(comp, _q("ssd", "Annotations")), _q("ssc", "Annotation"),
                               type=OSP_ANNOTATION)
        etree.SubElement(ann, _q("osp", "StepSizeHint"), value=repr(c.factor * float(step)))
    return ssv_tree(values) if values else None


def _units(root, units):
    """The SSD's ssd:Units: each unit once, with its SI base-unit exponents, factor and offset."""
    from lxml import etree

    units_el = etree.SubElement(root, _q("ssd", "Units"))
    for name in sorted(units):
        base = units[name]
        unit_el = etree.SubElement(units_el, _q("ssc", "Unit"), name=name)
        attrs = {k: str(getattr(base, k)) for k in ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
                 if getattr(base, k)}
        attrs.update({k: repr(float(getattr(base, k))) for k, d in (("factor", 1.0), ("offset", 0.0))
                      if float(getattr(base, k)) != d})
        etree.SubElement(unit_el, _q("ssc", "BaseUnit"), **attrs)


def _experiment(root, system):
    """The DefaultExperiment, with the fixed-step master as the Open Simulation Platform's annotation."""
    from lxml import etree

    exp = etree.SubElement(root, _q("ssd", "DefaultExperiment"), startTime=repr(float(system.start)),
                           stopTime=repr(float(system.stop)))
    ann = etree.SubElement(etree.SubElement(exp, _q("ssd", "Annotations")), _q("ssc", "Annotation"),
                           type=OSP_ANNOTATION)
    algo = etree.SubElement(ann, _q("osp", "Algorithm"))
    etree.SubElement(algo, _q("osp", "FixedStepAlgorithm"), baseStepSize=repr(float(system.step)))


def _xml(element):
    from lxml import etree

    return etree.tostring(element, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def export(system, out_path):
    """Write the SSP archive of `system` to out_path (atomically); returns its Path."""
    check_fmus(system)
    if not system.step > 0 or not system.stop > system.start:
        raise SspError("the experiment needs step > 0 and stop > start (got start %r, stop %r, step %r)"
                       % (system.start, system.stop, system.step))
    root, ssvs, fmus = build_documents(system)
    docs = {SSD_NAME: _xml(root)}
    docs.update({name: _xml(el) for name, el in ssvs.items()})
    problems = [p for name, data in docs.items() for p in _validate_document(name, data)]
    if problems:  # a bug here, not bad input: the writer must produce valid files
        raise SspError("the exported documents do not validate: %s" % "; ".join(problems[:3]))
    out = Path(out_path)
    if out.is_dir():
        raise SspError("%s is a folder; give the archive's file name (e.g. %s/system.ssp)" % (out, out))
    out.parent.mkdir(parents=True, exist_ok=True)
    partial = out.with_name("." + out.name + ".part")
    try:
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as z:
            for name, data in docs.items():
                z.writestr(zipfile.ZipInfo(name, _ZIP_DATE), data, zipfile.ZIP_DEFLATED)
            for name, path in fmus.items():
                z.writestr(zipfile.ZipInfo(name, _ZIP_DATE), path.read_bytes(), zipfile.ZIP_STORED)
        partial.replace(out)
    finally:
        if partial.exists():
            partial.unlink()
    return out


# --- reading and validation ---------------------------------------------------------------------

_SCHEMAS = {}


def _schema(file_name):
    from lxml import etree

    if file_name not in _SCHEMAS:
        _SCHEMAS[file_name] = etree.XMLSchema(file=str(schema_dir() / file_name))
    return _SCHEMAS[file_name]


def _validate_document(name, data):
    """Schema problems of one document (bytes), as 'name:line: message' strings."""
    from lxml import etree

    xsd = "SystemStructureDescription.xsd" if name.endswith(".ssd") else "SystemStructureParameterValues.xsd"
    try:
        doc = etree.fromstring(data)
    except etree.XMLSyntaxError as exc:
        return ["%s: not well-formed XML: %s" % (name, exc)]
    schema = _schema(xsd)
    if schema.validate(doc):
        return []
    return ["%s:%d: %s" % (name, e.line, e.message) for e in schema.error_log]


def validate(ssp_path):
    """Schema problems of an SSP archive's SystemStructure.ssd and every .ssv in it ([] = valid)."""
    try:
        with zipfile.ZipFile(ssp_path) as z:
            names = z.namelist()
            if SSD_NAME not in names:
                return ["%s: no %s in the archive" % (ssp_path, SSD_NAME)]
            return [p for n in names if n.endswith((".ssd", ".ssv")) for p in _validate_document(n, z.read(n))]
    except (OSError, zipfile.BadZipFile) as exc:
        return ["%s: cannot read the archive: %s" % (ssp_path, exc)]


def experiment(ssp_path):
    """(start, stop, step) of an archive's DefaultExperiment and fixed-step annotation."""
    from lxml import etree

    with zipfile.ZipFile(ssp_path) as z:
        root = etree.fromstring(z.read(SSD_NAME))
    exp = root.find("ssd:DefaultExperiment", NS)
    if exp is None:
        raise SspError("%s has no DefaultExperiment" % ssp_path)
    algo = exp.find("ssd:Annotations/ssc:Annotation[@type='%s']/osp:Algorithm/osp:FixedStepAlgorithm"
                    % OSP_ANNOTATION, NS)
    step = float(algo.get("baseStepSize")) if algo is not None else None
    return float(exp.get("startTime", 0.0)), float(exp.get("stopTime")), step


def step_hints(ssp_path):
    """{component: its communication step [s]} of the components with an OSP StepSizeHint."""
    from lxml import etree

    with zipfile.ZipFile(ssp_path) as z:
        root = etree.fromstring(z.read(SSD_NAME))
    out = {}
    for comp in root.findall("ssd:System/ssd:Elements/ssd:Component", NS):
        hint = comp.find("ssd:Annotations/ssc:Annotation[@type='%s']/osp:StepSizeHint" % OSP_ANNOTATION, NS)
        if hint is not None:
            out[comp.get("name")] = float(hint.get("value"))
    return out
