"""The status shim's fast path for fmi2SetReal / fmi2GetReal / fmi2DoStep (tools/fmi2_shim).

The shim calls the Python slave's compiled transfer functions and ``do_step`` directly instead of
going through pythonfmu's C++ layer.  Truth: the same FMUs with the fast path switched off
(``EDDYBRAKE_FMI_FAST=0``, i.e. pythonfmu's own path, which the rest of the suite also checks
against the core models): every output of every step bit-identical, messages and statuses the same,
and the FMI state machine (reset, FMU state, last successful time) intact.
"""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest
from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2StepFinishedTYPE)

REPO = Path(__file__).resolve().parents[1]


class Run:
    """One FMU instance with a message-collecting logger and the fast path on or off."""

    def __init__(self, path, name, fast, monkeypatch):
        monkeypatch.setenv("EDDYBRAKE_FMI_FAST", "1" if fast else "0")
        self.md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.reals_out = [v.valueReference for v in self.md.modelVariables
                          if v.type == "Real" and v.causality in ("output", "local")]
        self.inputs = [v for v in self.md.modelVariables if v.causality == "input" and v.type == "Real"]
        self.messages = []
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(
            lambda env, inst, status, cat, msg: self.messages.append((status, msg.decode())))
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        cb.stepFinished = fmi2StepFinishedTYPE()
        self._cb = cb
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=extract(str(path)),
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate(callbacks=cb, loggingOn=False)
        self.start()

    def start(self):
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def steps(self, n, t0=0.0):
        """n steps of 1 s; before each, every input is set to its start value (one batched
        fmi2SetReal, as a master does); returns the outputs after every step."""
        vrs = [v.valueReference for v in self.inputs]
        start = [float(v.start) for v in self.inputs]
        out = []
        for k in range(n):
            self.fmu.setReal(vrs, start)
            self.fmu.doStep(t0 + k, 1.0)
            out.append(self.fmu.getReal(self.reals_out))
        return out

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def _served():
    from fmu_common import slave
    return {s.instance_name for s in slave.fast_path_slaves}


@pytest.mark.parametrize("fmu", ["target", "chaser", "controller"])
def test_fast_path_gives_the_outputs_of_pythonfmus_path_bit_for_bit(project_fmus, fmu, monkeypatch):
    off = Run(project_fmus[fmu], f"off_{fmu}", False, monkeypatch)
    on = Run(project_fmus[fmu], f"on_{fmu}", True, monkeypatch)
    assert f"on_{fmu}" in _served() and f"off_{fmu}" not in _served()
    a, b = off.steps(200), on.steps(200)
    assert len(a[0]) > 10
    assert a == b                       # exact: the same Python code computes both
    # the same messages but for the instance name they start with
    assert ([(st, m.replace(f"off_{fmu}", "")) for st, m in off.messages]
            == [(st, m.replace(f"on_{fmu}", "")) for st, m in on.messages])
    off.close(), on.close()


def test_fast_path_reports_a_bad_input_as_the_slow_path_does(project_fmus, monkeypatch):
    """A range violation set through the fast setter (coil radius <= 0) and a NaN (sent to the
    slave's checked path): fmi2Error at the next doStep, the message naming the input."""
    for bad in (-1.0, math.nan):
        statuses, texts = [], []
        for fast in (False, True):
            r = Run(project_fmus["target"], "bad", fast, monkeypatch)
            r.steps(3)
            r.fmu.setReal([r.vr["coil_loop_radius_m"]], [bad])
            with pytest.raises(FMICallException) as exc:
                r.fmu.doStep(3.0, 1.0)
            statuses.append(exc.value.status)
            texts.append([m for s, m in r.messages if s >= 3])
            r.close()
        assert statuses == [3, 3]
        assert texts[0] == texts[1] and any("coil_loop_radius_m" in m for m in texts[1]), texts


def test_reset_gives_a_fresh_instance_on_the_fast_path(project_fmus, monkeypatch):
    """fmi2Reset: pythonfmu creates a new Python slave; the shim must follow it (a stale slave
    would keep the old state or crash)."""
    r = Run(project_fmus["target"], "reset_me", True, monkeypatch)
    first = r.steps(20)
    r.fmu.reset()
    r.start()
    again = r.steps(20)
    assert again == first
    fresh = Run(project_fmus["target"], "fresh", True, monkeypatch)
    assert fresh.steps(20) == first
    r.close(), fresh.close()


def test_fmu_state_and_last_successful_time_on_the_fast_path(project_fmus, monkeypatch):
    r = Run(project_fmus["controller"], "state", True, monkeypatch)
    r.steps(5)
    state = r.fmu.getFMUstate()
    ahead = r.steps(10, t0=5.0)
    assert r.fmu.getRealStatus(kind=2) == 15.0           # fmi2LastSuccessfulTime
    r.fmu.setFMUstate(state)
    assert r.steps(10, t0=5.0) == ahead
    r.fmu.freeFMUstate(state)
    r.close()


def test_fast_path_off_by_environment_variable(project_fmus, monkeypatch):
    r = Run(project_fmus["chaser"], "slow_only", False, monkeypatch)
    r.steps(2)
    assert "slow_only" not in _served()
    r.close()


def test_case_results_identical_with_and_without_the_fast_path(tmp_path):
    """End to end: 300 s of Ariane-4 through orchestrator/run.py; results.csv byte-identical."""
    out = {}
    for mode in ("0", "1"):
        env = dict(os.environ, EDDYBRAKE_FMI_FAST=mode)
        d = tmp_path / mode
        subprocess.run([sys.executable, str(REPO / "orchestrator" / "run.py"), str(REPO / "ssp" / "ariane4.ssp"),
                        "--stop-time", "300", "--output-interval", "1", "--output-dir", str(d),
                        "--quiet", "--no-plots"], check=True, env=env, cwd=REPO, timeout=300)
        out[mode] = (d / "results.csv").read_bytes()
        summary = json.loads((d / "summary.json").read_text())
        assert summary["steps"] == 300
    assert out["0"] == out["1"]
    assert out["1"].count(b"\n") == 302
