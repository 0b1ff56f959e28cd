"""The compiled hot path of the physics core, and the choice between it and the Python reference.

The pure-Python modules of this package (``vec``, ``coil``, ``eddy``, ``gravity_gradient``,
``rigid_body``, ``bodies``, ``guidance``) are the one readable reference of every equation.  The
per-step work of the three FMUs also exists compiled: C99 extension modules built from
``src/eddybrake/csrc/_c*.c`` by ``tools/build_ccore.py`` (``make fmus`` runs it) next to the
Python modules, ``eddybrake/_cNAME<EXT_SUFFIX>``, shipped inside each FMU's ``resources/`` for
the platform it was built on.  The C follows the Python reference operation for operation, and
the agreement tests (``tests/test_compiled_*.py``) hold the two together.

Where a compiled module cannot be loaded (another platform or Python version, a file missing,
or the environment variable ``EDDYBRAKE_PURE_PYTHON=1``) the models run the Python reference;
:func:`load` says why.  ``EDDYBRAKE_CCORE_DIR=<folder>`` loads the modules from another folder
(the sanitizer build of the test suite).
"""
from __future__ import annotations

import importlib
import importlib.machinery
import importlib.util
import os
import sys

#: Set to 1 (or any value but "", "0") to force the pure-Python reference everywhere.
FORCE_PYTHON_ENV = "EDDYBRAKE_PURE_PYTHON"
#: Folder to load the compiled modules from instead of this package's own (debug builds).
CCORE_DIR_ENV = "EDDYBRAKE_CCORE_DIR"

#: The choices of a model's ``core`` argument.
CORES = ("auto", "compiled", "python")

_cache: dict[tuple[str, str], tuple[object, str]] = {}


def forced_python() -> bool:
    """True when ``EDDYBRAKE_PURE_PYTHON`` asks for the pure-Python reference."""
    return os.environ.get(FORCE_PYTHON_ENV, "") not in ("", "0")


def _import(name: str, folder: str):
    if not folder:
        return importlib.import_module(f"{__package__}.{name}")
    path = os.path.join(folder, name + importlib.machinery.EXTENSION_SUFFIXES[0])
    full = f"{__package__}.{name}"
    loader = importlib.machinery.ExtensionFileLoader(full, path)
    spec = importlib.util.spec_from_file_location(full, path, loader=loader)
    if spec is None or not os.path.isfile(path):
        raise ImportError(f"no file {path}")
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    sys.modules[full] = module
    return module


def load(name: str) -> tuple[object | None, str]:
    """``(module, "")`` for the compiled module ``eddybrake.<name>``, or ``(None, reason)``.

    ``reason`` is one line for a log: the environment variable that forced the Python path, or
    the import error (file missing, built for another Python or platform).
    """
    if forced_python():
        return None, f"{FORCE_PYTHON_ENV}={os.environ[FORCE_PYTHON_ENV]} forces the pure-Python reference"
    folder = os.environ.get(CCORE_DIR_ENV, "")
    key = (name, folder)
    if key not in _cache:
        try:
            _cache[key] = (_import(name, folder), "")
        except ImportError as exc:     # missing, or built for another interpreter / platform
            _cache[key] = (None, f"compiled module eddybrake.{name} cannot be loaded ({exc}); "
                                 f"running the pure-Python reference")
    return _cache[key]


def select(name: str, core: str = "auto") -> tuple[object | None, str]:
    """The module a model with ``core`` ("auto", "compiled", "python") runs: ``(module, "")``,
    ``(None, reason)`` for the Python reference; ``ValueError`` when ``core="compiled"`` and the
    module cannot be loaded, or for an unknown ``core``."""
    if core not in CORES:
        raise ValueError(f"core must be one of {CORES}, got {core!r}")
    if core == "python":
        return None, "core='python' asks for the pure-Python reference"
    module, reason = load(name)
    if module is None and core == "compiled":
        raise ValueError(f"core='compiled': {reason}")
    return module, reason


__all__ = ["CORES", "FORCE_PYTHON_ENV", "CCORE_DIR_ENV", "forced_python", "load", "select"]
