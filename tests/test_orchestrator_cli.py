"""The CLI ``python orchestrator/run.py SSP ...`` run as a user runs it (a subprocess).

Systems: the fixture folders ``tests/fixtures/ssp_gain_chain`` and ``ssp_oscillator`` with small
FMUs built here (tests/fixtures/orch_*.py, example_oscillator.py).  Truths: the source FMU's
signals are known functions of time (``src.ramp = 1 m/s * t``, ``src.force = 2 N sin(3 rad/s
t)``), so recorded times, stop steps of ``--until`` and recorded values are checked against
numpy evaluations of them; the gain chain's analytic values; the FMUs' own modelDescription.xml
for the recorded columns; fmpy.util.read_csv for the file format.  Every bad input must give a
non-zero exit code and exactly one line on stderr, ``error: <file>: <element>: <problem>``,
never a traceback.
"""
from __future__ import annotations

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.util import read_csv

from tests.fixtures.ssp_cases import RUN_PY, build_fixture_fmus, make_case

SSD = "SystemStructure.ssd"
AMPLITUDE, OMEGA, RATE = 2.0, 3.0, 1.0       # tests/fixtures/ssp_oscillator/resources/src.ssv


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    return build_fixture_fmus(tmp_path_factory.mktemp("orch_cli_fmus"))


def run(*args, cwd=None, timeout=60):
    return subprocess.run([sys.executable, str(RUN_PY), *map(str, args)], capture_output=True,
                          text=True, cwd=cwd, timeout=timeout)


def summary_of(out):
    return json.loads((out / "summary.json").read_text())


def header_of(out):
    return (out / "results.csv").read_text().splitlines()[0].split(",")


def test_help():
    r = run("--help")
    assert r.returncode == 0 and r.stderr == ""
    for option in ("--stop-time", "--step", "--until", "--algorithm", "gauss-seidel", "jacobi",
                   "--output-interval", "--output-dir", "--allow-unknown-parameters"):
        assert option in r.stdout


def test_run_writes_results_summary_plots_and_a_progress_bar(fmus, tmp_path):
    folder = make_case("oscillator", tmp_path, fmus)
    out = tmp_path / "out"
    r = run(folder, "--output-dir", out)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("stop time 2 s reached; 200 steps, 2 s simulated")
    assert "200/200" in r.stderr and "Traceback" not in r.stderr          # the tqdm bar
    # results.csv: time first, then component.variable for every Real output of every FMU
    header = header_of(out)
    expected = {f"{comp}.{v.name}" for comp, fmu in (("src", "OrchSource.fmu"), ("osc", "ExampleOscillator.fmu"))
                for v in read_model_description(str(folder / "resources" / fmu)).modelVariables
                if v.causality == "output" and v.type == "Real"}
    assert header[0] == "time" and len(header) == len(set(header)) and set(header[1:]) == expected
    data = read_csv(out / "results.csv")                  # FMPy reads it
    assert list(data.dtype.names) == header
    t = data["time"]
    np.testing.assert_allclose(t, 0.05 * np.arange(41), rtol=0, atol=1e-12)   # the case's eb:Output interval
    np.testing.assert_allclose(data["src.ramp"], RATE * t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(data["src.force"], AMPLITUDE * np.sin(OMEGA * t), rtol=0, atol=1e-12)
    s = summary_of(out)
    assert s["stop_reason"] == "stop time 2 s reached" and s["algorithm"] == "gauss-seidel"
    assert s["steps"] == 200 and s["sim_time_s"] == pytest.approx(2.0, rel=1e-12)
    assert s["wall_time_s"] > 0 and s["real_time_factor"] == pytest.approx(2.0 / s["wall_time_s"], rel=1e-9)
    # the case annotation's summary keys: values of the last step
    assert s["energy_final_J"] == data["osc.energy"][-1] and s["ramp_final_m"] == pytest.approx(2.0, rel=1e-12)
    pngs = sorted(out.glob("*.png"))
    assert pngs and all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in pngs)


def test_stop_time_step_and_output_interval(fmus, tmp_path):
    folder = make_case("oscillator", tmp_path, fmus)
    out = tmp_path / "out"
    r = run(folder, "--stop-time", 0.5, "--step", 0.05, "--output-interval", 0.1, "--quiet",
            "--no-plots", "--output-dir", out)
    assert r.returncode == 0, r.stderr
    data = read_csv(out / "results.csv")
    np.testing.assert_allclose(data["time"], 0.1 * np.arange(6), rtol=0, atol=1e-12)
    np.testing.assert_allclose(data["src.ramp"], RATE * data["time"], rtol=0, atol=1e-12)
    s = summary_of(out)
    assert (s["steps"], s["step_s"], s["stop_time_s"]) == (10, 0.05, 0.5)
    assert s["sim_time_s"] == pytest.approx(0.5, rel=1e-12)


def test_set_overrides_a_parameter_of_the_ssp(fmus, tmp_path):
    """--set src.rate=2.5 beats the SSV's 1 m/s: the ramp is 2.5 m/s * t (the known signal)."""
    folder = make_case("oscillator", tmp_path, fmus)
    out = tmp_path / "out"
    r = run(folder, "--stop-time", 0.5, "--step", 0.05, "--set", "src.rate=2.5", "--quiet", "--no-plots",
            "--output-dir", out)
    assert r.returncode == 0, r.stderr
    data = read_csv(out / "results.csv")
    np.testing.assert_allclose(data["src.ramp"], 2.5 * data["time"], rtol=0, atol=1e-12)


@pytest.mark.parametrize("assignment, message", [
    ("src.rate", "expected COMPONENT.VARIABLE=VALUE"),
    ("nosuch.rate=1", "no component 'nosuch'"),
    ("src.nosuch=1", "has no variable 'nosuch'"),
    ("src.rate=fast", "value must be a number"),
    ("src.ramp=1", "cannot be set (causality output"),
])
def test_bad_set_gives_one_line(fmus, tmp_path, assignment, message):
    r = run(make_case("oscillator", tmp_path, fmus), "--set", assignment, "--quiet", "--no-plots",
            "--output-dir", tmp_path / "out")
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: --set {assignment}: ") and message in lines[0], r.stderr


def test_default_output_interval_is_every_step(fmus, tmp_path):
    """No eb:Output annotation and no --output-interval: one row per step (gain chain)."""
    out = tmp_path / "out"
    r = run(make_case("gain_chain", tmp_path, fmus), "--quiet", "--no-plots", "--output-dir", out)
    assert r.returncode == 0, r.stderr
    data = read_csv(out / "results.csv")
    np.testing.assert_allclose(data["time"], 0.1 * np.arange(11), rtol=0, atol=1e-12)
    np.testing.assert_allclose(data["g3.y"], 1.0 * (0.5 * (10.0 * (2.0 * 3000.0 / 1000.0) + 1.0) * 1000.0) + 1.0,
                               rtol=1e-12)


@pytest.mark.parametrize("expr", ["src.ramp >= 0.35", "src.ramp > 0.25 and src.force < 0"])
def test_until_stops_at_the_first_step_where_it_holds(fmus, tmp_path, expr):
    h = 0.1
    k = np.arange(1, 101)
    t = k * h
    holds = (RATE * t >= 0.35) if "0.35" in expr else ((RATE * t > 0.25) & (AMPLITUDE * np.sin(OMEGA * t) < 0))
    k_stop = int(k[np.argmax(holds)])                      # 4 (t = 0.4 s); 11 (t = 1.1 s > pi/3)
    out = tmp_path / "out"
    r = run(make_case("oscillator", tmp_path, fmus), "--step", h, "--until", expr, "--output-interval", 0.3,
            "--quiet", "--no-plots", "--output-dir", out)
    assert r.returncode == 0, r.stderr
    s = summary_of(out)
    assert s["stop_reason"] == f"--until {expr}" and s["steps"] == k_stop
    assert s["sim_time_s"] == pytest.approx(k_stop * h, rel=1e-12)
    assert s["time_to_threshold_s"] == pytest.approx(k_stop * h, rel=1e-12)
    data = read_csv(out / "results.csv")
    assert data["time"][-1] == pytest.approx(k_stop * h, rel=1e-12)   # the stop row is written
    assert np.all(np.diff(data["time"]) > 0)


def test_case_failure_condition_gives_exit_code_3_unless_switched_off(fmus, tmp_path):
    """The annotation's failure condition (edited to hold at the first step: the initial energy
    is 1/2 k r0^2 + 1/2 m v0^2 = 0.1275 J) ends the run with its reason and exit code 3."""
    folder = make_case("oscillator", tmp_path, fmus, edits={SSD: [("osc.energy &gt; 100", "osc.energy &gt; 0.1")]})
    out = tmp_path / "out"
    r = run(folder, "--quiet", "--no-plots", "--output-dir", out)
    assert r.returncode == 3
    s = summary_of(out)
    assert s["stop_reason"] == "oscillator energy above 100 J" and s["steps"] == 1
    assert s["time_to_threshold_s"] is None            # a failure is not a goal
    r = run(folder, "--quiet", "--no-plots", "--no-case-conditions", "--output-dir", out)
    assert r.returncode == 0 and summary_of(out)["steps"] == 200


def test_jacobi_option(fmus, tmp_path):
    folder = make_case("oscillator", tmp_path, fmus)
    results = {}
    for algorithm in ("gauss-seidel", "jacobi"):
        out = tmp_path / algorithm
        r = run(folder, "--algorithm", algorithm, "--quiet", "--no-plots", "--output-dir", out)
        assert r.returncode == 0, r.stderr
        assert summary_of(out)["algorithm"] == algorithm
        results[algorithm] = read_csv(out / "results.csv")
    # Jacobi hands the force over one step later (tests/test_orchestrator_ssp.py checks both
    # against fmpy.simulate_fmu); the source itself does not depend on the algorithm
    assert np.max(np.abs(results["jacobi"]["osc.r.x"] - results["gauss-seidel"]["osc.r.x"])) > 1e-5
    np.testing.assert_array_equal(results["jacobi"]["src.force"], results["gauss-seidel"]["src.force"])


def test_the_removed_parallel_option_is_ignored_with_a_one_line_note(fmus, tmp_path):
    """``--parallel`` (the worker-process mode, removed 2026-12-20): a script that still passes it
    runs as before, same results, with one note on stderr instead of an error."""
    folder = make_case("oscillator", tmp_path, fmus)
    outs = {}
    for extra in ((), ("--parallel", "on"), ("--parallel", "off")):
        out = outs[extra] = tmp_path / ("-".join(extra) or "plain")
        r = run(folder, *extra, "--quiet", "--no-plots", "--output-dir", out)
        assert r.returncode == 0, r.stderr
        if extra:
            lines = r.stderr.strip().splitlines()
            assert len(lines) == 1 and lines[0].startswith(f"note: --parallel {extra[1]} ignored: parallel "
                                                           "stepping was removed"), r.stderr
        else:
            assert r.stderr == ""
    for out in outs.values():
        assert (out / "results.csv").read_bytes() == (outs[()] / "results.csv").read_bytes()
        assert "worker_processes" not in summary_of(out)
    assert "--parallel" not in run("--help").stdout


def test_archive_and_folder_give_identical_results(fmus, tmp_path):
    from tools.pack_ssp import pack
    folder = make_case("oscillator", tmp_path, fmus)
    archive = pack(folder, folder / "resources", tmp_path / "oscillator.ssp")
    outs = []
    for source in (folder, archive, folder / SSD):
        out = tmp_path / f"out{len(outs)}"
        r = run(source, "--quiet", "--no-plots", "--output-interval", 0.01, "--output-dir", out)
        assert r.returncode == 0, r.stderr
        outs.append(out)
    csv = [(o / "results.csv").read_bytes() for o in outs]
    assert csv[0] == csv[1] == csv[2] and csv[0].count(b"\n") == 202
    keep = ("stop_reason", "steps", "sim_time_s", "energy_final_J")
    assert len({tuple(summary_of(o)[k] for k in keep) for o in outs}) == 1


@pytest.mark.parametrize("sig, reason", [(signal.SIGINT, "interrupted by the user"),
                                         (signal.SIGTERM, "interrupted by SIGTERM")])
def test_signal_stops_cleanly_with_results_and_summary(fmus, tmp_path, sig, reason):
    """Ctrl-C or SIGTERM (a batch system's kill): the step completes, the results are flushed,
    summary.json says why, and the exit status is 128 + the signal number, as a shell reports it
    (a sweep or a scheduler must not take the run for finished)."""
    folder = make_case("oscillator", tmp_path, fmus)
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, str(RUN_PY), str(folder), "--stop-time", "1e6", "--quiet",
                             "--no-plots", "--output-dir", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        csv = out / "results.csv"
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:          # rows on disk: the stepping loop is running
            if csv.is_file() and csv.read_bytes().count(b"\n") >= 3:
                break
            time.sleep(0.05)
        else:
            pytest.fail("no rows reached results.csv within 30 s")
        proc.send_signal(sig)
        stdout, stderr = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 128 + sig, stderr
    assert "Traceback" not in stderr and stdout.startswith(reason)
    s = summary_of(out)
    assert s["stop_reason"] == reason and 0 < s["steps"] < 10 ** 8
    assert s["stop_kind"] == "interrupted" and "signal" not in s
    text = csv.read_text()
    assert text.endswith("\n")                          # flushed, last row complete
    data = read_csv(csv)
    assert len(data) >= 3 and np.all(np.diff(data["time"]) > 0)
    assert data["time"][-1] <= s["sim_time_s"] + 1e-9
    np.testing.assert_allclose(data["src.ramp"], RATE * data["time"], rtol=0, atol=1e-9)


def test_allow_unknown_parameters(fmus, tmp_path):
    folder = make_case("gain_chain", tmp_path, fmus, edits={"resources/g1.ssv": [('name="gain"', 'name="gian"')]})
    out = tmp_path / "out"
    assert run(folder, "--quiet", "--no-plots", "--output-dir", out).returncode == 2
    r = run(folder, "--allow-unknown-parameters", "--quiet", "--no-plots", "--output-dir", out)
    assert r.returncode == 0, r.stderr
    np.testing.assert_allclose(read_csv(out / "results.csv")["g1.y"], 3000.0, rtol=1e-12)   # gain 1 (start)


def test_fmu_error_during_the_run_keeps_rows_and_summary(fmus, tmp_path):
    """A force of 1e308 N makes the oscillator's energy overflow in the first step."""
    folder = make_case("oscillator", tmp_path, fmus, edits={"resources/src.ssv": [('value="2.0"', 'value="1e308"')]})
    out = tmp_path / "out"
    r = run(folder, "--quiet", "--no-plots", "--output-dir", out)
    assert r.returncode == 1
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: FMU 'osc': output ") and "became inf at t = 0.01 s" in lines[0]
    s = summary_of(out)
    assert s["stop_reason"].startswith("error: FMU 'osc'") and s["steps"] == 0
    assert len(read_csv(out / "results.csv")) == 1       # the initial row


# ------------------------------------------------------------------------ bad input: one line
GAIN_Y = '<ssd:Connector name="y" kind="output"><ssc:Real unit="m"/></ssd:Connector>'
BAD = {
    # name: (case, edits, FMUs left out, extra args, substrings of the one stderr line)
    "missing FMU": ("gain_chain", {}, ("OrchGainKm.fmu",), [],
                    [SSD, "Component 'g2': FMU 'resources/OrchGainKm.fmu' not found"]),
    "broken FMU": ("gain_chain", {}, (), [],                        # the file is overwritten below
                   ["resources/OrchGain.fmu: cannot read modelDescription.xml"]),
    "unknown component": ("gain_chain", {SSD: [('endElement="g2"', 'endElement="g9"')]}, (), [],
                          [SSD, "Connection g1.y -> g9.u: unknown component 'g9'"]),
    "unknown connector in a connection": (
        "gain_chain", {SSD: [('endElement="g2" endConnector="u"', 'endElement="g2" endConnector="uu"')]}, (), [],
        [SSD, "Connection g1.y -> g2.uu: component 'g2' has no connector 'uu'"]),
    "connector the FMU lacks": (
        "gain_chain", {SSD: [(GAIN_Y, GAIN_Y + GAIN_Y.replace('"y"', '"z"'))]}, (), [],
        [SSD, "Component 'g1' Connector 'z': the FMU 'resources/OrchGain.fmu' has no variable of that name"]),
    "type mismatch SSD vs FMU": (
        "gain_chain", {SSD: [('<ssd:Connector name="u" kind="input"><ssc:Real unit="m"/>',
                              '<ssd:Connector name="u" kind="input"><ssc:Integer/>')]}, (), [],
        [SSD, "Component 'g1' Connector 'u': type mismatch: SSD says Integer, FMU says Real"]),
    "type mismatch in a connection": (
        "gain_chain", {SSD: [('<ssd:Connector name="u" kind="input"><ssc:Real unit="km"/>',
                              '<ssd:Connector name="u" kind="input"><ssc:Integer/>')]}, (), [],
        [SSD, "Connection g1.y -> g2.u: type mismatch: Real -> Integer"]),
    "unit mismatch in a connection": (
        "gain_chain", {SSD: [('<ssd:Connector name="y" kind="output"><ssc:Real unit="km"/>',
                              '<ssd:Connector name="y" kind="output"><ssc:Real unit="s"/>'),
                             ("<ssd:Units>", '<ssd:Units><ssc:Unit name="s"><ssc:BaseUnit s="1"/></ssc:Unit>')]},
        (), [], [SSD, "Connection g2.y -> g3.u: unit mismatch: 's' cannot be converted to 'm'"]),
    "unit mismatch SSD vs FMU": (
        "gain_chain", {SSD: [('<ssd:Connector name="u" kind="input"><ssc:Real unit="km"/>',
                              '<ssd:Connector name="u" kind="input"><ssc:Real unit="m"/>')]}, (), [],
        [SSD, "Component 'g2' Connector 'u': unit mismatch: SSD says 'm', the FMU variable is in 'km'"]),
    "undefined unit": (
        "gain_chain", {SSD: [('<ssc:Real unit="km"/>', '<ssc:Real unit="mile"/>')]}, (), [],
        [SSD, "Component 'g2' Connector 'u': unit 'mile' is not defined in ssd:Units"]),
    "connection ending at an output": (
        "gain_chain", {SSD: [('endElement="g3" endConnector="u"', 'endElement="g3" endConnector="y"')]}, (), [],
        [SSD, "Connection g2.y -> g3.y: end connector is of kind 'output', expected an input"]),
    "input connected twice": (
        "gain_chain", {SSD: [('endElement="g3" endConnector="u"/>', 'endElement="g3" endConnector="u"/>'
                              '<ssd:Connection startElement="g1" startConnector="y" endElement="g3" endConnector="u"/>')]},
        (), [], [SSD, "Connection g1.y -> g3.u: input 'g3.u' is already connected from g2.y"]),
    "Integer connection": (
        "gain_chain", {SSD: [(GAIN_Y, GAIN_Y.replace('<ssc:Real unit="m"/>', "<ssc:Integer/>")),
                             ('<ssd:Connector name="u" kind="input"><ssc:Real unit="km"/>',
                              '<ssd:Connector name="u" kind="input"><ssc:Integer/>')]}, (), [],
        [SSD, "Connection g1.y -> g2.u: only Real connections are supported, this one is Integer"]),
    "connection into an FMU output": (
        "oscillator", {SSD: [('startConnector="force" endElement="osc" endConnector="F.y"',
                              'startConnector="ramp" endElement="osc" endConnector="r.y"'),
                             ('<ssd:Connector name="r.y" kind="output">', '<ssd:Connector name="r.y" kind="input">')]},
        (), [], [SSD, "Component 'osc' Connector 'r.y': ends a connection, but the FMU variable has causality 'output'"]),
    "unknown parameter": ("gain_chain", {"resources/g1.ssv": [('name="gain"', 'name="gian"')]}, (), [],
                          ["g1.ssv: Parameter 'gian': component 'g1' (FMU 'resources/OrchGain.fmu') has no variable 'gian'"]),
    "parameter type mismatch": (
        "gain_chain", {"resources/g1.ssv": [('<ssv:Real value="2.0" unit="1"/>', '<ssv:Integer value="2"/>')]}, (), [],
        ["g1.ssv: Parameter 'gain': type mismatch: parameter set says Integer, FMU variable 'gain' is Real"]),
    "parameter on an output": (
        "gain_chain", {"resources/g1.ssv": [('name="gain"', 'name="y"')]}, (), [],
        ["g1.ssv: Parameter 'y': FMU variable 'y' of 'g1' cannot be set (causality output"]),
    "missing parameter set": (
        "gain_chain", {SSD: [("resources/g1.ssv", "resources/g0.ssv")]}, (), [],
        [SSD, "'g1' ParameterBinding: parameter set 'resources/g0.ssv' not found"]),
    "malformed SSD": ("gain_chain", {SSD: [("</ssd:SystemStructureDescription>", "</ssd:SystemStructure>")]}, (), [],
                      [SSD + ":", ": malformed XML: Opening and ending tag mismatch"]),
    "malformed SSV": ("gain_chain", {"resources/g1.ssv": [("</ssv:Parameters>", "</ssv:Parameter>")]}, (), [],
                      ["g1.ssv:8: malformed XML: Opening and ending tag mismatch"]),
    "schema violation in the SSD": (
        "gain_chain", {SSD: [(' endElement="g3" endConnector="u"', ' endElement="g3"')]}, (), [],
        [SSD + ":", "schema violation: Element 'ssd:Connection': The attribute 'endConnector' is required but missing."]),
    "schema violation in an SSV": (
        "gain_chain", {"resources/g1.ssv": [('value="2.0"', 'value="two"')]}, (), [],
        ["g1.ssv:5: schema violation: Element 'ssv:Real', attribute 'value': 'two' is not a valid value"]),
    "step 0": ("gain_chain", {}, (), ["--step", "0"], ["step must be > 0 s, got 0"]),
    "negative step": ("gain_chain", {}, (), ["--step", "-0.1"], ["step must be > 0 s, got -0.1"]),
    "step nan": ("gain_chain", {}, (), ["--step", "nan"], ["step must be > 0 s, got nan"]),
    "step 0 in the SSD": (
        "gain_chain", {SSD: [('baseStepSize="0.1"', 'baseStepSize="0"')]}, (), [],
        [SSD, "DefaultExperiment: osp:FixedStepAlgorithm baseStepSize must be > 0 s, got 0.0"]),
    "no step at all": (
        "gain_chain", {SSD: [('<osp:FixedStepAlgorithm baseStepSize="0.1"/>', "")]}, (), [],
        ["gain_chain: no step size: give --step or an osp:FixedStepAlgorithm baseStepSize"]),
    "stop time at the start": ("gain_chain", {}, (), ["--stop-time", "0"],
                               ["--stop-time must be > the start time 0.0 s, got 0.0"]),
    "output interval 0": ("gain_chain", {}, (), ["--output-interval", "0"],
                          ["--output-interval must be > 0 s, got 0.0"]),
    "--until syntax": ("gain_chain", {}, (), ["--until", "g3.y >"],
                       ["stop condition 'g3.y >': syntax error"]),
    "--until code": ("gain_chain", {}, (), ["--until", "__import__('os').getcwd()"],
                     ["stop condition '__import__('os').getcwd()': ", "is not allowed"]),
    "--until unknown variable": ("gain_chain", {}, (), ["--until", "g3.nope > 1"], ["unknown variable 'g3.nope'"]),
    "FMU rejects a parameter": (
        "oscillator", {"resources/osc.ssv": [('value="1.5"', 'value="-1.5"')]}, (), [],
        ["FMU 'osc': fmi2ExitInitializationMode at t = 0 s returned error",
         "parameter mass must be > 0 kg, got -1.5"]),
}


@pytest.mark.parametrize("name", list(BAD))
def test_bad_input_gives_one_line_and_a_nonzero_exit(fmus, tmp_path, name):
    case, edits, omit, args, expected = BAD[name]
    folder = make_case(case, tmp_path, fmus, edits=edits, omit_fmus=omit)
    if name == "broken FMU":
        (folder / "resources" / "OrchGain.fmu").write_bytes(b"not a zip file")
    r = run(folder, "--quiet", "--no-plots", "--output-dir", tmp_path / "out", *args)
    assert r.returncode != 0
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    line = lines[0]
    assert line.startswith("error: ") and "Traceback" not in r.stderr
    for part in expected:
        part = part if not part.startswith(SSD) else str(folder / part)
        assert part in line, f"{part!r} not in {line!r}"


def test_missing_ssp_path(tmp_path):
    r = run(tmp_path / "nothing.ssp", "--quiet")
    assert r.returncode == 2
    assert r.stderr.strip() == f"error: {tmp_path / 'nothing.ssp'}: no such file or folder"


def test_bad_option_value_is_reported_by_argparse():
    r = run("x.ssp", "--step", "fast")
    assert r.returncode == 2 and "argument --step: invalid float value: 'fast'" in r.stderr
    assert "Traceback" not in r.stderr
