"""modelDescription.xml post-processing and the FMU's ``documentation/index.html``.

:func:`postprocess_model_description` (FMI 2.0) and :func:`postprocess_model_description3`
(FMI 3.0) add what pythonfmu / pythonfmu3 do not write: ``UnitDefinitions`` (SI base-unit
exponents, tools/fmu_units.py), the checks that every Real / Float64 has a ``unit`` and every
variable a ``description``, a ``DefaultExperiment``; for FMI 2.0 also a full ``ModelStructure``
(Outputs and InitialUnknowns) and ``generationDateAndTime`` in UTC (:func:`fmi2_date_and_time`).
:func:`documentation_html` lists the variables and units of a finished modelDescription.xml.
"""
from __future__ import annotations

import html
import io
import sys
from typing import Optional, Sequence
from xml.etree import ElementTree as ET

try:
    from tools.fmu_errors import FmuBuildError
    from tools.fmu_units import unit_definitions
except ImportError:  # run as a script from tools/
    from fmu_errors import FmuBuildError
    from fmu_units import unit_definitions

# FMI 2.0 order of the children of fmiModelDescription
_ROOT_ORDER = ("ModelExchange", "CoSimulation", "UnitDefinitions", "TypeDefinitions",
               "LogCategories", "DefaultExperiment", "VendorAnnotations", "ModelVariables",
               "ModelStructure")

#: FMI 3.0 order of the children of fmiModelDescription
_ROOT_ORDER3 = ("ModelExchange", "CoSimulation", "ScheduledExecution", "UnitDefinitions",
                "TypeDefinitions", "LogCategories", "DefaultExperiment", "ModelVariables",
                "ModelStructure")
_FMI3_TYPES = ("Float32", "Float64", "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64",
               "UInt64", "Boolean", "String", "Binary", "Enumeration", "Clock")


def _effective_initial(causality: str, variability: str, initial: Optional[str]) -> Optional[str]:
    """FMI 2.0 default of ``initial`` (spec table p. 50) when the attribute is absent."""
    if initial:
        return initial
    if causality in ("parameter", "input"):
        return "exact" if causality == "parameter" else None
    if causality == "output":
        return "exact" if variability == "constant" else "calculated"
    if causality == "calculatedParameter":
        return "calculated"
    if causality == "local":
        return "exact" if variability == "constant" else "calculated"
    return None


def fmi2_date_and_time(value: str) -> str:
    """``generationDateAndTime`` as FMI 2.0 (section 2.2.1) asks: UTC, ``YYYY-MM-DDThh:mm:ssZ``.

    pythonfmu writes ``datetime.isoformat`` (``2026-12-20T10:09:22+00:00``), which VDMCheck
    rejects; any ISO 8601 time with a UTC offset is converted to UTC, seconds truncated.
    """
    from datetime import datetime, timezone
    try:
        moment = datetime.fromisoformat(value.strip())
    except ValueError:
        raise FmuBuildError(f"modelDescription.xml: generationDateAndTime {value!r} is not an "
                            "ISO 8601 date and time") from None
    if moment.tzinfo is None:
        raise FmuBuildError(f"modelDescription.xml: generationDateAndTime {value!r} has no time "
                            "zone, so it cannot be written in UTC")
    return moment.astimezone(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


def postprocess_model_description(xml: bytes, default_experiment: Optional[dict] = None) -> bytes:
    """Return modelDescription.xml with units, descriptions checked and a full ModelStructure.

    Parameters
    ----------
    xml : bytes
        modelDescription.xml as written by pythonfmu.
    default_experiment : dict, optional
        ``{"startTime": .., "stopTime": .., "stepSize": .., "tolerance": ..}`` used only when
        the slave class declares no ``default_experiment``.

    Raises
    ------
    FmuBuildError
        A Real without ``unit``, a variable without ``description``, an unknown unit, or no
        DefaultExperiment.
    """
    root = ET.fromstring(xml)
    variables = root.find("ModelVariables")
    problems, units = [], []
    entries = list(variables.findall("ScalarVariable"))
    for sv in entries:
        name = sv.get("name")
        if not (sv.get("description") or "").strip():
            problems.append(f"variable {name!r} has no description")
        real = sv.find("Real")
        if real is not None:
            unit = real.get("unit")
            if not unit:
                problems.append(f"Real variable {name!r} has no unit")
            else:
                units.append(unit)
    if problems:
        raise FmuBuildError("modelDescription.xml: " + "; ".join(problems))
    unit_element = _unit_definitions(units)

    if root.find("DefaultExperiment") is None:
        if not default_experiment:
            raise FmuBuildError("no DefaultExperiment: set default_experiment on the slave class "
                                "(pythonfmu.default_experiment.DefaultExperiment) or pass one")
        ET.SubElement(root, "DefaultExperiment", {k: repr(float(v)) for k, v in
                                                  default_experiment.items() if v is not None})

    structure = root.find("ModelStructure")
    if structure is not None:
        root.remove(structure)
    structure = ET.SubElement(root, "ModelStructure")
    outputs, initial_unknowns = [], []
    for index, sv in enumerate(entries, start=1):
        causality = sv.get("causality", "local")
        variability = sv.get("variability", "continuous")
        initial = _effective_initial(causality, variability, sv.get("initial"))
        if causality == "output":
            outputs.append(index)
            if initial in ("approx", "calculated"):
                initial_unknowns.append(index)
        elif causality == "calculatedParameter":
            initial_unknowns.append(index)
    if outputs:
        node = ET.SubElement(structure, "Outputs")
        for index in outputs:
            ET.SubElement(node, "Unknown", {"index": str(index)})
    if initial_unknowns:
        node = ET.SubElement(structure, "InitialUnknowns")
        for index in initial_unknowns:
            ET.SubElement(node, "Unknown", {"index": str(index)})

    if root.get("generationDateAndTime") is not None:
        root.set("generationDateAndTime", fmi2_date_and_time(root.get("generationDateAndTime")))
    return _finish_model_description(root, unit_element if units else None, _ROOT_ORDER, "PythonFMU")


def _unit_definitions(units: Sequence[str]) -> ET.Element:
    """``UnitDefinitions`` of ``units`` (tools/fmu_units.py); an unknown unit is a FmuBuildError."""
    try:
        return unit_definitions(units)
    except ValueError as exc:
        raise FmuBuildError(str(exc)) from None


def _finish_model_description(root: ET.Element, unit_element: Optional[ET.Element],
                              order: Sequence[str], default_tool: str) -> bytes:
    """The last steps of both post-processings: ``unit_element`` replaces the UnitDefinitions,
    the children of the root in the standard's ``order``, our name in ``generationTool``,
    indented UTF-8 with a final newline."""
    for old in root.findall("UnitDefinitions"):
        root.remove(old)
    if unit_element is not None:
        root.append(unit_element)
    children = sorted(list(root), key=lambda e: order.index(e.tag) if e.tag in order else len(order))
    for child in list(root):
        root.remove(child)
    root.extend(children)
    tool = root.get("generationTool", default_tool)
    if "fmu_build" not in tool:
        root.set("generationTool", f"{tool} + eddybrake tools/fmu_build.py")
    ET.indent(root, space="  ")
    buffer = io.BytesIO()
    ET.ElementTree(root).write(buffer, encoding="UTF-8", xml_declaration=True)
    return buffer.getvalue() + b"\n"


def documentation_html(xml: bytes) -> str:
    """``documentation/index.html``: the model, its experiment, units and variables."""
    root = ET.fromstring(xml)
    e = html.escape
    name = root.get("modelName", "")
    rows = []
    for vr_index, sv in enumerate(root.find("ModelVariables").findall("ScalarVariable"), start=1):
        typed = next(iter(sv))
        rows.append("<tr>" + "".join(f"<td>{e(str(x))}</td>" for x in (
            sv.get("name"), sv.get("valueReference"), typed.tag, sv.get("causality", "local"),
            sv.get("variability", "continuous"), typed.get("unit", ""), typed.get("start", ""),
            typed.get("min", ""), typed.get("max", ""), sv.get("description", ""))) + "</tr>")
    unit_rows = []
    units = root.find("UnitDefinitions")
    for unit in ([] if units is None else units.findall("Unit")):
        base = unit.find("BaseUnit")
        text = " ".join(f"{k}^{v}" for k, v in base.attrib.items()
                        if k not in ("factor", "offset")) or "(dimensionless)"
        factor = base.get("factor")
        unit_rows.append(f"<tr><td>{e(unit.get('name'))}</td><td>{e(text)}</td>"
                         f"<td>{e(factor or '1')}</td></tr>")
    experiment = root.find("DefaultExperiment")
    exp_text = ", ".join(f"{k}={v}" for k, v in (experiment.attrib.items() if experiment is not None else []))
    cs = root.find("CoSimulation")
    caps = ", ".join(f"{k}={v}" for k, v in cs.attrib.items())
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{e(name)}</title>
<style>body{{font-family:sans-serif}} table{{border-collapse:collapse}}
td,th{{border:1px solid #999;padding:2px 6px;font-size:90%}} th{{background:#eee}}</style></head>
<body>
<h1>{e(name)}</h1>
<p>{e(root.get('description', ''))}</p>
<p>FMI {e(root.get('fmiVersion', ''))} co-simulation, generated by {e(root.get('generationTool', ''))},
GUID {e(root.get('guid', ''))}.</p>
<h2>Default experiment</h2><p>{e(exp_text)}</p>
<h2>Capabilities</h2><p>{e(caps)}</p>
<h2>Status and errors</h2>
<p>Bad parameters or inputs (outside the range below, NaN or infinite) make
fmi2ExitInitializationMode or the next fmi2DoStep return fmi2Error with a log message naming the
variable, its allowed range and the value; the instance stays usable for fmi2GetXXX,
fmi2SetFMUstate, fmi2Reset and fmi2FreeInstance. Messages of status warning and worse reach the
host's logger even with loggingOn=false. The variable <code>fmi_status</code> holds the slave's
status.</p>
<p>Runtime: needs CPython {sys.version_info.major}.{sys.version_info.minor} (the FMU runs in the
host's interpreter, or loads libpython when the host is not Python) and its standard library only.</p>
<h2>Variables</h2>
<table><tr><th>name</th><th>vr</th><th>type</th><th>causality</th><th>variability</th><th>unit</th>
<th>start</th><th>min</th><th>max</th><th>description</th></tr>
{chr(10).join(rows)}
</table>
<h2>Units</h2>
<table><tr><th>unit</th><th>SI base units</th><th>factor</th></tr>
{chr(10).join(unit_rows)}
</table>
</body></html>
"""


def postprocess_model_description3(xml: bytes) -> bytes:
    """FMI 3.0 modelDescription.xml of pythonfmu3 with ``UnitDefinitions`` (tools/fmu_units.py,
    as the FMI 2.0 build) and the checks of :func:`postprocess_model_description`: every variable
    has a description, every Float64 a known unit, and there is a DefaultExperiment."""
    root = ET.fromstring(xml)
    problems, units = [], []
    for var in root.find("ModelVariables"):
        name = var.get("name")
        if var.tag not in _FMI3_TYPES:
            problems.append(f"variable {name!r} has the unknown type {var.tag}")
        if not (var.get("description") or "").strip():
            problems.append(f"variable {name!r} has no description")
        if var.tag == "Float64":
            if not var.get("unit"):
                problems.append(f"Float64 variable {name!r} has no unit")
            else:
                units.append(var.get("unit"))
    if root.find("DefaultExperiment") is None:
        problems.append("no DefaultExperiment (set default_experiment on the slave class)")
    if problems:
        raise FmuBuildError("modelDescription.xml (FMI 3.0): " + "; ".join(problems))
    unit_element = _unit_definitions(units)
    return _finish_model_description(root, unit_element if units else None, _ROOT_ORDER3, "PythonFMU3")
