"""Master internals of issue 20: the named per-component transfer records, the one finiteness
check, and failures at terminate logged (not swallowed).

Truths: the connections of a hand-made two-component system (tests/test_orchestrator_failures
fixtures) and the definition of a non-finite float."""
from __future__ import annotations

import logging
import math
from pathlib import Path
from types import SimpleNamespace

import pytest

from orchestrator.master import Master, NonFiniteOutput, check_finite
from orchestrator.ssp import load
from tests.test_orchestrator_failures import fmus, system  # noqa: F401 (fixture)


def test_check_finite_names_the_first_non_finite_output():
    check_finite("c", ["a", "b"], [1.0, -2.5], 0.0)            # finite: nothing
    check_finite("c", ["a", "b"], [1e308, 1e308], 0.0)         # a sum that overflows is not a NaN
    for bad in (math.nan, math.inf, -math.inf):
        with pytest.raises(NonFiniteOutput) as e:
            check_finite("c", ["a", "b", "d"], [1.0, bad, math.nan], 2.0)
        assert (e.value.component, e.value.variable, e.value.time) == ("c", "b", 2.0)
        assert str(e.value.value) == str(bad)


def test_transfer_records_follow_the_connections(fmus, tmp_path):  # noqa: F811
    m = Master(load(system(tmp_path, fmus)), step_size=0.1, watch=["bad.y", "bad.z"])
    m.instantiate()
    try:
        names = list(m.slaves)
        assert [t.name for t in m._gs_plan] == m.order
        for name, sl in m.slaves.items():
            step, init = m.step_transfers[name], m.init_transfers[name]
            assert step.slave is init.slave is sl and step.index == init.index == names.index(name)
            assert (init.n_in, init.n_out) == (len(sl.inputs), len(sl.outputs))
            assert (step.n_in, step.n_out) == (sl.n_in_step, sl.n_out_step)
            assert step.plan == init.plan[:step.n_in]
            for r in m.routes[name]:       # input r.dst_i comes from output r.src_i of r.src
                assert init.plan[r.dst_i] == (names.index(r.src), r.src_i)
    finally:
        m.terminate()


def test_a_failure_at_terminate_is_logged(fmus, tmp_path, caplog):  # noqa: F811
    m = Master(load(system(tmp_path, fmus)), step_size=0.1)
    m.initialize()
    name = m.order[0]
    real_terminate = m.slaves[name].fmu.terminate

    def failing():
        real_terminate()
        raise RuntimeError("disk on fire")
    m.slaves[name].fmu.terminate = failing
    with caplog.at_level(logging.WARNING, logger="orchestrator.master"):
        problems = m.terminate()
    assert problems == [f"FMU '{name}': fmi2Terminate at t = 0 s failed: disk on fire"]
    assert f"[{name}] error: {problems[0]}" in m.messages
    assert problems[0] in caplog.text
    assert m.slaves == {}


ARIANE4 = Path(__file__).resolve().parent.parent / "ssp" / "ariane4.ssp"


@pytest.mark.skipif(not ARIANE4.is_file(), reason="ssp/ariane4.ssp not built (make ssp)")
def test_a_cycle_ordered_by_default_warns_and_a_given_order_does_not():
    structure = load(ARIANE4)
    m = Master(structure, step_size=structure.step_size)
    given = Master(structure, step_size=structure.step_size, order=["controller", "target", "chaser"])
    jacobi = Master(structure, step_size=structure.step_size, algorithm="jacobi")
    try:
        for x in (m, given, jacobi):
            x.instantiate()
            assert x.order == ["controller", "target", "chaser"]   # the SSD's element order breaks the cycle
        assert "cycle" in m.order_warning and "--order" in m.order_warning
        assert given.order_warning is None and jacobi.order_warning is None
    finally:
        for x in (m, given, jacobi):
            x.terminate()
    with pytest.raises(ValueError, match="each component once"):
        Master(structure, step_size=structure.step_size, order=["target", "chaser"]).instantiate()


def test_step_order_annotation_and_option(tmp_path):
    from lxml import etree
    from orchestrator import run
    xml = f'<a xmlns:eb="{run.EB_NS}"><eb:Run><eb:StepOrder components="b, a"/></eb:Run></a>'
    structure = SimpleNamespace(annotations={run.RUN_ANNOTATION: etree.fromstring(xml)}, ssd_path="x.ssd")
    assert run.step_order_annotation(structure) == ["b", "a"]
    assert run.step_order_annotation(SimpleNamespace(annotations={}, ssd_path="x.ssd")) == []
    if ARIANE4.is_file():
        plan = run.prepare(run.parse_args([str(ARIANE4), "--order", "target,chaser,controller"]))
        assert plan.order == ["target", "chaser", "controller"]
        with pytest.raises(run.InputError, match="--order target,target,chaser: must name each component once"):
            run.prepare(run.parse_args([str(ARIANE4), "--order", "target,target,chaser"]))


def test_one_place_maps_outcomes_to_exit_codes():
    from orchestrator.run import Outcome, exit_code
    assert {o: exit_code(o) for o in Outcome if o is not Outcome.INTERRUPTED} == {
        Outcome.COMPLETED: 0, Outcome.FAILURE_CONDITION: 3, Outcome.FMU_ERROR: 1,
        Outcome.WRITE_ERROR: 1, Outcome.INPUT_ERROR: 2}
    assert exit_code(Outcome.INTERRUPTED, 2) == 130 and exit_code(Outcome.INTERRUPTED, 15) == 143
