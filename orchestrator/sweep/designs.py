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
    #: the table columns of one value: (name,), or the two angles of a sphere design
    columns: tuple = ()

    @property
    def cols(self) -> tuple:
        return self.columns or (self.name,)

    def assign(self, point: dict, v) -> None:
        """Put the value v (a tuple for a sphere design) into the design point."""
        if self.columns:
            point.update(zip(self.columns, v))
        else:
            point[self.name] = v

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
#: derived parameters of the geometry (docs/sensitivity.md): one choice sets several FMU values
#: consistently (fmu_common.cases), expanded by Case.expand into --set assignments
GEOMETRY = {
    "@omega_dir": "the ECI direction of the target's initial omega over the sphere, SPEC fib:N (N Fibonacci "
                  "directions; columns @omega_dir_ra_deg, @omega_dir_dec_deg): the target attitude q0_TN turned "
                  "by the smallest rotation that takes omega there, omega0_TN_T (body axes) kept",
    "@omega_dir_ra_deg": "right ascension of that direction [deg] (with @omega_dir_dec_deg)",
    "@omega_dir_dec_deg": "declination of that direction [deg] (with @omega_dir_ra_deg)",
    "@argp_deg": "argument of perigee [deg] of the target's orbit (a, e, i, true anomaly kept); the chaser "
                 "is placed again in its formation",
    "@raan_deg": "RAAN [deg] of the target's orbit (as @argp_deg)",
    "@formation": "the chaser's formation: along-track (behind, on the target's orbit: the cases'), radial "
                  "(below the target) or cross-track (along the orbit normal), at rest in the target's "
                  "orbital frame; sets chaser r0, v0, q0, omega0",
    "@chaser_rate_factor": "the chaser's initial rate as a multiple of the line of sight's (1: the cases')",
}
ALIASES.update(GEOMETRY)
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
    if name == "@omega_dir":
        n = _number(rest, what) if kind.strip() == "fib" and colon else 0
        if kind.strip() != "fib" or n < 1 or n != int(n):
            raise UsageError(f"{what}: @omega_dir takes fib:N (N >= 1 directions over the sphere)")
        return Dist(name, "values", tuple(sphere_angles(int(n))), False,
                    ("@omega_dir_ra_deg", "@omega_dir_dec_deg"))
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


def sphere_angles(n: int) -> list[tuple[float, float]]:
    """(right ascension, declination) [deg] of the n Fibonacci directions of
    ``fmu_common.cases.fibonacci_sphere``, rounded to 12 significant digits (the table's values
    are the runs' inputs)."""
    cases = _cases()
    out = []
    for x, y, z in cases.fibonacci_sphere(n):
        ra = math.degrees(math.atan2(y, x)) % 360.0
        dec = math.degrees(math.asin(max(-1.0, min(1.0, z))))
        out.append((float(f"{ra:.12g}"), float(f"{dec:.12g}")))
    return out


def direction(ra_deg: float, dec_deg: float) -> tuple[float, float, float]:
    """The unit vector of a right ascension and declination [deg]."""
    a, d = math.radians(ra_deg), math.radians(dec_deg)
    return (math.cos(d) * math.cos(a), math.cos(d) * math.sin(a), math.sin(d))


def _cases():
    try:
        from fmu_common import cases
    except ImportError:                         # src/ not on the path (a bare checkout)
        import sys
        from .base import REPO
        sys.path.insert(0, str(REPO / "src"))
        from fmu_common import cases
    return cases


def grid_design(dists: list[Dist]) -> list[dict]:
    points = []
    for combo in itertools.product(*[d.grid() for d in dists]):
        p: dict = {}
        for d, v in zip(dists, combo):
            d.assign(p, v)
        points.append(p)
    return points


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
    points = []
    for i in range(n):
        p: dict = {}
        for j, d in enumerate(dists):
            d.assign(p, d.draw(float(u[i, j]), i))
        points.append(p)
    return points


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
        geometry = {k: v for k, v in point.items() if k in GEOMETRY}
        for name, v in point.items():
            if name in GEOMETRY:
                continue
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
        if geometry:
            sets += self.geometry_sets(geometry)
        return [tuple(a.split("=", 1)) for a in self.fixed] + sets

    def _vec(self, name, comps="xyz"):
        return tuple(float(self.default(f"{name}.{c}" if len(comps) == 3 else f"{name}_{c}")) for c in comps)

    def geometry_sets(self, g: dict) -> list[tuple[str, str]]:
        """The --set assignments of the derived geometry parameters (:data:`GEOMETRY`) of one point,
        from the SSP's values (after --set) and fmu_common.cases: the target's orbit (RAAN, argument
        of perigee), its attitude (the ECI direction of omega), then the chaser placed again in its
        formation at d = controller.desired_distance_m, with its attitude and rate
        (``cases.chaser_formation``, ``cases.chaser_attitude``)."""
        C = _cases()
        out = []
        ra, dec = g.get("@omega_dir_ra_deg"), g.get("@omega_dir_dec_deg")
        if (ra is None) != (dec is None):
            raise UsageError("@omega_dir_ra_deg and @omega_dir_dec_deg go together (or @omega_dir=fib:N)")
        num = {}
        for k in ("@omega_dir_ra_deg", "@omega_dir_dec_deg", "@argp_deg", "@raan_deg", "@chaser_rate_factor"):
            if k in g:
                try:
                    num[k] = float(g[k])
                except (TypeError, ValueError):
                    raise UsageError(f"{k}={g[k]}: not a number") from None
                if not math.isfinite(num[k]):
                    raise UsageError(f"{k}={g[k]}: must be finite")
        r_t, v_t = self._vec("target.r0_TN_N"), self._vec("target.v0_TN_N")
        if "@argp_deg" in num or "@raan_deg" in num:
            try:
                r_t, v_t = C.with_elements(r_t, v_t, num.get("@raan_deg"), num.get("@argp_deg"))
            except ValueError as exc:
                raise UsageError(f"@argp_deg/@raan_deg: {exc}") from None
            out += [(f"target.r0_TN_N.{c}", repr(x)) for c, x in zip("xyz", r_t)]
            out += [(f"target.v0_TN_N.{c}", repr(x)) for c, x in zip("xyz", v_t)]
        if ra is not None:
            w_T = self._vec("target.omega0_TN_T")
            if not any(w_T):
                raise UsageError("@omega_dir: the case's initial rate is zero (no direction to turn)")
            q = C.target_attitude(w_T, direction(num["@omega_dir_ra_deg"], num["@omega_dir_dec_deg"]),
                                  self._vec("target.q0_TN", "wxyz"))
            out += [(f"target.q0_TN_{c}", repr(x)) for c, x in zip("wxyz", q)]
        if any(k in g for k in ("@argp_deg", "@raan_deg", "@formation", "@chaser_rate_factor")):
            formation = str(g.get("@formation", "along-track")).strip()
            if formation not in C.FORMATIONS:
                raise UsageError(f"@formation={formation}: one of {', '.join(C.FORMATIONS)}")
            d = float(self.default("controller.desired_distance_m"))
            r_c, v_c = C.chaser_formation(r_t, v_t, d, formation)
            q_c, w_c = C.chaser_attitude(r_t, r_c, v_c)
            k = num.get("@chaser_rate_factor", 1.0)
            w_c = tuple(k * x for x in w_c)
            out += [(f"chaser.r0_CN_N.{c}", repr(x)) for c, x in zip("xyz", r_c)]
            out += [(f"chaser.v0_CN_N.{c}", repr(x)) for c, x in zip("xyz", v_c)]
            out += [(f"chaser.q0_CN_{c}", repr(x)) for c, x in zip("wxyz", q_c)]
            out += [(f"chaser.omega0_CN_C.{c}", repr(x)) for c, x in zip("xyz", w_c)]
        return out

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
