"""The master algorithm: fixed-step co-simulation of FMI 2.0 co-simulation FMUs through fmpy
(and of FMI 3.0 ones: orchestrator/fmi3.py).

One macro step of length ``h`` from ``t``:

* **Gauss-Seidel** (default): components are stepped one after another in an order derived from
  the connection graph (a topological order; a cycle is broken at the first component of the SSD
  that is still waiting).  Before its ``doStep`` a component receives the newest value of each of
  its inputs: the output at ``t + h`` of a component already stepped in this macro step, the
  output at ``t`` otherwise.
* **Jacobi**: all inputs are set from the outputs at ``t``, then every component steps.

Values cross by value reference in one batched ``fmi2GetReal``/``fmi2SetReal`` call per
component and step, on preallocated ctypes arrays (fmpy's ``getReal`` allocates per call), through
bare ctypes prototypes of the three per-step functions whose arguments are ctypes objects made
once (:meth:`_Slave.bind_step_calls`; fmpy's prototypes convert every argument on every call).
Every FMI status other than OK/warning stops the run with an :class:`FMUError` naming the FMU,
the function, the time and the status.

**Compiled step.**  A Gauss-Seidel master runs each macro step by one call of ``gs_step`` in
``orchestrator/_gs_step.so`` (``orchestrator/csrc/gs_step.c``, built by ``make ccore``): the same
gathers, conversions, FMI calls and NaN/inf checks in the same order on the same buffers as the
Python loop of :meth:`Master.do_step`, so the same bits, without the Python around the nine FMI
calls of a step.  The Python loop runs the Jacobi master, and
every master when the library is not built (``Master(compiled_step=False)`` asks for it).
"""
from __future__ import annotations

import base64
import contextlib
import ctypes
import gc
import logging
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from fmpy import read_model_description

from .gs_step import _GS_STEP_LIBRARY, _GS_WHAT, _GsSlave, gs_step_function
from .slaves import STATUS, FMUError, NonFiniteOutput, Transfer, _Slave, check_finite, compile_gather
from .ssp import SystemStructure, one_line

#: importable from here as before the split (orchestrator/slaves.py, orchestrator/gs_step.py)
__all__ = ["STATUS", "FMUError", "NonFiniteOutput", "Transfer", "check_finite", "compile_gather",
           "gs_step_function", "lean_gc", "Master", "Route", "step_order"]

log = logging.getLogger(__name__)   # terminate's failures (run.py prints them as warnings)
log.addHandler(logging.NullHandler())

_FMI2_TRUE = ctypes.c_int(1)      # fmi2Boolean noSetFMUStatePriorToCurrentPoint of fmi2DoStep


@contextlib.contextmanager
def lean_gc(young_threshold: int = 100_000):
    """Python's cyclic garbage collector tuned for a long stepping loop (``with lean_gc(): ...``).

    A macro step allocates a few hundred short-lived tuples and lists (none of them in reference
    cycles: reference counting frees them), so the default young-generation threshold of 700
    container allocations starts a collection every few steps, each scanning the young objects.
    Inside the block the objects that exist already (FMUs, models, buffers) are frozen out of
    the collector's scans (``gc.freeze``) and a young collection runs every ``young_threshold``
    allocations: about 3 % of the Ariane-4 macro step (bench/cases_bench.py), memory still flat
    (bench/memory_bench.py).  Cycles are still collected.  The previous settings are restored.
    """
    previous = gc.get_threshold()
    gc.freeze()
    gc.set_threshold(young_threshold, previous[1], previous[2])
    try:
        yield
    finally:
        gc.set_threshold(*previous)
        gc.unfreeze()


@dataclass
class Route:
    """Where one input value comes from: ``dst_buf[dst_i] = factor * src_buf[src_i] + offset``."""
    src: str
    src_i: int
    dst: str
    dst_i: int
    factor: float
    offset: float


def step_order(structure: SystemStructure, order=(), algorithm: str = "gauss-seidel") -> tuple[list[str], str | None]:
    """``(order, warning)``: the order the components of ``structure`` step in (and are read and
    set in during initialisation), the rule of :class:`Master` and of the monolithic loop's check
    (orchestrator/monolithic.py).

    Given (``order`` not empty: ``Master(order=[...])``, ``run.py --order``, the SSD's
    ``eb:StepOrder``): checked to name every component once.  Derived otherwise: a topological
    order of the connection graph, ties and cycles resolved by the SSD's element order (a cycle is
    broken at the first component of the SSD that is still waiting, docs/master.md); for a
    Gauss-Seidel ``algorithm`` a cycle ordered so gives the ``warning`` (else ``None``), since the
    results depend on that order."""
    names = list(structure.components)
    if order:
        order = list(order)
        if sorted(order) != sorted(names) or len(set(order)) != len(order):
            raise ValueError(f"step order {', '.join(order)}: must name each component once "
                             f"({', '.join(names)})")
        return order, None
    deps = {n: set() for n in names}
    for c in structure.connections:
        if c.start_element != c.end_element:
            deps[c.end_element].add(c.start_element)
    order, done, broken = [], set(), []
    while len(order) < len(names):
        ready = [n for n in names if n not in done and deps[n] <= done]
        pick = ready[0] if ready else next(n for n in names if n not in done)
        if not ready:
            broken.append(pick)
        order.append(pick)
        done.add(pick)
    warning = None
    if broken and algorithm == "gauss-seidel":
        warning = (f"the connections form a cycle; the Gauss-Seidel step order {', '.join(order)} breaks it at "
                   f"{', '.join(broken)} by the SSD's element order (name the order with run.py --order or the "
                   "SSD's eb:StepOrder, docs/master.md)")
    return order, warning


@dataclass
class Master:
    structure: SystemStructure
    step_size: float
    start_time: float = 0.0
    algorithm: str = "gauss-seidel"
    record: list[str] | None = None          # "component.variable" to record; None = all outputs
    watch: list[str] = field(default_factory=list)  # read every step (stop conditions)
    check_finite: bool = True
    compiled_step: bool | str = "auto"       # serial Gauss-Seidel step in C (module docstring)
    order: list[str] = field(default_factory=list)  # step order; [] = derived (:func:`step_order`)
    time: float = 0.0
    steps: int = 0

    def __post_init__(self):
        if not self.step_size > 0:
            raise ValueError(f"step size must be > 0 s, got {self.step_size}")
        if self.algorithm not in ("gauss-seidel", "jacobi"):
            raise ValueError(f"algorithm must be 'gauss-seidel' or 'jacobi', got '{self.algorithm}'")
        if self.compiled_step not in ("auto", True, False):
            raise ValueError(f"compiled_step must be 'auto', True or False, got {self.compiled_step!r}")
        self._work = Path(tempfile.mkdtemp(prefix="eddybrake-run-"))
        self.slaves: dict[str, _Slave] = {}
        self.messages: list[str] = []
        self._cstep = None
        self.order_given = bool(self.order)
        self.order_warning: str | None = None  # set when a cycle was ordered by the SSD's element order

    # --- set-up --------------------------------------------------------------------------------

    def _on_log(self, slave_name: str, status: int, text: str) -> None:
        line = f"[{slave_name}] {STATUS[status] if 0 <= status < 6 else status}: {text}"
        self.slaves[slave_name].note_log(status, text)
        self.messages.append(line)

    def instantiate(self) -> None:
        s = self.structure
        self.order, self.order_warning = step_order(self.structure, self.order if self.order_given else (),
                                                    self.algorithm)
        step_counter = lambda: self.steps   # noqa: E731 (which step a logged message belongs to)
        for name, comp in s.components.items():
            if read_model_description(str(comp.fmu_path)).fmiVersion.startswith("3"):
                from .fmi3 import Slave3             # FMI 3.0 (orchestrator/fmi3.py)
                slave = Slave3(name, comp.fmu_path, self._work, None, step_counter=step_counter)
                function = "fmi3InstantiateCoSimulation"
            else:
                slave = _Slave(name, comp.fmu_path, self._work, None, step_counter=step_counter)
                function = "fmi2Instantiate"
            self.slaves[name] = slave
            try:
                slave.instantiate(self._on_log)
            except Exception as exc:
                raise FMUError(name, function, self.start_time, 3, str(exc)) from None
        self._build_routes()

    def _build_routes(self) -> None:
        s = self.structure
        ins: dict[str, list[str]] = {n: [] for n in s.components}
        outs: dict[str, list[str]] = {n: [] for n in s.components}
        # connections from parameters and calculated parameters (variability constant, fixed or
        # tunable: this master never changes a parameter during the run) carry one value for the
        # whole run: transferred during initialisation only, after the per-step ones in the lists
        fixed_ins = {n: [] for n in s.components}
        fixed_outs = {n: [] for n in s.components}
        for c in s.connections:
            if c.end_connector in ins[c.end_element] + fixed_ins[c.end_element]:
                raise ValueError(f"input '{c.end_element}.{c.end_connector}' is connected twice")
            fixed = self.slaves[c.start_element].vars[c.start_connector].variability in (
                "constant", "fixed", "tunable")
            (fixed_ins if fixed else ins)[c.end_element].append(c.end_connector)
            if c.start_connector not in outs[c.start_element] + fixed_outs[c.start_element]:
                (fixed_outs if fixed else outs)[c.start_element].append(c.start_connector)
        for full in self.watch:
            comp, _, var = full.partition(".")
            if comp not in self.slaves or var not in self.slaves[comp].vars:
                raise ValueError(f"unknown variable '{full}'")
            if var in fixed_outs[comp]:
                fixed_outs[comp].remove(var)
            if var not in outs[comp]:
                outs[comp].append(var)
        n_in_step = {n: len(ins[n]) for n in s.components}
        n_out_step = {n: len(outs[n]) for n in s.components}
        for n in s.components:
            ins[n] += fixed_ins[n]
            outs[n] += fixed_outs[n]
        if self.record is None:
            self.record = [f"{n}.{v}" for n, sl in self.slaves.items() for v in sl.real_outputs()]
        recs: dict[str, list[str]] = {n: [] for n in s.components}
        for full in self.record:
            comp, _, var = full.partition(".")
            if comp not in self.slaves or var not in self.slaves[comp].vars:
                raise ValueError(f"cannot record '{full}': no such component variable")
            if var not in outs[comp] and var not in recs[comp]:
                recs[comp].append(var)
        for n, sl in self.slaves.items():
            for v in ins[n] + outs[n] + recs[n]:
                if sl.vars[v].type != "Real":
                    raise ValueError(f"'{n}.{v}': only Real connections are supported, this is {sl.vars[v].type}")
            sl.set_io(ins[n], outs[n], recs[n], n_in_step[n], n_out_step[n])
        self.routes = {n: [] for n in s.components}
        for c in s.connections:
            self.routes[c.end_element].append(Route(
                c.start_element, outs[c.start_element].index(c.start_connector),
                c.end_element, ins[c.end_element].index(c.end_connector), c.factor, c.offset))
        # where each recorded value lives: (slave, buffer name, index)
        self._record_index = []
        for full in self.record:
            comp, _, var = full.partition(".")
            sl = self.slaves[comp]
            if var in sl.outputs:
                self._record_index.append((sl.out_buf, sl.outputs.index(var)))
            else:
                self._record_index.append((sl.rec_buf, sl.recorded.index(var)))
        # per component: input k <- output list j, entry i (plan[k] = (j, i)); conversions
        names = list(self.slaves)
        self.step_transfers: dict[str, Transfer] = {}
        self.init_transfers: dict[str, Transfer] = {}
        for idx, (n, sl) in enumerate(self.slaves.items()):
            plan = [None] * sl.n_in
            conversions = []
            for r in self.routes[n]:
                plan[r.dst_i] = (names.index(r.src), r.src_i)
                if r.factor != 1.0 or r.offset != 0.0:
                    conversions.append((r.dst_i, r.factor, r.offset))
            self.init_transfers[n] = Transfer(
                n, sl, idx, plan, compile_gather(plan), conversions, sl.n_in, sl.in_buf, sl.in_vr, sl.c_in,
                sl.n_out, sl.out_vr, sl.c_out, sl.out_buf)
            step_plan = plan[:sl.n_in_step]
            self.step_transfers[n] = Transfer(
                n, sl, idx, step_plan, compile_gather(step_plan),
                [cv for cv in conversions if cv[0] < sl.n_in_step], sl.n_in_step, sl.in_buf, sl.in_vr,
                sl.c_in_step, sl.n_out_step, sl.out_vr, sl.c_out_step, sl.out_buf)
        self._out_lists = [[0.0] * sl.n_out for sl in self.slaves.values()]
        # the per-step transfers in step order: what the Gauss-Seidel loop of do_step walks
        self._gs_plan = [self.step_transfers[n] for n in self.order]
        self._cstep = self._compiled_step()

    def _compiled_step(self):
        """The arguments of ``gs_step`` for this master (module docstring), or None: the Python
        loop steps (Jacobi master, ``compiled_step=False``, library not built)."""
        if (self.compiled_step is False or self.algorithm != "gauss-seidel"
                or any(getattr(sl, "fmi3", False) for sl in self.slaves.values())):
            return None
        function = gs_step_function()
        if function is None:
            if self.compiled_step is True:
                raise ValueError(f"compiled_step=True: {_GS_STEP_LIBRARY} is not built or does not match "
                                 "(make ccore)")
            return None
        names, position = list(self.slaves), {n: k for k, n in enumerate(self.order)}
        table = (_GsSlave * len(self.order))()
        keep = [table]                         # the arrays the table points into
        for entry, name in zip(table, self.order):
            sl, tr = self.slaves[name], self.step_transfers[name]
            f = sl.fmu._functions
            plan = tr.plan
            src_slave = (ctypes.c_int * max(len(plan), 1))(*[position[names[j]] for j, _ in plan])
            src_index = (ctypes.c_int * max(len(plan), 1))(*[i for _, i in plan])
            conv = tr.conversions
            conv_index = (ctypes.c_int * max(len(conv), 1))(*[di for di, _, _ in conv])
            conv_factor = (ctypes.c_double * max(len(conv), 1))(*[k for _, k, _ in conv])
            conv_offset = (ctypes.c_double * max(len(conv), 1))(*[o for _, _, o in conv])
            keep += [src_slave, src_index, conv_index, conv_factor, conv_offset]
            entry.component = sl._comp.value
            entry.set_real, entry.do_step, entry.get_real = (ctypes.cast(f[n], ctypes.c_void_p).value for n in
                                                             ("fmi2SetReal", "fmi2DoStep", "fmi2GetReal"))
            entry.n_in, entry.n_out = tr.n_in, tr.n_out
            entry.in_vr, entry.out_vr = ctypes.addressof(sl.in_vr), ctypes.addressof(sl.out_vr)
            entry.in_buf, entry.out_buf = ctypes.addressof(sl.in_buf), ctypes.addressof(sl.out_buf)
            entry.src_slave, entry.src_index = ctypes.addressof(src_slave), ctypes.addressof(src_index)
            entry.n_conv = len(conv)
            entry.conv_index, entry.conv_factor = ctypes.addressof(conv_index), ctypes.addressof(conv_factor)
            entry.conv_offset = ctypes.addressof(conv_offset)
        fail = (ctypes.c_int * 4)()
        return (function, table, ctypes.c_size_t(len(self.order)), fail, keep)

    def _compiled_step_failed(self, fail, t: float, t1: float) -> None:
        """The error of a failed ``gs_step``, as the Python loop raises it."""
        name = self.order[fail[0]]
        sl = self.slaves[name]
        if fail[1] == 4:
            raise NonFiniteOutput(name, sl.outputs[fail[3]], t1, sl.out_buf[fail[3]])
        raise FMUError(name, _GS_WHAT[fail[1]], t1 if fail[1] == 3 else t, fail[2], sl.detail())

    def _sync_output_lists(self) -> None:
        """The transfer lists from the output buffers (the compiled step reads and writes only
        the buffers)."""
        if self._cstep is not None:
            for tr in self.step_transfers.values():
                self._out_lists[tr.index] = tr.out_buf[:]

    def apply_parameters(self) -> None:
        for name, comp in self.structure.components.items():
            sl = self.slaves[name]
            for p in comp.parameters.values():
                vr = [sl.vr(p.name)]
                where = f"parameter '{name}.{p.name}' ({p.origin})"
                try:
                    if p.type == "Real":
                        sl.fmu.setReal(vr, [p.value if isinstance(p.value, list) else float(p.value)])
                    elif p.type == "Integer":
                        sl.fmu.setInteger(vr, [int(p.value)])
                    elif p.type == "Boolean":
                        sl.fmu.setBoolean(vr, [bool(p.value)])
                    elif p.type == "String":
                        sl.fmu.setString(vr, [str(p.value)])
                    else:
                        raise ValueError(f"{where}: type {p.type} is not supported")
                except Exception as exc:
                    detail = sl.detail() or str(exc)
                    raise FMUError(name, f"set {where}", self.start_time, 3, detail) from None

    def initialize(self, stop_time: float | None = None) -> None:
        """Instantiate, parameterise, initialise with connections propagated, exit init mode."""
        self.instantiate()
        self.time = self.start_time
        for name, sl in self.slaves.items():
            try:
                sl.fmu.setupExperiment(startTime=self.start_time, stopTime=stop_time)
            except Exception as exc:
                raise FMUError(name, "fmi2SetupExperiment", self.time, 3, str(exc)) from None
        self.apply_parameters()
        self._each_slave("enterInitializationMode", "fmi2EnterInitializationMode")
        # propagate connections until the values settle (as many passes as components)
        for _ in range(len(self.slaves)):
            for name in self.order:
                self._read(name, "fmi2GetReal (initialization)", self.time, every=True)
            for name in self.order:
                self._write(name, "fmi2SetReal (initialization)", every=True)
        self._each_slave("exitInitializationMode", "fmi2ExitInitializationMode")
        for name in self.order:
            self._read(name, "fmi2GetReal", self.time, every=True)

    def _each_slave(self, method: str, fmi_name: str) -> None:
        """``fmu.<method>()`` on every slave; an exception is that slave's :class:`FMUError` (status
        3, the slave's detail)."""
        for name, sl in self.slaves.items():
            try:
                getattr(sl.fmu, method)()
            except Exception:
                raise FMUError(name, fmi_name, self.time, 3, sl.detail()) from None

    # --- stepping ------------------------------------------------------------------------------

    def _read(self, name: str, what: str, t: float, every: bool = False) -> None:
        """Outputs of ``name`` into its buffer and its list (``t``: their time, for messages):
        those that change during the run, or ``every`` one (initialisation)."""
        tr = (self.init_transfers if every else self.step_transfers)[name]
        if tr.n_out:
            sl = tr.slave
            sl.check(sl._get(sl._comp, tr.out_vr, tr.c_out, tr.out_buf), what, t)
            values = tr.out_buf[:]                 # one C-level copy into a list
            if self.check_finite:
                check_finite(name, sl.outputs, values, t)
            self._out_lists[tr.index] = values

    def _write(self, name: str, what: str, every: bool = False) -> None:
        """Inputs of ``name`` from the output lists: those fed from outputs that change during
        the run, or ``every`` one (initialisation)."""
        tr = (self.init_transfers if every else self.step_transfers)[name]
        if tr.n_in:
            sl = tr.slave
            values = tr.gather(self._out_lists)
            for di, k, o in tr.conversions:
                values[di] = k * values[di] + o    # unit conversions and linear transformations
            tr.in_buf[:tr.n_in] = values
            sl.check(sl._set(sl._comp, tr.in_vr, tr.c_in, tr.in_buf), what, self.time)

    def do_step(self) -> None:
        """Advance every component by one macro step.

        On an error (:class:`FMUError`, :class:`NonFiniteOutput`) :attr:`time` and :attr:`steps`
        stay those of the last completed macro step; the components already stepped in this one
        are not rolled back (the run stops)."""
        t, h = self.time, self.step_size
        t1 = self.start_time + (self.steps + 1) * h  # no drift from repeated addition
        ct, ch, true = ctypes.c_double(t), ctypes.c_double(h), _FMI2_TRUE
        if self._cstep is not None:
            function, table, n, fail, _ = self._cstep
            if function(table, n, ct, ch, _FMI2_TRUE if self.check_finite else 0, fail):
                self._compiled_step_failed(fail, t, t1)
        elif self.algorithm == "gauss-seidel":
            # _write, fmi2DoStep, _read per component, written out (the hot path of the Python loop)
            lists, finite = self._out_lists, self.check_finite
            for tr in self._gs_plan:
                sl = tr.slave
                comp = sl._comp
                if tr.n_in:
                    values = tr.gather(lists)
                    for di, k, o in tr.conversions:
                        values[di] = k * values[di] + o
                    tr.in_buf[:tr.n_in] = values
                    status = sl._set(comp, tr.in_vr, tr.c_in, tr.in_buf)
                    if status > 1:
                        raise FMUError(tr.name, "fmi2SetReal", t, status, sl.detail())
                status = sl._do(comp, ct, ch, true)
                if status > 1:
                    raise FMUError(tr.name, "fmi2DoStep", t, status, sl.detail())
                if tr.n_out:                     # outputs read here belong to t + h
                    status = sl._get(comp, tr.out_vr, tr.c_out, tr.out_buf)
                    if status > 1:
                        raise FMUError(tr.name, "fmi2GetReal", t1, status, sl.detail())
                    values = tr.out_buf[:]
                    if finite:
                        check_finite(tr.name, sl.outputs, values, t1)
                    lists[tr.index] = values
        else:
            for name in self.order:
                self._write(name, "fmi2SetReal")
            for name in self.order:
                sl = self.slaves[name]
                sl.check(sl._do(sl._comp, ct, ch, true), "fmi2DoStep", t)
            for name in self.order:
                self._read(name, "fmi2GetReal", t1)
        self.steps += 1
        self.time = t1

    def values(self) -> list[float]:
        """Current values of the recorded variables, in the order of :attr:`record` (reads the
        record-only outputs now; the connected ones were read after the step)."""
        for name, sl in self.slaves.items():
            if sl.n_rec:
                sl.check(sl._get(sl._comp, sl.rec_vr, sl.c_rec, sl.rec_buf), "fmi2GetReal", self.time)
                if self.check_finite:
                    check_finite(name, sl.recorded, sl.rec_buf[:], self.time, recorded=True)
        return [buf[i] for buf, i in self._record_index]

    def value(self, full_name: str) -> float:
        sl_name, _, var = full_name.partition(".")
        sl = self.slaves[sl_name]
        if var in sl.outputs:
            return sl.out_buf[sl.outputs.index(var)]
        return sl.fmu.getReal([sl.vr(var)])[0]

    def value_source(self, full_name: str):
        """``(buffer, index)`` where a variable read every step is after each step."""
        sl_name, _, var = full_name.partition(".")
        sl = self.slaves[sl_name]
        if var not in sl.outputs:
            raise ValueError(f"'{full_name}' is not read every step: pass it in Master.watch")
        return sl.out_buf, sl.outputs.index(var)

    def value_getter(self, full_name: str):
        """A cheap callable returning the current value of a variable read every step."""
        sl_name, _, var = full_name.partition(".")
        sl = self.slaves[sl_name]
        if var not in sl.outputs:
            raise ValueError(f"'{full_name}' is not read every step: pass it in Master.watch")
        buf, i = sl.out_buf, sl.outputs.index(var)
        return lambda: buf[i]

    # --- checkpoints ---------------------------------------------------------------------------

    def state_unsupported(self) -> list[str]:
        """Components whose FMU cannot get and serialise its state (no checkpoints possible)."""
        return [n for n, sl in self.slaves.items()
                if not (sl.md.coSimulation.canGetAndSetFMUstate and sl.md.coSimulation.canSerializeFMUstate)]

    def get_state(self) -> dict:
        """The master's state after a completed macro step, JSON-serialisable.

        ``fmus``: each FMU's serialised state (``fmi2GetFMUstate`` + ``fmi2SerializeFMUstate``,
        base64); ``outputs``: the transfer lists (the outputs every input of the next step is set
        from), with the output names for a consistency check; ``time``, ``steps``.  Floats go
        through JSON as their shortest round-trip ``repr``, so :meth:`set_state` restores them
        bit for bit.
        """
        self._sync_output_lists()
        fmus = {}
        for name, sl in self.slaves.items():
            try:
                st = sl.fmu.getFMUstate()
                try:
                    blob = sl.fmu.serializeFMUstate(st)
                finally:
                    sl.fmu.freeFMUstate(st)
            except Exception as exc:
                raise FMUError(name, "fmi2GetFMUstate/fmi2SerializeFMUstate", self.time, 3,
                               sl.detail() or str(exc)) from None
            fmus[name] = base64.b64encode(blob).decode("ascii")
        return {"time": self.time, "steps": self.steps, "step_size": self.step_size,
                "start_time": self.start_time, "algorithm": self.algorithm, "order": list(self.order),
                "outputs": {name: {"names": list(sl.outputs),
                                   "values": list(self._out_lists[self.step_transfers[name].index])}
                            for name, sl in self.slaves.items()},
                "fmus": fmus}

    def set_state(self, state: dict) -> None:
        """Continue from :meth:`get_state` of a run of the same system (after :meth:`initialize`,
        which replays the set-up so that everything the FMUs derive from their parameters is as
        in the original run; the FMU states then overwrite the dynamic part).

        Raises ``ValueError`` when the state belongs to another configuration."""
        for key in ("step_size", "start_time", "algorithm"):
            if state.get(key) != getattr(self, key):
                raise ValueError(f"checkpoint {key} is {state.get(key)!r}, this run has {getattr(self, key)!r}")
        if state.get("order") != self.order or sorted(state.get("fmus", {})) != sorted(self.slaves):
            raise ValueError(f"checkpoint components {sorted(state.get('fmus', {}))} (order {state.get('order')}) "
                             f"differ from this system's {self.order}")
        for name, sl in self.slaves.items():
            saved = state["outputs"][name]
            if saved["names"] != sl.outputs or len(saved["values"]) != sl.n_out:
                raise ValueError(f"checkpoint outputs of '{name}' differ from this run's ({sl.outputs})")
        for name, sl in self.slaves.items():
            blob = base64.b64decode(state["fmus"][name])
            try:
                st = sl.fmu.deSerializeFMUstate(blob)
                try:
                    sl.fmu.setFMUstate(st)
                finally:
                    sl.fmu.freeFMUstate(st)
            except Exception as exc:
                raise FMUError(name, "fmi2DeSerializeFMUstate/fmi2SetFMUstate", state["time"], 3,
                               sl.detail() or str(exc)) from None
        self.steps = int(state["steps"])
        self.time = float(state["time"])
        if self.time != self.start_time + self.steps * self.step_size:
            raise ValueError(f"checkpoint time {self.time!r} s is not step {self.steps} of {self.step_size} s")
        for name, sl in self.slaves.items():
            values = [float(v) for v in state["outputs"][name]["values"]]
            self._out_lists[self.step_transfers[name].index] = values
            if sl.n_out:
                sl.out_buf[:] = values

    def terminate(self) -> list[str]:
        """``fmi2Terminate`` and ``fmi2FreeInstance`` of every component (each is tried even when
        another failed) and the temporary folder removed.  A failure is not raised (the run's
        outcome is already decided) but logged: a line in :attr:`messages` (fmu.log), a warning
        of the ``orchestrator.master`` logger, and in the returned list (empty when all went well)."""
        problems = []
        for name, sl in self.slaves.items():
            for function, call in (("fmi2Terminate", sl.fmu.terminate), ("fmi2FreeInstance", sl.fmu.freeInstance)):
                try:
                    call()
                except Exception as exc:
                    detail = sl.detail() or one_line(str(exc)) or type(exc).__name__
                    text = f"FMU '{name}': {function} at t = {self.time:g} s failed: {detail}"
                    problems.append(text)
                    self.messages.append(f"[{name}] error: {text}")
                    log.warning(text)
        self.slaves.clear()
        shutil.rmtree(self._work, ignore_errors=True)
        return problems
