"""The C mirror of eddybrake.coil (csrc/coil_field.h, exposed by the test-only module _ccoil)
gives the Python reference's bits.

coil_field.h follows coil.py operation for operation and is compiled with -ffp-contract=off
(tools/build_ccore.py), and Python floats are IEEE doubles with the same libm ``sqrt``; so the
results must be EQUAL, bit for bit (compared as packed doubles: -0.0 != 0.0 here), not merely
close.  Points: generic random poses and coils, the exact axis (closed forms), near the axis,
near the wire (long AGM), inside and outside the loop's radius, the loop's plane, the far field
on both sides of the dipole switch at 1e9 a; the dipole on its own; the coil's constants, the
moment and the cylindrical kernel.  Invalid input: the C returns a nonzero status (ValueError
here) exactly where the Python raises.

Skips when the module is not built (``.venv/bin/python tools/build_ccore.py``) and fails when
the environment variable ``CI`` is set.  Runs against the sanitizer build too
(``EDDYBRAKE_CCORE_DIR``, tests/test_compiled_fmus.py).
"""
from __future__ import annotations

import math
import random

import pytest

from eddybrake import coil
from tests.compiled_support import bits, require_compiled

_ccoil = require_compiled("_ccoil")

N_RANDOM = 400          # per point family below; 7 families of loop points + dipoles: > 2500


def _unit(v):
    n = math.sqrt(sum(c * c for c in v))
    return tuple(c / n for c in v)


def _random_coil(rng):
    """Turns, current (either sign) and radius over several decades."""
    return (rng.choice([1.0, 500.0, rng.uniform(1.0, 2000.0)]),
            rng.choice([115.0, -115.0, rng.uniform(-1e4, 1e4)]),
            rng.choice([1.65, 10.0 ** rng.uniform(-3.0, 3.0)]))


def _random_axis(rng):
    """Random direction, random length (normalised inside), sometimes exactly unit."""
    kind = rng.random()
    if kind < 0.15:
        return rng.choice([(0.0, 0.0, 1.0), (0.0, -1.0, 0.0), (1.0, 0.0, 0.0)])
    axis = (rng.gauss(0, 1), rng.gauss(0, 1), rng.gauss(0, 1))
    if kind < 0.4:
        return _unit(axis)
    return tuple(c * 10.0 ** rng.uniform(-3, 3) for c in axis)


def _frame(axis):
    """Two unit vectors orthogonal to the (unit) axis."""
    n = _unit(axis)
    h = (1.0, 0.0, 0.0) if abs(n[0]) < 0.9 else (0.0, 1.0, 0.0)
    u = _unit((n[1] * h[2] - n[2] * h[1], n[2] * h[0] - n[0] * h[2], n[0] * h[1] - n[1] * h[0]))
    v = (n[1] * u[2] - n[2] * u[1], n[2] * u[0] - n[0] * u[2], n[0] * u[1] - n[1] * u[0])
    return n, u, v


def _point(centre, axis, rho, z, phi):
    n, u, v = _frame(axis)
    c, s = math.cos(phi), math.sin(phi)
    return tuple(centre[i] + z * n[i] + rho * (c * u[i] + s * v[i]) for i in range(3))


def _loop_cases():
    """(family, coil, centre, axis, point) over all the regions of coil._loop_field_and_jacobian."""
    rng = random.Random(20261220)
    cases = []
    for family in ("generic", "axis", "near_axis", "near_wire", "plane", "far", "huge"):
        for _ in range(N_RANDOM):
            turns, current, a = _random_coil(rng)
            centre = tuple(rng.uniform(-5.0, 5.0) * a for _ in range(3))
            axis = _random_axis(rng)
            phi = rng.uniform(0.0, 2.0 * math.pi)
            if family == "generic":          # anywhere within a few radii
                point = tuple(centre[i] + rng.uniform(-4.0, 4.0) * a for i in range(3))
            elif family == "axis":           # exactly on the axis when it is a coordinate axis
                z = rng.choice([0.0, rng.uniform(-5.0, 5.0) * a])
                point = _point(centre, axis, 0.0, z, phi)
                if rng.random() < 0.5:
                    axis = rng.choice([(0.0, 0.0, 2.5), (0.0, -1.0, 0.0), (3.0, 0.0, 0.0)])
                    k = [i for i in range(3) if axis[i] != 0.0][0]
                    point = tuple(centre[i] + (z if i == k else 0.0) for i in range(3))
            elif family == "near_axis":
                rho = a * 10.0 ** rng.uniform(-15.0, -1.0)
                point = _point(centre, axis, rho, rng.uniform(-3.0, 3.0) * a, phi)
            elif family == "near_wire":      # 1e-12 a .. 0.1 a from the wire, any direction
                d = a * 10.0 ** rng.uniform(-12.0, -1.0)
                psi = rng.uniform(0.0, 2.0 * math.pi)
                point = _point(centre, axis, a + d * math.cos(psi), d * math.sin(psi), phi)
            elif family == "plane":          # z = 0 (t = 0), inside and outside the radius
                point = _point(centre, axis, a * rng.uniform(0.0, 5.0), 0.0, phi)
            elif family == "far":            # 10 a .. 1e12 a: both sides of the 1e9 a dipole switch
                r = a * 10.0 ** rng.uniform(1.0, 12.0)
                th = math.acos(rng.uniform(-1.0, 1.0))
                point = _point(centre, axis, r * math.sin(th), r * math.cos(th), phi)
            else:                            # large coordinates, large offsets
                centre = tuple(rng.uniform(-7e6, 7e6) for _ in range(3))
                point = tuple(centre[i] + rng.uniform(-30.0, 30.0) for i in range(3))
            cases.append((family, (turns, current, a), centre, axis, point))
    return cases


LOOP_CASES = _loop_cases()


def test_loop_field_and_jacobianbits():
    counts, raised = {}, 0
    for family, (turns, current, a), centre, axis, point in LOOP_CASES:
        try:
            want = coil.loop_field_and_jacobian(turns, current, a, centre, axis, point)
        except ValueError:               # a random point that fell on the wire: C must say so too
            raised += 1
            with pytest.raises(ValueError, match="coil_field status"):
                _ccoil.loop_field_and_jacobian(turns, current, a, centre, axis, point)
            continue
        got = _ccoil.loop_field_and_jacobian(turns, current, a, centre, axis, point)
        assert bits(got) == bits(want), (family, turns, current, a, centre, axis, point)
        counts[family] = counts.get(family, 0) + 1
    assert raised < 10
    assert all(counts[f] >= N_RANDOM - 10 for f in counts) and len(counts) == 7, counts
    assert sum(counts.values()) >= 1000


def test_regions_are_all_reached():
    """The families above do reach the three branches (axis closed form, kernel, dipole)."""
    branches = {"axis": 0, "kernel": 0, "far": 0}
    for _, (turns, current, a), centre, axis, point in LOOP_CASES:
        k = coil._loop_constants(turns, current, a)
        try:
            _, _, _, z, _, _, _, rho = coil._pose(k[2], k[6], centre, axis, point)
        except ValueError:
            continue
        if rho < k[7]:
            branches["axis"] += 1
        elif rho * rho + z * z > k[8]:
            branches["far"] += 1
        else:
            branches["kernel"] += 1
    assert min(branches.values()) >= 50, branches


def test_kernel_and_constantsbits():
    rng = random.Random(7)
    for _ in range(2000):
        r = rng.choice([rng.uniform(0.0, 3.0), 10.0 ** rng.uniform(-15, 6), 1.0 + rng.gauss(0, 1e-6)])
        omr = 1.0 - r
        z = rng.choice([0.0, rng.uniform(-3.0, 3.0), 10.0 ** rng.uniform(-12, 6)])
        if omr * omr + z * z < 1e-26:
            continue
        assert bits(_ccoil.kernel_all(r, omr, z)) == bits(coil._kernel_all(r, omr, z))
    for _ in range(300):
        turns, current, a = _random_coil(rng)
        assert bits(_ccoil.loop_constants(turns, current, a)) == \
            bits(coil._loop_constants(turns, current, a))
        axis = _random_axis(rng)
        assert bits(_ccoil.loop_moment(turns, current, a, axis)) == \
            bits(coil.loop_moment(turns, current, a, axis))


def test_dipole_field_and_jacobianbits():
    rng = random.Random(72)
    n = 0
    for _ in range(1500):
        m = tuple(rng.gauss(0.0, 1.0) * 10.0 ** rng.uniform(-2, 7) for _ in range(3))
        r = tuple(rng.gauss(0.0, 1.0) * 10.0 ** rng.uniform(-6, 8) for _ in range(3))
        if rng.random() < 0.1:
            r = (0.0, 0.0, rng.uniform(-10.0, 10.0))
        assert bits(_ccoil.dipole_field_and_jacobian(m, r)) == \
            bits(coil.dipole_field_and_jacobian(m, r)), (m, r)
        n += 1
    assert n >= 1000


NAN, INF = float("nan"), float("inf")
GOOD = (500.0, 115.0, 1.65, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), (1.0, 2.0, 3.0))


@pytest.mark.parametrize("index, value", [
    (0, 0.0), (0, -3.0), (0, NAN), (0, INF), (1, NAN), (1, INF), (1, -INF),
    (2, 0.0), (2, -1.0), (2, NAN), (2, INF),
    (3, (0.0, INF, 0.0)), (3, (NAN, 0.0, 0.0)), (4, (0.0, 0.0, 0.0)), (4, (0.0, NAN, 1.0)),
    (4, (1e200, 1e200, 0.0)), (5, (NAN, 0.0, 0.0)), (5, (0.0, 0.0, -INF)),
    (5, (1.65, 0.0, 0.0)), (5, (0.0, -1.65, 1e-14)), (5, (1e308, -1e308, 0.0)),
])
def test_loop_invalid_input_nonzero_status(index, value):
    args = list(GOOD)
    args[index] = value
    with pytest.raises(ValueError):
        coil.loop_field_and_jacobian(*args)
    with pytest.raises(ValueError, match="coil_field status"):
        _ccoil.loop_field_and_jacobian(*args)


@pytest.mark.parametrize("args", [
    (1e200, 1.0, 1e200, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), (1.0, 2.0, 3.0)),   # N a I overflows
    (1e-300, 1e-300, 1e-3, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), (1e-3, 0.0, 1e-3)),  # underflows
    (500.0, 0.0, 1.65, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), (1.0, 2.0, 3.0)),    # no current
    (500.0, 115.0, 1.65, (0.0, 0.0, 0.0), (1e-160, 0.0, 0.0), (1.0, 2.0, 3.0)),  # nn underflows
])
def test_loop_edge_input_no_error_and_samebits(args):
    """Where the Python does not raise (even if the result is not finite), neither does the C."""
    try:
        want = coil.loop_field_and_jacobian(*args)
    except ValueError:
        with pytest.raises(ValueError, match="coil_field status"):
            _ccoil.loop_field_and_jacobian(*args)
        return
    assert bits(_ccoil.loop_field_and_jacobian(*args)) == bits(want)


@pytest.mark.parametrize("m, r", [
    ((1.0, 0.0, 0.0), (0.0, 0.0, 0.0)), ((1.0, NAN, 0.0), (1.0, 0.0, 0.0)),
    ((INF, 0.0, 0.0), (1.0, 0.0, 0.0)), ((1.0, 0.0, 0.0), (0.0, -INF, 1.0)),
    ((1.0, 0.0, 0.0), (1e200, 0.0, 0.0)), ((1.0, 0.0, 0.0), (1e-170, 0.0, 0.0)),
])
def test_dipole_invalid_input_nonzero_status(m, r):
    with pytest.raises(ValueError):
        coil.dipole_field_and_jacobian(m, r)
    with pytest.raises(ValueError, match="coil_field status"):
        _ccoil.dipole_field_and_jacobian(m, r)


@pytest.mark.parametrize("args", [
    (0.0, 115.0, 1.65, (0.0, 0.0, 1.0)), (500.0, NAN, 1.65, (0.0, 0.0, 1.0)),
    (500.0, 115.0, -1.0, (0.0, 0.0, 1.0)), (500.0, 115.0, 1.65, (0.0, 0.0, 0.0)),
    (500.0, 115.0, 1.65, (0.0, INF, 0.0)),
])
def test_moment_and_constants_invalid_input_nonzero_status(args):
    with pytest.raises(ValueError):
        coil.loop_moment(*args)
    with pytest.raises(ValueError, match="coil_field status"):
        _ccoil.loop_moment(*args)
    if args[3] == (0.0, 0.0, 1.0):       # a bad coil: the constants fail already
        with pytest.raises(ValueError):
            coil._loop_constants(*args[:3])
        with pytest.raises(ValueError, match="coil_field status"):
            _ccoil.loop_constants(*args[:3])


def test_int_inputs_samebits():
    """Python ints where floats are expected (exact in doubles): the same bits."""
    args = (500, 115, 2, (0, 0, 0), (0, 0, 1), (1, 2, 3))
    for point in [(1, 2, 3), (0, 0, 5), (3, 0, 0), (10 ** 12, 0, 1)]:
        args = args[:5] + (point,)
        assert bits(_ccoil.loop_field_and_jacobian(*args)) == \
            bits(coil.loop_field_and_jacobian(*args))
    assert bits(_ccoil.dipole_field_and_jacobian((1, 2, 3), (4, 5, 6))) == \
        bits(coil.dipole_field_and_jacobian((1, 2, 3), (4, 5, 6)))
