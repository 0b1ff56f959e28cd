"""Pack an SSP case folder with the built FMUs into an ``.ssp`` archive.

``pack(folder, fmus)`` is the library function; ``tools/pack_ssp.py`` is its command line
(``make ssp``).  It lives in ``orchestrator/`` because the orchestrator packs variants itself
(``validate.make_variant``) and ``orchestrator`` must not import ``tools`` (docs/architecture.md).

The archive holds ``SystemStructure.ssd`` at its root, the folder's ``resources/`` (parameter
sets) and, in ``resources/``, every FMU that a Component's ``source`` names (taken from ``fmus``).
"""
from __future__ import annotations

import zipfile
from pathlib import Path

from lxml import etree

NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription"}


def pack(folder: Path, fmus: Path, out: Path | None = None) -> Path:
    ssd = folder / "SystemStructure.ssd"
    if not ssd.is_file():
        raise SystemExit(f"error: {folder}: no SystemStructure.ssd")
    out = out or folder.with_suffix(".ssp")
    sources = [c.get("source") for c in etree.parse(str(ssd)).getroot().iterfind(".//ssd:Component", NS)]
    tmp = out.with_suffix(".ssp.tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.write(ssd, "SystemStructure.ssd")
        for f in sorted((folder / "resources").rglob("*")):
            if f.is_file() and f.suffix != ".fmu":
                zf.write(f, f.relative_to(folder).as_posix())
        for src in sources:
            fmu = fmus / Path(src).name
            if not fmu.is_file():
                tmp.unlink()
                raise SystemExit(f"error: {ssd}: FMU '{src}' not found in {fmus} (run 'make fmus')")
            zf.write(fmu, src)
    tmp.replace(out)                      # atomic: never a half-written archive
    return out
