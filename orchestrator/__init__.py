"""The co-simulation master and its studies.

Importing the package puts the repository's ``src/`` on ``sys.path`` (once, here), so that
``eddybrake`` and ``fmu_common`` import from a checkout without the editable install; the
modules that can run as a script import this package first (``import orchestrator``).
"""
import sys as _sys
from pathlib import Path as _Path

_SRC = str(_Path(__file__).resolve().parent.parent / "src")
if _SRC not in _sys.path:
    _sys.path.insert(0, _SRC)
