"""Loading and checking SSP 1.0 system structures (`.ssp` archives or SSD folders).

The loader turns a `SystemStructure.ssd` and its `.ssv` parameter sets into a plain
:class:`SystemStructure`: components with their FMU paths and connectors, flat connections with
their linear transformation (unit conversion included), resolved parameter values and the
experiment (start, stop, step).  It validates every document against the SSP 1.0.1 XML schemas
that FMPy ships, and reports every problem as one :class:`SSPError` line naming the file, the
element and what is wrong.

Parameter precedence follows the standard (SSD schema, ``TParameterBindings``): within one
``ParameterBindings`` element, later bindings override earlier ones; bindings on the system
override bindings on a component.  A binding's ``prefix`` is prepended to every name of its
parameter source (so a component's parameter set can be bound at system level with
``prefix="component."``).  One deliberate difference: a parameter name that matches no
variable of the component is an error here (the standard says "ignored"), because a silently
ignored typo in a parameter file is the worst kind of wrong answer.  Use
``allow_unknown_parameters=True`` for the standard's behaviour.

Units: a connection converts from the start connector's unit to the end connector's unit
(``ssd:Units``), then applies its ``ssc:LinearTransformation`` (the order the standard gives).  A
connector's unit must be the unit of the FMU variable it stands for; a parameter's unit is
converted to the FMU variable's unit with the units of its parameter set, of the SSD and, as a
fallback, of the FMU's ``UnitDefinitions``.
"""
from __future__ import annotations

import atexit
import copy
import math
import os
import shutil
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path

from lxml import etree

from .ssp_values import (BASE_UNITS, NS, TYPES, Parameter, SSPError, Unit, _is_file, _number, _parse_units,
                         _parse_xml, _read_value, _schema_check, load_ssv, one_line, parse_parameter_set,
                         unit_conversion)

#: the SSP loader's interface (the names of orchestrator/ssp_values.py importable from here as before the split)
__all__ = ["NS", "TYPES", "BASE_UNITS", "OSP_ANNOTATION", "MAX_ARCHIVE_BYTES", "one_line", "SSPError", "Unit",
           "Parameter", "Connector", "Component", "Connection", "SystemStructure", "unit_conversion",
           "parse_parameter_set", "load_ssv", "open_ssp", "fmu_variables", "load", "apply_overrides",
           "check_against_fmus"]

OSP_ANNOTATION = "com.opensimulationplatform"
#: largest total unpacked size of an .ssp archive (a zip bomb is refused, not extracted)
MAX_ARCHIVE_BYTES = 4 * 2 ** 30


@dataclass
class Connector:
    name: str
    kind: str            # input, output, parameter, calculatedParameter, inout
    type: str            # Real, Integer, Boolean, String, Enumeration
    unit: str | None = None


@dataclass
class Component:
    name: str
    source: str          # path of the FMU relative to the SSP root, as written in the SSD
    fmu_path: Path       # resolved path on disk
    connectors: dict[str, Connector] = field(default_factory=dict)
    parameters: dict[str, Parameter] = field(default_factory=dict)


@dataclass(frozen=True)
class Connection:
    start_element: str
    start_connector: str
    end_element: str
    end_connector: str
    factor: float = 1.0  # value_end = factor * value_start + offset
    offset: float = 0.0


@dataclass
class SystemStructure:
    name: str
    root: Path                      # folder holding SystemStructure.ssd (extracted archive)
    ssd_path: Path
    components: dict[str, Component]
    connections: list[Connection]
    units: dict[str, Unit]
    start_time: float = 0.0
    stop_time: float | None = None
    step_size: float | None = None
    annotations: dict[str, etree._Element] = field(default_factory=dict)


# --- the SSD -------------------------------------------------------------------------------------

def open_ssp(path: str | os.PathLike, extract_dir: str | os.PathLike | None = None) -> Path:
    """Folder holding SystemStructure.ssd: the folder itself, or the archive extracted.

    An archive is extracted to ``extract_dir`` (a fresh temporary folder by default).
    """
    path = Path(path)
    try:
        if path.is_dir():
            if not (path / "SystemStructure.ssd").is_file():
                raise SSPError(f"{path}: folder has no SystemStructure.ssd")
            return path
        if path.suffix == ".ssd" and path.is_file():
            return path.parent
        if not path.exists():
            raise SSPError(f"{path}: no such file or folder")
        if not zipfile.is_zipfile(path):
            raise SSPError(f"{path}: not an SSP archive (zip), an .ssd file or a folder")
    except OSError as exc:                      # permissions, a name too long, ...
        raise SSPError(f"{path}: cannot open: {exc.strerror or exc}") from None
    if extract_dir is None:
        import tempfile
        extract_dir = tempfile.mkdtemp(prefix="eddybrake-ssp-")
        atexit.register(shutil.rmtree, extract_dir, True)   # removed when the process ends
    extract_dir = Path(extract_dir)
    inside = extract_dir.resolve()
    try:
        with zipfile.ZipFile(path) as zf:
            infos = zf.infolist()
            names = [i.filename for i in infos]
            if "SystemStructure.ssd" not in names:
                raise SSPError(f"{path}: archive has no SystemStructure.ssd at its root")
            twice = sorted({n for n in names if names.count(n) > 1})
            if twice:
                raise SSPError(f"{path}: archive has several members named '{twice[0]}'")
            for n in names:
                target = (extract_dir / n).resolve()
                if target != inside and inside not in target.parents:
                    raise SSPError(f"{path}: archive member '{n}' escapes the archive folder")
            total = sum(i.file_size for i in infos)
            if total > MAX_ARCHIVE_BYTES:
                raise SSPError(f"{path}: the archive unpacks to {total} bytes, more than {MAX_ARCHIVE_BYTES}")
            zf.extractall(extract_dir)
    except SSPError:
        raise
    except (zipfile.BadZipFile, zlib.error, EOFError, NotImplementedError, RuntimeError, ValueError,
            UnicodeDecodeError, OverflowError) as exc:   # what zipfile raises for damaged archives
        raise SSPError(f"{path}: damaged SSP archive: {type(exc).__name__}: {exc}") from None
    except OSError as exc:
        raise SSPError(f"{path}: cannot extract the archive to {extract_dir}: {exc}") from None
    return extract_dir


_FMU_CACHE: dict[tuple, tuple] = {}


def fmu_variables(fmu_path: str | os.PathLike):
    """``({name: variable}, {unit name: Unit})`` of an FMU's modelDescription.xml, cached by the
    file's path, size and modification time (fmpy takes milliseconds to read one)."""
    fmu_path = Path(fmu_path)
    try:
        st = fmu_path.stat()
        key = (str(fmu_path.resolve()), st.st_size, st.st_mtime_ns)
    except (OSError, ValueError):
        key = None
    if key is not None and key in _FMU_CACHE:
        return _FMU_CACHE[key]
    result = _fmu_variables(fmu_path)
    if key is not None:
        if len(_FMU_CACHE) > 64:
            _FMU_CACHE.clear()
        _FMU_CACHE[key] = result
    return result


def _fmu_variables(fmu_path: Path):
    """``({name: variable}, {unit name: Unit})`` of an FMU's modelDescription.xml."""
    from fmpy import read_model_description
    try:
        md = read_model_description(str(fmu_path))
    except Exception as exc:  # fmpy raises many kinds for broken FMUs
        raise SSPError(f"{fmu_path}: cannot read modelDescription.xml: {exc}") from None
    if md.fmiVersion != "2.0":
        raise SSPError(f"{fmu_path}: FMI version {md.fmiVersion} is not supported (FMI 2.0 co-simulation only)")
    if md.coSimulation is None:
        raise SSPError(f"{fmu_path}: the FMU does not support co-simulation (model exchange only)")
    units = {}
    for u in md.unitDefinitions:
        b = u.baseUnit
        if b is not None:
            units[u.name] = Unit(u.name, tuple(int(getattr(b, n)) for n in BASE_UNITS),
                                 float(b.factor), float(b.offset))
    return {v.name: v for v in md.modelVariables}, units


def load(path: str | os.PathLike, *, allow_unknown_parameters: bool = False,
         extract_dir: str | os.PathLike | None = None, check_fmus: bool = True) -> SystemStructure:
    """Load, validate and resolve an SSP archive, SSD file or SSD folder."""
    root = open_ssp(path, extract_dir)
    given = Path(path)
    ssd_path = given if given.suffix == ".ssd" and given.is_file() else root / "SystemStructure.ssd"
    doc = _parse_xml(ssd_path, "SystemStructureDescription.xsd")
    where = str(ssd_path)
    if doc.get("version") not in ("1.0", "1.0.1"):
        raise SSPError(f"{where}: SystemStructureDescription version must be 1.0, got {doc.get('version')}")
    units = _parse_units(doc.find("ssd:Units", NS), where)
    system = doc.find("ssd:System", NS)
    sys_name = system.get("name")

    components: dict[str, Component] = {}
    elements = system.find("ssd:Elements", NS)
    for el in ([] if elements is None else elements):
        if not isinstance(el.tag, str):
            continue
        tag = etree.QName(el).localname
        if tag == "System":
            raise SSPError(f"{where}: System '{sys_name}': nested systems are not supported (element '{el.get('name')}')")
        if tag != "Component":
            continue
        name = el.get("name")
        ctype = el.get("type", "application/x-fmu-sharedlibrary")
        if ctype != "application/x-fmu-sharedlibrary":
            raise SSPError(f"{where}: Component '{name}': type '{ctype}' is not supported (only FMUs)")
        if name in components:
            raise SSPError(f"{where}: Component '{name}' is defined twice")
        source = el.get("source")
        if not source:
            raise SSPError(f"{where}: Component '{name}' has no source (the FMU's path)")
        try:
            fmu_path = (root / source).resolve()
        except (OSError, ValueError, RuntimeError) as exc:
            raise SSPError(f"{where}: Component '{name}': source '{source}' is not a usable path: {exc}") from None
        if check_fmus and not _is_file(fmu_path):
            raise SSPError(f"{where}: Component '{name}': FMU '{source}' not found ({fmu_path})")
        comp = Component(name, source, fmu_path)
        conns = el.find("ssd:Connectors", NS)
        for c in ([] if conns is None else conns.findall("ssd:Connector", NS)):
            typ, unit = None, None
            for t in TYPES:
                te = c.find(f"ssc:{t}", NS)
                if te is not None:
                    typ, unit = t, te.get("unit")
            if typ is None:
                raise SSPError(f"{where}: Component '{name}' Connector '{c.get('name')}': no type element (ssc:Real, ...)")
            if unit is not None and unit not in units:
                raise SSPError(f"{where}: Component '{name}' Connector '{c.get('name')}': unit '{unit}' is not defined in ssd:Units")
            comp.connectors[c.get("name")] = Connector(c.get("name"), c.get("kind"), typ, unit)
        components[name] = comp

    # parameter bindings: component level first, then system level (higher precedence)
    for el in ([] if elements is None else elements.findall("ssd:Component", NS)):
        _apply_bindings(el, components[el.get("name")], None, root, where, units,
                        allow_unknown_parameters)
    _apply_bindings(system, None, components, root, where, units, allow_unknown_parameters)

    connections = []
    cx = system.find("ssd:Connections", NS)
    ends = {}
    for c in ([] if cx is None else cx.findall("ssd:Connection", NS)):
        conn = _connection(c, components, units, where)
        end = (conn.end_element, conn.end_connector)
        if end in ends:
            raise SSPError(f"{where}: Connection {conn.start_element}.{conn.start_connector} -> {end[0]}.{end[1]}: "
                           f"input '{end[0]}.{end[1]}' is already connected from {ends[end]}")
        ends[end] = f"{conn.start_element}.{conn.start_connector}"
        connections.append(conn)

    start, stop, step = 0.0, None, None
    annotations = {}
    de = doc.find("ssd:DefaultExperiment", NS)
    if de is not None:
        here = f"{where}: DefaultExperiment"
        start = _number(de.get("startTime", "0"), "startTime", here)
        stop = _number(de.get("stopTime"), "stopTime", here) if de.get("stopTime") is not None else None
        for a in de.findall("ssd:Annotations/ssc:Annotation", NS):
            annotations[a.get("type")] = a
            if a.get("type") == OSP_ANNOTATION:
                fs = a.find("osp:Algorithm/osp:FixedStepAlgorithm", NS)
                if fs is not None and fs.get("baseStepSize") is not None:
                    step = _number(fs.get("baseStepSize"), "osp:FixedStepAlgorithm baseStepSize", here)
    if step is not None and not step > 0:
        raise SSPError(f"{where}: DefaultExperiment: osp:FixedStepAlgorithm baseStepSize must be > 0 s, got {step}")
    if stop is not None and not stop > start:
        raise SSPError(f"{where}: DefaultExperiment: stopTime must be > startTime, got {start}..{stop}")

    structure = SystemStructure(sys_name, root, ssd_path, components, connections, units,
                                start, stop, step, annotations)
    if check_fmus:
        check_against_fmus(structure, allow_unknown_parameters)
    return structure


def _apply_bindings(owner, component, components, root, where, units, allow_unknown=False):
    pbs = owner.find("ssd:ParameterBindings", NS)
    if pbs is None:
        return
    owner_name = owner.get("name")
    for pb in pbs.findall("ssd:ParameterBinding", NS):
        if pb.find("ssd:ParameterMapping", NS) is not None:
            raise SSPError(f"{where}: '{owner_name}' ParameterBinding: ParameterMapping is not supported")
        ptype = pb.get("type", "application/x-ssp-parameter-set")
        if ptype != "application/x-ssp-parameter-set":
            raise SSPError(f"{where}: '{owner_name}' ParameterBinding: type '{ptype}' is not supported")
        source, prefix = pb.get("source"), pb.get("prefix", "")
        if source:
            base = root if pb.get("sourceBase", "SSD") == "SSD" else root / Path(component.source if component else "").parent
            if not _is_file(base / source):
                raise SSPError(f"{where}: '{owner_name}' ParameterBinding: parameter set '{source}' not found "
                               f"({base / source})")
            params, ssv_units = load_ssv(base / source)
        else:
            inline = pb.find("ssd:ParameterValues/ssv:ParameterSet", NS)
            if inline is None:
                raise SSPError(f"{where}: '{owner_name}' ParameterBinding has neither a source nor an inline ssv:ParameterSet")
            label = f"{where}: '{owner_name}' inline ParameterSet"
            # (the SSD schema leaves the inline set unchecked; a deep copy keeps the SSD's line numbers)
            _schema_check(etree.ElementTree(copy.deepcopy(inline)), "SystemStructureParameterValues.xsd", where,
                          f"'{owner_name}' inline ParameterSet")
            params, ssv_units = parse_parameter_set(inline, label)
        all_units = {**units, **ssv_units}
        for p in params:
            name = prefix + p.name          # the standard: the prefix is prepended to every name
            if component is not None:
                target, var = component, name
            else:
                comp_name, _, var = name.partition(".")
                if comp_name not in components or not var:
                    if allow_unknown:
                        continue
                    shown = f"'{name}' (prefix '{prefix}' + '{p.name}')" if prefix else f"'{name}'"
                    raise SSPError(f"{p.origin}: system-level parameter must be named 'component.variable' "
                                   f"with a known component ({', '.join(components)}), got {shown}")
                target = components[comp_name]
            p = Parameter(var, p.type, p.value, p.unit, p.origin)
            p._units = all_units  # kept for unit conversion against the FMU variable
            target.parameters[var] = p


def _connection(c, components, units, where) -> Connection:
    se, sc, ee, ec = (c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector"))
    label = f"{where}: Connection {se or '(system)'}.{sc} -> {ee or '(system)'}.{ec}"
    if se is None or ee is None:
        raise SSPError(f"{label}: connections to system connectors are not supported (flat systems only)")
    for el, con in ((se, sc), (ee, ec)):
        if el not in components:
            raise SSPError(f"{label}: unknown component '{el}'")
        if con not in components[el].connectors:
            raise SSPError(f"{label}: component '{el}' has no connector '{con}'")
    a, b = components[se].connectors[sc], components[ee].connectors[ec]
    if a.kind not in ("output", "inout", "calculatedParameter", "parameter"):
        raise SSPError(f"{label}: start connector is of kind '{a.kind}', expected an output")
    if b.kind not in ("input", "inout", "parameter"):
        raise SSPError(f"{label}: end connector is of kind '{b.kind}', expected an input")
    if a.type != b.type:
        raise SSPError(f"{label}: type mismatch: {a.type} -> {b.type}")
    if a.type != "Real":
        raise SSPError(f"{label}: only Real connections are supported, this one is {a.type}")
    factor, offset = 1.0, 0.0
    if c.get("suppressUnitConversion", "false") not in ("true", "1"):
        factor, offset = unit_conversion(a.unit, b.unit, units, label)
    lt = c.find("ssc:LinearTransformation", NS)
    if lt is not None:
        f2 = _number(lt.get("factor", "1"), "ssc:LinearTransformation factor", label)
        o2 = _number(lt.get("offset", "0"), "ssc:LinearTransformation offset", label)
        factor, offset = f2 * factor, f2 * offset + o2
    if not (math.isfinite(factor) and math.isfinite(offset)):
        raise SSPError(f"{label}: the unit conversion and linear transformation give factor {factor} and "
                       f"offset {offset}; both must be finite")
    for other in ("ssc:BooleanMappingTransformation", "ssc:IntegerMappingTransformation",
                  "ssc:EnumerationMappingTransformation"):
        if c.find(other, NS) is not None:
            raise SSPError(f"{label}: {other} is not supported")
    return Connection(se, sc, ee, ec, factor, offset)


def apply_overrides(structure: SystemStructure, assignments: list[str]) -> None:
    """Set parameters from ``COMPONENT.VARIABLE=VALUE`` strings (``run.py --set``), on top of
    every parameter binding of the SSP (highest precedence).  The value is in the FMU variable's
    own unit (``modelDescription.xml``); SSPError names the assignment if the component or the
    variable does not exist, cannot be set before the run, or the value is not of its type."""
    for text in assignments:
        where = f"--set {text}"
        name, eq, raw = text.partition("=")
        comp_name, dot, var = name.strip().partition(".")
        if not eq or not dot or not var:
            raise SSPError(f"{where}: expected COMPONENT.VARIABLE=VALUE, e.g. "
                           "controller.tau_m1=25")
        comp = structure.components.get(comp_name)
        if comp is None:
            raise SSPError(f"{where}: no component '{comp_name}' (components: "
                           f"{', '.join(structure.components)})")
        v = fmu_variables(comp.fmu_path)[0].get(var)
        if v is None:
            raise SSPError(f"{where}: component '{comp_name}' (FMU '{comp.source}') has no variable '{var}'")
        if v.variability == "constant" or (v.causality not in ("parameter", "input")
                                           and v.initial not in ("exact", "approx")):
            raise SSPError(f"{where}: '{var}' of '{comp_name}' cannot be set (causality {v.causality}, "
                           f"variability {v.variability})")
        value = _read_value("Integer" if v.type == "Enumeration" else v.type, raw.strip(), where)
        comp.parameters[var] = Parameter(var, v.type, value, v.unit, where)


def check_against_fmus(structure: SystemStructure, allow_unknown_parameters: bool = False) -> None:
    """Check connectors and parameters against each FMU's modelDescription.xml."""
    where = str(structure.ssd_path)
    connected_ends = {(c.end_element, c.end_connector) for c in structure.connections}
    for comp in structure.components.values():
        variables, fmu_units = fmu_variables(comp.fmu_path)
        for con in comp.connectors.values():
            v = variables.get(con.name)
            label = f"{where}: Component '{comp.name}' Connector '{con.name}'"
            if v is None:
                raise SSPError(f"{label}: the FMU '{comp.source}' has no variable of that name")
            if v.type != con.type:
                raise SSPError(f"{label}: type mismatch: SSD says {con.type}, FMU says {v.type}")
            if con.unit and v.unit and con.unit != v.unit:
                raise SSPError(f"{label}: unit mismatch: SSD says '{con.unit}', the FMU variable is in "
                               f"'{v.unit}' (declare the connector in the FMU's unit; conversions "
                               "happen between connectors)")
            if (comp.name, con.name) in connected_ends and not (
                    v.causality == "input" or (v.causality == "parameter" and v.variability == "tunable")):
                raise SSPError(f"{label}: ends a connection, but the FMU variable has causality "
                               f"'{v.causality}' (variability '{v.variability}'); only inputs and "
                               "tunable parameters can be set during the run")
        for p in list(comp.parameters.values()):
            v = variables.get(p.name)
            if v is None:
                if allow_unknown_parameters:
                    del comp.parameters[p.name]
                    continue
                raise SSPError(f"{p.origin}: component '{comp.name}' (FMU '{comp.source}') has no variable '{p.name}'")
            if v.type != p.type:
                raise SSPError(f"{p.origin}: type mismatch: parameter set says {p.type}, FMU variable '{p.name}' is {v.type}")
            if v.variability == "constant" or (v.causality not in ("parameter", "input") and v.initial not in ("exact", "approx")):
                raise SSPError(f"{p.origin}: FMU variable '{p.name}' of '{comp.name}' cannot be set (causality {v.causality}, variability {v.variability})")
            if p.type == "Real" and p.unit and v.unit and p.unit != v.unit:
                known = {**fmu_units, **getattr(p, "_units", structure.units)}
                factor, offset = unit_conversion(p.unit, v.unit, known, p.origin)
                value = factor * p.value + offset
                if not math.isfinite(value):
                    raise SSPError(f"{p.origin}: {p.value} {p.unit} is {value} {v.unit}: not a finite value")
                comp.parameters[p.name] = Parameter(p.name, p.type, value, v.unit, p.origin)
