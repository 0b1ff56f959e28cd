"""The master's compiled Gauss-Seidel step (orchestrator/csrc/gs_step.c) against its Python loop.

Truth: ``Master(compiled_step=False)``, the Python loop of ``Master.do_step`` (itself tested
against the monolithic loop and fmpy.ssp elsewhere).  The compiled step must
give the same values bit for bit, the same state, and the same errors at the same step.
"""
from __future__ import annotations

import os

import pytest

from orchestrator.master import FMUError, Master, NonFiniteOutput, gs_step_function
from orchestrator.ssp import load
from tests.fixtures.ssp_cases import REPO
from tests.test_orchestrator_failures import fmus, system  # noqa: F401 (fixture)


@pytest.fixture(scope="module", autouse=True)
def library():
    if gs_step_function() is None:
        if os.environ.get("CI"):
            pytest.fail("orchestrator/_gs_step.so is not built (make ccore)")
        pytest.skip("orchestrator/_gs_step.so is not built (make ccore)")


def test_ariane4_same_values_and_state_as_the_python_loop():
    path = REPO / "ssp" / "ariane4.ssp"
    if not path.is_file():
        pytest.skip("ssp/ariane4.ssp not built (make ssp)")
    structure = load(path)
    masters = [Master(structure, step_size=structure.step_size, compiled_step=c) for c in (True, False)]
    for m in masters:
        m.initialize()
    assert masters[0]._cstep is not None and masters[1]._cstep is None
    try:
        for k in range(300):
            for m in masters:
                m.do_step()
            if k % 50 == 0:
                assert masters[0].values() == masters[1].values(), k
        a, b = (m.get_state() for m in masters)
        assert a["outputs"] == b["outputs"] and a["time"] == b["time"] and a["steps"] == b["steps"] == 300
    finally:
        for m in masters:
            m.terminate()


def _failure(folder, compiled: bool):
    structure = load(folder)
    m = Master(structure, step_size=0.1, compiled_step=compiled, watch=["bad.y", "bad.z"])
    m.initialize()
    assert (m._cstep is not None) == compiled
    try:
        for _ in range(20):
            m.do_step()
    except (FMUError, NonFiniteOutput) as exc:
        return type(exc).__name__, str(exc), m.steps, m.time
    finally:
        m.terminate()
    return None


@pytest.mark.parametrize("times", [dict(t_nan=0.35), dict(t_inf=0.6), dict(t_discard=0.25), dict(t_error=0.05),
                                   dict(t_warn=0.1, t_silent_discard=0.45)])
def test_errors_as_the_python_loop_reports_them(fmus, tmp_path, times):  # noqa: F811
    folder = system(tmp_path, fmus, **times)
    compiled, python = _failure(folder, True), _failure(folder, False)
    assert compiled is not None and compiled == python


def test_the_jacobi_master_keeps_the_python_loop():
    path = REPO / "ssp" / "ariane4.ssp"
    if not path.is_file():
        pytest.skip("ssp/ariane4.ssp not built (make ssp)")
    structure = load(path)
    m = Master(structure, step_size=structure.step_size, algorithm="jacobi")
    m.instantiate()
    try:
        assert m._cstep is None
    finally:
        m.terminate()
    with pytest.raises(ValueError, match="compiled_step"):
        Master(structure, step_size=structure.step_size, compiled_step="yes")
