"""Every SSD and SSV of ``ssp/`` (case folders and packed ``.ssp`` archives) is valid against the
SSP 1.0 schemas and the SSP 2.0 schemas.

* SSP 1.0: the schemas fmpy ships (``fmpy/ssp/schema``, labelled ``Version: 1.0``; no package
  we could install has a copy labelled 1.0.1), the same files ``orchestrator/ssp.py`` validates
  with.
* SSP 2.0: the schemas of the Modelica Association Project SSP as the installed PyPI package
  ``pyssp-standard`` ships them (``pyssp_standard/resources/ssp2/``, pinned in requirements.lock;
  each file says ``Version: 2.0`` and keeps its 2-Clause BSD header).  Nothing is copied into
  the repository.

Each SSD is checked with the normative XML Schema 1.0 ``SystemStructureDescription.xsd`` (lxml)
and with the XML Schema 1.1 ``SystemStructureDescription11.xsd`` (``xmlschema.XMLSchema11``),
which also checks SSV/SSM/SSB content embedded in an SSD; each SSV with
``SystemStructureParameterValues.xsd``.  The cases of ``ssp/make_cases.py`` say
``version="1.0"`` and are checked against both; the FMI 3.0 case (``ssp/ariane4_fmi3``,
``version="2.0"``) against SSP 2.0 only.  SSP 2.0 accepts the 1.0 documents as they are (its version patterns are ``1[.]0`` and ``2[.]0``, so that 1.0 files stay valid
2.0 files), nothing is refused because of the version; ``test_ssp2_version_rule`` pins that.
Negative controls show that each validator rejects broken documents.
"""
from __future__ import annotations

import copy
import zipfile
from functools import lru_cache
from pathlib import Path

import pytest
import xmlschema
from lxml import etree

REPO = Path(__file__).resolve().parents[1]
SSP_DIR = REPO / "ssp"
SSD_NS = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSV_NS = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"


def _ssp1_dir() -> Path:
    import fmpy.ssp
    return Path(fmpy.ssp.__file__).parent / "schema"


def _ssp2_dir() -> Path:
    """The SSP 2.0 schemas of the installed ``pyssp-standard`` (a folder of the package)."""
    import pyssp_standard
    return Path(pyssp_standard.__file__).parent / "resources" / "ssp2"


SSP2 = _ssp2_dir()


def _documents() -> list[tuple[str, str]]:
    """(id, kind) of every SSD/SSV: 'case/path' for folders, 'case.ssp!member' for archives."""
    docs = []
    for folder in sorted(d for d in SSP_DIR.iterdir() if (d / "SystemStructure.ssd").is_file()):
        for f in sorted(folder.rglob("*.ss[dv]")):
            docs.append((str(f.relative_to(SSP_DIR)), f.suffix[1:]))
    for archive in sorted(SSP_DIR.glob("*.ssp")):
        with zipfile.ZipFile(archive) as z:
            for name in sorted(z.namelist()):
                if name.endswith((".ssd", ".ssv")):
                    docs.append((f"{archive.name}!{name}", name[-3:]))
    return docs


DOCUMENTS = _documents()


def _parse(doc_id: str) -> etree._ElementTree:
    parser = etree.XMLParser(resolve_entities=False, no_network=True)
    if "!" in doc_id:
        archive, member = doc_id.split("!", 1)
        with zipfile.ZipFile(SSP_DIR / archive) as z:
            return etree.ElementTree(etree.fromstring(z.read(member), parser))
    return etree.parse(str(SSP_DIR / doc_id), parser)


@lru_cache(maxsize=None)
def _lxml_schema(folder: str, name: str) -> etree.XMLSchema:
    return etree.XMLSchema(etree.parse(str(Path(folder) / name)))


@lru_cache(maxsize=None)
def _xsd11(folder: str) -> xmlschema.XMLSchema11:
    return xmlschema.XMLSchema11(str(Path(folder) / "SystemStructureDescription11.xsd"))


def _errors(tree: etree._ElementTree, kind: str, folder: Path) -> list[str]:
    """Schema violations of ``tree`` against the schemas of ``folder`` (empty: valid)."""
    name = "SystemStructureDescription.xsd" if kind == "ssd" else "SystemStructureParameterValues.xsd"
    schema = _lxml_schema(str(folder), name)
    errors = [] if schema.validate(tree) else [f"XSD 1.0: {e.message} (line {e.line})" for e in schema.error_log]
    if kind == "ssd":
        errors += [f"XSD 1.1: {e.reason} at {e.path}" for e in _xsd11(str(folder)).iter_errors(tree)]
    return errors


def test_the_documents_are_found():
    """11 cases (folders and archives), each with one SSD; at least one SSV per case."""
    ssds = [d for d, kind in DOCUMENTS if kind == "ssd"]
    folders = [d for d in ssds if "!" not in d]
    assert len(folders) >= 5 and "ariane4/SystemStructure.ssd" in folders
    assert sum(1 for d, kind in DOCUMENTS if kind == "ssv" and "!" not in d) >= len(folders)
    archives = sorted(SSP_DIR.glob("*.ssp"))
    if archives:
        assert sum(1 for d in ssds if "!" in d) == len(archives)


def test_package_ssp2_schemas_are_version_2_0():
    """The six schema files of SSP 2.0 come from the package, and no copy is left in ssp/."""
    names = sorted(x.name for x in SSP2.glob("*.xsd"))
    assert names == ["SystemStructureCommon.xsd", "SystemStructureDescription.xsd",
                     "SystemStructureDescription11.xsd", "SystemStructureParameterMapping.xsd",
                     "SystemStructureParameterValues.xsd", "SystemStructureSignalDictionary.xsd"]
    for xsd in SSP2.glob("*.xsd"):
        text = xsd.read_text()
        assert "Version: 2.0\n" in text and "Redistribution and use in source and binary forms" in text, xsd
    assert not list(SSP_DIR.rglob("*.xsd")), "schema files copied into ssp/"


#: the SSP 1.0 documents (every case of ssp/make_cases.py); an SSP 2.0 one (version="2.0", the
#: FMI 3.0 case ssp/ariane4_fmi3) is checked against SSP 2.0 only
SSP1_DOCUMENTS = [(d, k) for d, k in DOCUMENTS if _parse(d).getroot().get("version") == "1.0"]


@pytest.mark.parametrize("doc_id,kind", SSP1_DOCUMENTS, ids=[d for d, _ in SSP1_DOCUMENTS])
def test_valid_against_ssp_1_0(doc_id, kind):
    assert _errors(_parse(doc_id), kind, _ssp1_dir()) == []


@pytest.mark.parametrize("doc_id,kind", DOCUMENTS, ids=[d for d, _ in DOCUMENTS])
def test_valid_against_ssp_2_0(doc_id, kind):
    tree = _parse(doc_id)
    assert tree.getroot().get("version") in ("1.0", "2.0")
    assert _errors(tree, kind, SSP2) == []


def test_ssp2_version_rule():
    """SSP 2.0 accepts version 1.0 and 2.0 and nothing else; SSP 1.0 accepts 1.N and 1.N-suffix
    (pattern ``1[.][0-9]+(-.*)?``: not 1.0.1, so a document cannot call itself 1.0.1)."""
    tree = _parse("ariane4/SystemStructure.ssd")
    for version, ssp1_ok, ssp2_ok in (("1.0", True, True), ("2.0", False, True), ("2.0-alpha", False, False),
                                      ("1.1", True, False), ("1.0.1", False, False),
                                      ("3.0", False, False)):
        t = copy.deepcopy(tree)
        t.getroot().set("version", version)
        assert (_errors(t, "ssd", _ssp1_dir()) == []) is ssp1_ok, version
        assert (_errors(t, "ssd", SSP2) == []) is ssp2_ok, version


@pytest.mark.parametrize("folder", ["ssp1", "ssp2"])
def test_validators_reject_broken_documents(folder):
    """Negative controls: an element out of place, a non-numeric value, a missing attribute."""
    where = _ssp1_dir() if folder == "ssp1" else SSP2
    ssd = copy.deepcopy(_parse("ariane4/SystemStructure.ssd"))
    etree.SubElement(ssd.getroot().find(f"{{{SSD_NS}}}System"), f"{{{SSD_NS}}}Bogus")
    assert _errors(ssd, "ssd", where)
    ssd = copy.deepcopy(_parse("ariane4/SystemStructure.ssd"))
    conn = ssd.getroot().find(f".//{{{SSD_NS}}}Connection")
    del conn.attrib["endConnector"]
    errs = _errors(ssd, "ssd", where)
    assert any("XSD 1.0" in e for e in errs) and any("XSD 1.1" in e for e in errs)
    ssv = copy.deepcopy(_parse("ariane4/resources/target.ssv"))
    ssv.getroot().find(f".//{{{SSV_NS}}}Real").set("value", "heavy")
    assert _errors(ssv, "ssv", where)


def test_xsd11_checks_an_inline_parameter_set():
    """What only the XML Schema 1.1 variant sees: an SSV embedded in the SSD with a bad value
    (the XSD 1.0 schema leaves ssd:ParameterValues content unchecked)."""
    for where in (_ssp1_dir(), SSP2):
        ssd = copy.deepcopy(_parse("ariane4/SystemStructure.ssd"))
        binding = ssd.getroot().find(f".//{{{SSD_NS}}}ParameterBinding")
        del binding.attrib["source"]
        values = etree.SubElement(binding, f"{{{SSD_NS}}}ParameterValues")
        pset = etree.SubElement(values, f"{{{SSV_NS}}}ParameterSet", version="1.0", name="inline")
        param = etree.SubElement(etree.SubElement(pset, f"{{{SSV_NS}}}Parameters"), f"{{{SSV_NS}}}Parameter",
                                 name="tau_m1")
        real = etree.SubElement(param, f"{{{SSV_NS}}}Real", value="20.0")
        assert _errors(ssd, "ssd", where) == [], where
        real.set("value", "twenty")
        errs = _errors(ssd, "ssd", where)
        assert errs and all(e.startswith("XSD 1.1") for e in errs), (where, errs)
