"""FMI 3.0 co-simulation FMUs and SSP 2.0 systems for the master (orchestrator/master.py).

:func:`load_ssp2` reads an SSP 2.0 system whose components are FMI 3.0 FMUs (ssp/ariane4_fmi3,
made by tools/ssp_fmi3.py) into the :class:`orchestrator.ssp.SystemStructure` the master runs:
an array connector ``v`` (``<ssc:Dimension size="3"/>``) is seen as its elements ``v[1]`` ..
``v[3]`` (FMI 3.0 structured names), a connection of two arrays as one connection per element
(each with the connection's unit conversion and linear transformation), an array parameter
(``<ssv:Float64 value="x y z"/>``) as one parameter whose value is a list.  What it takes of SSP
2.0: flat systems of FMU components, connectors of Float64 (and Int32, Boolean, String for
parameters), fixed dimensions, whole-array or element (startIndices/endIndices) connections,
parameter sets by file or inline, units, the DefaultExperiment with the OSP step annotation;
anything else is an :class:`~orchestrator.ssp.SSPError`.  The documents are checked against the
SSP 2.0 schemas of the installed ``pyssp-standard`` when it is there.

:class:`Slave3` is the master's ``_Slave`` for an FMI 3.0 FMU (fmpy's ``FMU3Slave``): the same
buffers of one value per element, moved by ``fmi3GetFloat64``/``fmi3SetFloat64`` on the value
references of the arrays (bare ctypes prototypes, as the FMI 2.0 path), ``fmi3DoStep``, and the
FMI 2.0-named calls the master makes during set-up (``setupExperiment``, ``setReal``,
``getFMUstate`` ...) mapped onto their FMI 3.0 functions.  An FMI 3.0 system runs in the Python
loop (the compiled Gauss-Seidel step is FMI 2.0).
"""
from __future__ import annotations

import ctypes
import math
from pathlib import Path
from types import SimpleNamespace

from fmpy import extract, read_model_description
from lxml import etree

from .slaves import FMUError, SlaveLog
from .ssp import OSP_ANNOTATION, Component, Connection, Connector, SystemStructure, open_ssp
from .ssp_values import NS, Parameter, SSPError, _is_file, _number, _parse_units, unit_conversion

_TYPE = {"Float64": "Real", "Int32": "Integer", "Boolean": "Boolean", "String": "String"}


def is_fmi3(fmu_path) -> bool:
    return read_model_description(str(fmu_path)).fmiVersion.startswith("3")


# --- SSP 2.0 ---------------------------------------------------------------------------------

def _ssp2_schema(name: str):
    try:
        import pyssp_standard
    except ImportError:
        return None
    path = Path(pyssp_standard.__file__).parent / "resources" / "ssp2" / name
    return etree.XMLSchema(etree.parse(str(path))) if path.is_file() else None


def _parse(path: Path, schema_name: str) -> etree._Element:
    try:
        tree = etree.parse(str(path), etree.XMLParser(resolve_entities=False, no_network=True))
    except (OSError, etree.XMLSyntaxError) as exc:
        raise SSPError(f"{path}: cannot read: {exc}") from None
    schema = _ssp2_schema(schema_name)
    if schema is not None and not schema.validate(tree):
        err = schema.error_log.last_error
        raise SSPError(f"{path}:{err.line}: SSP 2.0 schema violation: {err.message}")
    return tree.getroot()


def _typed(el: etree._Element, prefix: str):
    """``(type, element)`` of the first ssc:/ssv: type child (Float64, Int32, Boolean, String)."""
    for t in _TYPE:
        te = el.find(f"{prefix}:{t}", NS)
        if te is not None:
            return t, te
    return None, None


def _parameters(root: etree._Element, where: str) -> list[Parameter]:
    params = []
    for p in root.find("ssv:Parameters", NS).findall("ssv:Parameter", NS):
        here = f"{where}: Parameter '{p.get('name')}'"
        t, v = _typed(p, "ssv")
        if t is None:
            raise SSPError(f"{here}: type not supported (Float64, Int32, Boolean, String)")
        raw = (v.get("value") or "").split()
        if t == "Float64":
            values = [_number(x, "value", here) for x in raw]
        elif t == "Int32":
            values = [int(x) for x in raw]
        elif t == "Boolean":
            values = [x in ("true", "1") for x in raw]
        else:
            values = [v.get("value")]
        if not values:
            raise SSPError(f"{here}: no value")
        params.append(Parameter(p.get("name"), _TYPE[t], values if len(values) > 1 else values[0],
                                v.get("unit"), here))
    return params


def load_ssp2(path, extract_dir=None) -> SystemStructure:
    """An SSP 2.0 archive or folder of FMI 3.0 FMUs as the master's SystemStructure (module
    docstring)."""
    root = open_ssp(path, extract_dir)
    ssd_path = root / "SystemStructure.ssd"
    doc = _parse(ssd_path, "SystemStructureDescription.xsd")
    where = str(ssd_path)
    if doc.get("version") != "2.0":
        raise SSPError(f"{where}: SystemStructureDescription version must be 2.0, got {doc.get('version')}")
    units = _parse_units(doc.find("ssd:Units", NS), where)
    system = doc.find("ssd:System", NS)
    components: dict[str, Component] = {}
    sizes: dict[tuple[str, str], int] = {}
    for el in system.findall("ssd:Elements/ssd:Component", NS):
        name, source = el.get("name"), el.get("source")
        fmu_path = (root / source).resolve()
        if not _is_file(fmu_path):
            raise SSPError(f"{where}: Component '{name}': FMU '{source}' not found ({fmu_path})")
        comp = Component(name, source, fmu_path)
        for c in el.findall("ssd:Connectors/ssd:Connector", NS):
            t, te = _typed(c, "ssc")
            label = f"{where}: Component '{name}' Connector '{c.get('name')}'"
            if t != "Float64":
                raise SSPError(f"{label}: only Float64 connectors are supported, got {t}")
            dims = c.findall("ssc:Dimension", NS)
            if len(dims) > 1 or any(d.get("size") is None for d in dims):
                raise SSPError(f"{label}: only one-dimensional arrays of fixed size are supported")
            n = int(dims[0].get("size")) if dims else 0
            sizes[name, c.get("name")] = n
            for element in ([f"{c.get('name')}[{i}]" for i in range(1, n + 1)] if n else [c.get("name")]):
                comp.connectors[element] = Connector(element, c.get("kind"), "Real", te.get("unit"))
        for pb in el.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS):
            if pb.get("source"):
                ssv = root / pb.get("source")
                params = _parameters(_parse(ssv, "SystemStructureParameterValues.xsd"), str(ssv))
            else:
                inline = pb.find("ssd:ParameterValues/ssv:ParameterSet", NS)
                params = _parameters(inline, f"{where}: '{name}' inline ParameterSet")
            for p in params:
                comp.parameters[pb.get("prefix", "") + p.name] = p
        components[name] = comp
    connections = []
    for c in system.findall("ssd:Connections/ssd:Connection", NS):
        se, sc, ee, ec = (c.get(k) for k in ("startElement", "startConnector", "endElement", "endConnector"))
        label = f"{where}: Connection {se}.{sc} -> {ee}.{ec}"
        if (se, sc) not in sizes or (ee, ec) not in sizes:
            raise SSPError(f"{label}: unknown component or connector")
        a, b = components[se].connectors, components[ee].connectors

        def ends(element, connector, attribute):
            n = sizes[element, connector]
            given = c.get(attribute)
            if given is not None:
                return [f"{connector}[{int(i)}]" for i in given.split()]
            return [f"{connector}[{i}]" for i in range(1, n + 1)] if n else [connector]
        starts, stops = ends(se, sc, "startIndices"), ends(ee, ec, "endIndices")
        if len(starts) != len(stops) or not all(s in a for s in starts) or not all(s in b for s in stops):
            raise SSPError(f"{label}: the two ends have different sizes or indices out of range")
        factor, offset = 1.0, 0.0
        if c.get("suppressUnitConversion", "false") not in ("true", "1"):
            factor, offset = unit_conversion(a[starts[0]].unit, b[stops[0]].unit, units, label)
        lt = c.find("ssc:LinearTransformation", NS)
        if lt is not None:
            f2 = _number(lt.get("factor", "1"), "ssc:LinearTransformation factor", label)
            o2 = _number(lt.get("offset", "0"), "ssc:LinearTransformation offset", label)
            factor, offset = f2 * factor, f2 * offset + o2
        connections += [Connection(se, s, ee, e, factor, offset) for s, e in zip(starts, stops)]
    start, stop, step = 0.0, None, None
    de = doc.find("ssd:DefaultExperiment", NS)
    if de is not None:
        start = _number(de.get("startTime", "0"), "startTime", where)
        stop = _number(de.get("stopTime"), "stopTime", where) if de.get("stopTime") is not None else None
        for a in de.findall("ssd:Annotations/ssc:Annotation", NS):
            fs = a.find("osp:Algorithm/osp:FixedStepAlgorithm", NS) if a.get("type") == OSP_ANNOTATION else None
            if fs is not None and fs.get("baseStepSize") is not None:
                step = _number(fs.get("baseStepSize"), "baseStepSize", where, positive=True)
    return SystemStructure(system.get("name"), root, ssd_path, components, connections, units,
                           start, stop, step)


# --- the slave -------------------------------------------------------------------------------

class _Plan:
    """One transfer list of element names as an FMI 3.0 call: the value references of the arrays
    (each once), the number of values, and where element k of the list is among them."""

    def __init__(self, slave: "Slave3", names: list[str]):
        vrs, offsets, total = [], {}, 0
        for n in names:
            vr, _, size = slave.vars[n].valueReference
            if vr not in offsets:
                offsets[vr] = total
                vrs.append(vr)
                total += size
        self.where = [offsets[slave.vars[n].valueReference[0]] + slave.vars[n].valueReference[1] for n in names]
        self.identity = self.where == list(range(total))
        self.vrs = (ctypes.c_uint32 * max(len(vrs), 1))(*vrs)
        self.nvr, self.nvalues = ctypes.c_size_t(len(vrs)), ctypes.c_size_t(total)
        self.scratch = (ctypes.c_double * max(total, 1))()
        self.names = names
        self.complete = sorted(self.where) == list(range(total))   # every element of each array


class Slave3(SlaveLog):
    """The master's slave for an FMI 3.0 co-simulation FMU (module docstring); same attributes
    and calls as ``slaves._Slave``."""

    fmi3 = True

    def __init__(self, name: str, fmu_path: Path, work_dir: Path, log=None, step_counter=None):
        from fmpy.fmi3 import FMU3Slave
        self.name = name
        self._step_counter = step_counter
        self.inputs, self.outputs, self.recorded = [], [], []
        self.md = read_model_description(str(fmu_path))
        if self.md.coSimulation is None:
            raise ValueError(f"FMU '{name}' ({fmu_path}) does not support co-simulation")
        unzip = extract(str(fmu_path), unzipdir=str(work_dir / name))
        self.vars = {}
        for v in self.md.modelVariables:
            typ = _TYPE.get(v.type, v.type)
            size = math.prod(v.shape) if v.shape else 1
            whole = SimpleNamespace(name=v.name, valueReference=(v.valueReference, None, size), type=typ,
                                    causality=v.causality, variability=v.variability, unit=v.unit,
                                    array=bool(v.shape))
            self.vars[v.name] = whole
            for i in range(size if v.shape else 0):
                self.vars[f"{v.name}[{i + 1}]"] = SimpleNamespace(
                    name=f"{v.name}[{i + 1}]", valueReference=(v.valueReference, i, size), type=typ,
                    causality=v.causality, variability=v.variability, unit=v.unit, array=False)
            if not v.shape:
                whole.valueReference = (v.valueReference, 0, 1)
        self.log_messages: list[str] = []
        self.last_problem = None
        self._log = log
        self._comp = None
        self.fmu3 = FMU3Slave(guid=self.md.guid, unzipDirectory=unzip,
                              modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu = _Fmi2Names(self)
        self.in_vr = self.in_buf = self.out_vr = self.out_buf = None
        self.n_in = self.n_out = 0
        self.n_in_step = self.n_out_step = 0
        self._plans: dict = {}

    def real_outputs(self) -> list[str]:
        return [n for n, v in self.vars.items() if v.causality == "output" and v.type == "Real" and not v.array]

    def instantiate(self, on_log) -> None:
        def log(env, status, category, message):
            on_log(self.name, status, message.decode("utf-8", "replace") if message else "")
        self.fmu3.instantiate(loggingOn=True, logMessage=log)
        self.bind_step_calls()

    def bind_step_calls(self) -> None:
        bare = ctypes.CFUNCTYPE(ctypes.c_int)
        dll = self.fmu3.dll
        self._comp = ctypes.c_void_p(self.fmu3.component)
        self._get3, self._set3, self._do3 = (bare(ctypes.cast(getattr(dll, f), ctypes.c_void_p).value)
                                             for f in ("fmi3GetFloat64", "fmi3SetFloat64", "fmi3DoStep"))
        self._flags = [ctypes.c_bool() for _ in range(3)]
        self._last = ctypes.c_double()
        self._true = ctypes.c_bool(True)

    def vr(self, var: str):
        return self.vars[var].valueReference

    def set_io(self, inputs, outputs, recorded, n_in_step=None, n_out_step=None) -> None:
        self.inputs, self.outputs, self.recorded = list(inputs), list(outputs), list(recorded)
        self.n_in, self.n_out, self.n_rec = len(inputs), len(outputs), len(recorded)
        self.n_in_step = self.n_in if n_in_step is None else n_in_step
        self.n_out_step = self.n_out if n_out_step is None else n_out_step
        size = ctypes.c_size_t
        self.in_vr, self.out_vr, self.rec_vr = (ctypes.c_uint32 * 1)(), (ctypes.c_uint32 * 1)(), (ctypes.c_uint32 * 1)()
        self.in_buf = (ctypes.c_double * self.n_in)()
        self.out_buf = (ctypes.c_double * self.n_out)()
        self.rec_buf = (ctypes.c_double * self.n_rec)()
        self.c_in, self.c_in_step = size(self.n_in), size(self.n_in_step)
        self.c_out, self.c_out_step, self.c_rec = size(self.n_out), size(self.n_out_step), size(self.n_rec)
        self._plans = {}
        for vr, counts, names in ((self.in_vr, (self.c_in, self.c_in_step), inputs),
                                  (self.out_vr, (self.c_out, self.c_out_step), outputs),
                                  (self.rec_vr, (self.c_rec,), recorded)):
            for c in counts:
                plan = _Plan(self, names[:c.value])
                if vr is self.in_vr and not plan.complete:
                    raise ValueError(f"'{self.name}': an FMI 3.0 array input is set whole: connect every "
                                     f"element of the arrays among {plan.names}")
                self._plans[id(vr), id(c)] = plan

    def _get(self, comp, vr, n, buf) -> int:
        plan = self._plans[id(vr), id(n)]
        if plan.identity:
            return self._get3(comp, plan.vrs, plan.nvr, buf, plan.nvalues)
        status = self._get3(comp, plan.vrs, plan.nvr, plan.scratch, plan.nvalues)
        scratch = plan.scratch
        for k, j in enumerate(plan.where):
            buf[k] = scratch[j]
        return status

    def _set(self, comp, vr, n, buf) -> int:
        plan = self._plans[id(vr), id(n)]
        if plan.identity:
            return self._set3(comp, plan.vrs, plan.nvr, buf, plan.nvalues)
        scratch = plan.scratch
        for k, j in enumerate(plan.where):
            scratch[j] = buf[k]
        return self._set3(comp, plan.vrs, plan.nvr, scratch, plan.nvalues)

    def _do(self, comp, t, h, _no_set_prior) -> int:
        ev, term, early = self._flags
        return self._do3(comp, t, h, self._true, ctypes.byref(ev), ctypes.byref(term), ctypes.byref(early),
                         ctypes.byref(self._last))

    def check(self, status: int, function: str, t: float) -> None:
        if status > 1:
            raise FMUError(self.name, function.replace("fmi2", "fmi3").replace("Real", "Float64"), t,
                           status, self.detail())


class _Fmi2Names:
    """The FMI 2.0-named calls the master makes on ``slave.fmu`` during set-up, value reads and
    checkpoints, on the FMI 3.0 instance."""

    def __init__(self, slave: Slave3):
        self._s = slave
        self._times = (0.0, None)

    def setupExperiment(self, startTime=0.0, stopTime=None, **_):
        self._times = (startTime, stopTime)

    def enterInitializationMode(self):
        self._s.fmu3.enterInitializationMode(startTime=self._times[0], stopTime=self._times[1])

    def exitInitializationMode(self):
        self._s.fmu3.exitInitializationMode()   # co-simulation without event mode: step mode

    def _set(self, setter, refs, values):
        flat = []
        vrs = []
        for (vr, index, size), value in zip(refs, values):
            if index is None and size > 1:
                value = list(value) if isinstance(value, (list, tuple)) else [value]
                if len(value) != size:
                    raise ValueError(f"array of {size} values, got {len(value)}")
                flat += value
            elif size > 1:
                raise ValueError("an element of an FMI 3.0 array cannot be set alone: set the whole array")
            else:
                flat.append(value)
            vrs.append(vr)
        setter(vrs, flat)

    def setReal(self, refs, values):
        self._set(self._s.fmu3.setFloat64, refs, [v if isinstance(v, list) else float(v) for v in values])

    def setInteger(self, refs, values):
        self._set(self._s.fmu3.setInt32, refs, values)

    def setBoolean(self, refs, values):
        self._set(self._s.fmu3.setBoolean, refs, values)

    def setString(self, refs, values):
        self._set(self._s.fmu3.setString, refs, values)

    def getReal(self, refs):
        out = []
        for vr, index, size in refs:
            values = self._s.fmu3.getFloat64([vr], nValues=size)
            out += values if index is None else [values[index]]
        return out

    def getFMUstate(self):
        return self._s.fmu3.getFMUState()

    def setFMUstate(self, state):
        self._s.fmu3.setFMUState(state)

    def freeFMUstate(self, state):
        self._s.fmu3.freeFMUState(state)

    def serializeFMUstate(self, state):
        return self._s.fmu3.serializeFMUState(state)

    def deSerializeFMUstate(self, blob):
        return self._s.fmu3.deserializeFMUState(blob)

    def terminate(self):
        self._s.fmu3.terminate()

    def freeInstance(self):
        self._s.fmu3.freeInstance()
