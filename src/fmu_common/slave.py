"""Base class and declaration helpers for the project's pythonfmu slaves.

This module is shipped inside every FMU (``resources/fmu_common/``) by ``tools/build_fmus.py``
and runs on a bare CPython: it imports only the standard library and ``pythonfmu`` (which
pythonfmu itself copies into each FMU).  See ``docs/fmu_build.md``.

What :class:`FmuSlave` adds to ``pythonfmu.Fmi2Slave``
------------------------------------------------------
* One-call declarations with a unit, a description and an optional allowed range:
  :meth:`FmuSlave.add_real`, :meth:`FmuSlave.add_vector` (``name.x``, ``name.y``, ``name.z``),
  :meth:`FmuSlave.add_integer`.  Units and ranges end up in modelDescription.xml.
* A validate-and-error pattern that never raises into pythonfmu.  A Python exception inside a
  pythonfmu 0.7 callback becomes ``fmi2Fatal`` and pythonfmu then releases the Python slave,
  so the instance is dead.  Instead, every parameter is checked (finite, and inside its range,
  then :meth:`FmuSlave.validate`) at ``exitInitializationMode`` and, after the host changes it,
  before the next ``doStep``; every input before the first ``doStep`` and, after the host
  changes it, before the next one (never at ``exitInitializationMode``: an engine may leave
  the inputs of a loop unset or at zero there).  A bad value is logged as ``"<instance>: parameter mass_kg must be > 0 kg, got
  -5.0"`` with status error, the slave's ``fmi_status`` variable (value reference 0) becomes 3,
  and ``do_step`` returns False.  The FMU's status shim (``tools/fmi2_shim``) reads
  ``fmi_status`` and returns ``fmi2Error`` to the host.  Without the shim (e.g. the win64
  binary) initialization errors are raised (host sees ``fmi2Fatal``) and step errors give
  ``fmi2Discard``.
* Which path of the physics core runs (:meth:`FmuSlave.add_physics_core`,
  :meth:`FmuSlave.use_core`): the String calculated parameter ``physics_core`` (``"compiled"`` or
  ``"python"``, from the model's ``core``), and the reason of a fall-back to the pure-Python
  reference logged once per instance (status warning when the compiled module cannot be loaded,
  status OK when ``EDDYBRAKE_PURE_PYTHON`` asked for it).
* FMU state (``fmi2GetFMUstate``/``SetFMUstate``/``Serialize``/``DeSerialize``): all declared
  variables plus the model's internal state from :meth:`FmuSlave.get_model_state` (a
  JSON-serialisable deep copy: lists, dicts, floats, ints, strings) and the communication time.

A subclass implements :meth:`FmuSlave.initialize` (optional, after parameters are valid) and
:meth:`FmuSlave.step` (required).  Both may raise ``ValueError`` (e.g. from the physics core);
the base class turns that into an FMI error with the message, never a crash.
"""
from __future__ import annotations

import math
import os
import sys
import weakref
from typing import Any, Callable, Iterable, Optional, Sequence

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.enums import Fmi2Initial, Fmi2Status

FMI_OK = 0
FMI_WARNING = 1
FMI_DISCARD = 2
FMI_ERROR = 3
FMI_FATAL = 4

#: Value reference of the slave's status variable, read by the status shim.
STATUS_VALUE_REFERENCE = 0
#: Name of the status variable.
STATUS_VARIABLE = "fmi_status"
#: File the build tool puts into ``resources/`` when the FMU's linux64 binary is the status shim.
SHIM_MARKER = "fmi2_status_shim.txt"

_CAUSALITY = {
    "parameter": Fmi2Causality.parameter,
    "calculatedParameter": Fmi2Causality.calculatedParameter,
    "input": Fmi2Causality.input,
    "output": Fmi2Causality.output,
    "local": Fmi2Causality.local,
}
_VARIABILITY = {
    None: None,
    "constant": Fmi2Variability.constant,
    "fixed": Fmi2Variability.fixed,
    "tunable": Fmi2Variability.tunable,
    "discrete": Fmi2Variability.discrete,
    "continuous": Fmi2Variability.continuous,
}


class Range:
    """Allowed interval of a variable; an open bound excludes its end point.

    ``Range(lo=0, lo_open=True)`` is ``> 0``; ``Range(0, 1)`` is ``[0, 1]``.  Every checked
    Real must also be finite (NaN and inf are always rejected).
    """

    def __init__(self, lo: Optional[float] = None, hi: Optional[float] = None,
                 lo_open: bool = False, hi_open: bool = False):
        if lo is not None and hi is not None and not lo <= hi:
            raise ValueError(f"Range needs lo <= hi, got lo={lo!r}, hi={hi!r}")
        self.lo, self.hi, self.lo_open, self.hi_open = lo, hi, lo_open, hi_open

    def contains(self, value: float) -> bool:
        if not math.isfinite(value):
            return False
        if self.lo is not None and (value <= self.lo if self.lo_open else value < self.lo):
            return False
        if self.hi is not None and (value >= self.hi if self.hi_open else value > self.hi):
            return False
        return True

    def text(self, unit: str = "") -> str:
        """``'must be > 0 kg'``, ``'must be in [0, 1]'``, ``'must be finite m'``."""
        u = "" if unit in ("", "1") else f" {unit}"
        if self.lo is None and self.hi is None:
            return f"must be finite{u}".rstrip()
        if self.hi is None:
            return f"must be {'>' if self.lo_open else '>='} {self.lo:g}{u}"
        if self.lo is None:
            return f"must be {'<' if self.hi_open else '<='} {self.hi:g}{u}"
        left = "(" if self.lo_open else "["
        right = ")" if self.hi_open else "]"
        return f"must be in {left}{self.lo:g}, {self.hi:g}{right}{u}"


FINITE = Range()
POSITIVE = Range(lo=0.0, lo_open=True)
NON_NEGATIVE = Range(lo=0.0)


def symmetric_tensor(obj, prefix: str):
    """Symmetric 3x3 tensor (tuple of rows) from the six variables ``<prefix>_xx``, ``_yy``,
    ``_zz``, ``_xy``, ``_xz``, ``_yz`` of a slave (inertia or magnetic tensor parameters)."""
    g = lambda c: getattr(obj, f"{prefix}_{c}")  # noqa: E731
    return ((g("xx"), g("xy"), g("xz")), (g("xy"), g("yy"), g("yz")), (g("xz"), g("yz"), g("zz")))


def rng_state_to_json(rng) -> list:
    """``random.Random`` state as JSON-friendly lists (tuples do not survive JSON)."""
    version, internal, gauss_next = rng.getstate()
    return [version, list(internal), gauss_next]


def rng_state_from_json(rng, state: Sequence) -> None:
    """Inverse of :func:`rng_state_to_json` (accepts lists or tuples)."""
    version, internal, gauss_next = state
    rng.setstate((version, tuple(internal), gauss_next))


def exact_decimal(value: float) -> str:
    """``value`` as pythonfmu writes a Real (``%.16g``) when that reads back to the same double,
    else the shortest string that does (``repr``, 17 digits): a host that applies the model
    description's start values gets the doubles the slave starts with."""
    text = f"{float(value):.16g}"
    return text if float(text) == float(value) else repr(float(value))


class RealWithUnit(Real):
    """pythonfmu ``Real`` that also writes ``unit``, ``min`` and ``max`` into the XML."""

    def __init__(self, name: str, unit: str, start: Optional[float] = None,
                 min: Optional[float] = None, max: Optional[float] = None, **kwargs):
        super().__init__(name, start=start, **kwargs)
        self.unit, self.min, self.max = unit, min, max

    def to_xml(self):
        element = super().to_xml()
        real = element.find("Real")
        if real.get("start") is not None:
            real.set("start", exact_decimal(self.start))
        real.set("unit", self.unit)
        if self.min is not None:
            real.set("min", f"{self.min:.16g}")
        if self.max is not None:
            real.set("max", f"{self.max:.16g}")
        return element


class IntegerWithRange(Integer):
    """pythonfmu ``Integer`` that also writes ``min`` and ``max`` into the XML."""

    def __init__(self, name: str, start: Optional[int] = None, min: Optional[int] = None,
                 max: Optional[int] = None, **kwargs):
        super().__init__(name, start=start, **kwargs)
        self.min, self.max = min, max

    def to_xml(self):
        element = super().to_xml()
        integer = element.find("Integer")
        if self.min is not None:
            integer.set("min", str(int(self.min)))
        if self.max is not None:
            integer.set("max", str(int(self.max)))
        return element


#: The slave created last in this process (pythonfmu creates one per fmi2Instantiate and
#: fmi2Reset); the status shim picks it up right after creation with :func:`fast_path`.
_newest = None
#: Slaves handed to the shim's fast path (for tests and diagnostics).
fast_path_slaves: "weakref.WeakSet" = weakref.WeakSet()


def fast_path(instance_name: str):
    """For the FMU's status shim (``tools/fmi2_shim``), called right after pythonfmu created a
    slave: ``(do_step, log_queue, getter_for, setter_for)`` of that slave, or ``None`` (no slave,
    or not the one named ``instance_name``).  ``getter_for(vrs)`` / ``setter_for(vrs)`` return the
    compiled transfer function of a value-reference tuple (:meth:`FmuSlave._fast_getter`,
    :meth:`FmuSlave._fast_setter`) or ``None`` when that list must take pythonfmu's path."""
    global _newest
    slave = _newest() if _newest is not None else None
    _newest = None
    if slave is None or slave.instance_name != instance_name:
        return None
    fast_path_slaves.add(slave)
    return (slave.do_step, slave.log_queue, slave._fast_getter, slave._fast_setter)


def _escape_percent(message: str) -> str:
    # pythonfmu hands the message to the FMI logger as a printf format string
    return message.replace("%", "%%")


class FmuSlave(Fmi2Slave):
    """Base class of the project's co-simulation slaves (see the module docstring).

    Subclasses call ``super().__init__(**kwargs)`` first, then declare variables with
    :meth:`add_real`, :meth:`add_vector`, :meth:`add_integer`, and implement :meth:`step`.
    """

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.fmi_status = FMI_OK
        self.time = 0.0
        self.start_time = 0.0
        self.stop_time: Optional[float] = None
        self._checks: dict[str, tuple] = {}   # attribute -> (kind, var names, unit, Range|None)
        self._dirty: set[str] = set()         # attributes set by the host since the last check
        self._error_reported_in_step = False
        self._real_slots: dict[str, tuple[str, int, str]] = {}   # FMI name -> (attribute, index, causality)
        self._vr_get = self._vr_set_input = None                # vr tables, built on first use
        self._getters, self._setters = {}, {}                    # compiled per vr list (see below)
        self._inputs_set = False                                 # an input was set since the last step
        self._inputs_unchecked = False                           # ... by the generic path: check all
        self._nonfinite_input = False                            # a NaN/inf among the values set
        self._pending_ranges: list = []                          # (attribute, Range) of inputs set
        self._lazy_stale = True                                  # lazy outputs need a refresh
        self._lazy_vrs: set = set()
        self._initialized = False                                # exitInitializationMode passed
        resources = self.resources or ""
        # pythonfmu 0.7 puts the resources folder in front of sys.path again at every
        # fmi2Instantiate: one more entry per instance for the life of the process (a host that
        # instantiates 10 000 times imports through 10 000 entries).  One is enough.
        if resources and sys.path.count(resources) > 1:
            sys.path.remove(resources)                           # the newest; the first stays
        self._status_shim = (sys.platform.startswith("linux")
                             and os.path.isfile(os.path.join(resources, SHIM_MARKER)))
        status = Integer(STATUS_VARIABLE, causality=Fmi2Causality.local,
                         variability=Fmi2Variability.discrete, initial=Fmi2Initial.exact, start=0,
                         description="status of the slave's last FMI call "
                                     "(0 ok, 2 discard, 3 error); read by the FMU's status shim")
        self.register_variable(status, nested=False)
        assert status.value_reference == STATUS_VALUE_REFERENCE
        global _newest
        _newest = weakref.ref(self)

    # ------------------------------------------------------------------ declarations
    def add_real(self, name: str, causality: str, start: float, unit: str, description: str,
                 variability: Optional[str] = None, check: Optional[Range] = None) -> None:
        """Declare a Real variable stored in ``self.<name>``.

        Parameters
        ----------
        name : str
            Variable name, also the attribute name (a Python identifier).
        causality : str
            ``parameter``, ``calculatedParameter``, ``input``, ``output`` or ``local``.
        start : float
            Initial value (the XML ``start`` of parameters and inputs).
        unit : str
            Unit symbol known to ``tools/fmu_units.py`` (``"1"`` for dimensionless).
        description : str
            Non-empty text; put the frame in it where it matters.
        variability : str, optional
            FMI variability; defaults: parameters ``fixed``, calculated parameters ``fixed``,
            others ``continuous``.
        check : Range, optional
            Allowed range for parameters and inputs (always also finite).
        """
        self._declare_checks(name, causality, [name], unit, description, check)
        setattr(self, name, float(start))
        variability = self._default_variability(causality, variability)
        var = RealWithUnit(name, unit=unit, causality=_CAUSALITY[causality],
                           variability=_VARIABILITY[variability], description=description,
                           initial=self._initial(causality, variability),
                           min=self._xml_min(check), max=self._xml_max(check),
                           getter=lambda: getattr(self, name),
                           setter=self._scalar_setter(name, causality))
        self.register_variable(var, nested=False)
        self._real_slots[name] = (name, -1, causality)

    def add_vector(self, name: str, causality: str, start: Sequence[float], unit: str,
                   description: str, components: Sequence[str] = ("x", "y", "z"),
                   variability: Optional[str] = None, check: Optional[Range] = None) -> None:
        """Declare a vector stored as a list in ``self.<name>``; FMI names ``name.x`` etc.

        ``start`` must have one value per component; the description of each component
        variable is ``"<description> (<component> component)"``.  ``check`` applies to each
        component.  Assign outputs with ``self.name = [..]`` or ``self.name[:] = vec``.
        """
        start = [float(v) for v in start]
        if len(start) != len(components):
            raise ValueError(f"{name}: start needs {len(components)} values, got {len(start)}")
        var_names = [f"{name}.{c}" for c in components]
        self._declare_checks(name, causality, var_names, unit, description, check)
        setattr(self, name, list(start))
        variability = self._default_variability(causality, variability)
        for i, (component, var_name) in enumerate(zip(components, var_names)):
            var = RealWithUnit(var_name, unit=unit, causality=_CAUSALITY[causality],
                               variability=_VARIABILITY[variability],
                               description=f"{description} ({component} component)",
                               initial=self._initial(causality, variability),
                               min=self._xml_min(check), max=self._xml_max(check),
                               getter=self._component_getter(name, i),
                               setter=self._component_setter(name, i, causality))
            self.register_variable(var, nested=False)
            self._real_slots[var_name] = (name, i, causality)

    def add_integer(self, name: str, causality: str, start: int, description: str,
                    variability: Optional[str] = None, lo: Optional[int] = None,
                    hi: Optional[int] = None) -> None:
        """Declare an Integer (FMI 2.0 Integers carry no unit), range ``[lo, hi]``."""
        check = Range(lo, hi) if (lo is not None or hi is not None) else FINITE
        self._declare_checks(name, causality, [name], "1", description, check)
        setattr(self, name, int(start))
        if variability is None:
            variability = "fixed" if causality in ("parameter", "calculatedParameter") else "discrete"
        var = IntegerWithRange(name, min=lo, max=hi, causality=_CAUSALITY[causality],
                               variability=_VARIABILITY[variability], description=description,
                               initial=self._initial(causality, variability),
                               getter=lambda: getattr(self, name),
                               setter=self._scalar_setter(name, causality, int))
        self.register_variable(var, nested=False)

    #: Name of the String variable that tells which path of the physics core runs.
    PHYSICS_CORE = "physics_core"

    def add_physics_core(self) -> None:
        """Declare ``physics_core`` (String, calculated parameter, fixed): ``"compiled"`` or
        ``"python"``, set by :meth:`use_core` when the slave builds its model (at initialization;
        ``""`` before)."""
        self.physics_core = ""
        self._core_logged = False
        var = String(self.PHYSICS_CORE, causality=Fmi2Causality.calculatedParameter,
                     variability=Fmi2Variability.fixed, initial=Fmi2Initial.calculated,
                     description="path of the physics core that runs: compiled (the C module shipped "
                                 "in resources/eddybrake) or python (the pure-Python reference: the "
                                 "module cannot be loaded here, or EDDYBRAKE_PURE_PYTHON=1); set at "
                                 "initialization, the reason of a fall-back is logged once",
                     getter=lambda: self.physics_core,
                     setter=lambda value: None)   # calculated: the model decides, not the host
        self.register_variable(var, nested=False)

    def use_core(self, model) -> None:
        """After building a model of the physics core: ``physics_core`` is its ``core``
        (``"compiled"`` or ``"python"``), and the first time this instance runs the Python
        reference, ``model.core_reason`` is logged (status warning when the compiled module
        cannot be loaded, OK when the environment or the slave asked for the Python path)."""
        core = model.core
        self.physics_core = core
        if core != "compiled" and not self._core_logged:
            self._core_logged = True
            from eddybrake import compiled     # shipped beside fmu_common in every FMU
            reason = model.core_reason or "no reason given"
            forced = compiled.forced_python()
            self.log(_escape_percent(f"{self.instance_name}: physics core: {reason}"),
                     Fmi2Status.ok if forced else Fmi2Status.warning,
                     "logAll" if forced else "logStatusWarning")

    # ------------------------------------------------------------------ hooks for subclasses
    def initialize(self) -> None:
        """Called at exitInitializationMode after all parameters are valid (and at
        enterInitializationMode when they already are): set derived quantities and the initial
        outputs.  The inputs may be unset or invalid here (not checked yet): do not rely on
        them, or only when they are valid.  May raise ``ValueError``."""

    def step(self, current_time: float, step_size: float) -> Optional[bool]:
        """Advance from ``current_time`` by ``step_size``; return False to discard the step."""
        raise NotImplementedError

    def validate(self) -> Optional[str]:
        """Extra consistency check across parameters (at initialisation and after a parameter
        changed); return an error message or None.  Cross-input conditions belong in
        :meth:`step`, where the inputs are used."""
        return None

    def get_model_state(self) -> dict:
        """Internal state not held in FMI variables, as a JSON-serialisable *copy*."""
        return {}

    def set_model_state(self, state: dict) -> None:
        """Restore what :meth:`get_model_state` returned (possibly after a JSON round trip)."""

    # ------------------------------------------------------------------ error handling
    def log_message(self, message: str, status: int = FMI_OK) -> None:
        """Log ``"<instance>: message"`` to the host (``%`` is escaped for the C logger)."""
        self.log(_escape_percent(f"{self.instance_name}: {message}"), Fmi2Status(status))

    def fail(self, message: str, status: int = FMI_ERROR) -> None:
        """Record an error: log it and raise ``fmi_status`` (it stays until reset/state restore)."""
        self.fmi_status = max(self.fmi_status, status)
        self.log_message(message, status)

    def _check(self, attributes: Iterable[str], validate: bool = True) -> bool:
        ok = True
        for attribute in attributes:
            entry = self._checks.get(attribute)
            if entry is None:
                continue
            kind, var_names, unit, check = entry
            value = getattr(self, attribute)
            values = value if isinstance(value, list) else [value]
            for var_name, v in zip(var_names, values):
                if not check.contains(v):
                    self.fail(f"{kind} {var_name} {check.text(unit)}, got {v!r}")
                    ok = False
        if ok and validate:
            message = self._guarded("validate", self.validate)
            if isinstance(message, str) and message:
                self.fail(message)
                ok = False
        return ok and self.fmi_status < FMI_ERROR

    def _guarded(self, where: str, function: Callable, *args) -> Any:
        try:
            return function(*args)
        except Exception as exc:  # never let an exception reach pythonfmu (-> fatal, dead slave)
            self.fail(f"{where}: {type(exc).__name__}: {exc}")
            return False

    def _raise_without_shim(self) -> None:
        if self.fmi_status >= FMI_ERROR and not self._status_shim:
            raise RuntimeError("initialization failed (see the error messages above)")

    # ------------------------------------------------------------------ pythonfmu callbacks
    def setup_experiment(self, start_time: float, stop_time: Optional[float] = None,
                         tolerance: Optional[float] = None):
        self.start_time = float(start_time)
        self.time = float(start_time)
        self.stop_time = stop_time

    def enter_initialization_mode(self):
        # FMI 2.0 lets the host read outputs in Initialization Mode, and a master propagates them
        # over connections before exitInitializationMode (e.g. the chaser's mass and inertia to
        # the controller): so compute them now if the parameters are already valid.  Nothing is
        # reported here; the full check with its messages runs at exitInitializationMode, which
        # calls initialize() again (values may change in Initialization Mode; it is idempotent).
        if self._quietly_valid():
            try:
                self.initialize()
            except Exception:
                pass

    def exit_initialization_mode(self):
        # Parameters are checked here; inputs are not: an engine may leave an input that comes
        # from a loop unset, or at zero, until the first doStep (a container FMU, fmpy.ssp).
        # Every input is checked (finite, range) before the first doStep instead, where it is
        # used, and the subclass checks its cross-input conditions there.
        self._lazy_stale = True
        self._dirty.clear()
        if self._check(self._parameter_attributes()):
            self._guarded("initialize", self.initialize)
        self._inputs_set = self._inputs_unchecked = True
        self._initialized = self.fmi_status < FMI_ERROR
        self._raise_without_shim()

    def _parameter_attributes(self) -> list:
        return [a for a, entry in self._checks.items() if entry[0] == "parameter"]

    def _quietly_valid(self) -> bool:
        """Parameters in range and :meth:`validate` passes, without logging."""
        for attribute in self._parameter_attributes():
            kind, var_names, unit, check = self._checks[attribute]
            value = getattr(self, attribute)
            for v in (value if isinstance(value, list) else [value]):
                if not check.contains(v):
                    return False
        try:
            return not self.validate()
        except Exception:
            return False

    def do_step(self, current_time: float, step_size: float) -> bool:
        if self.fmi_status >= FMI_ERROR:
            if not self._error_reported_in_step:
                self._error_reported_in_step = True
                self.log_message("doStep refused: the instance is in the error state "
                                 "(restore an FMU state or reset it)", FMI_ERROR)
            return False
        if self._dirty:
            dirty = set(self._dirty)
            self._dirty.clear()  # the same set object: the setters hold a reference to it
            if not self._check(dirty):
                return False
        if self._inputs_set:
            self._inputs_set = False
            if not self._check_inputs_fast():
                return False
        try:                      # (inline, not _guarded: no context string on the hot path)
            result = self.step(current_time, step_size)
        except Exception as exc:  # never let an exception reach pythonfmu (-> fatal, dead slave)
            self.fail(f"doStep at t={current_time!r} s: {type(exc).__name__}: {exc}")
            return False
        self._lazy_stale = True
        if result is False or self.fmi_status >= FMI_ERROR:
            return False
        self.time = current_time + step_size
        return True

    # ------------------------------------------------------------------ FMU state
    # ------------------------------------------------------------------ fast value transfer
    def _build_vr_tables(self) -> None:
        self._vr_get, self._vr_set_input = {}, {}
        self._lazy_vrs = {var.value_reference for var in self.vars.values()
                          if self._real_slots.get(var.name, ("",))[0] in self.lazy_outputs}
        for var in self.vars.values():
            slot = self._real_slots.get(var.name)
            if slot is not None:
                self._vr_get[var.value_reference] = slot[:2]
                if slot[2] == "input":
                    self._vr_set_input[var.value_reference] = slot[:2]
        inputs = [a for a, e in self._checks.items() if e[0] == "input"]
        # inputs whose allowed range is more than "finite" are range-checked at every step
        self._ranged_inputs = [a for a in inputs if self._checks[a][3] is not FINITE]
        self._range_checks = [(a, self._checks[a][3]) for a in self._ranged_inputs]
        self._all_inputs = inputs
        self._scalar_inputs = [a for a in inputs if not isinstance(getattr(self, a), (list, tuple))]
        self._vector_inputs = [a for a in inputs if isinstance(getattr(self, a), (list, tuple))]

    #: Attributes a subclass wants set to True by every fmi2SetReal (e.g. "inputs changed, run
    #: my cross-input checks before the next step"); set_real and the shim's fast path set them.
    input_flags: tuple = ()

    #: Outputs that are expensive and rarely read (e.g. osculating elements, energies): they are
    #: recomputed by :meth:`refresh_lazy_outputs` only when a host reads one after a step.
    lazy_outputs: tuple = ()

    def refresh_lazy_outputs(self) -> None:
        """Recompute the :attr:`lazy_outputs` from the current state (subclasses)."""

    def get_real(self, vrs):
        """fmi2GetReal on a value-reference table, through the function compiled for the list
        (:meth:`_compile_transfer`), instead of pythonfmu's generic version, which looks up each
        variable and calls its getter closure after an ``isinstance`` check (the cost of the three
        ways: bench/transfer_bench.py, docs/performance.md)."""
        if self._vr_get is None:
            self._build_vr_tables()
        if self._lazy_stale and not self._lazy_vrs.isdisjoint(vrs):
            self._refresh_lazy()
        key = tuple(vrs)
        getter = self._getters.get(key)
        if getter is None:
            getter = self._compiled(key, setter=False)
            if getter is None:
                d = self.__dict__
                try:
                    return [d[n] if i < 0 else d[n][i] for n, i in map(self._vr_get.__getitem__, vrs)]
                except KeyError:
                    return super().get_real(vrs)
        return getter(self.__dict__)

    def _refresh_lazy(self) -> None:
        self._lazy_stale = False
        try:
            self.refresh_lazy_outputs()
        except Exception as exc:
            self.fail(f"computing {', '.join(self.lazy_outputs)}: {type(exc).__name__}: {exc}")

    def set_real(self, vrs, values):
        """fmi2SetReal: inputs are stored directly and checked before the next doStep
        (:meth:`_check_inputs_fast`); parameters go through the checked setters."""
        if self._vr_get is None:
            self._build_vr_tables()
        key = tuple(vrs)
        setter = self._setters.get(key)
        if setter is None:
            setter = self._compiled(key, setter=True)
        if setter is not None:
            setter(self.__dict__, values)
            total = sum(values)                    # NaN or inf anywhere makes it non-finite
            if total - total != 0.0:
                self._nonfinite_input = True
            if setter.ranges:
                self._pending_ranges += setter.ranges
            self._inputs_set = True
            for flag in self.input_flags:
                setattr(self, flag, True)
            return
        d, table = self.__dict__, self._vr_set_input
        rest_vrs, rest_values = [], []
        for vr, value in zip(vrs, values):
            slot = table.get(vr)
            if slot is None:
                rest_vrs.append(vr)
                rest_values.append(value)
            elif slot[1] < 0:
                d[slot[0]] = float(value)
            else:
                d[slot[0]][slot[1]] = float(value)
        self._inputs_set = self._inputs_unchecked = True
        for flag in self.input_flags:
            setattr(self, flag, True)
        if rest_vrs:
            super().set_real(rest_vrs, rest_values)

    #: at most this many compiled value-reference lists are kept per direction (a host that asks
    #: for ever new lists, e.g. one variable at a time, is served by the generic loop beyond it)
    _MAX_COMPILED = 64

    @classmethod
    def _compile_transfer(cls, vrs: tuple, table: dict, setter: bool, cast: bool = True):
        """A function moving the values of the value references ``vrs`` between the slave's
        attributes and a list, compiled once per list a host uses (hosts repeat the same list
        at every step, and straight-line code skips the per-value table lookup and branch of a
        loop over the table; bench/transfer_bench.py measures both):
        ``getter(d) -> [*d['r_N'], d['mass'], d['v_N'][2], ...]`` or ``setter(d, v)`` storing
        ``float(v[k])`` (``v[k]`` itself with ``cast=False``: the values are floats already);
        every value reference must be in ``table``.

        A whole vector asked for in the order of its components (``r_N.x``, ``r_N.y``,
        ``r_N.z``: what hosts connect) moves as one: ``*d['r_N']`` in a getter, a new list
        ``d['r_N'] = v[k:k + 3]`` in a setter (the same float objects as the value-by-value
        code, in one operation instead of three)."""
        n_components: dict = {}
        for attribute, index in table.values():
            if index >= 0:
                n_components[attribute] = n_components.get(attribute, 0) + 1
        runs = []                      # (attribute, index or None for the whole vector, k)
        k, n = 0, len(vrs)
        while k < n:
            attribute, index = table[vrs[k]]
            m = n_components.get(attribute, 0)
            if (index == 0 and k + m <= n
                    and all(table[vrs[k + j]] == (attribute, j) for j in range(m))):
                runs.append((attribute, None, k, m))
                k += m
            else:
                runs.append((attribute, index, k, 1))
                k += 1
        # the names are the slave's own attribute names; repr() quotes them safely
        if setter:
            value = "float(v[{}])" if cast else "v[{}]"
            lines = []
            for attribute, index, k, m in runs:
                if index is None:      # a list either way (the shim passes a list of floats)
                    rhs = (f"v[{k}:{k + m}]" if not cast
                           else "[" + ", ".join(value.format(k + j) for j in range(m)) + "]")
                    lines.append(f"d[{attribute!r}] = {rhs}")
                else:
                    target = f"d[{attribute!r}]" + ("" if index < 0 else f"[{index}]")
                    lines.append(f"{target} = {value.format(k)}")
            body = "".join(f"\n    {line}" for line in lines) or "\n    pass"
            source = f"def transfer(d, v):{body}"
        else:
            items = [f"*d[{a!r}]" if i is None else f"d[{a!r}]" + ("" if i < 0 else f"[{i}]")
                     for a, i, _, _ in runs]
            source = f"def transfer(d):\n    return [{', '.join(items)}]"
        namespace: dict = {}
        exec(compile(source, f"<{cls.__name__} value transfer>", "exec"), {"float": float}, namespace)
        transfer = namespace["transfer"]
        transfer.source = source        # for reading (tests, debugging)
        return transfer

    def _compiled(self, vrs: tuple, setter: bool):
        """:meth:`_compile_transfer` for this slave, cached; a setter also carries ``ranges``, the
        (attribute, Range) checks of the inputs it writes whose range is narrower than finite.
        ``None`` when a value reference is not in the table (the generic path then serves the
        call, with its checks and messages) or the cache is full."""
        table, cache = (self._vr_set_input, self._setters) if setter else (self._vr_get, self._getters)
        if len(cache) >= self._MAX_COMPILED or any(vr not in table for vr in vrs):
            return None
        transfer = self._compile_transfer(vrs, table, setter)
        if setter:
            transfer.ranges = self._ranges_written(vrs)
        cache[vrs] = transfer
        return transfer

    def _ranges_written(self, vrs) -> list:
        """The (attribute, Range) checks, narrower than finite, of the inputs ``vrs`` write."""
        written = {self._vr_set_input[vr][0] for vr in vrs}
        return [(a, c) for a, c in self._range_checks if a in written]

    # The status shim's fast path (tools/fmi2_shim, "Fast path"): for a value-reference list the
    # shim sees for the first time it asks for one function doing what get_real / set_real do
    # for that list, then calls it directly at every step.  Same code, without pythonfmu's
    # per-call conversions; None sends the list through pythonfmu (parameters, unknown value
    # references, a subclass overriding get_real / set_real, a full getter cache).
    def _fast_getter(self, vrs):
        """``fn() -> list`` of the values of ``vrs`` (refreshing the lazy outputs first when
        ``vrs`` has one and they are stale), or None."""
        if type(self).get_real is not FmuSlave.get_real:
            return None
        if self._vr_get is None:
            self._build_vr_tables()
        key = tuple(vrs)
        getter = self._getters.get(key) or self._compiled(key, setter=False)
        if getter is None:
            return None
        d = self.__dict__
        if self._lazy_vrs.isdisjoint(key):
            return lambda: getter(d)

        def get():
            if self._lazy_stale:
                self._refresh_lazy()
            return getter(d)
        return get

    def _fast_setter(self, vrs):
        """``fn(values)`` storing finite floats (the shim checks them) into the inputs ``vrs``
        and doing set_real's bookkeeping (range checks pending, inputs set), or None."""
        if type(self).set_real is not FmuSlave.set_real:
            return None
        if self._vr_get is None:
            self._build_vr_tables()
        key = tuple(vrs)
        if any(vr not in self._vr_set_input for vr in key):
            return None
        transfer = self._compile_transfer(key, self._vr_set_input, setter=True, cast=False)
        d, ranges, flags = self.__dict__, self._ranges_written(key), self.input_flags

        def set_(values):
            transfer(d, values)
            if ranges:
                self._pending_ranges += ranges
            self._inputs_set = True
            for flag in flags:
                d[flag] = True
        return set_

    def _check_inputs_fast(self) -> bool:
        """The inputs set since the last step: finite (:meth:`set_real` took one ``sum`` of the
        values; the per-variable check with its message only when that was not finite) and in
        range where the range is narrower.  After a set through the generic path: every input."""
        if not (self._inputs_unchecked or self._nonfinite_input):
            pending = self._pending_ranges
            if not pending:
                return True
            self._pending_ranges = []
            return self._in_ranges(pending)
        self._inputs_unchecked = self._nonfinite_input = False
        self._pending_ranges = []
        if self._vr_get is None:             # no get/set yet (a doStep right after initialization)
            self._build_vr_tables()
        d = self.__dict__
        total = 0.0
        for a in self._scalar_inputs:
            total += d[a]
        for a in self._vector_inputs:
            total += sum(d[a])
        if total - total != 0.0 and not self._check(self._all_inputs, validate=False):
            return False
        return self._in_ranges(self._range_checks)

    def _in_ranges(self, checks) -> bool:
        """Each ``(attribute, Range)`` of ``checks`` holds; the first that does not is reported
        with its message (:meth:`_check`) and makes this False."""
        d = self.__dict__
        for a, check in checks:
            v = d[a]
            if not all(map(check.contains, v)) if type(v) is not float else not check.contains(v):
                return self._check([a], validate=False)
        return True

    def _get_fmu_state(self) -> dict:
        state = {var.name: var.getter() for var in self.vars.values()}
        # before initialization there is no model to save (a model left by an earlier run of
        # this instance is stale: exitInitializationMode builds the model anew)
        state["__fmu_common__"] = {
            "time": self.time, "start_time": self.start_time, "stop_time": self.stop_time,
            "error_reported": self._error_reported_in_step, "initialized": self._initialized,
            "model": self.get_model_state() if self._initialized else None,
        }
        return state

    def _set_fmu_state(self, state: dict) -> None:
        self._lazy_stale = True
        for var in self.vars.values():
            if var.name in state and var.setter is not None:
                var.setter(state[var.name])
        common = state["__fmu_common__"]
        self.time = common["time"]
        self.start_time = common["start_time"]
        self.stop_time = common["stop_time"]
        self._error_reported_in_step = common["error_reported"]
        self._initialized = common.get("initialized", True)
        if self._initialized:
            self._guarded("set_model_state", self.set_model_state, common["model"])

    # ------------------------------------------------------------------ internals
    def _declare_checks(self, attribute, causality, var_names, unit, description, check):
        if causality not in _CAUSALITY:
            raise ValueError(f"{attribute}: causality must be one of {sorted(_CAUSALITY)}, "
                             f"got {causality!r}")
        if not description or not description.strip():
            raise ValueError(f"{attribute}: a description is required")
        if not unit:
            raise ValueError(f"{attribute}: a unit is required (use '1' for dimensionless)")
        if hasattr(self, attribute):
            raise ValueError(f"{attribute}: name already used by the slave")
        if causality in ("parameter", "input"):
            kind = "parameter" if causality == "parameter" else "input"
            self._checks[attribute] = (kind, var_names, unit, check or FINITE)

    @staticmethod
    def _default_variability(causality, variability):
        if variability is not None:
            return variability
        if causality in ("parameter", "calculatedParameter"):
            return "fixed"
        return "continuous"

    @staticmethod
    def _initial(causality, variability):
        if causality in ("parameter", "input") or variability == "constant":
            return None  # FMI default: exact
        if causality == "calculatedParameter":
            return Fmi2Initial.calculated
        return Fmi2Initial.calculated if causality == "output" else None

    @staticmethod
    def _xml_min(check):
        return None if check is None else check.lo

    @staticmethod
    def _xml_max(check):
        return None if check is None else check.hi

    def _scalar_setter(self, name, causality, cast=float):
        if causality in ("parameter", "input"):
            dirty = self._dirty

            def setter(value):
                setattr(self, name, cast(value))
                dirty.add(name)
        else:
            def setter(value):
                setattr(self, name, cast(value))
        return setter

    def _component_getter(self, name, index):
        return lambda: getattr(self, name)[index]

    def _component_setter(self, name, index, causality):
        mark = causality in ("parameter", "input")
        dirty = self._dirty

        def setter(value):
            current = getattr(self, name)
            if type(current) is not list:
                current = list(current)
                setattr(self, name, current)
            current[index] = float(value)
            if mark:
                dirty.add(name)
        return setter
