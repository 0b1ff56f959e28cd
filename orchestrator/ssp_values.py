"""The documents of an SSP below its system structure: reading and schema-checking SSP XML,
numbers, units (``ssc:Units`` and the conversion between two of them) and parameter sets (``.ssv``
files and inline ``ssv:ParameterSet``), and the one error type, :class:`SSPError`.

The SSD reader (orchestrator/ssp.py, which re-exports these names) and the SSP 2.0 reader of the
FMI 3.0 cases (orchestrator/fmi3.py) build on them.

Units: a value in unit ``a`` is ``factor_a * value + offset_a`` in SI base units, with the base
units' exponents (``ssc:BaseUnit``); two units convert into each other only
when their exponents agree (:func:`unit_conversion`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from lxml import etree

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "ssm": "http://ssp-standard.org/SSP1/SystemStructureParameterMapping",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
}
TYPES = ("Real", "Integer", "Boolean", "String", "Enumeration", "Binary")
BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


def one_line(text: str) -> str:
    """``text`` with line breaks and other control characters written as escapes (``\\n``,
    ``\\x00``), so that a message stays one line whatever the documents contain."""
    if text.isprintable():
        return text
    out = []
    for c in str(text):
        if c.isprintable() or c == " ":
            out.append(c)
        elif c in "\n\r\t":
            out.append({"\n": "\\n", "\r": "\\r", "\t": "\\t"}[c])
        else:
            out.append(c.encode("unicode_escape").decode("ascii"))
    return "".join(out)


class SSPError(Exception):
    """A problem in an SSP document: one line naming the file, the element and the problem."""

    def __init__(self, message: str):
        super().__init__(one_line(str(message)))


@dataclass(frozen=True)
class Unit:
    """An SSP unit: SI base-unit exponents, and value_SI = factor * value + offset."""
    name: str
    exponents: tuple[int, ...]
    factor: float = 1.0
    offset: float = 0.0



@dataclass
class Parameter:
    name: str
    type: str
    value: float | int | bool | str
    unit: str | None
    origin: str          # "file: element" where the value came from, for error messages



# --- schema validation -------------------------------------------------------------------------

_SCHEMAS: dict[str, etree.XMLSchema] = {}


def _schema(name: str) -> etree.XMLSchema:
    if name not in _SCHEMAS:
        import fmpy.ssp
        path = Path(fmpy.ssp.__file__).parent / "schema" / name
        _SCHEMAS[name] = etree.XMLSchema(etree.parse(str(path)))
    return _SCHEMAS[name]


def _schema_check(tree, schema_name: str, path: str, what: str = "") -> None:
    """SSPError ``<path>:<line>: [<what>: ]schema violation: <message>`` if ``tree`` is not valid."""
    schema = _schema(schema_name)
    if not schema.validate(tree):
        err = schema.error_log.last_error
        message = err.message
        for prefix, uri in NS.items():   # '{http://ssp-standard.org/SSP1/...}Connection' -> 'ssd:Connection'
            message = message.replace("{" + uri + "}", prefix + ":")
        raise SSPError(f"{path}:{err.line}: {what + ': ' if what else ''}schema violation: {message}")


def _is_file(path: Path) -> bool:
    """``path.is_file()`` that says False instead of raising (names too long, ...)."""
    try:
        return path.is_file()
    except (OSError, ValueError):
        return False


def _number(raw, what: str, where: str, positive: bool = False, nonzero: bool = False) -> float:
    """A finite float from an attribute; SSPError naming ``what`` otherwise."""
    try:
        value = float(raw)
    except (TypeError, ValueError):
        raise SSPError(f"{where}: {what} must be a number, got {raw!r}") from None
    if not math.isfinite(value):
        raise SSPError(f"{where}: {what} must be finite, got {raw}")
    if positive and not value > 0:
        raise SSPError(f"{where}: {what} must be > 0, got {raw}")
    if nonzero and value == 0:
        raise SSPError(f"{where}: {what} must not be 0")
    return value


def _parse_xml(path: Path, schema_name: str) -> etree._Element:
    try:
        tree = etree.parse(str(path), etree.XMLParser(resolve_entities=False, no_network=True,
                                                      huge_tree=False))
    except OSError as exc:
        raise SSPError(f"{path}: cannot read: {exc}") from None
    except etree.XMLSyntaxError as exc:
        raise SSPError(f"{path}:{exc.lineno}: malformed XML: {exc.msg}") from None
    except (ValueError, RecursionError, MemoryError) as exc:   # lxml's own limits
        raise SSPError(f"{path}: cannot parse: {type(exc).__name__}: {exc}") from None
    _schema_check(tree, schema_name, str(path))
    return tree.getroot()


# --- units ---------------------------------------------------------------------------------------

def _parse_units(el: etree._Element | None, where: str) -> dict[str, Unit]:
    units: dict[str, Unit] = {}
    if el is None:
        return units
    for u in el.findall("ssc:Unit", NS):
        name = u.get("name")
        bu = u.find("ssc:BaseUnit", NS)
        if bu is None:
            raise SSPError(f"{where}: Unit '{name}' has no BaseUnit")
        try:
            exps = tuple(int(bu.get(b, "0")) for b in BASE_UNITS)
        except ValueError:
            raise SSPError(f"{where}: Unit '{name}': base-unit exponents must be integers") from None
        here = f"{where}: Unit '{name}' BaseUnit"
        units[name] = Unit(name, exps, _number(bu.get("factor", "1"), "factor", here, nonzero=True),
                           _number(bu.get("offset", "0"), "offset", here))
    return units


def unit_conversion(from_unit: str | None, to_unit: str | None, units: dict[str, Unit],
                    where: str) -> tuple[float, float]:
    """(factor, offset) so that value_to = factor * value_from + offset.

    Raises SSPError when the units are not defined or have different base-unit exponents.
    """
    if from_unit == to_unit or from_unit is None or to_unit is None:
        return 1.0, 0.0
    for u in (from_unit, to_unit):
        if u not in units:
            raise SSPError(f"{where}: unit '{u}' is not defined in ssd:Units")
    a, b = units[from_unit], units[to_unit]
    for u in (a, b):
        if not (math.isfinite(u.factor) and u.factor != 0 and math.isfinite(u.offset)):
            raise SSPError(f"{where}: unit '{u.name}' has factor {u.factor} and offset {u.offset}: the factor "
                           "must be finite and not 0, the offset finite")
    if a.exponents != b.exponents:
        raise SSPError(f"{where}: unit mismatch: '{from_unit}' cannot be converted to '{to_unit}'")
    # SI = a.factor * x + a.offset ; y = (SI - b.offset) / b.factor
    return a.factor / b.factor, (a.offset - b.offset) / b.factor


# --- parameter sets ------------------------------------------------------------------------------

def _read_value(typ: str, raw: str | None, where: str):
    if raw is None:
        raise SSPError(f"{where}: ssv:{typ} has no value attribute")
    if typ == "Real":
        return _number(raw, "value", where)
    if typ == "Integer":
        try:
            value = int(raw.strip())
        except ValueError:
            raise SSPError(f"{where}: value must be an integer, got {raw!r}") from None
        if not -2 ** 31 <= value < 2 ** 31:
            raise SSPError(f"{where}: value must be a 32-bit integer (FMI 2.0), got {raw}")
        return value
    if typ == "Boolean":
        if raw.strip() not in ("true", "false", "1", "0"):
            raise SSPError(f"{where}: value must be true or false, got {raw!r}")
        return raw.strip() in ("true", "1")
    return raw


def parse_parameter_set(root: etree._Element, where: str) -> tuple[list[Parameter], dict[str, Unit]]:
    """Parameters and units of an ``ssv:ParameterSet`` element."""
    units = _parse_units(root.find("ssv:Units", NS), where)
    params = []
    for p in root.find("ssv:Parameters", NS).findall("ssv:Parameter", NS):
        name = p.get("name")
        for typ in TYPES:
            v = p.find(f"ssv:{typ}", NS)
            if v is not None:
                here = f"{where}: Parameter '{name}'"
                if typ == "Binary":
                    raise SSPError(f"{here}: Binary parameters are not supported")
                params.append(Parameter(name, typ, _read_value(typ, v.get("value"), here),
                                        v.get("unit"), here))
                break
    return params, units


def load_ssv(path: Path) -> tuple[list[Parameter], dict[str, Unit]]:
    root = _parse_xml(path, "SystemStructureParameterValues.xsd")
    return parse_parameter_set(root, str(path))
