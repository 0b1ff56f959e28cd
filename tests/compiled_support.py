"""Shared by the agreement tests of the compiled core (tests/test_compiled_*.py).

:func:`require_compiled` loads a compiled module or skips the test module (with the reason),
except in CI (environment variable ``CI`` set, the pure-Python path not forced), where a missing
module is an error.  :func:`bits` packs a nested tuple of floats into bytes, so that equality is
bit for bit (``-0.0 != 0.0``, NaN equal to the same NaN).
"""
from __future__ import annotations

import os
import struct

import pytest

from eddybrake import compiled


def require_compiled(name: str):
    """The compiled module ``eddybrake.<name>`` (``compiled.load``), else skip the calling test
    module; in CI raise instead."""
    module, reason = compiled.load(name)
    if module is None:
        if os.environ.get("CI") and not compiled.forced_python():
            raise RuntimeError(f"CI: the compiled module is required: {reason}")
        pytest.skip(reason, allow_module_level=True)
    return module


def bits(x) -> bytes:
    """The packed doubles of a nested tuple of floats (bit-exact comparison, NaN-safe)."""
    flat = []

    def walk(v):
        if isinstance(v, (tuple, list)):
            for w in v:
                walk(w)
        else:
            flat.append(float(v))
    walk(x)
    return struct.pack(f"<{len(flat)}d", *flat)
