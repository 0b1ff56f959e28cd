"""Parameters and designs: ``--param`` specs, grid and random designs, the SSP of a sweep (``Case``)."""
from __future__ import annotations

import hashlib
import itertools
import math
from dataclasses import dataclass
from pathlib import Path

from .base import TAU_NAMES, UsageError, _number
from .specs import RunSpec, canonical_sets


@dataclass
class Dist:
    """One parameter's values: a fixed list (grid) or a distribution (random designs)."""

    name: str
    kind: str                                  # values, uniform, loguniform, normal, choice, seq
    args: tuple = ()
    integer: bool = False

    def grid(self) -> list:
        if self.kind != "values":
            raise UsageError(f"--param {self.name}: a grid needs values (a,b,c or lin:A:B:N or log:A:B:N), "
                             f"got a distribution '{self.kind}'")
        return list(self.args)

    def draw(self, u: float, i: int):
        """The value for the unit-interval coordinate u (sample number i for seq)."""
        k, a = self.kind, self.args
        if k == "uniform":
            v = a[0] + u * (a[1] - a[0])
        elif k == "loguniform":
            v = 10 ** (math.log10(a[0]) + u * (math.log10(a[1]) - math.log10(a[0])))
        elif k == "normal":
            from scipy.stats import norm
            v = float(norm.ppf(min(max(u, 1e-12), 1 - 1e-12), loc=a[0], scale=a[1]))
        elif k in ("choice", "values"):
            v = a[min(int(u * len(a)), len(a) - 1)]
        elif k == "seq":
            v = int(a[0]) + i
        else:  # pragma: no cover - parse_param refuses other kinds
            raise UsageError(f"--param {self.name}: unknown kind {k}")
        if self.integer and not isinstance(v, int):
            v = int(round(v))
        return v


ALIASES = {"@omega0_deg_s": "initial |omega_t| [deg/s]: scales the target's omega0_TN_T, keeping its direction",
           "@distance_m": "desired distance d [m]: sets controller.desired_distance_m and scales the chaser's "
                          "initial offset from the target (position and velocity) to it"}
_INTEGER_VARS = {"controller.seed", "controller.pointing_law", "controller.eps_r_dot_mode",
                 "controller.inaccuracy_mode", "target.coil_field_model", "target.gravity_gradient_on",
                 "target.earth_field_model"}


def _value(text: str, integer: bool):
    text = text.strip()
    if integer:
        try:
            return int(text)
        except ValueError:
            return text                        # let the SSP loader name the type error
    try:
        return float(text)
    except ValueError:
        return text


def parse_param(text: str) -> Dist:
    """``NAME=SPEC``: ``a,b,c`` | ``lin:A:B:N`` | ``log:A:B:N`` | ``uniform:A:B`` |
    ``loguniform:A:B`` | ``normal:MU:SD`` | ``choice:a,b,c`` | ``seq:START``."""
    name, eq, spec = text.partition("=")
    name, spec = name.strip(), spec.strip()
    what = f"--param {text}"
    if not eq or not spec or not name:
        raise UsageError(f"{what}: expected NAME=SPEC, e.g. controller.tau_m2=4,8,12 or controller.seed=seq:1")
    if not (name in ALIASES or ("." in name and not name.startswith("@"))):
        raise UsageError(f"{what}: NAME must be COMPONENT.VARIABLE or one of {', '.join(ALIASES)}")
    integer = name in _INTEGER_VARS
    kind, colon, rest = spec.partition(":")
    if not colon:
        return Dist(name, "values", tuple(_value(v, integer) for v in spec.split(",")), integer)
    kind = kind.strip()
    parts = rest.split(":")
    if kind in ("lin", "log"):
        if len(parts) != 3:
            raise UsageError(f"{what}: {kind}:A:B:N needs three numbers")
        a, b = _number(parts[0], what), _number(parts[1], what)
        n = _number(parts[2], what)
        if n < 1 or n != int(n):
            raise UsageError(f"{what}: N must be an integer >= 1, got {parts[2]}")
        n = int(n)
        if kind == "log":
            if not (a > 0 and b > 0):
                raise UsageError(f"{what}: log:A:B:N needs A, B > 0, got {a}, {b}")
            vals = [a] if n == 1 else [10 ** (math.log10(a) + k * (math.log10(b) - math.log10(a)) / (n - 1))
                                       for k in range(n)]
        else:
            vals = [a] if n == 1 else [a + k * (b - a) / (n - 1) for k in range(n)]
        vals = [float(f"{v:.12g}") for v in vals]
        return Dist(name, "values", tuple(int(round(v)) if integer else v for v in vals), integer)
    if kind in ("uniform", "loguniform", "normal"):
        if len(parts) != 2:
            raise UsageError(f"{what}: {kind}:A:B needs two numbers")
        a, b = _number(parts[0], what), _number(parts[1], what)
        if kind == "normal" and not b > 0:
            raise UsageError(f"{what}: normal:MU:SD needs SD > 0, got {b}")
        if kind != "normal" and not b > a:
            raise UsageError(f"{what}: {kind}:A:B needs B > A, got {a}, {b}")
        if kind == "loguniform" and not a > 0:
            raise UsageError(f"{what}: loguniform:A:B needs A > 0, got {a}")
        return Dist(name, kind, (a, b), integer)
    if kind == "choice":
        return Dist(name, "choice", tuple(_value(v, integer) for v in rest.split(",")), integer)
    if kind == "seq":
        start = _number(rest, what)
        if start != int(start):
            raise UsageError(f"{what}: seq:START needs an integer, got {rest}")
        return Dist(name, "seq", (int(start),), True)
    raise UsageError(f"{what}: unknown kind '{kind}' (lin, log, uniform, loguniform, normal, choice, seq "
                     "or a comma-separated list)")


def grid_design(dists: list[Dist]) -> list[dict]:
    return [dict(zip([d.name for d in dists], combo)) for combo in itertools.product(*[d.grid() for d in dists])]


def random_design(dists: list[Dist], n: int, seed: int, method: str) -> list[dict]:
    """n points: ``lhs`` (Latin hypercube), ``sobol`` (scrambled) or ``iid`` (independent draws)."""
    import numpy as np
    from scipy.stats import qmc
    k = len(dists)
    if method == "lhs":
        u = qmc.LatinHypercube(d=k, seed=seed).random(n)
    elif method == "sobol":
        u = qmc.Sobol(d=k, scramble=True, seed=seed).random(n)
    else:
        u = np.random.default_rng(seed).random((n, k))
    return [{d.name: d.draw(float(u[i, j]), i) for j, d in enumerate(dists)} for i in range(n)]


class Case:
    """The SSP of a sweep: parameter defaults, expansion of aliases, specs, stability gate."""

    def __init__(self, ssp: str, fixed: list[str]):
        from orchestrator.ssp import SSPError, apply_overrides, load
        p = Path(ssp)
        if not p.exists():
            raise UsageError(f"--ssp {ssp}: no such file or folder")
        self.ssp = str(p.resolve())
        self.fixed = list(fixed)
        try:
            self.structure = load(self.ssp)
            apply_overrides(self.structure, self.fixed)
        except SSPError as exc:
            raise UsageError(str(exc)) from None
        self.digest = _digest(p)
        self._apply, self._err = apply_overrides, SSPError
        self._scratch = None                    # a second copy for checking assignments

    def default(self, name: str):
        comp, _, var = name.partition(".")
        try:
            return self.structure.components[comp].parameters[var].value
        except KeyError:
            raise UsageError(f"{name}: the SSP {self.ssp} gives it no value") from None

    def expand(self, point: dict) -> list[tuple[str, str]]:
        """The run.py assignments of one design point (aliases expanded), after the fixed ones."""
        sets = []
        for name, v in point.items():
            if name == "@omega0_deg_s":
                w = [float(self.default(f"target.omega0_TN_T.{c}")) for c in "xyz"]
                norm = math.sqrt(sum(x * x for x in w))
                if norm == 0:
                    raise UsageError("@omega0_deg_s: the case's initial rate is zero (no direction to scale)")
                sets += [(f"target.omega0_TN_T.{c}", repr(x * math.radians(float(v)) / norm)) for c, x in zip("xyz", w)]
            elif name == "@distance_m":
                rt = [float(self.default(f"target.r0_TN_N.{c}")) for c in "xyz"]
                vt = [float(self.default(f"target.v0_TN_N.{c}")) for c in "xyz"]
                rc = [float(self.default(f"chaser.r0_CN_N.{c}")) for c in "xyz"]
                vc = [float(self.default(f"chaser.v0_CN_N.{c}")) for c in "xyz"]
                d0 = math.sqrt(sum((a - b) ** 2 for a, b in zip(rc, rt)))
                s = float(v) / d0
                sets.append(("controller.desired_distance_m", repr(float(v))))
                sets += [(f"chaser.r0_CN_N.{c}", repr(t + (a - t) * s)) for c, a, t in zip("xyz", rc, rt)]
                sets += [(f"chaser.v0_CN_N.{c}", repr(t + (a - t) * s)) for c, a, t in zip("xyz", vc, vt)]
            else:
                sets.append((name, v if isinstance(v, str) else repr(v)))
        return [tuple(a.split("=", 1)) for a in self.fixed] + sets

    def check(self, sets) -> None:
        """Names and types of the assignments (run.py's own check): UsageError if one is bad."""
        if self._scratch is None:
            from orchestrator.ssp import load
            self._scratch = load(self.ssp)
        try:
            self._apply(self._scratch, [f"{n}={v}" for n, v in sets])
        except self._err as exc:
            raise UsageError(str(exc)) from None

    def effective(self, sets) -> dict:
        """Controller tau_m, delay, law and the step after the assignments (for the gate)."""
        vals = {n: float(self.default(n)) for n in TAU_NAMES}
        vals["controller.delay_s"] = float(self.default("controller.delay_s"))
        for n, v in sets:
            if n in vals:
                try:
                    vals[n] = float(v)
                except ValueError:
                    pass
        vals["h"] = float(self.structure.step_size)
        return vals

    def spec(self, sets, stop_time, output_interval, fail_if=(), warn_if=()) -> RunSpec:
        return RunSpec(self.ssp, self.digest, canonical_sets(sets), stop_time, output_interval,
                       tuple(fail_if), tuple(warn_if))


def _digest(p: Path) -> str:
    h = hashlib.sha256()
    files = [p] if p.is_file() else sorted(q for q in p.rglob("*") if q.is_file())
    for q in files:
        h.update(str(q.relative_to(p) if q != p else q.name).encode())
        with open(q, "rb") as f:
            for chunk in iter(lambda: f.read(1 << 20), b""):
                h.update(chunk)
    return h.hexdigest()
