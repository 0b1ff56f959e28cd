"""The C mirror of eddybrake.rigid_body (csrc/rigid_body.h, exposed by the test-only module
_crigid) gives the Python reference's bits.

rigid_body.h follows rigid_body.py operation for operation (angular_acceleration, derivative,
the stage loop of rk4_step over RK4_STAGES, rk4_combine, with_unit_quaternion,
project_rotational_invariants) and is compiled with -ffp-contract=off (tools/build_ccore.py);
Python floats are IEEE doubles with the same libm ``sqrt``.  So the results must be EQUAL, bit for
bit (compared as packed doubles: -0.0 != 0.0 here), not merely close.

The loads model of _crigid (point-mass gravity plus a constant force; a constant body torque plus
a ramp in time and a rate damping) is written below in Python with the same expressions and handed
to rigid_body.rk4_step with ``weighted=True``, so the stage weights the step hands to the loads are
compared too.  Random states (positions to GEO, any attitude, exactly unit or rounded quaternions,
rates to 0.3 rad/s), diagonal and full inertias, steps 0.01-2 s, conserve on and off, gravity and
each torque term on and off.  Invalid input: the C returns a nonzero status exactly where the
Python raises ValueError, and a failing loads callback stops the step with its own status.

Skips when the module is not built (``.venv/bin/python tools/build_ccore.py``) and fails when the
environment variable ``CI`` is set.  Runs against the sanitizer build too (``EDDYBRAKE_CCORE_DIR``,
tests/test_compiled_fmus.py).
"""
from __future__ import annotations

import math
import random

import pytest

from eddybrake import orbit
from eddybrake import rigid_body as rb
from eddybrake.vec import quat_to_dcm
from tests.compiled_support import bits, require_compiled

_crigid = require_compiled("_crigid")

N_RANDOM = 1500        # random cases per test (each case: conserve on and off)


def _random_inertia(rng, diagonal):
    """A physical inertia tensor (principal moments 10-3e4 kg m^2), diagonal or turned by a random
    rotation, and its inverse."""
    while True:
        d = sorted(10.0 ** rng.uniform(1.0, 4.5) for _ in range(3))
        if d[0] + d[1] < d[2]:
            continue
        if diagonal:
            m = ((d[0], 0.0, 0.0), (0.0, d[1], 0.0), (0.0, 0.0, d[2]))
        else:
            R = quat_to_dcm(_random_unit_quaternion(rng))
            m = tuple(tuple(sum(R[i][k] * d[k] * R[j][k] for k in range(3)) for j in range(3))
                      for i in range(3))
        try:
            sym = rb.validate_inertia(m)
            return sym, rb.inertia_inverse(sym)
        except ValueError:
            continue


def _random_unit_quaternion(rng):
    q = [rng.gauss(0.0, 1.0) for _ in range(4)]
    n = math.sqrt(sum(c * c for c in q))
    return tuple(c / n for c in q)


def _random_state(rng):
    r = rng.choice([6.6e6, 7.078137e6, 4.2e7]) * (1.0 + rng.uniform(-0.05, 0.05))
    u = _random_unit_quaternion(rng)[1:]
    n = math.sqrt(sum(c * c for c in u))
    r_N = tuple(r * c / n for c in u)
    v_N = tuple(rng.uniform(-8e3, 8e3) for _ in range(3))
    q = _random_unit_quaternion(rng)
    kind = rng.random()
    if kind < 0.15:        # a rounded attitude: normalised by the step (|q|^2 - 1 > 1e-12)
        q = tuple(c * (1.0 + rng.uniform(1e-9, 1e-3)) for c in q)
    elif kind < 0.3:       # off by rounding only: not re-normalised
        q = tuple(c * (1.0 + rng.uniform(-1e-15, 1e-15)) for c in q)
    elif kind < 0.35:
        q = rng.choice([(1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 1.0, 0.0), (0.5, 0.5, -0.5, 0.5)])
    w = tuple(rng.choice([0.0, rng.uniform(-0.3, 0.3)]) if kind < 0.5 else rng.uniform(-0.3, 0.3)
              for _ in range(3))
    return r_N + v_N + q + w


def _random_loads(rng, mass):
    mu = rng.choice([0.0, orbit.MU_EARTH])
    F0 = tuple(rng.choice([0.0, rng.uniform(-10.0, 10.0)]) for _ in range(3))
    T0 = tuple(rng.choice([0.0, rng.uniform(-1.0, 1.0)]) for _ in range(3))
    T1 = tuple(rng.choice([0.0, rng.uniform(-0.01, 0.01)]) for _ in range(3))
    damping = rng.choice([0.0, 10.0 ** rng.uniform(-2.0, 2.0)])
    return mu, F0, T0, T1, damping


class PythonLoads:
    """The loads model of _crigid in Python (same expressions), weighted: sums w F and w T."""

    def __init__(self, mass, mu, F0, T0, T1, damping, fail_stage=-1):
        self.mass, self.mu, self.F0, self.T0, self.T1, self.damping = mass, mu, F0, T0, T1, damping
        self.fail_stage, self.calls = fail_stage, 0
        self.accF = (0.0, 0.0, 0.0)
        self.accT = (0.0, 0.0, 0.0)

    def __call__(self, t, s, w):
        if self.calls == self.fail_stage:
            raise RuntimeError("loads failed")
        self.calls += 1
        x, y, z = s[0], s[1], s[2]
        r2 = x * x + y * y + z * z
        k = -self.mu * self.mass / (r2 * math.sqrt(r2))
        F0, T0, T1, d = self.F0, self.T0, self.T1, self.damping
        F = (k * x + F0[0], k * y + F0[1], k * z + F0[2])
        T = (T0[0] + t * T1[0] - d * s[10], T0[1] + t * T1[1] - d * s[11],
             T0[2] + t * T1[2] - d * s[12])
        self.accF = tuple(a + w * f for a, f in zip(self.accF, F))
        self.accT = tuple(a + w * f for a, f in zip(self.accT, T))
        return F, T


def _both(s, t, h, mass, I, J, conserve, loads_args, fail_stage=-1):
    """(python result or the exception, python loads) and the C (status, state, acc)."""
    py = PythonLoads(mass, *loads_args, fail_stage=fail_stage)
    try:
        res = rb.rk4_step(s, t, h, mass, I, J, py, conserve, weighted=True)
    except (ValueError, RuntimeError) as exc:
        res = exc
    c = _crigid.rk4_step(s, t, h, mass, I, J, conserve, *loads_args, fail_stage)
    return res, py, c


@pytest.mark.parametrize("diagonal", [True, False], ids=["principal-axes", "full-inertia"])
def test_rk4_step_compiled_equals_python_bit_for_bit(diagonal):
    rng = random.Random(20261220 + diagonal)
    n_projected = 0
    for i in range(N_RANDOM):
        I, J = _random_inertia(rng, diagonal)
        s = _random_state(rng)
        mass = 10.0 ** rng.uniform(1.0, 4.0)
        h = rng.choice([1.0, 0.5, 0.1, 10.0 ** rng.uniform(-2.0, 0.3)])
        t = rng.choice([0.0, rng.uniform(0.0, 1e5)])
        loads_args = _random_loads(rng, mass)
        for conserve in (True, False):
            res, py, (status, state, acc) = _both(s, t, h, mass, I, J, conserve, loads_args)
            assert status == 0, (i, conserve, res)
            assert bits(state) == bits(res), (i, conserve, s, state, res)
            assert bits(acc[0]) == bits(py.accF + py.accT), (i, conserve)
            assert acc[1] == py.calls == 4
            if conserve and bits(res) != bits(rb.rk4_step(s, t, h, mass, I, J, py, False,
                                                            weighted=True)):
                n_projected += 1
    assert n_projected > N_RANDOM // 2     # the projection really changed most results


def test_stage_weights_are_the_rk4_quadrature():
    """The weights the C step hands to the loads are RK4_WEIGHTS (sum 1): a constant force is
    its own weighted mean."""
    I = rb.validate_inertia(((3.0, 0, 0), (0, 4.0, 0), (0, 0, 5.0)))
    J = rb.inertia_inverse(I)
    s = rb.make_state((7e6, 0, 0), (0, 7.5e3, 0), (1, 0, 0, 0), (0.01, 0.02, 0.03))
    F0 = (3.0, -6.0, 1.5)
    status, _, ((fx, fy, fz, *_), calls) = _crigid.rk4_step(
        s, 0.0, 1.0, 10.0, I, J, True, 0.0, F0, (0.0,) * 3, (0.0,) * 3, 0.0, -1)
    assert status == 0 and calls == 4
    w = rb.RK4_WEIGHTS
    assert w == (1.0 / 6.0, 2.0 / 6.0, 2.0 / 6.0, 1.0 / 6.0)
    assert (fx, fy, fz) == tuple(w[3] * f + (w[2] * f + (w[1] * f + (w[0] * f + 0.0))) for f in F0)
    assert (fx, fy, fz) == pytest.approx(F0, rel=1e-15)


def test_derivative_and_projection_compiled_equal_python():
    rng = random.Random(7)
    for i in range(N_RANDOM):
        I, J = _random_inertia(rng, i % 2 == 0)
        s = _random_state(rng)
        mass = 10.0 ** rng.uniform(1.0, 4.0)
        F = tuple(rng.uniform(-1e4, 1e4) for _ in range(3))
        T = tuple(rng.uniform(-1.0, 1.0) for _ in range(3))
        assert bits(_crigid.derivative(s, mass, I, J, F, T)) == bits(
            rb.derivative(s, mass, I, J, F, T)), i
        q = _random_unit_quaternion(rng)
        w = s[10:13]
        H = rb.angular_momentum_N(q, w, I)
        dK = rng.choice([0.0, 1e-12, rng.uniform(-1e-7, 1e-7)])   # none, tiny, a correction
        K = rb.rotational_kinetic_energy(w, I) * (1.0 + dK)
        assert bits(_crigid.project_rotational_invariants(q, H, K, J)) == bits(
            rb.project_rotational_invariants(q, H, K, J)), i


def test_status_where_python_raises():
    I = ((28000.0, 0.0, 0.0), (0.0, 28000.0, 0.0), (0.0, 0.0, 3000.0))
    J = rb.inertia_inverse(I)
    s = rb.make_state((7e6, 0, 0), (0, 7.5e3, 0), (1, 0, 0, 0), (0.1, 0.1, 0.1))
    quiet = (orbit.MU_EARTH, (0.0,) * 3, (0.0,) * 3, (0.0,) * 3, 0.0)
    nan, inf = float("nan"), float("inf")
    cases = [  # (state, h, mass, loads args, C status, Python message)
        (s, 0.0, 100.0, quiet, _crigid.RB_BAD_ARG, "h must be > 0 s"),
        (s, -1.0, 100.0, quiet, _crigid.RB_BAD_ARG, "h must be > 0 s"),
        (s, nan, 100.0, quiet, _crigid.RB_BAD_ARG, "h must be > 0 s"),
        (s, 1.0, 0.0, quiet, _crigid.RB_BAD_ARG, "mass_kg must be > 0 kg"),
        (s, 1.0, nan, quiet, _crigid.RB_BAD_ARG, "mass_kg must be > 0 kg"),
        (s[:6] + (0.0, 0.0, 0.0, 0.0) + s[10:], 1.0, 100.0, quiet, _crigid.RB_BAD_QUAT,
         "non-zero finite quaternion"),
        (s[:6] + (nan, 0.0, 0.0, 0.0) + s[10:], 1.0, 100.0, quiet, _crigid.RB_BAD_QUAT,
         "non-zero finite quaternion"),
        (s[:3] + (nan,) + s[4:], 1.0, 100.0, quiet, _crigid.RB_NONFINITE, "non-finite"),
        (s[:11] + (inf,) + s[12:], 1.0, 100.0, quiet, _crigid.RB_NONFINITE, "non-finite"),
        (s, 1.0, 100.0, (0.0, (0.0,) * 3, (0.0, inf, 0.0), (0.0,) * 3, 0.0), _crigid.RB_NONFINITE,
         "non-finite"),
        (s, 1.0, 100.0, (0.0, (nan, 0.0, 0.0), (0.0,) * 3, (0.0,) * 3, 0.0), _crigid.RB_NONFINITE,
         "non-finite"),
        (s[:6] + (inf, 0.0, 0.0, 0.0) + s[10:], 1.0, 100.0, quiet, _crigid.RB_NONFINITE,
         "non-finite"),
    ]
    for state, h, mass, largs, want, message in cases:
        for conserve in (True, False):
            status, out, _ = _crigid.rk4_step(state, 0.0, h, mass, I, J, conserve, *largs, -1)
            assert (status, out) == (want, None), (state, h, mass, largs)
            with pytest.raises(ValueError, match=message):
                rb.rk4_step(state, 0.0, h, mass, I, J, PythonLoads(mass, *largs), conserve,
                            weighted=True)


@pytest.mark.parametrize("fail_stage", [0, 1, 2, 3])
def test_failing_loads_stop_the_step(fail_stage):
    """The loads' own status comes back unchanged, after exactly the stages before it, with no
    state; the Python step stops at the same stage with the loads' exception."""
    I = ((2128.0, 0.0, 0.0), (0.0, 2128.0, 0.0), (0.0, 0.0, 1631.0))
    J = rb.inertia_inverse(I)
    s = rb.make_state((7e6, 0, 0), (0, 7.5e3, 0), (1, 0, 0, 0), (0.1, 0.0, 0.2))
    largs = (orbit.MU_EARTH, (1.0, 0.0, 0.0), (0.0, 0.1, 0.0), (0.0,) * 3, 1.0)
    res, py, (status, out, acc) = _both(s, 0.0, 1.0, 1402.0, I, J, True, largs, fail_stage)
    assert (status, out) == (_crigid.RB_LOADS_FAILED, None)
    assert isinstance(res, RuntimeError)
    assert acc[1] == py.calls == fail_stage
    assert bits(acc[0]) == bits(py.accF + py.accT)
