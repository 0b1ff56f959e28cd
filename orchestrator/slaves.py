"""One FMI 2.0 co-simulation FMU as the master drives it (orchestrator/master.py): :class:`_Slave`
(the instance, its preallocated transfer buffers and bare ctypes step calls, its log), the
per-component :class:`Transfer` records and their input gathers (:func:`compile_gather`), the
errors of a run (:class:`FMUError`, :class:`NonFiniteOutput`) and the one finiteness check
(:func:`check_finite`).  The FMI 3.0 twin of :class:`_Slave` is ``fmi3.Slave3``.
"""
from __future__ import annotations

import ctypes
import math
from dataclasses import dataclass
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2Real, fmi2ValueReference

STATUS = ["ok", "warning", "discard", "error", "fatal", "pending"]


class FMUError(RuntimeError):
    """An FMU returned an error: carries component, function, time and status."""

    def __init__(self, component: str, function: str, time: float, status: int, detail: str = ""):
        label = STATUS[status] if 0 <= status < len(STATUS) else str(status)
        msg = f"FMU '{component}': {function} at t = {time:g} s returned {label}"
        super().__init__(msg + (f": {detail}" if detail else ""))
        self.component, self.function, self.time, self.status = component, function, time, status


class NonFiniteOutput(RuntimeError):
    """An output became NaN or infinite.  Outputs that are connected or read by a stop condition
    are checked after every step; the others when a row is recorded (``recorded=True``)."""

    def __init__(self, component: str, variable: str, time: float, value: float, recorded: bool = False):
        if recorded:
            msg = (f"FMU '{component}': output '{variable}' is {value} at t = {time:g} s (a recorded output: "
                   "checked at each recorded row, so it became non-finite after the previous row)")
        else:
            msg = f"FMU '{component}': output '{variable}' became {value} at t = {time:g} s"
        super().__init__(msg)
        self.component, self.variable, self.time, self.value = component, variable, time, value


def check_finite(component: str, names, values, t: float, recorded: bool = False) -> None:
    """Raise :class:`NonFiniteOutput` for the first NaN or infinite entry of ``values`` (the
    outputs ``names`` of ``component`` at ``t``).  The one finiteness check of the Python paths
    (the compiled step makes the same one in C): one ``sum`` over the values, a per-entry scan
    only when the sum is not finite."""
    total = sum(values)                    # NaN or inf anywhere makes the sum non-finite
    if total - total != 0.0:
        for i, v in enumerate(values):
            if not math.isfinite(v):
                raise NonFiniteOutput(component, names[i], t, v, recorded=recorded)


@dataclass(slots=True)
class Transfer:
    """What one component exchanges around its ``fmi2DoStep``: the inputs set before it
    (gathered from the output lists, with the connections' linear conversions) and the outputs
    read after it.  Each component has two: the per-step one (:attr:`Master.step_transfers`, the
    leading entries of the buffers, those that change during the run) and the one of
    initialisation (:attr:`Master.init_transfers`, every entry)."""
    name: str                  # the component
    slave: object              # its _Slave (or fmi3.Slave3)
    index: int                 # its output list in Master._out_lists
    plan: list                 # input k <- (source list j, entry i)
    gather: object             # compile_gather(plan): the input values from the output lists
    conversions: list          # (input k, factor, offset): value = factor * value + offset
    n_in: int
    in_buf: object
    in_vr: object
    c_in: object               # n_in as a ctypes.c_size_t
    n_out: int
    out_vr: object
    c_out: object
    out_buf: object


def compile_gather(plan):
    """``gather(lists) -> values``: input ``k`` of a component is ``lists[j][i]`` for
    ``plan[k] = (j, i)`` (the output list of component ``j``, entry ``i``), as one generated
    list display, so that the hot loop does not iterate over the plan.  A run of consecutive
    entries of one source (a vector connected component by component, ``r.x, r.y, r.z``) is
    one slice, ``*lists[j][i:i + m]``: the same float objects, fewer operations."""
    items, k = [], 0
    while k < len(plan):
        j, i = plan[k]
        m = 1
        while k + m < len(plan) and plan[k + m] == (j, i + m):
            m += 1
        items.append(f"*L[{j}][{i}:{i + m}]" if m > 1 else f"L[{j}][{i}]")
        k += m
    source = f"def gather(L):\n    return [{', '.join(items)}]"
    namespace: dict = {}
    exec(compile(source, "<master input gather>", "exec"), {}, namespace)
    gather = namespace["gather"]
    gather.source = source
    return gather


class SlaveLog:
    """What an FMU logged, as a slave keeps it (:class:`_Slave`, ``fmi3.Slave3``): needs the
    attributes ``log_messages``, ``last_problem`` and ``_step_counter``."""

    def detail(self) -> str:
        """The FMU's own explanation of a failure: the last message it logged with status warning
        or worse in the current macro step (an older one would explain another call), else ''."""
        if self.last_problem is not None and self.last_problem[0] == self.step_of_log():
            return self.last_problem[1]
        return ""

    def step_of_log(self) -> int:
        return self._step_counter() if self._step_counter is not None else 0

    def note_log(self, status: int, text: str) -> None:
        """A message the FMU logged: kept, and as the explanation of a failure in this macro step
        (:meth:`detail`) when its status is warning or worse."""
        self.log_messages.append(text)
        if status >= 1:
            self.last_problem = (self.step_of_log(), text)


class _Slave(SlaveLog):
    """One FMU instance with preallocated transfer buffers.  ``step_counter``: returns the
    master's macro step (which step a logged message belongs to, :meth:`detail`)."""

    def __init__(self, name: str, fmu_path: Path, work_dir: Path, log=None, step_counter=None):
        self.name = name
        self._step_counter = step_counter
        self.md = read_model_description(str(fmu_path))
        if self.md.coSimulation is None:
            raise ValueError(f"FMU '{name}' ({fmu_path}) does not support co-simulation")
        unzip = extract(str(fmu_path), unzipdir=str(work_dir / name))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.log_messages: list[str] = []
        self.last_problem: tuple[int, str] | None = None   # (macro step, text) of the last warning/error log
        self._log = log
        self._comp = None
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=unzip,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=self.name)
        f = self.fmu._functions
        self._get, self._set, self._do = f["fmi2GetReal"], f["fmi2SetReal"], f["fmi2DoStep"]
        self.in_vr = self.in_buf = self.out_vr = self.out_buf = None
        self.n_in = self.n_out = 0
        self.n_in_step = self.n_out_step = 0   # the leading entries transferred at every step
        self.inputs: list[str] = []
        self.outputs: list[str] = []
        self.recorded: list[str] = []
        self._callbacks = None

    def instantiate(self, on_log) -> None:
        """``fmi2Instantiate`` with logging on, every message passed to ``on_log(name, status,
        text)``; then :meth:`bind_step_calls`."""
        from fmpy import calloc, free
        from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                               fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2StepFinishedTYPE)

        def logger(env, instance, status, category, message):
            on_log(self.name, status, message.decode("utf-8", "replace") if message else "")
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(logger)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        cb.stepFinished = fmi2StepFinishedTYPE()
        self._callbacks = cb                   # kept alive as long as the instance
        self.fmu.instantiate(callbacks=cb, loggingOn=True)
        self.bind_step_calls()

    def bind_step_calls(self) -> None:
        """After ``fmi2Instantiate``: ``_get``, ``_set``, ``_do`` become prototypes without
        ``argtypes`` of the same C functions, called with ctypes objects only (the instance as a
        ``c_void_p``, lengths as ``c_size_t``, times as ``c_double``: no Python int or float is
        ever passed, so nothing is narrowed to a C int), returning the fmi2Status as an int."""
        bare = ctypes.CFUNCTYPE(ctypes.c_int)
        f = self.fmu._functions
        self._comp = ctypes.c_void_p(self.fmu.component)
        self._get, self._set, self._do = (bare(ctypes.cast(f[name], ctypes.c_void_p).value)
                                          for name in ("fmi2GetReal", "fmi2SetReal", "fmi2DoStep"))

    def vr(self, var: str) -> int:
        return self.vars[var].valueReference

    def real_outputs(self) -> list[str]:
        """Names of the Real outputs (what the master records by default)."""
        return [v.name for v in self.md.modelVariables if v.causality == "output" and v.type == "Real"]

    def set_io(self, inputs: list[str], outputs: list[str], recorded: list[str],
               n_in_step: int | None = None, n_out_step: int | None = None) -> None:
        """``outputs`` are read after every step, ``recorded`` (the rest) only when recording.

        Only the first ``n_in_step`` inputs and ``n_out_step`` outputs are transferred at every
        step; the rest come from and go to parameters (values fixed after initialisation) and
        are transferred during initialisation only."""
        self.inputs, self.outputs, self.recorded = list(inputs), list(outputs), list(recorded)
        self.n_in, self.n_out, self.n_rec = len(inputs), len(outputs), len(recorded)
        self.n_in_step = self.n_in if n_in_step is None else n_in_step
        self.n_out_step = self.n_out if n_out_step is None else n_out_step
        self.in_vr = (fmi2ValueReference * self.n_in)(*[self.vr(v) for v in inputs])
        self.in_buf = (fmi2Real * self.n_in)()
        self.out_vr = (fmi2ValueReference * self.n_out)(*[self.vr(v) for v in outputs])
        self.out_buf = (fmi2Real * self.n_out)()
        self.rec_vr = (fmi2ValueReference * self.n_rec)(*[self.vr(v) for v in recorded])
        self.rec_buf = (fmi2Real * self.n_rec)()
        size = ctypes.c_size_t
        self.c_in, self.c_in_step = size(self.n_in), size(self.n_in_step)
        self.c_out, self.c_out_step, self.c_rec = size(self.n_out), size(self.n_out_step), size(self.n_rec)

    def check(self, status: int, function: str, t: float) -> None:
        if status > 1:
            raise FMUError(self.name, function, t, status, self.detail())
