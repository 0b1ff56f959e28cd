"""The ctypes binding of the master's compiled Gauss-Seidel step, ``gs_step`` in
``orchestrator/_gs_step.so`` (``orchestrator/csrc/gs_step.c``, built by ``make ccore``): the
mirror of its ``GsSlave`` struct and the loader.  ``Master._compiled_step`` (orchestrator/master.py)
fills the table and calls it.
"""
from __future__ import annotations

import ctypes
from pathlib import Path

_GS_STEP_LIBRARY = Path(__file__).with_name("_gs_step.so")
_GS_WHAT = {1: "fmi2SetReal", 2: "fmi2DoStep", 3: "fmi2GetReal"}


class _GsSlave(ctypes.Structure):
    """ctypes mirror of ``GsSlave`` in orchestrator/csrc/gs_step.c (one component of the step)."""
    _fields_ = [("component", ctypes.c_void_p), ("set_real", ctypes.c_void_p), ("do_step", ctypes.c_void_p),
                ("get_real", ctypes.c_void_p), ("n_in", ctypes.c_size_t), ("n_out", ctypes.c_size_t),
                ("in_vr", ctypes.c_void_p), ("out_vr", ctypes.c_void_p), ("in_buf", ctypes.c_void_p),
                ("out_buf", ctypes.c_void_p), ("src_slave", ctypes.c_void_p), ("src_index", ctypes.c_void_p),
                ("n_conv", ctypes.c_size_t), ("conv_index", ctypes.c_void_p), ("conv_factor", ctypes.c_void_p),
                ("conv_offset", ctypes.c_void_p)]


_gs_step_function = None


def gs_step_function():
    """``gs_step`` of orchestrator/_gs_step.so through ``ctypes.PyDLL`` (the GIL stays held, as
    the FMUs' Python expects), or None when the library is not built, does not load, or does not
    match :class:`_GsSlave`."""
    global _gs_step_function
    if _gs_step_function is None:
        _gs_step_function = False
        if _GS_STEP_LIBRARY.is_file():
            try:
                lib = ctypes.PyDLL(str(_GS_STEP_LIBRARY))
                lib.gs_slave_size.restype = ctypes.c_size_t
                if lib.gs_slave_size() == ctypes.sizeof(_GsSlave):
                    lib.gs_step.restype = ctypes.c_int
                    _gs_step_function = lib.gs_step
            except (OSError, AttributeError):
                pass
    return _gs_step_function or None
