"""orchestrator/monolithic.py: the SSP scenario as one Python loop over the core reproduces the
co-simulation of the FMUs (orchestrator/master.py, Gauss-Seidel) to round-off.

Truth: the co-simulation itself - the three FMUs driven through FMI by the master, every value
crossing the FMU boundary - recorded every step for 300 s of the case (30 s for sphere2d, whose
step is 0.01 s).  "To round-off" is measured, not assumed: the envelope of each column is how far
the monolithic trajectory moves when every initial position, velocity and rate of the bodies is
moved by one ulp; the co-simulation must stay within 10x that envelope (plus 8 ulp of the
column's largest value, for columns the perturbation leaves untouched).  The same loop run on the
same parameters in the same order performs the same IEEE operations, so today the two agree bit
for bit; the envelope keeps the test meaningful if an FMU script reorders an addition.  A test
that the check has teeth: a relative change of 1e-9 in the coil current (target alone: 1e-7
in an inertia) fails it.
"""
from __future__ import annotations

import copy
import math
from dataclasses import replace
from pathlib import Path

import pytest

from orchestrator.master import Master
from orchestrator.monolithic import THREE_BODY_RECORD, Monolithic, run
from orchestrator.ssp import Parameter, load

REPO = Path(__file__).resolve().parents[1]
CASES = {"ariane4": 300.0, "ariane5": 300.0, "sphere2d": 30.0, "envisat": 300.0}
SAFETY = 10.0
ULPS = 8.0

pytestmark = pytest.mark.skipif(not all((REPO / "ssp" / f"{c}.ssp").is_file() for c in CASES),
                                reason="ssp/*.ssp not built (make ssp)")


def cosim(structure, stop, record):
    """Master run recording ``record`` after every step (and the initial values)."""
    m = Master(structure, step_size=structure.step_size, record=record)
    m.initialize()
    rows = [m.values()]
    for _ in range(round((stop - structure.start_time) / structure.step_size)):
        m.do_step()
        rows.append(m.values())
    m.terminate()
    return {name: [r[j] for r in rows] for j, name in enumerate(record)}


def nudge(structure, component, name, ulps=1):
    """``structure`` with parameter ``component.name`` moved by ``ulps`` ulp (upwards)."""
    p = structure.components[component].parameters[name]
    v = p.value
    for _ in range(ulps):
        v = math.nextafter(v, math.inf)
    structure.components[component].parameters[name] = Parameter(p.name, p.type, v, p.unit, p.origin)


def perturbed(structure):
    """A deep copy with every initial position, velocity and rate of the bodies moved by 1 ulp."""
    s = copy.deepcopy(structure)
    for comp, bases in (("target", ("r0_TN_N", "v0_TN_N", "omega0_TN_T")),
                        ("chaser", ("r0_CN_N", "v0_CN_N", "omega0_CN_C"))):
        if comp in s.components:
            for b in bases:
                for c in "xyz":
                    if f"{b}.{c}" in s.components[comp].parameters:
                        nudge(s, comp, f"{b}.{c}")
    return s


def excess(reference, candidate, envelope):
    """Columns where ``candidate`` leaves the round-off band around ``reference``:
    ``{name: (max difference, allowed)}``."""
    bad = {}
    for name, ref in reference.items():
        scale = max(abs(x) for x in ref)
        env = max(abs(a - b) for a, b in zip(ref, envelope[name]))
        allowed = SAFETY * env + ULPS * math.ulp(scale)
        diff = max(abs(a - b) for a, b in zip(ref, candidate[name]))
        if not diff <= allowed:
            bad[name] = (diff, allowed)
    return bad


@pytest.fixture(scope="module", params=list(CASES))
def case(request):
    name = request.param
    structure = load(REPO / "ssp" / f"{name}.ssp")
    stop = structure.start_time + CASES[name]
    mono = run(structure, stop)
    return {"name": name, "structure": structure, "stop": stop, "mono": mono,
            "envelope": run(perturbed(structure), stop).columns}


def test_monolithic_reproduces_the_cosimulation(case):
    mono = case["mono"]
    co = cosim(case["structure"], case["stop"], list(mono.columns))
    n = round((case["stop"] - case["structure"].start_time) / case["structure"].step_size)
    assert len(mono.time) == n + 1 and mono.time[-1] == case["stop"]
    bad = excess(mono.columns, co, case["envelope"])
    assert not bad, f"{case['name']}: co-simulation outside the round-off band: {bad}"


def test_the_check_has_teeth(case):
    """A small change of a physical parameter is outside the round-off band: 1e-9 relative in
    the coil current; for the target alone (Envisat spins about a principal axis and brakes in
    the Earth's field over months, so 300 s barely feel its parameters) 1e-7 in an inertia."""
    s = copy.deepcopy(case["structure"])
    comp, name, rel = (("chaser", "coil_current_A", 1e-9) if "chaser" in s.components
                       else ("target", "inertia_T_xx", 1e-7))
    p = s.components[comp].parameters[name]
    s.components[comp].parameters[name] = Parameter(p.name, p.type, p.value * (1 + rel), p.unit, p.origin)
    other = run(s, case["stop"]).columns
    assert excess(case["mono"].columns, other, case["envelope"])


def test_recording_interval_picks_rows_of_the_full_run(case):
    every = run(case["structure"], case["stop"], record_every=7)
    full = case["mono"]
    n = len(full.time) - 1
    idx = [0] + [k for k in range(1, n + 1) if k % 7 == 0 or k == n]
    assert every.time == [full.time[i] for i in idx]
    for name, col in every.columns.items():
        assert col == [full.columns[name][i] for i in idx]


def test_unsupported_systems_are_refused():
    s = load(REPO / "ssp" / "ariane4.ssp")
    with pytest.raises(ValueError, match="connections differ.*missing"):
        Monolithic(replace(s, connections=s.connections[:-1]))
    scaled = replace(s, connections=[replace(c, factor=2.0) if i == 0 else c
                                     for i, c in enumerate(s.connections)])
    with pytest.raises(ValueError, match="factor 1, offset 0"):
        Monolithic(scaled)
    two = replace(s, components={k: v for k, v in s.components.items() if k != "controller"})
    with pytest.raises(ValueError, match="components must be"):
        Monolithic(two)
    with pytest.raises(ValueError, match="step must be > 0"):
        Monolithic(s, step=0.0)
    with pytest.raises(ValueError, match="whole number of steps"):
        run(s, stop=10.5)



def test_the_order_check_reads_the_ssd_step_order():
    """The system check asks the master's ordering rule (orchestrator.master.step_order) with the
    SSD's eb:StepOrder, as run.py does: an SSD that names another order is refused; the master's
    own order for the same structure is what the check compares."""
    from orchestrator.master import step_order
    from orchestrator.run_cli import EB_NS, RUN_ANNOTATION, step_order_annotation
    s = copy.deepcopy(load(REPO / "ssp" / "ariane4.ssp"))
    assert step_order(s, step_order_annotation(s))[0] == ["controller", "target", "chaser"]
    s.annotations[RUN_ANNOTATION].find(".//eb:StepOrder", {"eb": EB_NS}).set("components", "target,controller,chaser")
    assert step_order(s, step_order_annotation(s)) == (["target", "controller", "chaser"], None)
    with pytest.raises(ValueError, match="order must be controller, target, chaser, got.*target', 'controller'"):
        Monolithic(s)

def test_record_names_are_fmu_outputs():
    """Every recorded column is an output of the FMU it is named after (the master records it)."""
    from orchestrator.ssp import fmu_variables
    s = load(REPO / "ssp" / "ariane4.ssp")
    for full in THREE_BODY_RECORD:
        comp, _, var = full.partition(".")
        v = fmu_variables(s.components[comp].fmu_path)[0][var]
        assert v.causality == "output", full
