"""Bit-for-bit comparison of the physics reference with an older tree's (a one-off check tool).

    .venv/bin/python tools/compare_reference.py --baseline /work/baseline [--steps 3000]

runs the same deterministic cases through ``eddybrake.bodies`` of this repository (Python
reference and, where it loads, the compiled core) and of ``--baseline DIR`` (a checkout with its
own ``src/eddybrake``, e.g. a worktree of an older commit), each in its own interpreter with
``PYTHONPATH=<tree>/src``, and prints, per section, the first quantity whose bits differ:

* ``target``: random states over every switch combination of ``TargetModel`` (as
  tests/test_compiled_bodies.py enumerates them): the coil pose at tau = 0, h/2, h, the loads at
  a random stage state, then two steps with their outputs;
* ``chaser``: random states over the switches of ``ChaserModel``: loads, two steps, coil outputs;
* ``coupled``: the Ariane-4 pair (ssp/ariane4 parameters) coupled at 1 s with a simple
  station-keeping law (test scaffolding, not the project's guidance), ``--steps`` macro steps.

Exit status 0 when every record is equal, 1 otherwise.  Nothing here is a test truth: the tool
tells where two implementations part, it does not say which one is right.
"""
from __future__ import annotations

import argparse
import inspect
import itertools
import json
import math
import os
import random
import struct
import subprocess
import sys

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MU = 398600.44e9                     # orbit.MU_EARTH

TARGET_OUTPUTS = ("state", "F_tc_avg_N", "T_tc_avg_N", "B_coil_N", "F_eddy_N", "T_eddy_T", "B_earth_N")


# --- deterministic inputs (no eddybrake import: the same in every interpreter) -----------------

def _along(k, v, origin=(0.0, 0.0, 0.0)):
    """``origin + k v/|v|``."""
    n = math.sqrt(sum(c * c for c in v))
    return tuple(o + k * c / n for o, c in zip(origin, v))


def _gauss3(rng, s=1.0):
    return tuple(rng.gauss(0.0, s) for _ in range(3))


def _orbit_state(rng, max_rate):
    r = rng.choice([6.628e6, 7.078137e6, 4.2e7]) * (1.0 + rng.uniform(-0.01, 0.01))
    q = _along(1.0, tuple(rng.gauss(0.0, 1.0) for _ in range(4)), (0.0,) * 4)
    w = tuple(rng.choice([0.0, rng.uniform(-max_rate, max_rate)]) if rng.random() < 0.2
              else rng.uniform(-max_rate, max_rate) for _ in range(3))
    return (_along(r, _gauss3(rng)) + _along(math.sqrt(MU / r) * rng.uniform(0.9, 1.3), _gauss3(rng))
            + q + w)


def _symmetric(rng, d):
    w, x, y, z = _along(1.0, tuple(rng.gauss(0.0, 1.0) for _ in range(4)), (0.0,) * 4)
    R = ((1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
         (2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
         (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)))
    m = [[sum(R[i][k] * d[k] * R[j][k] for k in range(3)) for j in range(3)] for i in range(3)]
    return tuple(tuple(0.5 * (m[i][j] + m[j][i]) for j in range(3)) for i in range(3))


def _inertia(rng, full):
    while True:
        d = sorted(10.0 ** rng.uniform(2.5, 4.5) for _ in range(3))
        if d[0] + d[1] >= d[2]:
            break
    return _symmetric(rng, d) if full else ((d[0], 0.0, 0.0), (0.0, d[1], 0.0), (0.0, 0.0, d[2]))


def _tensor(rng, full):
    d = tuple(10.0 ** rng.uniform(4.0, 7.0) for _ in range(3))
    return _symmetric(rng, d) if full else ((d[0], 0.0, 0.0), (0.0, d[1], 0.0), (0.0, 0.0, d[2]))


def _coil(rng, s):
    r, v = s[0:3], s[3:6]
    radius = rng.choice([1.65, 10.0 ** rng.uniform(-0.5, 0.7)])
    axis = _gauss3(rng, rng.choice([1.0, 3.0]))
    kind = rng.random()
    if kind < 0.1:                   # on the coil's axis
        centre = _along(-rng.uniform(3.0, 40.0), axis, r)
    elif kind < 0.15:                # beyond the dipole switch of the exact loop
        centre = _along(2e9 * radius, _gauss3(rng), r)
    else:
        centre = _along(rng.uniform(3.0, 60.0), _gauss3(rng), r)
    NI = rng.choice([57500.0, -57500.0, rng.uniform(-1e5, 1e5), 0.0 if rng.random() < 0.3 else 1e3])
    omega = (0.0, 0.0, 0.0) if rng.random() < 0.2 else _gauss3(rng, 0.01)
    return centre, tuple(x + y for x, y in zip(v, _gauss3(rng, 0.05))), axis, NI, radius, omega


TARGET_COMBOS = list(itertools.product(["exact", "dipole"], ["off", "dipole", "igrf"], [False, True],
                                       [False, True], [False, True], [False, True], [False, True],
                                       [1.0, 0.3]))
CHASER_COMBOS = list(itertools.product([False, True], [False, True], [0.0, MU], [False, True], [1.0, 0.3]))

ARIANE4_TARGET = dict(mass_kg=2154.0, inertia_T=((28000.0, 0.0, 0.0), (0.0, 28000.0, 0.0), (0.0, 0.0, 3000.0)),
                      tensor_T=((5908000.0, 0.0, 0.0), (0.0, 5908000.0, 0.0), (0.0, 0.0, 1951000.0)),
                      mu_eff=0.95, mu=398600440000000.0)
TARGET_STATE0 = (7078137.0, 0.0, 0.0, -0.0, 7504.286473473065, 0.0, 1.0, 0.0, 0.0, 0.0) + (0.10122909661567112,) * 3
CHASER_STATE0 = ((7078136.999992936, -9.999999999997502, 0.0) + (0.010602064460565245, 7504.286473465576, 0.0)
                 + (0.7071070309395081, -0.0, -0.0, 0.7071065314334989) + (0.0, 0.0, 0.0010602064460567893))


# --- worker: runs the cases with the eddybrake on sys.path, writes the records ----------------

def _flat(x, out):
    if isinstance(x, (tuple, list)):
        for y in x:
            _flat(y, out)
    else:
        out.append(float(x).hex())
    return out


def _worker(core, steps):
    from eddybrake.bodies import ChaserModel, TargetModel
    kw_core = {"core": core} if "core" in inspect.signature(TargetModel).parameters else {}
    records = []

    def rec(section, case, name, value):
        records.append((section, case, name, _flat(value, [])))

    def outputs(m, case, k):
        for name in TARGET_OUTPUTS:
            rec("target", case, f"step {k}: {name}", getattr(m, name))

    loads = "core_loads" if core == "compiled" else "loads"
    for i, combo in enumerate(TARGET_COMBOS):
        coil_field, earth, rate, gravity, gg, coil_eddy, full, internal = combo
        rng = random.Random(1000 + i)
        I, M = _inertia(rng, full), _tensor(rng, full)
        m = TargetModel(2154.0, I, M, rng.choice([0.95, 1.0, rng.uniform(0.0, 1.0)]),
                        _orbit_state(rng, 0.3), mu=MU, gravity=gravity, gravity_gradient=gg,
                        coil_eddy=coil_eddy, coil_field=coil_field, earth_field=earth,
                        earth_field_rate=rate, internal_step_s=internal, **kw_core)
        for j in range(3):
            case = f"target {combo} state {j}"
            s = m.state = _orbit_state(rng, 0.3)
            t = rng.choice([0.0, rng.uniform(0.0, 1e5)])
            for k in range(2):
                h = rng.choice([1.0, 0.5, 2.0, 0.7])
                coil = _coil(rng, s)
                stage = _orbit_state(rng, 0.3)
                tau = h * rng.choice([0.0, 0.5, 1.0, rng.random()])
                m.set_coil(*coil)
                for x in (0.0, 0.5 * h, h):
                    rec("target", case, f"step {k}: coil_pose({x})", m.coil_pose(x))
                m._t0 = t
                rec("target", case, f"step {k}: loads(t0 + {tau})", getattr(m, loads)(t + tau, stage))
                m.set_coil(*coil)
                m.step(t, h)
                outputs(m, case, k)
                t += h

    for i, (full, lever, mu, conserve, internal) in enumerate(CHASER_COMBOS):
        rng = random.Random(500 + i)
        I = _inertia(rng, full)
        kw = dict(coil_offset_C=_gauss3(rng) if lever else (0.0, 0.0, 0.0), coil_axis_C=_gauss3(rng),
                  coil_radius_m=rng.choice([1.65, 0.7]), coil_turns=rng.choice([500.0, 37.0]),
                  coil_current_A=rng.choice([115.0, -115.0, rng.uniform(-200.0, 200.0)]), mu=mu,
                  internal_step_s=internal, conserve_invariants=conserve)
        m = ChaserModel(1402.0, I, _orbit_state(rng, 0.02), **kw, **kw_core)
        for j in range(32):
            case = f"chaser {(full, lever, mu, conserve, internal)} state {j}"
            m.state = _orbit_state(rng, 0.02)
            rec("chaser", case, "coil_outputs", m.coil_outputs())
            m.set_inputs(*((0.0, 0.0, 0.0),) * 4)
            rec("chaser", case, "loads", getattr(m, loads)(0.0, _orbit_state(rng, 0.02)))
            t = rng.uniform(0.0, 1e5)
            for k in range(2):
                inputs = (_gauss3(rng, 0.5), _gauss3(rng, 0.05), _gauss3(rng, 1e-3), _gauss3(rng, 1e-3))
                h = rng.choice([1.0, 0.5, 2.0, 0.7])
                m.set_inputs(*inputs)
                m.step(t, h)
                rec("chaser", case, f"step {k}: state", m.state)
                rec("chaser", case, f"step {k}: coil_outputs", m.coil_outputs())
                t += h

    target = TargetModel(state0=TARGET_STATE0, **ARIANE4_TARGET, **kw_core)
    chaser = ChaserModel(1402.0, ((2128.0, 0.0, 0.0), (0.0, 2128.0, 0.0), (0.0, 0.0, 1631.0)),
                         CHASER_STATE0, coil_axis_C=(1.0, 0.0, 0.0), coil_radius_m=1.65,
                         coil_turns=500.0, coil_current_A=115.0, mu=398600440000000.0, **kw_core)
    offset = tuple(CHASER_STATE0[i] - TARGET_STATE0[i] for i in range(3))
    for k in range(steps):
        coil = chaser.coil_outputs()
        rec("coupled", f"macro step {k}", "chaser coil_outputs", coil)
        target.set_coil(coil[0], coil[1], coil[2], 500.0 * 115.0, 1.65, coil[3])
        target.step(float(k), 1.0)
        for name in TARGET_OUTPUTS[:-1]:
            rec("coupled", f"macro step {k}", f"target {name}", getattr(target, name))
        st, sc = target.state, chaser.state                 # PD station keeping and pointing
        dr = tuple(sc[i] - st[i] - offset[i] for i in range(3))
        F = tuple(-0.14 * dr[i] - 19.6 * (sc[3 + i] - st[3 + i]) for i in range(3))
        u, a = _along(1.0, tuple(st[i] - coil[0][i] for i in range(3))), coil[2]
        e = (a[1] * u[2] - a[2] * u[1], a[2] * u[0] - a[0] * u[2], a[0] * u[1] - a[1] * u[0])
        w, x, y, z = sc[6:10]
        C = ((1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
             (2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
             (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)))
        T = tuple(5.0 * (C[0][j] * e[0] + C[1][j] * e[1] + C[2][j] * e[2]) - 140.0 * sc[10 + j]
                  for j in range(3))
        chaser.set_inputs(F, T, target.F_tc_avg_N, target.T_tc_avg_N)
        chaser.step(float(k), 1.0)
        rec("coupled", f"macro step {k}", "chaser state", chaser.state)
    json.dump(records, sys.stdout)


# --- driver ----------------------------------------------------------------------------------

def _run(tree, core, steps):
    env = dict(os.environ, PYTHONPATH=os.path.join(tree, "src"))
    env.pop("EDDYBRAKE_PURE_PYTHON", None)
    out = subprocess.run([sys.executable, os.path.abspath(__file__), "--worker", core,
                          "--steps", str(steps)], env=env, cwd="/", check=True,
                         capture_output=True, text=True).stdout
    return json.loads(out)


def _ulps(a, b):
    ia, ib = (struct.unpack("<q", struct.pack("<d", float.fromhex(x)))[0] for x in (a, b))
    return abs(ia - ib)


def compare(base, new, label, show=1):
    """Print the first ``show`` differing records of each section (a case's first one only);
    return the number of differing records."""
    assert [r[:3] for r in base] == [r[:3] for r in new], "the two runs recorded different cases"
    bad, shown, cases = 0, {}, set()
    for (section, case, name, xs), (_, _, _, ys) in zip(base, new):
        if xs != ys:
            bad += 1
            if len(shown.setdefault(section, [])) < show and case not in cases:
                cases.add(case)
                i = next(i for i, (x, y) in enumerate(zip(xs, ys)) if x != y)
                shown[section].append(f"  {section}: {case}, {name}[{i}]: {float.fromhex(xs[i])!r} "
                                      f"vs {float.fromhex(ys[i])!r} ({_ulps(xs[i], ys[i])} ulp)")
    for s in dict.fromkeys(r[0] for r in base):
        n = sum(1 for r in base if r[0] == s)
        m = sum(1 for r, q in zip(base, new) if r[0] == s and r[3] != q[3])
        print(f"  {s}: {m} of {n} records differ" + "".join("\n" + x for x in shown.get(s, [])))
    print(f"{label}: {bad} of {len(base)} records differ")
    return bad


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--baseline", help="tree with the other src/eddybrake")
    ap.add_argument("--steps", type=int, default=3000, help="macro steps of the coupled run")
    ap.add_argument("--show", type=int, default=1, help="differences shown per section")
    ap.add_argument("--core", choices=("python", "compiled", "both"), default="both",
                    help="core(s) of this repository's models to compare")
    ap.add_argument("--worker", choices=("python", "compiled"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        _worker(args.worker, args.steps)
        return 0
    if not args.baseline:
        ap.error("--baseline DIR is required")
    base = _run(args.baseline, "python", args.steps)
    bad = 0
    for core in ("python", "compiled") if args.core == "both" else (args.core,):
        print(f"{REPO} core={core} vs {args.baseline}:")
        bad += compare(base, _run(REPO, core, args.steps), f"core={core}", args.show)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
