"""Failures during a run of ``orchestrator/run.py`` (issue 10): FMUs that return discard or error,
outputs that become NaN or infinite, warning and failure conditions, physically meaningless states.

System: ``src`` (tests/fixtures/orch_source.py, ``ramp = t``) -> ``bad`` (tests/fixtures/
orch_misbehave.py: ``y = t``, ``z = t / 2``, misbehaving from given times), step 0.1 s, stop 1 s.
Truth: the fixture's definition (which step fails, and how) and the master's contract: the run stops
at the failing step with one stderr line naming the FMU, the variable or function, the time and the
status, results.csv keeps every row before it, summary.json has the stop reason and a ``failure``
record, the exit status is 1 (3 for a failure condition).  The real cases: ariane4 with the
desired distance set to 2.5 m must stop on the minimum-distance failure condition of its
annotation, between the two recorded rows where the distance crosses 3 m.
"""
from __future__ import annotations

import json
import shutil
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from fmpy.util import read_csv

from tests.fixtures.ssp_cases import FIXTURES, REPO, RUN_PY, build_fixture_fmus, make_case

H = 0.1

SSD = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations" name="misbehave" version="1.0">
  <ssd:System name="misbehave">
    <ssd:Elements>
      <ssd:Component name="src" source="resources/OrchSource.fmu">
        <ssd:Connectors><ssd:Connector name="ramp" kind="output"><ssc:Real unit="m"/></ssd:Connector></ssd:Connectors>
      </ssd:Component>
      <ssd:Component name="bad" source="resources/OrchMisbehave.fmu">
        <ssd:Connectors><ssd:Connector name="u" kind="input"><ssc:Real unit="1"/></ssd:Connector></ssd:Connectors>
        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="bad"><ssv:Parameters>{params}</ssv:Parameters></ssv:ParameterSet>
        </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="src" startConnector="ramp" endElement="bad" endConnector="u"
                      suppressUnitConversion="true"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:Units>
    <ssc:Unit name="m"><ssc:BaseUnit m="1"/></ssc:Unit>
    <ssc:Unit name="1"><ssc:BaseUnit/></ssc:Unit>
  </ssd:Units>
  <ssd:DefaultExperiment startTime="0.0" stopTime="1.0">
    <ssd:Annotations><ssc:Annotation type="com.opensimulationplatform"><osp:Algorithm>
      <osp:FixedStepAlgorithm baseStepSize="0.1"/></osp:Algorithm></ssc:Annotation></ssd:Annotations>
  </ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"""


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    from tools.fmu_build import build_fmu
    out = build_fixture_fmus(tmp_path_factory.mktemp("failure_fmus"))
    assert build_fmu(FIXTURES / "orch_misbehave.py", out).name == "OrchMisbehave.fmu"
    return out


def system(tmp_path, fmus, ssd=SSD, **times):
    """The src -> bad system (or another ``ssd`` of the same two FMUs) with ``bad``'s t_*
    parameters, as a folder."""
    folder = tmp_path / "misbehave"
    (folder / "resources").mkdir(parents=True)
    for f in ("OrchSource.fmu", "OrchMisbehave.fmu"):
        shutil.copy(fmus / f, folder / "resources" / f)
    params = "".join(f'<ssv:Parameter name="{k}"><ssv:Real value="{v!r}"/></ssv:Parameter>' for k, v in times.items())
    (folder / "SystemStructure.ssd").write_text(ssd.format(params=params))
    return folder


def run(*args, timeout=60):
    return subprocess.run([sys.executable, str(RUN_PY), *map(str, args)], capture_output=True, text=True,
                          timeout=timeout)


def finished(folder, tmp_path, *args):
    out = tmp_path / "out"
    r = run(folder, "--quiet", "--no-plots", "--output-dir", out, *args)
    summary = json.loads((out / "summary.json").read_text())
    return r, summary, read_csv(out / "results.csv"), out


def one_error_line(r) -> str:
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in r.stderr, r.stderr
    return lines[0]


def check_rows_until(data, n_rows, every=1):
    """Rows at 0, every*h, ... (n_rows of them), with the fixture's y = t."""
    t = every * H * np.arange(n_rows)
    np.testing.assert_allclose(data["time"], t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(data["bad.y"], t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(data["bad.z"], 0.5 * t, rtol=0, atol=1e-12)


def test_nan_in_a_watched_output_stops_at_that_step(fmus, tmp_path):
    """z is NaN from the step ending at 0.4 s; a condition on z makes it read every step."""
    r, s, data, _ = finished(system(tmp_path, fmus, t_nan=0.35), tmp_path, "--warn-if", "bad.z > 1e9")
    assert r.returncode == 1
    assert one_error_line(r) == "error: FMU 'bad': output 'z' became nan at t = 0.4 s"
    assert s["stop_reason"] == "error: FMU 'bad': output 'z' became nan at t = 0.4 s"
    assert s["failure"] == {"component": "bad", "variable": "z", "time_s": pytest.approx(0.4, abs=1e-12),
                            "status": "output nan", "message": s["stop_reason"][len("error: "):]}
    assert s["steps"] == 3 and s["sim_time_s"] == pytest.approx(0.3, abs=1e-12)   # the last completed step
    check_rows_until(data, 4)                                   # 0 ... 0.3 s, nothing after
    assert r.stdout.startswith("error: FMU 'bad'") and "3 steps" in r.stdout


def test_inf_in_a_watched_output(fmus, tmp_path):
    r, s, data, _ = finished(system(tmp_path, fmus, t_inf=0.6), tmp_path, "--until", "bad.y > 100")
    assert r.returncode == 1
    assert one_error_line(r) == "error: FMU 'bad': output 'y' became inf at t = 0.6 s"
    assert s["failure"]["variable"] == "y" and s["failure"]["status"] == "output inf" and s["steps"] == 5
    check_rows_until(data, 6)


def test_nan_in_a_recorded_output_is_found_at_the_next_row(fmus, tmp_path):
    """z is NaN from 0.3 s; it is only recorded (every 0.2 s), so it is found at the 0.4 s row."""
    r, s, data, _ = finished(system(tmp_path, fmus, t_nan=0.25), tmp_path, "--output-interval", 0.2)
    assert r.returncode == 1
    line = one_error_line(r)
    assert line.startswith("error: FMU 'bad': output 'z' is nan at t = 0.4 s (a recorded output")
    assert s["failure"]["time_s"] == pytest.approx(0.4, abs=1e-12) and s["steps"] == 4
    check_rows_until(data, 2, every=2)                          # rows 0 and 0.2 s


def test_discard_names_fmu_function_time_status_and_message(fmus, tmp_path):
    r, s, data, _ = finished(system(tmp_path, fmus, t_discard=0.25), tmp_path)
    assert r.returncode == 1
    expected = "FMU 'bad': fmi2DoStep at t = 0.2 s returned discard: bad: deliberate discard at t=0.30000000000000004 s"
    assert one_error_line(r) == f"error: {expected}"
    assert s["stop_reason"] == f"error: {expected}"
    assert s["failure"] == {"component": "bad", "function": "fmi2DoStep", "time_s": pytest.approx(0.2, abs=1e-12),
                            "status": "discard", "message": expected}
    assert s["steps"] == 2
    check_rows_until(data, 3)


def test_silent_discard_does_not_borrow_an_older_message(fmus, tmp_path):
    """A warning logged at 0.1 s must not be given as the reason of a discard at 0.5 s."""
    r, s, data, out = finished(system(tmp_path, fmus, t_warn=0.1, t_silent_discard=0.45), tmp_path)
    assert r.returncode == 1
    assert one_error_line(r) == "error: FMU 'bad': fmi2DoStep at t = 0.4 s returned discard"
    assert "[bad] warning: bad: deliberate warning at t=0.1 s" in (out / "fmu.log").read_text()
    check_rows_until(data, 5)


def test_error_status_with_the_fmus_message(fmus, tmp_path):
    r, s, data, _ = finished(system(tmp_path, fmus, t_error=0.05), tmp_path)
    assert r.returncode == 1
    line = one_error_line(r)
    assert line.startswith("error: FMU 'bad': fmi2DoStep at t = 0 s returned error: bad: doStep at t=0.0 s: "
                           "ValueError: deliberate error at t=0.1 s")
    assert s["failure"]["status"] == "error" and s["steps"] == 0
    check_rows_until(data, 1)                                   # the initial row


def test_warnings_are_reported_once_and_the_run_goes_on(fmus, tmp_path):
    r, s, data, _ = finished(system(tmp_path, fmus), tmp_path, "--warn-if", "bad.y > 0.25",
                             "--warn-if", "bad.z > 100")
    assert r.returncode == 0, r.stderr
    assert r.stderr.strip().splitlines() == ["warning: t = 0.3 s: --warn-if bad.y > 0.25"]
    assert s["warnings"] == [{"expr": "bad.y > 0.25", "reason": "--warn-if bad.y > 0.25",
                              "time_s": pytest.approx(0.3, abs=1e-12)}]
    assert s["steps"] == 10 and s["stop_reason"] == "stop time 1 s reached"
    check_rows_until(data, 11)


def test_fail_if_stops_with_exit_status_3(fmus, tmp_path):
    r, s, data, _ = finished(system(tmp_path, fmus), tmp_path, "--fail-if", "bad.y >= 0.5")
    assert r.returncode == 3
    assert s["stop_reason"] == "--fail-if bad.y >= 0.5" and s["stop_kind"] == "failure" and s["steps"] == 5
    assert s["time_to_threshold_s"] is None
    check_rows_until(data, 6)


def test_condition_that_cannot_be_evaluated(fmus, tmp_path):
    r, s, data, _ = finished(system(tmp_path, fmus), tmp_path, "--until", "bad.y / (bad.y - bad.y) > 1")
    assert r.returncode == 2
    assert one_error_line(r) == ("error: stop condition 'bad.y / (bad.y - bad.y) > 1': ZeroDivisionError: "
                                 "float division by zero at t = 0.1 s")
    assert s["stop_reason"].startswith("error: stop condition") and s["steps"] == 1


@pytest.fixture(scope="module")
def osc_fmus(tmp_path_factory):
    return build_fixture_fmus(tmp_path_factory.mktemp("osc_fmus"))


def test_case_annotation_warning_kind(osc_fmus, tmp_path):
    """The oscillator's failure condition (energy > 100 J) turned into a warning that holds at once."""
    folder = make_case("oscillator", tmp_path, osc_fmus, edits={"SystemStructure.ssd": [
        ('kind="failure" expr="osc.energy &gt; 100"', 'kind="warning" expr="osc.energy &gt; 0.1"')]})
    r = run(folder, "--quiet", "--no-plots", "--output-dir", tmp_path / "out")
    assert r.returncode == 0, r.stderr
    assert r.stderr.strip() == "warning: t = 0.01 s: oscillator energy above 100 J"
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["steps"] == 200 and s["warnings"][0]["time_s"] == pytest.approx(0.01, abs=1e-12)


@pytest.mark.parametrize("old, new, expected", [
    ('kind="failure"', 'kind="fatal"', "kind must be one of goal, failure, warning, got 'fatal'"),
    ('expr="osc.energy &gt; 100"', 'exp="osc.energy &gt; 100"', "eb:StopCondition without an expr attribute"),
    ('<eb:Output interval="0.05"/>', '<eb:Output interval="often"/>',
     "eb:Output interval must be a number of seconds, got 'often'"),
    ('expr="osc.energy &gt; 100"', 'expr="osc.energy &gt;"', "syntax error"),
])
def test_bad_case_annotation_gives_one_line(osc_fmus, tmp_path, old, new, expected):
    folder = make_case("oscillator", tmp_path, osc_fmus, edits={"SystemStructure.ssd": [(old, new)]})
    r = run(folder, "--quiet", "--no-plots", "--output-dir", tmp_path / "out")
    assert r.returncode == 2 and expected in one_error_line(r)


# ------------------------------------------------------------------------------ the real cases
CASES = ("ariane4", "ariane4_paper", "ariane5", "ariane5_paper", "sphere2d")


@pytest.mark.parametrize("case", CASES)
def test_every_case_has_the_safety_conditions(case):
    from lxml import etree
    doc = etree.parse(str(REPO / "ssp" / case / "SystemStructure.ssd"))
    conds = {(c.get("kind"), c.get("expr")) for c in doc.iter("{https://eddybrake.org/SSP/RunAnnotations}StopCondition")}
    assert ("failure", "controller.distance_m < 3") in conds
    assert ("failure", "abs(controller.eps_r) > 0.5") in conds
    assert ("failure", "controller.pointing_angle_deg > 30") in conds
    assert ("warning", "controller.pointing_angle_deg > 10") in conds
    for c, q in (("target", "q_TN"), ("chaser", "q_CN")):
        assert ("warning", f"abs({' + '.join(f'{c}.{q}_{k} ** 2' for k in 'wxyz')} - 1) > 1e-9") in conds


@pytest.mark.skipif(not (REPO / "ssp" / "ariane4.ssp").is_file(), reason="make ssp not run")
def test_ariane4_closer_than_3_m_stops_on_the_minimum_distance_condition(tmp_path):
    """Desired distance 2.5 m and no |eps_r| bound: the chaser closes in from 10 m and the run must
    stop at the first step where the distance is below 3 m (rows every step)."""
    folder = tmp_path / "ariane4"
    with zipfile.ZipFile(REPO / "ssp" / "ariane4.ssp") as zf:
        zf.extractall(folder)
    ssv = folder / "resources" / "controller.ssv"
    old = '<ssv:Parameter name="desired_distance_m"><ssv:Real value="10.0"'
    assert old in ssv.read_text()
    ssv.write_text(ssv.read_text().replace(old, old.replace("10.0", "2.5")))
    ssd = folder / "SystemStructure.ssd"
    lines = [x for x in ssd.read_text().splitlines(keepends=True) if "controller.eps_r) &gt; 0.5" not in x]
    ssd.write_text("".join(lines))
    r, s, data, _ = finished(folder, tmp_path, "--output-interval", 1, "--stop-time", 1000)
    assert r.returncode == 3, r.stderr
    assert s["stop_reason"].startswith("bodies closer than 3 m") and s["stop_kind"] == "failure"
    d = data["controller.distance_m"]
    assert d[-1] < 3.0 and np.all(d[:-1] >= 3.0) and d[0] == pytest.approx(10.0, abs=0.01)
    assert s["distance_final_m"] == d[-1] and data["time"][-1] == s["stop_condition_time_s"]


@pytest.mark.skipif(not (REPO / "ssp" / "ariane4.ssp").is_file(), reason="make ssp not run")
def test_a_normal_ariane4_run_raises_no_warning(tmp_path):
    r, s, _, _ = finished(REPO / "ssp" / "ariane4.ssp", tmp_path, "--stop-time", 500)
    assert r.returncode == 0 and r.stderr == "" and s["warnings"] == []


def test_first_true_agrees_with_the_conditions_one_by_one():
    """FirstTrue (one compiled chain reading buffers) against each Condition on a dict, on random
    values (numpy rng 12345), including an evaluation error."""
    from orchestrator.conditions import Condition, ConditionError, FirstTrue
    exprs = ["a.x > 0.5", "abs(a.x - b.y) < 0.1 and not b.z > 0", "sqrt(abs(a.x)) + b.y ** 2 >= 1",
             "min(a.x, b.y) < -0.8 or max(b.z, 0) > 0.9", "-1 < a.x * b.z < -0.5"]
    conds = [Condition(e) for e in exprs]
    buf_a, buf_b = [0.0], [0.0, 0.0, 0.0]
    sources = {"a.x": (buf_a, 0), "b.y": (buf_b, 1), "b.z": (buf_b, 2)}
    first = FirstTrue(conds, sources)
    rng = np.random.default_rng(12345)
    seen = set()
    for x, y, z in rng.uniform(-1, 1, size=(2000, 3)):
        buf_a[0], buf_b[1], buf_b[2] = x, y, z
        env = {"a.x": x, "b.y": y, "b.z": z}
        expected = next((i for i, c in enumerate(conds) if c(env)), -1)
        assert first() == expected
        seen.add(expected)
    assert seen == {-1, 0, 1, 2, 3, 4}
    broken = FirstTrue([Condition("a.x > 2"), Condition("a.x / b.y > 1")], sources)
    buf_a[0], buf_b[1] = 1.0, 0.0
    with pytest.raises(ConditionError, match=r"stop condition 'a.x / b.y > 1': ZeroDivisionError"):
        broken()
