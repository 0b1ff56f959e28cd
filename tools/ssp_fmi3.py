"""The SSP 2.0 case of the FMI 3.0 FMUs: ``ssp/ariane4`` -> ``ssp/ariane4_fmi3`` (``make ssp``).

    python tools/ssp_fmi3.py [--source ssp/ariane4] [--out ssp/ariane4_fmi3]

The FMI 2.0 case stays the one source of the case's values (ssp/make_cases.py writes it); this
derives the FMI 3.0 one from it, SSD and parameter sets, with the same components, FMU file
names (packed from fmus/fmi3/ by ``tools/pack_ssp.py --fmus fmus/fmi3``), connections, units
and values, written as SSP 2.0:

* ``version="2.0"``; connector types ``ssc:Float64`` (FMI 2.0 Real) and ``ssc:Int32``;
* the three scalar connectors ``v.x``, ``v.y``, ``v.z`` of a vector become one array connector
  ``v`` with ``<ssc:Dimension size="3"/>`` (the FMI 3.0 FMUs' Float64 arrays), and the three
  connections between two vectors one connection of the whole arrays;
* in the parameter sets, ``ssv:Float64`` / ``ssv:Int32``, a vector parameter as one array value
  (``value="x y z"``, row-major as SSP 2.0 says).

docs/interop.md, section "FMI 3.0".
"""
from __future__ import annotations

import argparse
import copy
import sys
from pathlib import Path

from lxml import etree

REPO = Path(__file__).resolve().parents[1]
SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
NS = {"ssd": SSD, "ssc": SSC, "ssv": SSV}
COMPONENTS = ("x", "y", "z")
TYPES = {"Real": "Float64", "Integer": "Int32"}


def _vector_of(name: str):
    """``('r_N', 0)`` for ``'r_N.x'``; None for a scalar name."""
    base, dot, c = name.rpartition(".")
    return (base, COMPONENTS.index(c)) if dot and c in COMPONENTS else None


def _retype(parent: etree._Element, ns: str) -> None:
    for old, new in TYPES.items():
        for el in parent.findall(f"{{{ns}}}{old}"):
            el.tag = f"{{{ns}}}{new}"


def convert_ssd(root: etree._Element, case: str) -> etree._Element:
    root = copy.deepcopy(root)
    root.set("version", "2.0")
    root.set("name", case)
    system = root.find("ssd:System", NS)
    system.set("name", case)
    for comp in system.iterfind("ssd:Elements/ssd:Component", NS):
        connectors = comp.find("ssd:Connectors", NS)
        if connectors is None:
            continue
        done = set()
        for c, base, index in _retyped_vectors(connectors, SSC):
            if base in done:
                connectors.remove(c)
                continue
            if index != 0:
                raise SystemExit(f"error: {comp.get('name')}.{c.get('name')}: a vector's connectors must "
                                 "come in the order x, y, z")
            done.add(base)
            c.set("name", base)
            etree.SubElement(c, f"{{{SSC}}}Dimension", size=str(len(COMPONENTS)))
    connections = system.find("ssd:Connections", NS)
    if connections is not None:
        seen = {}
        for c in list(connections):
            if not isinstance(c.tag, str):
                continue
            a, b = _vector_of(c.get("startConnector")), _vector_of(c.get("endConnector"))
            if a is None and b is None:
                continue
            if a is None or b is None or a[1] != b[1]:
                raise SystemExit(f"error: connection {c.get('startConnector')} -> {c.get('endConnector')}: "
                                 "only whole vectors are connected (x to x, y to y, z to z)")
            key = (c.get("startElement"), a[0], c.get("endElement"), b[0])
            lt = c.find("ssc:LinearTransformation", NS)
            rest = b"" if lt is None else etree.tostring(lt)
            if key in seen:
                if seen[key] != rest:
                    raise SystemExit(f"error: connection {key}: the components of a vector are "
                                     "transformed differently")
                connections.remove(c)
                continue
            seen[key] = rest
            c.set("startConnector", a[0])
            c.set("endConnector", b[0])
    return root


def _retyped_vectors(parent: etree._Element, namespace: str):
    """Retype every child element of ``parent`` into ``namespace`` (:func:`_retype`) and yield
    ``(child, base, index)`` for those that are a component of a vector (``base.x`` ...)."""
    for child in list(parent):
        if not isinstance(child.tag, str):
            continue
        _retype(child, namespace)
        vec = _vector_of(child.get("name"))
        if vec is not None:
            yield (child, *vec)


def convert_ssv(root: etree._Element, case: str) -> etree._Element:
    root = copy.deepcopy(root)
    root.set("version", "2.0")
    root.set("name", case)
    params = root.find("ssv:Parameters", NS)
    vectors = {}
    for p, base, index in _retyped_vectors(params, SSV):
        value = p.find("ssv:Float64", NS)
        if base not in vectors:
            vectors[base] = (p, value, [None] * len(COMPONENTS))
            p.set("name", base)
        else:
            params.remove(p)
        first, first_value, values = vectors[base]
        if value.get("unit") != first_value.get("unit"):
            raise SystemExit(f"error: parameter {base}: its components have different units")
        values[index] = value.get("value")
    for base, (p, value, values) in vectors.items():
        if None in values:
            raise SystemExit(f"error: parameter {base}: components {COMPONENTS} are not all given")
        value.set("value", " ".join(values))
    return root


def convert(source: Path, out: Path) -> list[Path]:
    """Write ``out/SystemStructure.ssd`` and ``out/resources/*.ssv`` from the case ``source``."""
    parser = etree.XMLParser(remove_blank_text=False, resolve_entities=False, no_network=True)
    case = out.name
    written = []
    (out / "resources").mkdir(parents=True, exist_ok=True)
    ssd = convert_ssd(etree.parse(str(source / "SystemStructure.ssd"), parser).getroot(), case)
    ssd.addprevious(etree.Comment(f" Generated by tools/ssp_fmi3.py from ssp/{source.name} (do not edit): "
                                  "SSP 2.0, FMI 3.0 FMUs, vectors as arrays "))
    ssd.getprevious().tail = "\n"
    target = out / "SystemStructure.ssd"
    etree.ElementTree(ssd).write(str(target), xml_declaration=True, encoding="UTF-8")
    written.append(target)
    for ssv in sorted((source / "resources").glob("*.ssv")):
        target = out / "resources" / ssv.name
        root = convert_ssv(etree.parse(str(ssv), parser).getroot(), case)
        etree.ElementTree(root).write(str(target), xml_declaration=True, encoding="UTF-8")
        written.append(target)
    return written


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--source", type=Path, default=REPO / "ssp" / "ariane4")
    p.add_argument("--out", type=Path, default=REPO / "ssp" / "ariane4_fmi3")
    args = p.parse_args(argv)
    for path in convert(args.source, args.out):
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
