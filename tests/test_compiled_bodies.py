"""The compiled step of eddybrake.bodies (csrc/_cbodies.c, module _cbodies) gives the Python
reference's bits.

_cbodies.c follows TargetModel.stage_loads / step and ChaserModel.loads / step / coil_outputs
operation for operation, with the kernels of vec3.h, coil_field.h and rigid_body.h (each the
mirror of its Python module), compiled with -ffp-contract=off (tools/build_ccore.py); Python
floats are IEEE doubles with the same libm (sqrt, sin, cos).  So the results must be EQUAL, bit
for bit (packed doubles: -0.0 != 0.0 here), not merely close; nowhere is a tolerance needed.

* ``test_target_agrees_*``: >= 1000 random states over every switch combination (exact loop or
  dipole coil field, Earth field off / dipole / IGRF with and without its rate, gravity, gravity
  gradient and coil eddy loads on and off, full or principal-axes inertia and tensor, one or
  several RK4 sub-steps), two steps each, with coils near, on the axis and beyond the dipole
  switch, either current sign, N I = 0, a turning or a still chaser; every output compared, and
  the compiled loads (``core_loads``) against ``loads`` at a stage of each step.
* ``test_chaser_agrees_*``: >= 1000 random states (full or diagonal inertia, coil lever or
  none, gravity on/off, plain or projected RK4, sub-steps), the step and the coil outputs.
* Bad inputs: the compiled model raises the Python reference's exception (it re-runs the step in
  Python when the C returns a status) and commits nothing.
* ``test_coupled_ariane4_run_agrees``: the Ariane-4 pair (ssp/ariane4 parameters) coupled as in
  the co-simulation, with a simple station-keeping and pointing law, run on both cores side by
  side: equal at every step.  ``BODIES_AGREEMENT_STEPS`` sets the length (default 3000; run once
  with 100000 for docs/performance.md).

Skips when the module is not built (``.venv/bin/python tools/build_ccore.py``) and fails when
the environment variable ``CI`` is set.  Runs against the sanitizer build too
(``EDDYBRAKE_CCORE_DIR``, tests/test_compiled_fmus.py).
"""
from __future__ import annotations

import itertools
import math
import os
import random

import pytest

from eddybrake import compiled, orbit
from eddybrake.bodies import ChaserModel, TargetModel
from tests.compiled_support import bits, require_compiled

_cbodies = require_compiled("_cbodies")

MU = orbit.MU_EARTH
STATES_PER_TARGET_COMBO = 3        # 384 combinations: 1152 states
STATES_PER_CHASER_COMBO = 32       # 32 combinations: 1024 states
TARGET_OUTPUTS = ("state", "time_s", "F_tc_avg_N", "T_tc_avg_N", "B_coil_N", "F_eddy_N",
                  "T_eddy_T", "B_earth_N")


def _unit(v):
    n = math.sqrt(sum(c * c for c in v))
    return tuple(c / n for c in v)


def _gauss3(rng, s=1.0):
    return tuple(rng.gauss(0.0, s) for _ in range(3))


def _add(a, b):
    return tuple(x + y for x, y in zip(a, b))


def _scale(k, a):
    return tuple(k * x for x in a)


def _random_quaternion(rng, rounded=True):
    q = _unit(tuple(rng.gauss(0.0, 1.0) for _ in range(4)))
    kind = rng.random()
    if kind < 0.15 and rounded:                  # rounded: the step normalises it
        q = tuple(c * (1.0 + rng.uniform(1e-9, 1e-4)) for c in q)
    elif kind < 0.25:
        q = rng.choice([(1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 1.0, 0.0), (-0.5, 0.5, -0.5, 0.5)])
    return q


def _random_orbit_state(rng, max_rate, rounded=True):
    r = rng.choice([6.628e6, 7.078137e6, 4.2e7]) * (1.0 + rng.uniform(-0.01, 0.01))
    r_N = _scale(r, _unit(_gauss3(rng)))
    v_N = _scale(math.sqrt(MU / r) * rng.uniform(0.9, 1.3), _unit(_gauss3(rng)))
    w = tuple(rng.choice([0.0, rng.uniform(-max_rate, max_rate)]) if rng.random() < 0.2
              else rng.uniform(-max_rate, max_rate) for _ in range(3))
    return r_N + v_N + _random_quaternion(rng, rounded) + w


def _rotated(rng, d):
    """A symmetric matrix with eigenvalues d in random axes."""
    R = _random_dcm(rng)
    return tuple(tuple(sum(R[i][k] * d[k] * R[j][k] for k in range(3)) for j in range(3))
                 for i in range(3))


def _random_dcm(rng):
    w, x, y, z = _unit(tuple(rng.gauss(0.0, 1.0) for _ in range(4)))
    return ((1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
            (2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
            (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)))


def _random_inertia(rng, full):
    while True:
        d = sorted(10.0 ** rng.uniform(2.5, 4.5) for _ in range(3))
        if d[0] + d[1] >= d[2]:
            break
    if not full:
        return ((d[0], 0.0, 0.0), (0.0, d[1], 0.0), (0.0, 0.0, d[2]))
    m = _rotated(rng, d)
    return tuple(tuple(0.5 * (m[i][j] + m[j][i]) for j in range(3)) for i in range(3))


def _random_tensor(rng, full):
    d = tuple(rng.choice([0.0, 10.0 ** rng.uniform(4.0, 7.0)]) if rng.random() < 0.1
              else 10.0 ** rng.uniform(4.0, 7.0) for _ in range(3))
    if not full:
        return ((d[0], 0.0, 0.0), (0.0, d[1], 0.0), (0.0, 0.0, d[2]))
    m = _rotated(rng, d)
    return tuple(tuple(0.5 * (m[i][j] + m[j][i]) for j in range(3)) for i in range(3))


def _random_coil(rng, s):
    """Coil inputs of set_coil for a target at state s: near (3-60 m), on its axis, or beyond the
    dipole switch of the exact loop (1e9 radii)."""
    r, v = s[0:3], s[3:6]
    radius = rng.choice([1.65, 10.0 ** rng.uniform(-0.5, 0.7)])
    axis = _gauss3(rng, rng.choice([1.0, 3.0]))
    kind = rng.random()
    if kind < 0.1:                   # the target on the coil's axis (closed forms)
        n = _unit(axis)
        centre = _add(r, _scale(-rng.uniform(3.0, 40.0), n))
    elif kind < 0.15:                # far field (dipole branch of the exact loop)
        centre = _add(r, _scale(2e9 * radius, _unit(_gauss3(rng))))
    else:
        centre = _add(r, _scale(rng.uniform(3.0, 60.0), _unit(_gauss3(rng))))
    velocity = _add(v, _gauss3(rng, 0.05))
    NI = rng.choice([57500.0, -57500.0, rng.uniform(-1e5, 1e5), 0.0 if rng.random() < 0.3 else 1e3])
    omega_C = (0.0, 0.0, 0.0) if rng.random() < 0.2 else _gauss3(rng, 0.01)
    return centre, velocity, axis, NI, radius, omega_C


def _target_pair(combo, rng):
    coil_field, earth, rate, gravity, gg, coil_eddy, full, internal = combo
    I, M = _random_inertia(rng, full), _random_tensor(rng, full)
    s0 = _random_orbit_state(rng, 0.3, rounded=False)
    kw = dict(mu=MU, gravity=gravity, gravity_gradient=gg, coil_eddy=coil_eddy, coil_field=coil_field,
              earth_field=earth, earth_field_rate=rate, internal_step_s=internal)
    mu_eff = rng.choice([0.95, 1.0, rng.uniform(0.0, 1.0)])
    py = TargetModel(2154.0, I, M, mu_eff, s0, core="python", **kw)
    cc = TargetModel(2154.0, I, M, mu_eff, s0, core="compiled", **kw)
    assert (py.core, cc.core, cc.core_reason) == ("python", "compiled", "")
    return py, cc


TARGET_COMBOS = list(itertools.product(["exact", "dipole"], ["off", "dipole", "igrf"], [False, True],
                                       [False, True], [False, True], [False, True], [False, True],
                                       [1.0, 0.3]))


def _target_outputs(m):
    return bits([getattr(m, name) for name in TARGET_OUTPUTS])


@pytest.mark.parametrize("earth", ["off", "dipole", "igrf"])
def test_target_agrees_bit_for_bit(earth):
    """Every combination with this Earth field: a fresh pair of models per combination, then
    STATES_PER_TARGET_COMBO random states (set as the models' state) of two steps each, new coil
    inputs at every step; step lengths 1 s, 0.5 s and 2 s (1 to 7 sub-steps)."""
    combos = [c for c in TARGET_COMBOS if c[1] == earth]
    n = 0
    for i, combo in enumerate(combos):
        rng = random.Random(1000 * i + ["off", "dipole", "igrf"].index(earth))
        py, cc = _target_pair(combo, rng)
        for _ in range(STATES_PER_TARGET_COMBO):
            s = _random_orbit_state(rng, 0.3)
            t = rng.choice([0.0, rng.uniform(0.0, 1e5)])
            py.state = cc.state = s
            for k in range(2):
                h = rng.choice([1.0, 0.5, 2.0])
                coil = _random_coil(rng, s)
                for m in (py, cc):
                    m.set_coil(*coil)
                    m.step(t, h)
                assert _target_outputs(cc) == _target_outputs(py), (combo, k, s, coil)
                # the loads at a stage of that step (the C's own loads, as the tests of
                # tests/test_bodies.py use them against the truths)
                tau, stage = h * rng.choice([0.0, 0.5, 1.0, rng.random()]), _random_orbit_state(rng, 0.3)
                assert bits(cc.core_loads(t + tau, stage)) == bits(py.loads(t + tau, stage))
                t += h
            n += 1
    assert n == len(combos) * STATES_PER_TARGET_COMBO
    assert 3 * n >= 1000


def test_target_outputs_are_not_trivial():
    """Guard: in the agreement cases the eddy outputs are really exercised (not all zero)."""
    rng = random.Random(7)
    py, cc = _target_pair(("exact", "dipole", True, True, True, True, True, 0.3), rng)
    s = py.state
    coil = (_add(s[0:3], (8.0, -3.0, 2.0)), s[3:6], (0.3, 1.0, -0.2), 57500.0, 1.65, (0.0, 0.0, 0.01))
    for m in (py, cc):
        m.set_coil(*coil)
        m.step(0.0, 1.0)
    assert all(any(x != 0.0 for x in getattr(cc, name)) for name in TARGET_OUTPUTS[2:7])
    assert _target_outputs(cc) == _target_outputs(py)


CHASER_COMBOS = list(itertools.product([False, True], [False, True], [0.0, MU], [False, True], [1.0, 0.3]))


def test_chaser_agrees_bit_for_bit():
    """Every combination (inertia full or diagonal, coil lever or none, mu 0 or Earth,
    conserve_invariants, sub-steps): STATES_PER_CHASER_COMBO random states of two steps with
    random maneuvers and reactions; the state and the coil outputs compared after each."""
    n = 0
    for i, (full, lever, mu, conserve, internal) in enumerate(CHASER_COMBOS):
        rng = random.Random(500 + i)
        I = _random_inertia(rng, full)
        offset = _gauss3(rng) if lever else (0.0, 0.0, 0.0)
        axis = _gauss3(rng)
        current = rng.choice([115.0, -115.0, rng.uniform(-200.0, 200.0)])
        kw = dict(coil_offset_C=offset, coil_axis_C=axis, coil_radius_m=rng.choice([1.65, 0.7]),
                  coil_turns=rng.choice([500.0, 37.0]), coil_current_A=current, mu=mu,
                  internal_step_s=internal, conserve_invariants=conserve)
        s0 = _random_orbit_state(rng, 0.02, rounded=False)
        py = ChaserModel(1402.0, I, s0, core="python", **kw)
        cc = ChaserModel(1402.0, I, s0, core="compiled", **kw)
        assert (py.core, cc.core, cc.core_reason) == ("python", "compiled", "")
        for _ in range(STATES_PER_CHASER_COMBO):
            py.state = cc.state = _random_orbit_state(rng, 0.02)
            assert bits(cc.coil_outputs()) == bits(py.coil_outputs())
            stage = _random_orbit_state(rng, 0.02)
            assert bits(cc.core_loads(0.0, stage)) == bits(py.loads(0.0, stage))
            t = rng.uniform(0.0, 1e5)
            for _ in range(2):
                inputs = (_gauss3(rng, 0.5), _gauss3(rng, 0.05), _gauss3(rng, 1e-3), _gauss3(rng, 1e-3))
                h = rng.choice([1.0, 0.5, 2.0])
                for m in (py, cc):
                    m.set_inputs(*inputs)
                    m.step(t, h)
                assert bits(cc.state) == bits(py.state)
                assert bits(cc.coil_outputs()) == bits(py.coil_outputs())
                t += h
            n += 1
    assert n >= 1000


# ------------------------------------------------------------------------------------------
# bad inputs: the Python reference's error, nothing committed
# ------------------------------------------------------------------------------------------

ARIANE4_TARGET = dict(mass_kg=2154.0, inertia_T=((28000.0, 0.0, 0.0), (0.0, 28000.0, 0.0), (0.0, 0.0, 3000.0)),
                      tensor_T=((5908000.0, 0.0, 0.0), (0.0, 5908000.0, 0.0), (0.0, 0.0, 1951000.0)),
                      mu_eff=0.95)
R0 = (7078137.0, 0.0, 0.0)
V0 = (-0.0, 7504.286473473065, 0.0)
W0 = (0.10122909661567112,) * 3
TARGET_STATE0 = R0 + V0 + (1.0, 0.0, 0.0, 0.0) + W0
GOOD_COIL = ((7078137.0, -10.0, 0.0), (0.0, 7504.3, 0.0), (0.0, 1.0, 0.0), 57500.0, 1.65, (0.0, 0.0, 1e-3))
NAN, INF = float("nan"), float("inf")


def _with(coil, **changes):
    names = ("centre", "velocity", "axis", "NI", "radius", "omega")
    c = dict(zip(names, coil))
    c.update(changes)
    return tuple(c[n] for n in names)


TARGET_BAD = {
    # name: (model keywords, state, coil inputs, step length)
    "coil centre NaN": ({}, TARGET_STATE0, _with(GOOD_COIL, centre=(NAN, 0.0, 0.0)), 1.0),
    "coil centre inf, dipole": ({"coil_field": "dipole"}, TARGET_STATE0,
                                _with(GOOD_COIL, centre=(INF, 0.0, 0.0)), 1.0),
    "target on the wire": ({"gravity": False, "gravity_gradient": False}, TARGET_STATE0,
                           _with(GOOD_COIL, centre=(7078137.0 - 1.65, 0.0, 0.0), velocity=V0,
                                 radius=7078137.0 - (7078137.0 - 1.65), omega=(0.0, 0.0, 0.0)), 1.0),
    "chaser rate NaN": ({}, TARGET_STATE0, _with(GOOD_COIL, omega=(0.0, NAN, 0.0)), 1.0),
    "N I infinite": ({}, TARGET_STATE0, _with(GOOD_COIL, NI=INF), 1.0),
    "N I infinite, dipole": ({"coil_field": "dipole"}, TARGET_STATE0, _with(GOOD_COIL, NI=INF), 1.0),
    "state NaN": ({}, R0 + V0 + (1.0, 0.0, 0.0, 0.0) + (NAN, 0.0, 0.0), GOOD_COIL, 1.0),
    "zero quaternion": ({}, R0 + V0 + (0.0, 0.0, 0.0, 0.0) + W0, GOOD_COIL, 1.0),
    "h = 0": ({}, TARGET_STATE0, GOOD_COIL, 0.0),
    "h < 0": ({}, TARGET_STATE0, GOOD_COIL, -1.0),
    "h NaN": ({}, TARGET_STATE0, GOOD_COIL, NAN),
    "h infinite": ({}, TARGET_STATE0, GOOD_COIL, INF),
    "at the Earth's centre": ({}, (0.0, 0.0, 0.0) + V0 + (1.0, 0.0, 0.0, 0.0) + W0, GOOD_COIL, 1.0),
    "Earth dipole at the centre": ({"gravity": False, "gravity_gradient": False, "coil_eddy": False,
                                    "earth_field": "dipole"},
                                   (0.0, 0.0, 0.0) + V0 + (1.0, 0.0, 0.0, 0.0) + W0, GOOD_COIL, 1.0),
    "coil centre at the Earth's centre": ({}, TARGET_STATE0,
                                          _with(GOOD_COIL, centre=(0.0, 0.0, 0.0)), 1.0),
}


def _raised(fn):
    try:
        fn()
    except Exception as exc:       # noqa: BLE001 - the type and message are what is compared
        return type(exc), str(exc)
    return None


@pytest.mark.parametrize("name", list(TARGET_BAD))
def test_target_bad_input_gives_the_python_error(name):
    kw, state, coil, h = TARGET_BAD[name]
    models = [TargetModel(state0=TARGET_STATE0, core=core, **ARIANE4_TARGET, **kw) for core in ("python", "compiled")]
    errors = []
    for m in models:
        m.set_coil(*GOOD_COIL)
        m.step(0.0, 1.0)                      # a good step first: outputs to keep
        m.state = state
        before = _target_outputs(m)
        m.set_coil(*coil)
        errors.append(_raised(lambda: m.step(1.0, h)))
        assert _target_outputs(m) == before, "a failed step committed something"
    assert errors[0] is not None, "the Python reference accepted the bad input"
    assert errors[1] == errors[0]
    # and the models go on alike from the committed state
    for m in models:
        m.state = TARGET_STATE0
        m.set_coil(*GOOD_COIL)
        m.step(2.0, 1.0)
    assert _target_outputs(models[1]) == _target_outputs(models[0])


CHASER_STATE0 = ((7078136.999992936, -9.999999999997502, 0.0) + (0.010602064460565245, 7504.286473465576, 0.0)
                 + (0.7071070309395081, -0.0, -0.0, 0.7071065314334989) + (0.0, 0.0, 0.0010602064460567893))
ZERO = (0.0, 0.0, 0.0)
CHASER_BAD = {
    # name: (model keywords, state, inputs, step length, coil_outputs raises too)
    "maneuver NaN": ({}, CHASER_STATE0, ((NAN, 0.0, 0.0), ZERO, ZERO, ZERO), 1.0, False),
    "reaction torque inf": ({}, CHASER_STATE0, (ZERO, ZERO, ZERO, (0.0, INF, 0.0)), 1.0, False),
    "at the Earth's centre": ({}, (0.0, 0.0, 0.0) + CHASER_STATE0[3:], (ZERO,) * 4, 1.0, False),
    "h = 0": ({}, CHASER_STATE0, (ZERO,) * 4, 0.0, False),
    "h NaN": ({}, CHASER_STATE0, (ZERO,) * 4, NAN, False),
    "zero quaternion": ({}, CHASER_STATE0[0:6] + (0.0,) * 4 + CHASER_STATE0[10:], (ZERO,) * 4, 1.0, False),
    "turns infinite": ({"coil_turns": INF}, CHASER_STATE0, (ZERO,) * 4, 1.0, True),
    "state NaN": ({}, CHASER_STATE0[0:12] + (NAN,), (ZERO,) * 4, 1.0, False),
}


@pytest.mark.parametrize("name", list(CHASER_BAD))
def test_chaser_bad_input_gives_the_python_error(name):
    kw, state, inputs, h, outputs_raise = CHASER_BAD[name]
    models = [ChaserModel(1402.0, ((2128.0, 0.0, 0.0), (0.0, 2128.0, 0.0), (0.0, 0.0, 1631.0)), CHASER_STATE0,
                          core=core, **kw) for core in ("python", "compiled")]
    step_errors, output_errors = [], []
    for m in models:
        m.state = state
        m.set_inputs(*inputs)
        step_errors.append(_raised(lambda: m.step(0.0, h)))
        if step_errors[-1] is not None:
            assert bits(m.state) == bits(state), "a failed step committed something"
        output_errors.append(_raised(m.coil_outputs))
    assert step_errors[0] is not None or outputs_raise
    assert step_errors[1] == step_errors[0]
    assert bits(models[1].state) == bits(models[0].state)
    assert output_errors[1] == output_errors[0]
    assert (output_errors[0] is not None) == outputs_raise
    if output_errors[0] is None:
        assert bits(models[1].coil_outputs()) == bits(models[0].coil_outputs())


def test_core_choice_and_forced_python(monkeypatch):
    """core='python' runs the reference and says why; EDDYBRAKE_PURE_PYTHON=1 forces it for
    core='auto'; an unknown core is a ValueError."""
    m = TargetModel(state0=TARGET_STATE0, core="python", **ARIANE4_TARGET)
    assert m.core == "python" and "python" in m.core_reason
    assert TargetModel(state0=TARGET_STATE0, **ARIANE4_TARGET).core == "compiled"
    monkeypatch.setenv(compiled.FORCE_PYTHON_ENV, "1")
    m = TargetModel(state0=TARGET_STATE0, **ARIANE4_TARGET)
    c = ChaserModel(1402.0, ((2128.0, 0.0, 0.0), (0.0, 2128.0, 0.0), (0.0, 0.0, 1631.0)), CHASER_STATE0)
    assert (m.core, c.core) == ("python", "python")
    assert compiled.FORCE_PYTHON_ENV in m.core_reason
    with pytest.raises(ValueError, match="core must be one of"):
        ChaserModel(1402.0, ((2128.0, 0.0, 0.0), (0.0, 2128.0, 0.0), (0.0, 0.0, 1631.0)), CHASER_STATE0,
                    core="fast")


# ------------------------------------------------------------------------------------------
# the coupled Ariane-4 run
# ------------------------------------------------------------------------------------------

def _ariane4_pair(core):
    """The target and chaser of ssp/ariane4/resources (target.ssv, chaser.ssv)."""
    target = TargetModel(state0=TARGET_STATE0, mu=398600440000000.0, core=core, **ARIANE4_TARGET)
    chaser = ChaserModel(1402.0, ((2128.0, 0.0, 0.0), (0.0, 2128.0, 0.0), (0.0, 0.0, 1631.0)), CHASER_STATE0,
                         coil_axis_C=(1.0, 0.0, 0.0), coil_radius_m=1.65, coil_turns=500.0,
                         coil_current_A=115.0, mu=398600440000000.0, core=core)
    return target, chaser


def _station_keeping(target, chaser, coil, offset_N):
    """Test scaffolding (the same in both runs): a PD law holding the chaser at ``offset_N``
    from the target (ECI) and the coil axis pointing at it.  Not the project's guidance."""
    st, sc = target.state, chaser.state
    dr = tuple(sc[i] - st[i] - offset_N[i] for i in range(3))
    dv = tuple(sc[3 + i] - st[3 + i] for i in range(3))
    F = tuple(-0.14 * dr[i] - 19.6 * dv[i] for i in range(3))
    u = _unit(tuple(st[i] - coil[0][i] for i in range(3)))
    a = coil[2]
    e = (a[1] * u[2] - a[2] * u[1], a[2] * u[0] - a[0] * u[2], a[0] * u[1] - a[1] * u[0])
    w, x, y, z = sc[6:10]                         # e to chaser axes: dcm_NC^T e
    C = ((1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
         (2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
         (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)))
    e_C = tuple(C[0][j] * e[0] + C[1][j] * e[1] + C[2][j] * e[2] for j in range(3))
    T = tuple(5.0 * e_C[j] - 140.0 * sc[10 + j] for j in range(3))
    return F, T


def _coupled_step(target, chaser, k, offset_N):
    t = float(k)
    coil = chaser.coil_outputs()
    target.set_coil(coil[0], coil[1], coil[2], 500.0 * 115.0, 1.65, coil[3])
    target.step(t, 1.0)
    F, T = _station_keeping(target, chaser, coil, offset_N)
    chaser.set_inputs(F, T, target.F_tc_avg_N, target.T_tc_avg_N)
    chaser.step(t, 1.0)


def test_coupled_ariane4_run_agrees():
    """The two cores side by side over BODIES_AGREEMENT_STEPS macro steps of 1 s: the target's
    and the chaser's states and the target's step averages equal at every step.  The run is
    not trivial: the target's rate decays by the eddy torque and the reactions act."""
    steps = int(os.environ.get("BODIES_AGREEMENT_STEPS", "3000"))
    py, cc = _ariane4_pair("python"), _ariane4_pair("compiled")
    assert (py[0].core, py[1].core, cc[0].core, cc[1].core) == ("python", "python", "compiled", "compiled")
    offset = tuple(CHASER_STATE0[i] - TARGET_STATE0[i] for i in range(3))
    w0 = math.sqrt(sum(x * x for x in W0))
    first_difference = None
    for k in range(steps):
        _coupled_step(*py, k, offset)
        _coupled_step(*cc, k, offset)
        if (_target_outputs(cc[0]) != _target_outputs(py[0]) or bits(cc[1].state) != bits(py[1].state)):
            first_difference = k
            break
    assert first_difference is None, f"the cores differ from step {first_difference}"
    w = math.sqrt(sum(x * x for x in py[0].state[10:13]))
    assert w < w0 * (1.0 - 1e-3 * min(steps, 1000) / 1000.0)
    assert any(x != 0.0 for x in py[0].F_tc_avg_N)
