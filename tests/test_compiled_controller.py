"""The compiled controller step (csrc/_ccontroller.c, module eddybrake._ccontroller) gives the
Python reference's bits.

_ccontroller.c mirrors eddybrake.guidance function for function (guidance_errors and its
kernels, maneuvers, inaccurate_gains / inaccurate_maneuvers, draw_chi, DelayLine push / pieces /
release, hold_average, delta_v, Controller._step_reference) in the same operation order, built
with -ffp-contract=off (tools/build_ccore.py), with Python's own float semantics where C's differ
(math.atan2's special values, float ``%``) and the same libm.  The inaccuracy draws come from the
controller's own random.Random in both cores.  So outputs and states must be EQUAL, bit for bit
(compared as packed doubles: -0.0 != 0.0, NaN == NaN), not merely close; no comparison here needs
a tolerance.

Covered: >= 1000 random sensed states over every switch combination (pointing law, eps_r_dot
mode, inaccuracy mode, chi_cm 0 / small / large, delay 0 / = h / fractional / many samples,
theta_d 0 / -0 / signed, the vector law's cone theta_d in (0, pi/2], an infinite tau, coil axes,
full inertias, varying steps, large t), with exact edge geometries mixed in; get_state /
set_state through JSON mid-run; moving a state between the cores mid-run; every rejected step (the C returns a status and the Python reference raises its
ValueError, with the same message and no trace in the state or the random stream); the core
selection (``core``, ``EDDYBRAKE_PURE_PYTHON``).

Skips when the module is not built (``.venv/bin/python tools/build_ccore.py``) and fails when the
environment variable ``CI`` is set.  Runs against the sanitizer build too (``EDDYBRAKE_CCORE_DIR``,
tests/test_compiled_fmus.py).
"""
from __future__ import annotations

import itertools
import json
import math
import random
import struct

import pytest

from eddybrake import compiled
from eddybrake import guidance as g
from eddybrake.guidance import Controller, Sensed, StepOutput
from tests.compiled_support import require_compiled

_ccontroller = require_compiled("_ccontroller")

SEED = 20240617
DELAYS = (0.0, 1.0, 2.5, 9.7)      # none, one step, fractional, ~10-40 samples held (growth)
CHI_CMS = (0.0, 0.01, 0.3)
STEPS_PER_RUN = 10
STEP_SIZES = ((1.0,), (0.7, 1.0, 0.25, 1.9), (0.5,))


def bits(x):
    """Exact identity of nested data: floats as packed doubles (-0.0 != 0.0, NaN == NaN)."""
    if isinstance(x, (tuple, list)):
        return tuple(bits(v) for v in x)
    if isinstance(x, float):
        return struct.pack("<d", x)
    return x


def outcome(ctrl, t, h, s):
    """bits() of the step's output, or the type and message of what it raised."""
    try:
        out = ctrl.step(t, h, s)
    except (ValueError, ZeroDivisionError) as exc:
        return type(exc), str(exc)
    assert type(out) is StepOutput
    return bits(out)


def unit_quat(rng):
    q = [rng.gauss(0.0, 1.0) for _ in range(4)]
    n = math.sqrt(sum(x * x for x in q))
    return tuple(x / n for x in q)


def random_inertia(rng):
    """A random symmetric positive definite inertia [kg m^2] (diagonal plus products)."""
    d = [rng.uniform(1500.0, 2500.0) for _ in range(3)]
    xy, xz, yz = (rng.uniform(-100.0, 100.0) for _ in range(3))
    return ((d[0], xy, xz), (xy, d[1], yz), (xz, yz, d[2]))


def random_sensed(rng, k, axis_C):
    """Random sensed state: chaser anywhere to GEO, target ~10 m away in any direction, any
    attitudes, rates to ~0.2 rad/s; every few states an exact edge: coil axis exactly on the line
    of sight (e = 0), planar geometry, zero relative velocity and rates (signed zeros), identity
    quaternions, target exactly on z of the chaser (linear2d's singular line of sight)."""
    r_c = tuple(rng.uniform(-4.2e7, 4.2e7) for _ in range(3))
    v_c = tuple(rng.uniform(-8e3, 8e3) for _ in range(3))
    rel = [rng.gauss(0.0, 1.0) for _ in range(3)]
    n = math.sqrt(sum(x * x for x in rel))
    dist = rng.uniform(5.0, 15.0)
    rel = tuple(dist * x / n for x in rel)
    s = Sensed(tuple(a + b for a, b in zip(r_c, rel)),
               tuple(v + rng.gauss(0.0, 0.3) for v in v_c), r_c, v_c, unit_quat(rng),
               tuple(rng.gauss(0.0, 0.05) for _ in range(3)), unit_quat(rng),
               tuple(rng.gauss(0.0, 0.2) for _ in range(3)))
    kind = k % 9
    if kind == 1:      # coil axis exactly on the line of sight: m_hat x u_r = 0
        s = s._replace(q_CN=(1.0, 0.0, 0.0, 0.0), r_CN_N=(0.0, 0.0, 0.0),
                       r_TN_N=tuple(10.0 * a for a in axis_C))
    elif kind == 3:    # planar, no relative motion, zero rates with signed zeros
        s = s._replace(r_TN_N=(s.r_CN_N[0] + 8.0, s.r_CN_N[1] - 6.0, s.r_CN_N[2]),
                       v_TN_N=s.v_CN_N, omega_CN_C=(0.0, -0.0, 0.0), q_TN=s.q_CN,
                       omega_TN_T=(-0.0, 0.0, -0.0))
    elif kind == 5:    # identity / signed-zero quaternions
        s = s._replace(q_CN=(-0.0, 0.0, -0.0, 1.0), q_TN=(1.0, -0.0, 0.0, 0.0))
    elif kind == 7:    # lists, as the FMU passes them
        s = Sensed(*(list(f) for f in s))
    elif kind == 8 and k % 27 == 8:   # target on z of N from the chaser: linear2d raises
        s = s._replace(r_TN_N=(s.r_CN_N[0], s.r_CN_N[1], s.r_CN_N[2] + 10.0))
    return s


def combos():
    """Every switch combination, with the scalar parameters varied along."""
    rng = random.Random(SEED)
    axes = ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.6, 0.0, 0.8), (1.0, 2.0, -2.0))
    out = []
    for k, (law, mode, inacc, delay, chi_cm) in enumerate(itertools.product(
            g.POINTING_LAWS, g.EPS_R_DOT_MODES, g.INACCURACY_MODES, DELAYS, CHI_CMS)):
        theta_d = 0.0 if law == "vector" else (0.0, -0.0, 0.4, -2.0)[k % 4]
        out.append(dict(
            pointing_law=law, eps_r_dot_mode=mode, inaccuracy_mode=inacc, delay_s=delay,
            chi_cm=chi_cm, desired_angle_rad=theta_d, seed=k, coil_axis_C=axes[k % 4],
            inertia_C=random_inertia(rng), mass_kg=rng.uniform(500.0, 3000.0),
            desired_distance_m=rng.uniform(5.0, 15.0), d_th_m=rng.uniform(0.5, 2.0),
            tau_m1=20.0, tau_m2=rng.choice((12.0, 2000.0)), tau_m3=(700.0, math.inf)[k % 2],
            tau_m4=rng.choice((2.0, 10.0)), tau_m5=rng.choice((1e-4, 6.0))))
    # the vector law's cone (0 < theta_d <= pi/2: pointing_error_cone, cone_roll_damping), every
    # other switch along
    for k, (mode, inacc, delay, chi_cm) in enumerate(itertools.product(
            g.EPS_R_DOT_MODES, g.INACCURACY_MODES, DELAYS, CHI_CMS)):
        out.append(dict(
            pointing_law="vector", eps_r_dot_mode=mode, inaccuracy_mode=inacc, delay_s=delay,
            chi_cm=chi_cm, desired_angle_rad=(math.pi / 2, 0.4, 1e-3)[k % 3], seed=1000 + k,
            coil_axis_C=axes[k % 4], inertia_C=random_inertia(rng), mass_kg=rng.uniform(500.0, 3000.0),
            desired_distance_m=rng.uniform(5.0, 15.0), d_th_m=rng.uniform(0.5, 2.0),
            tau_m1=20.0, tau_m2=rng.choice((12.0, 2000.0)), tau_m3=(700.0, math.inf)[k % 2],
            tau_m4=rng.choice((2.0, 10.0)), tau_m5=rng.choice((1e-4, 6.0))))
    return out


COMBOS = combos()


def test_module_and_cores():
    """The compiled type is what core='compiled' runs; 'python' and EDDYBRAKE_PURE_PYTHON give the
    reference with a reason; an unknown core is a ValueError."""
    ctrl = Controller(COMBOS[0], core="compiled")
    assert (ctrl.core, ctrl.core_reason) == ("compiled", "")
    assert isinstance(ctrl._core, _ccontroller.Controller)
    assert Controller(COMBOS[0]).core == "compiled"            # auto, module built
    ref = Controller(COMBOS[0], core="python")
    assert ref.core == "python" and "python" in ref.core_reason
    with pytest.raises(ValueError, match="core must be one of"):
        Controller(COMBOS[0], core="fast")


def test_pure_python_environment(monkeypatch):
    monkeypatch.setenv(compiled.FORCE_PYTHON_ENV, "1")
    ctrl = Controller(COMBOS[0])
    assert ctrl.core == "python" and compiled.FORCE_PYTHON_ENV in ctrl.core_reason
    with pytest.raises(ValueError, match="core='compiled'"):
        Controller(COMBOS[0], core="compiled")


def test_random_states_all_switches_bit_identical():
    """>= 1000 random sensed states over all switch combinations: every output of every step
    and the final states (delay line, Delta-V sums, random stream) equal bit for bit; the
    compiled step itself ran (status 0) wherever the reference did not raise, except for the
    list / int inputs it leaves to the reference."""
    rng = random.Random(SEED + 1)
    n_states = n_raised = n_compiled = 0
    for c, params in enumerate(COMBOS):
        fast, ref = Controller(params, core="compiled"), Controller(params, core="python")
        hs = STEP_SIZES[c % len(STEP_SIZES)]
        t = (0.0, 1234.5, 3.0e6)[c % 3]
        for k in range(STEPS_PER_RUN):
            h = hs[k % len(hs)]
            s = random_sensed(rng, c * STEPS_PER_RUN + k, fast._axis_C)
            got, want = outcome(fast, t, h, s), outcome(ref, t, h, s)
            assert got == want, (params, k)
            n_states += 1
            if isinstance(want[0], type):
                n_raised += 1
            elif fast._core.status == 0:
                n_compiled += 1
            t += h
        assert bits(fast.get_state()) == bits(ref.get_state()), params
    assert n_states >= 1000
    assert n_compiled >= 0.9 * (n_states - n_raised), (n_states, n_raised, n_compiled)
    assert 0 < n_raised < 0.1 * n_states


def test_delay_line_fills_and_releases_like_the_reference():
    """A long delay over small steps (growth of the compiled line past its initial room), then
    a change of step: the held samples, t_first and the released horizon are the reference's."""
    params = dict(COMBOS[5], delay_s=13.3, chi_cm=0.2)
    fast, ref = Controller(params, core="compiled"), Controller(params, core="python")
    rng = random.Random(SEED + 2)
    t = 7.0
    for k in range(120):
        h = 0.25 if k < 80 else 1.5
        s = random_sensed(rng, 2 * k, fast._axis_C)
        assert outcome(fast, t, h, s) == outcome(ref, t, h, s)
        if k % 10 == 0:
            assert bits(fast.get_state()) == bits(ref.get_state())
        t += h
    state = fast.get_state()
    assert fast._core.delay_samples == len(state[7][4]) > 8
    assert bits(state) == bits(ref.get_state())


@pytest.mark.parametrize("c", [0, 7, 23, 40, 61, 88, 101, 143])
def test_state_round_trip_and_core_switch_mid_run(c):
    """Stop after 8 steps, save through JSON, restore into fresh controllers of both cores and
    continue 8 steps: both continuations equal the uninterrupted compiled run bit for bit; and
    a state taken from the Python core continues on the compiled one."""
    params = COMBOS[c]
    rng = random.Random(SEED + 3 + c)
    hs = STEP_SIZES[c % len(STEP_SIZES)]
    steps, t = [], 100.0
    for k in range(16):
        h = hs[k % len(hs)]
        steps.append((t, h, random_sensed(rng, 4 * k + 2, (1.0, 0.0, 0.0))))
        t += h
    whole = Controller(params, core="compiled")
    ref_whole = [outcome(whole, *st) for st in steps]

    first = Controller(params, core="compiled")
    assert [outcome(first, *st) for st in steps[:8]] == ref_whole[:8]
    saved = json.loads(json.dumps(first.get_state()))
    for core in ("compiled", "python"):
        again = Controller(params, core=core)
        again.set_state(saved)
        assert bits(again.last_output) == ref_whole[7]
        assert bits(again.get_state()) == bits(first.get_state())
        assert [outcome(again, *st) for st in steps[8:]] == ref_whole[8:], core

    py = Controller(params, core="python")
    assert [outcome(py, *st) for st in steps[:8]] == ref_whole[:8]
    switched = Controller(params, core="compiled")
    switched.set_state(py.get_state())
    assert [outcome(switched, *st) for st in steps[8:]] == ref_whole[8:]
    assert bits(switched.get_state()) == bits(whole.get_state())


def rejected_cases(s):
    """(name, t, h, sensed) after a first step at t = 10 s with h = 1 s."""
    nan = float("nan")
    return [
        ("time going back", 10.5, 1.0, s),
        ("h = 0", 11.0, 0.0, s),
        ("h < 0", 11.0, -1.0, s),
        ("t not finite", math.inf, 1.0, s),
        ("h not finite", 11.0, nan, s),
        ("NaN in sensed", 11.0, 1.0, s._replace(omega_TN_T=(0.0, nan, 0.0))),
        ("inf in sensed", 11.0, 1.0, s._replace(r_CN_N=(-math.inf, 0.0, 0.0))),
        ("short field", 11.0, 1.0, s._replace(q_TN=(1.0, 0.0, 0.0))),
        ("chaser on the target", 11.0, 1.0, s._replace(r_TN_N=s.r_CN_N)),
        ("linear2d: line of sight on z", 11.0, 1.0,
         s._replace(r_TN_N=(s.r_CN_N[0], s.r_CN_N[1], s.r_CN_N[2] - 9.0))),
        ("linear2d: coil axis on z", 11.0, 1.0, s._replace(q_CN=(0.5, 0.5, -0.5, 0.5))),
        ("sample not after the last one", 10.0 + 1e-10, 1.0, s),
    ]


@pytest.mark.parametrize("law", g.POINTING_LAWS)
@pytest.mark.parametrize("delay", [0.0, 2.5])
def test_rejected_steps_raise_the_reference_error_and_leave_no_trace(law, delay):
    """Where the reference raises, the compiled step returns a status, changes nothing, and the
    step re-run in Python raises the same error; afterwards both cores go on identically (so the
    random stream and the line were left as the reference leaves them).  Integers in the sensed
    state are left to the reference too, and succeed."""
    params = dict(COMBOS[0], pointing_law=law, delay_s=delay, chi_cm=0.05,
                  desired_angle_rad=0.0, coil_axis_C=(1.0, 0.0, 0.0))
    s = Sensed((7.0e6 + 8.0, 6.0, 0.5), (0.0, 7.5e3, 0.01), (7.0e6, 0.0, 0.0), (0.0, 7.5e3, 0.0),
               (0.99, 0.01, -0.02, math.sqrt(1.0 - 0.99 ** 2 - 0.01 ** 2 - 0.02 ** 2)),
               (0.01, -0.02, 0.03), (1.0, 0.0, 0.0, 0.0), (0.1, 0.1, 0.1))
    for name, t, h, bad in rejected_cases(s):
        fast, ref = Controller(params, core="compiled"), Controller(params, core="python")
        first = 10.0
        if name == "sample not after the last one":   # a tiny step: t passes the t_next slack
            assert outcome(fast, first, 1e-12, s) == outcome(ref, first, 1e-12, s)
            t = first
        else:
            assert outcome(fast, first, 1.0, s) == outcome(ref, first, 1.0, s)
        before = bits(fast.get_state())
        got, want = outcome(fast, t, h, bad), outcome(ref, t, h, bad)
        if law != "linear2d" and name.startswith("linear2d"):
            assert got == want and not isinstance(want[0], type), name
            continue
        assert isinstance(want[0], type), name
        assert got == want, name
        assert fast._core.status != 0, name
        assert bits(fast.get_state()) == bits(ref.get_state()), name
        if name != "sample not after the last one":    # the reference raises before its draws
            assert bits(fast.get_state()) == before, name
        t_next = fast.get_state()[2]
        assert outcome(fast, t_next, 1.0, s) == outcome(ref, t_next, 1.0, s), name
        assert fast._core.status == 0
        assert bits(fast.get_state()) == bits(ref.get_state()), name
    # integers: the compiled step declines them, the reference computes with them
    ints = s._replace(v_TN_N=(0, 7500, 0), q_TN=(1, 0, 0, 0), omega_TN_T=(0, 0, 0))
    fast, ref = Controller(params, core="compiled"), Controller(params, core="python")
    for k in range(4):
        assert outcome(fast, 2.0 * k, 1.0, ints) == outcome(ref, 2.0 * k, 1.0, ints)
        assert fast._core.status == 2
        assert outcome(fast, 2.0 * k + 1.0, 1.0, s) == outcome(ref, 2.0 * k + 1.0, 1.0, s)
        assert fast._core.status == 0
    assert bits(fast.get_state()) == bits(ref.get_state())


def test_vector_law_at_theta_d_rejects_a_line_of_sight_on_the_orbit_normal_like_the_reference():
    """The vector law at theta_d != 0 needs the line of sight off the chaser's orbit normal: the
    compiled step returns ST_VECTOR_AXIS (9), changes nothing, and the reference raises; then both
    go on identically."""
    params = dict(COMBOS[0], pointing_law="vector", desired_angle_rad=math.pi / 2, delay_s=2.5,
                  chi_cm=0.05, coil_axis_C=(0.0, 1.0, 0.0))
    s = Sensed((7.0e6 + 8.0, 6.0, 0.5), (0.0, 7.5e3, 0.01), (7.0e6, 0.0, 0.0), (0.0, 7.5e3, 0.0),
               (0.99, 0.01, -0.02, math.sqrt(1.0 - 0.99 ** 2 - 0.01 ** 2 - 0.02 ** 2)),
               (0.01, -0.02, 0.03), (1.0, 0.0, 0.0, 0.0), (0.1, 0.1, 0.1))
    bad = s._replace(r_TN_N=(7.0e6, 0.0, 10.0), v_TN_N=(0.0, 7.5e3, 0.0))   # along h = r_c x v_c
    fast, ref = Controller(params, core="compiled"), Controller(params, core="python")
    assert outcome(fast, 0.0, 1.0, s) == outcome(ref, 0.0, 1.0, s)
    assert fast._core.status == 0
    before = bits(fast.get_state())
    got, want = outcome(fast, 1.0, 1.0, bad), outcome(ref, 1.0, 1.0, bad)
    assert got == want and want[0] is ValueError and "orbit normal" in want[1]
    assert fast._core.status == 9
    assert bits(fast.get_state()) == before == bits(ref.get_state())
    assert outcome(fast, 1.0, 1.0, s) == outcome(ref, 1.0, 1.0, s)
    assert fast._core.status == 0
    assert bits(fast.get_state()) == bits(ref.get_state())


def test_compiled_state_checks():
    """set_state with another delay is refused by the Python side before the compiled one."""
    a = Controller(dict(COMBOS[0], delay_s=1.0), core="compiled")
    b = Controller(dict(COMBOS[0], delay_s=2.0), core="compiled")
    with pytest.raises(ValueError, match="DelayLine state is for delay_s=1.0"):
        b.set_state(a.get_state())
    assert bits(b.get_state()) == bits(Controller(dict(COMBOS[0], delay_s=2.0)).get_state())


def test_compiled_type_errors_leave_the_state_alone():
    """Programming errors at the compiled type's boundary are Python errors (TypeError, or the
    random callable's own exception), and the step changes nothing."""
    ctrl = Controller(COMBOS[3], core="compiled")
    s = random_sensed(random.Random(SEED), 0, ctrl._axis_C)
    ctrl.step(0.0, 1.0, s)
    before = bits(ctrl.get_state())
    core = ctrl._core
    with pytest.raises(TypeError, match="takes 4 arguments"):
        core.step(1.0, 1.0, s)

    def broken():
        raise RuntimeError("no draws today")
    with pytest.raises(RuntimeError, match="no draws today"):
        core.step(1.0, 1.0, s, broken)
    with pytest.raises(TypeError):
        core.step(1.0, 1.0, s, lambda: "0.5")
    assert bits(ctrl.get_state()) == before
    with pytest.raises(TypeError, match="out_type"):
        _ccontroller.Controller((1.0, 0.0, 0.0), 10.0, 0.0, 0, 0, 1402.0, g.ControllerParams().inertia_C,
                                (1.0,) * 5, 0.0, 0, 1.65, 0.0, dict)


def outcome_valid(ctrl, t, h, s, valid):
    """bits() of a step with the measurement flag ``valid`` (False: Controller.hold)."""
    try:
        out = ctrl.step(t, h, s, valid)
    except (ValueError, ZeroDivisionError) as exc:
        return type(exc), str(exc)
    assert type(out) is StepOutput
    return bits(out)


def test_held_samples_bit_identical():
    """Invalid measurements (issue 19 point 4, src/sensor_fmu): runs over every switch
    combination with about one sample in three invalid, in runs of one to four, the first
    sample of some runs invalid (nothing to hold yet): every output and the final states equal
    bit for bit, the compiled hold ran (status 0), and a held sample draws nothing (the random
    stream is that of the valid samples alone)."""
    rng = random.Random(SEED + 11)
    n_held = n_held_compiled = 0
    for c, params in enumerate(COMBOS):
        fast, ref = Controller(params, core="compiled"), Controller(params, core="python")
        valid_only = Controller(params, core="python")
        hs = STEP_SIZES[c % len(STEP_SIZES)]
        t = (0.0, 1234.5, 3.0e6)[c % 3]
        pattern = [rng.random() > 0.35 for _ in range(STEPS_PER_RUN)]
        if c % 5 == 0:
            pattern[0] = False
        for k, valid in enumerate(pattern):
            h = hs[k % len(hs)]
            s = random_sensed(rng, c * STEPS_PER_RUN + k, fast._axis_C)
            got, want = outcome_valid(fast, t, h, s, valid), outcome_valid(ref, t, h, s, valid)
            assert got == want, (params, k, valid)
            if valid:
                outcome_valid(valid_only, t, h, s, True)
            else:
                n_held += 1
                n_held_compiled += fast._core.status == 0
            t += h
        assert bits(fast.get_state()) == bits(ref.get_state()), params
        assert fast.get_state()[6] == valid_only.get_state()[6]      # same random stream
    assert n_held >= 300 and n_held_compiled == n_held


def test_held_sample_repeats_the_last_command():
    """Independent of the reference's code: with no delay and no inaccuracy the executed
    maneuver of a held sample equals the last valid sample's executed maneuver; the Delta-V
    grows by |F1|/m h + |F2|/m h + |T|/(d_th m) h of that command; the error fields repeat;
    with nothing to hold (first sample invalid) the maneuvers are zero."""
    params = dict(COMBOS[0], delay_s=0.0, chi_cm=0.0)
    for core in ("compiled", "python"):
        ctrl = Controller(params, core=core)
        first = ctrl.step(0.0, 1.0, random_sensed(random.Random(3), 0, ctrl._axis_C), False)
        assert first.F_mc1_N == first.F_mc2_N == first.T_mc1_C == (0.0, 0.0, 0.0)
        assert first.dv_printed == 0.0
        s = random_sensed(random.Random(4), 2, ctrl._axis_C)
        a = ctrl.step(1.0, 1.0, s)
        b = ctrl.step(2.0, 0.5, s._replace(r_TN_N=(math.nan,) * 3), False)   # sensed not read
        assert (b.F_mc1_N, b.F_mc2_N, b.T_mc1_C) == (a.F_mc1_N, a.F_mc2_N, a.T_mc1_C)
        assert (b.eps_r, b.eps_theta, b.pointing_angle, b.chi) == (a.eps_r, a.eps_theta,
                                                                   a.pointing_angle, a.chi)
        m, dth = params["mass_kg"], params["d_th_m"]
        n = lambda v: math.sqrt(sum(x * x for x in v))   # noqa: E731
        step_dv = 0.5 * (n(a.F_mc1_N) / m + n(a.F_mc2_N) / m + n(a.T_mc1_C) / (dth * m))
        assert b.dv_printed - a.dv_printed == pytest.approx(step_dv, rel=1e-12)
        assert (b.t, b.h) == (2.0, 0.5)
