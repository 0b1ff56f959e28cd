"""Pack SSP case folders with the built FMUs: ``ssp/<case>/`` + ``fmus/*.fmu`` -> ``ssp/<case>.ssp``.

    python tools/pack_ssp.py [--fmus fmus/] [CASE_FOLDER ...]

The archive holds ``SystemStructure.ssd`` at its root, the folder's ``resources/`` (parameter
sets) and, in ``resources/``, every FMU that a Component's ``source`` names (taken from
``--fmus``; ``orchestrator/ssp_pack.py`` does the packing).  Default: every folder of ``ssp/`` that has a SystemStructure.ssd.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from orchestrator.ssp_pack import pack  # noqa: E402  (the library function; re-exported here)

__all__ = ["pack", "main"]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("folders", nargs="*", type=Path)
    p.add_argument("--fmus", type=Path, default=REPO / "fmus")
    args = p.parse_args(argv)
    folders = args.folders or sorted(d for d in (REPO / "ssp").iterdir() if (d / "SystemStructure.ssd").is_file())
    for folder in folders:
        print(f"packed {pack(folder, args.fmus)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
