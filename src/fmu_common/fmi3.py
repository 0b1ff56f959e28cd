"""FMI 3.0 exporter of the project's slaves: :class:`FmuSlave3` (pythonfmu3 0.3).

One declaration of each FMU's variables, two exporters.  An FMU script declares its variables
once, in the ``__init__`` of its :class:`fmu_common.FmuSlave` subclass (``add_real``,
``add_vector``, ``add_integer``, ``add_physics_core``), and implements ``validate``,
``initialize``, ``step``, ...  The FMI 2.0 FMU is that class built with pythonfmu.  The FMI 3.0
FMU is a three-line script (``src/*_fmu/*_fmi3.py``)::

    from fmu_common.fmi3 import Fmi3Slave, FmuSlave3
    from target_body import TargetBody as TargetBodyFmi2

    class TargetBody(TargetBodyFmi2, FmuSlave3, Fmi3Slave):
        '''The target as an FMI 3.0 co-simulation FMU (same variables and physics).'''

built with pythonfmu3 (``tools/fmu_build.py``: :func:`build_fmu3`).  The method resolution
order puts :class:`FmuSlave3` between the FMU's class and :class:`FmuSlave`, so the FMU's own
code and FmuSlave's checks, messages and FMU state run unchanged, and FmuSlave3 only changes
how a declared variable becomes an FMI variable:

* every variable keeps its name, unit, description, causality, variability, range
  (``min``/``max``) and start value; Real becomes Float64, Integer becomes Int32; FMI 3.0's
  independent variable ``time`` (s) is added;
* a vector (``add_vector``: ``r_TN_N.x``, ``.y``, ``.z`` in FMI 2.0) becomes one Float64 array
  ``r_TN_N`` of dimension 3 (``<Dimension start="3"/>``); its elements are ``r_TN_N[1]`` ..
  ``r_TN_N[3]`` (FMI 3.0 structured names) in messages;
* an input set by the host is checked before the next ``doStep`` as in FMI 2.0 (finite, in
  range, then the slave's own input checks); a bad one makes ``fmi3DoStep`` return
  ``fmi3Error`` with the message (pythonfmu3 takes the status from the step result: no status
  shim is needed);
* a bad parameter at ``fmi3ExitInitializationMode`` gives ``fmi3Fatal`` with the message:
  pythonfmu3's ``ExitInitializationMode`` has no status return, every Python exception becomes
  ``fmi3Fatal`` (the FMI 2.0 FMUs return ``fmi2Error`` there through their status shim).

pythonfmu3 needs numpy for arrays only in its default getters and setters and in a check when a
variable with dimensions is created; FmuSlave3 gives every array its own getter and setter
(plain lists) and sets the dimension after creation, so the FMUs run on a bare CPython as the
FMI 2.0 ones do.  FmuSlave derives from pythonfmu's ``Fmi2Slave``, so the FMI 3.0 FMUs also
carry pythonfmu's Python files (not its binaries) in ``resources/``.
"""
from __future__ import annotations

from typing import Optional, Sequence

from pythonfmu import Integer, Real, String
from pythonfmu3 import (Dimension, Fmi3Causality, Fmi3Initial, Fmi3Slave, Fmi3SlaveBase, Fmi3Status,
                        Fmi3StepResult, Fmi3Variability, Float64, Int32)
from pythonfmu3 import String as String3

from .slave import FMI_ERROR, STATUS_VARIABLE, FmuSlave, exact_decimal

__all__ = ["Fmi3Slave", "FmuSlave3", "Float64Var", "Int32Var"]

_MODEL_ATTRIBUTES = ("author", "license", "version", "copyright", "description", "default_experiment")


def _enum3(enum3, value2):
    return None if value2 is None else enum3[value2.name]


class Float64Var(Float64):
    """pythonfmu3 ``Float64`` with ``min`` and ``max``; ``size`` > 0 makes it a 1-D array
    (``<Dimension start=size>``) without pythonfmu3's numpy check (it needs a getter returning a
    list and a setter taking one)."""

    def __init__(self, name: str, unit: str, size: int = 0, min: Optional[float] = None,
                 max: Optional[float] = None, **kwargs):
        super().__init__(name, unit=unit, **kwargs)
        if size:
            self._dimensions = [Dimension(start=str(int(size)))]
        self.min, self.max = min, max

    def to_xml(self):
        element = super().to_xml()
        if element.get("start") is not None:   # pythonfmu3's %.16g does not always read back exactly
            values = self.start if isinstance(self.start, (list, tuple)) else [self.start]
            element.set("start", " ".join(exact_decimal(v) for v in values))
        if self.min is not None:
            element.set("min", f"{self.min:.16g}")
        if self.max is not None:
            element.set("max", f"{self.max:.16g}")
        return element


class Int32Var(Int32):
    """pythonfmu3 ``Int32`` with ``min`` and ``max``."""

    def __init__(self, name: str, min: Optional[int] = None, max: Optional[int] = None, **kwargs):
        super().__init__(name, **kwargs)
        self.min, self.max = min, max

    def to_xml(self):
        element = super().to_xml()
        if self.min is not None:
            element.set("min", str(int(self.min)))
        if self.max is not None:
            element.set("max", str(int(self.max)))
        return element


class FmuSlave3(FmuSlave, Fmi3Slave):
    """FMI 3.0 variant of :class:`FmuSlave` (see the module docstring).  Not used alone: an FMU
    class derives from its FMI 2.0 class, then from this, then from ``Fmi3Slave``."""

    # pythonfmu3 behaviour wins over pythonfmu's where both define a method (Fmi2Slave comes
    # first in the method resolution order)
    to_xml = Fmi3SlaveBase.to_xml
    get_string = Fmi3SlaveBase.get_string
    set_string = Fmi3SlaveBase.set_string
    get_boolean = Fmi3SlaveBase.get_boolean
    set_boolean = Fmi3SlaveBase.set_boolean

    def __init__(self, **kwargs):
        Fmi3SlaveBase.__init__(self, **kwargs)   # units, type definitions, event indicators
        self._lazy_vrs3: Optional[set] = None
        FmuSlave.__init__(self, **kwargs)        # FmuSlave's state, then Fmi2Slave's (vars)
        # FMI 3.0 wants exactly one independent variable: the communication time
        Fmi3SlaveBase.register_variable(self, Float64Var(
            "time", unit="s", causality=Fmi3Causality.independent,
            variability=Fmi3Variability.continuous, description="simulation time (independent "
            "variable): the end of the last completed step", getter=lambda: self.time), nested=False)
        for name in _MODEL_ATTRIBUTES:           # both bases set these to None on the instance
            value = getattr(type(self), name, None)
            if value is not None:
                setattr(self, name, value)

    # ------------------------------------------------------------------ declarations
    def register_variable(self, var, nested: bool = False, var_type=None, has_event_indicator=False):
        """Register ``var``; an FMI 2.0 variable made by FmuSlave becomes its FMI 3.0 twin."""
        if isinstance(var, (Real, Integer, String)):
            twin = self._fmi3_twin(var)
            Fmi3SlaveBase.register_variable(self, twin, nested=False)
            var.value_reference = twin.value_reference
            return
        Fmi3SlaveBase.register_variable(self, var, nested=False, var_type=var_type,
                                        has_event_indicator=has_event_indicator)

    def _fmi3_twin(self, var):
        description = var.description
        if var.name == STATUS_VARIABLE:        # no status shim in the FMI 3.0 FMUs
            description = ("status of the slave's last FMI call (0 ok, 2 discard, 3 error; "
                           "fmi3DoStep returns it)")
        common = dict(causality=_enum3(Fmi3Causality, var.causality),
                      variability=_enum3(Fmi3Variability, var.variability),
                      initial=_enum3(Fmi3Initial, var.initial), description=description,
                      getter=var.getter, setter=var.setter)
        if isinstance(var, Real):
            if var.causality is not None and var.causality.name == "input":
                common["setter"] = self._input_setter(var.name, vector=False)
            return Float64Var(var.name, unit=getattr(var, "unit", None), min=getattr(var, "min", None),
                              max=getattr(var, "max", None), **common)
        if isinstance(var, Integer):
            return Int32Var(var.name, min=getattr(var, "min", None), max=getattr(var, "max", None),
                            **common)
        return String3(var.name, **common)

    def add_vector(self, name: str, causality: str, start: Sequence[float], unit: str,
                   description: str, components: Sequence[str] = ("x", "y", "z"),
                   variability: Optional[str] = None, check=None) -> None:
        """A vector as one Float64 array ``name`` of ``len(components)`` elements (stored as a
        list in ``self.<name>``, as :meth:`FmuSlave.add_vector` does)."""
        start = [float(v) for v in start]
        if len(start) != len(components):
            raise ValueError(f"{name}: start needs {len(components)} values, got {len(start)}")
        n = len(components)
        self._declare_checks(name, causality, [f"{name}[{i}]" for i in range(1, n + 1)], unit,
                             description, check)
        setattr(self, name, list(start))
        variability = self._default_variability(causality, variability)
        if causality == "input":
            setter = self._input_setter(name, vector=True)
        else:
            setter = self._array_setter(name, causality in ("parameter", "input"))
        var = Float64Var(name, unit=unit, size=n, min=self._xml_min(check), max=self._xml_max(check),
                         causality=Fmi3Causality[causality],
                         variability=Fmi3Variability[variability],
                         initial=_enum3(Fmi3Initial, self._initial(causality, variability)),
                         description=f"{description} (components {', '.join(components)})",
                         getter=lambda: list(getattr(self, name)), setter=setter)
        Fmi3SlaveBase.register_variable(self, var, nested=False)
        self._real_slots[name] = (name, -1, causality)

    def _array_setter(self, name, mark):
        dirty = self._dirty

        def setter(values):
            setattr(self, name, [float(v) for v in values])
            if mark:
                dirty.add(name)
        return setter

    def _input_setter(self, name, vector):
        """An input: stored, then checked before the next step (FmuSlave's ``set_real`` path:
        every input finite and in range, then the slave's ``input_flags``)."""
        d = self.__dict__

        def setter(value):
            d[name] = [float(v) for v in value] if vector else float(value)
            self._inputs_set = self._inputs_unchecked = True
            for flag in self.input_flags:
                d[flag] = True
        return setter

    # ------------------------------------------------------------------ pythonfmu3 callbacks
    def get_float64(self, vrs):
        if self._lazy_vrs3 is None:
            self._lazy_vrs3 = {vr for vr, var in self.vars.items() if var.name in self.lazy_outputs}
        if self._lazy_stale and not self._lazy_vrs3.isdisjoint(vrs):
            self._refresh_lazy()
        return Fmi3SlaveBase.get_float64(self, vrs)

    def set_float64(self, vrs, values):
        if self._vr_get is None:
            self._build_vr_tables()     # FmuSlave's lists of inputs, used by its input checks
        Fmi3SlaveBase.set_float64(self, vrs, values)

    def do_step(self, current_time: float, step_size: float):
        if self._vr_get is None:
            self._build_vr_tables()
        if FmuSlave.do_step(self, current_time, step_size):
            return Fmi3StepResult(status=Fmi3Status.ok)
        return Fmi3StepResult(status=Fmi3Status.error if self.fmi_status >= FMI_ERROR
                              else Fmi3Status.discard)

    def log(self, msg: str, status=Fmi3Status.ok, category: Optional[str] = None, debug: bool = False):
        Fmi3SlaveBase.log(self, msg, Fmi3Status(int(status)), category, debug)
