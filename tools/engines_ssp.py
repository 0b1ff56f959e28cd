"""A minimal SSP reader for the engine adapters of tools/engines.py, independent of
orchestrator/ssp.py (the engines are compared with our master, so they do not read the SSP
through its code).

:func:`read_ssp` unpacks an ``.ssp`` archive or folder and returns what the adapters need
(:class:`Ssp`: components with their connectors, types, units and parameter bindings; connections;
the OSP step size), and refuses what they do not handle: a unit conversion, a transformation on a
connection, system-level bindings.
"""
from __future__ import annotations

import os
import shutil
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from xml.etree import ElementTree as ET

_NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
       "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
       "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
       "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations"}


@dataclass
class Component:
    name: str
    fmu: Path                                    # extracted FMU file
    kinds: dict[str, str]                        # connector name -> kind (input, output, ...)
    types: dict[str, str]                        # FMU variable name -> Real, Integer, Boolean, String
    units: dict[str, str | None]                 # FMU variable name -> unit
    parameters: dict[str, float | int | bool | str] = field(default_factory=dict)


@dataclass
class Ssp:
    name: str                                    # the SSD's name: the case, its parameter sets' name
    archive: Path                                # what was given (.ssp archive or folder)
    folder: Path                                 # folder holding SystemStructure.ssd
    components: dict[str, Component]
    connections: list[tuple[str, str, str, str]]  # (start element, connector, end element, connector)
    step_size: float | None                      # OSP FixedStepAlgorithm baseStepSize
    start_time: float


_VALUE_TYPES = {"Real": float, "Integer": int, "Boolean": lambda s: s.strip() in ("true", "1"),
                "String": str}


def _parameter_set(pset: ET.Element):
    """(name, type, value, unit) of each parameter of an ssv:ParameterSet element."""
    for p in pset.iterfind("ssv:Parameters/ssv:Parameter", _NS):
        (typed,) = list(p)
        kind = typed.tag.rpartition("}")[2]
        if kind not in _VALUE_TYPES:
            raise ValueError(f"parameter {p.get('name')}: type {kind} not handled")
        yield p.get("name"), kind, _VALUE_TYPES[kind](typed.get("value")), typed.get("unit")


def read_ssp(path: str | os.PathLike, work_dir: str | os.PathLike) -> Ssp:
    """Unpack ``path`` (``.ssp`` archive or folder) into ``work_dir`` and read what the adapters
    need: components, connectors, connections, component-level parameter bindings (.ssv files or
    inline sets, ``prefix``), the OSP step size.  Raises ``ValueError`` for what the adapters do
    not handle: system-level bindings, ``sourceBase="component"``, a unit that differs from the
    FMU variable's (a conversion), transformations on connections."""
    from fmpy import read_model_description

    path, work_dir = Path(path), Path(work_dir)
    folder = work_dir / "ssp"
    if path.is_dir():
        shutil.copytree(path, folder)
    else:
        with zipfile.ZipFile(path) as z:
            z.extractall(folder)
    ssd_file = folder / "SystemStructure.ssd"
    doc = ET.parse(ssd_file).getroot()
    system = doc.find("ssd:System", _NS)
    if system.find("ssd:ParameterBindings", _NS) is not None:
        raise ValueError(f"{ssd_file}: system-level parameter bindings are not handled")
    components = {}
    for el in system.find("ssd:Elements", _NS):
        if el.tag != f"{{{_NS['ssd']}}}Component":
            raise ValueError(f"{ssd_file}: only FMU components are handled, found {el.tag}")
        name = el.get("name")
        md = read_model_description(str(folder / el.get("source")))
        fmu_unit = {v.name: v.unit for v in md.modelVariables}
        comp = Component(name, folder / el.get("source"), {}, {v.name: v.type for v in md.modelVariables},
                         fmu_unit)
        for c in el.iterfind("ssd:Connectors/ssd:Connector", _NS):
            comp.kinds[c.get("name")] = c.get("kind")
            real = c.find("ssc:Real", _NS)
            unit = None if real is None else real.get("unit")
            if unit is not None and unit != fmu_unit.get(c.get("name")):
                raise ValueError(f"{ssd_file}: connector {name}.{c.get('name')} in {unit}, the FMU "
                                 f"uses {fmu_unit.get(c.get('name'))}: needs a unit conversion")
        for b in el.iterfind("ssd:ParameterBindings/ssd:ParameterBinding", _NS):
            if b.get("sourceBase", "SSD") != "SSD":
                raise ValueError(f"{ssd_file}: {name}: sourceBase={b.get('sourceBase')} not handled")
            if b.get("source"):
                where = folder / b.get("source")
                pset = ET.parse(where).getroot()
            else:
                where = f"{ssd_file}: {name}: inline parameter set"
                pset = b.find("ssd:ParameterValues/ssv:ParameterSet", _NS)
            for pname, kind, value, unit in _parameter_set(pset):
                var = b.get("prefix", "") + pname
                if comp.types.get(var) != kind:
                    raise ValueError(f"{where}: {name} has no {kind} variable '{var}'")
                if unit is not None and unit != fmu_unit[var]:
                    raise ValueError(f"{where}: parameter {var} in {unit}, the FMU uses "
                                     f"{fmu_unit[var]}: needs a unit conversion")
                comp.parameters[var] = value            # a later binding overrides
        components[name] = comp
    connections = []
    for c in system.iterfind("ssd:Connections/ssd:Connection", _NS):
        conn = (c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector"))
        if len(c):
            raise ValueError(f"{ssd_file}: connection {conn[0]}.{conn[1]} has a transformation: not handled")
        u0, u1 = components[conn[0]].units.get(conn[1]), components[conn[2]].units.get(conn[3])
        if u0 != u1:
            raise ValueError(f"{ssd_file}: connection {conn[0]}.{conn[1]} [{u0}] -> {conn[2]}.{conn[3]} "
                             f"[{u1}] needs a unit conversion")
        connections.append(conn)
    step = doc.find("ssd:DefaultExperiment/ssd:Annotations/ssc:Annotation/osp:Algorithm/"
                    "osp:FixedStepAlgorithm", _NS)
    experiment = doc.find("ssd:DefaultExperiment", _NS)
    return Ssp(doc.get("name"), path, folder, components, connections,
               None if step is None else float(step.get("baseStepSize")),
               0.0 if experiment is None else float(experiment.get("startTime", 0.0)))
