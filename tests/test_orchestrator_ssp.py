"""SSP loader (orchestrator/ssp.py) and master (orchestrator/master.py) on FMUs that are not ours.

The systems are the fixture folders ``tests/fixtures/ssp_*`` with small FMUs built here from
``tests/fixtures/orch_*.py`` and ``example_oscillator.py`` (none of them is a project FMU).
Truths:

* the gain chain: the analytic value of affine gains with an m -> km unit conversion followed
  by a LinearTransformation (SSP 1.0: unit conversion first, then ``factor * x + offset``);
* the driven oscillator: ``fmpy.simulate_fmu`` of the same oscillator FMU with the same
  parameters and the source's signal given as an input table.  The master must reproduce it to
  1e-12 (same RK4 inside the FMU, same inputs: only rounding of the time arithmetic differs).
  Gauss-Seidel steps the source first, so over ``[t_k, t_k+1]`` the oscillator holds the
  source's value at ``t_k+1``; Jacobi gives it the value at ``t_k``: one step of lag, which the
  test states explicitly and checks to matter (the two runs differ by far more than 1e-12);
* parameter precedence: the rules of the SSD schema's ``TParameterBindings`` documentation
  (later bindings in one ParameterBindings override earlier ones; system-level bindings
  override component-level ones; ``prefix`` is prepended to the names of the source);
* unit conversion: hand-derived factors and offsets (km, deg/s, degree Celsius/Fahrenheit).
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu

from orchestrator.master import Master
from orchestrator.ssp import SSPError, Unit, load, unit_conversion
from tests.fixtures.ssp_cases import build_fixture_fmus, make_case

H_OSC = 0.01         # oscillator case step [s] (its SSD)
N_OSC = 200          # steps to its stop time 2 s
AMPLITUDE, OMEGA = 2.0, 3.0                       # resources/src.ssv
OSC_START = {"mass": 1.5, "stiffness": 6.0, "damping": 0.3, "r0.x": 0.2, "v0.y": -0.1,
             "substeps": 4}                       # resources/osc.ssv
OSC_OUT = ["r.x", "r.y", "v.x", "v.y", "energy"]


@pytest.fixture(scope="module", autouse=True)
def _restore_sys_path():
    """pythonfmu prepends each instance's resources/ to sys.path; undo it for later test files."""
    saved = list(sys.path)
    yield
    sys.path[:] = saved


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    return build_fixture_fmus(tmp_path_factory.mktemp("orch_fmus"))


def simulate(structure, algorithm="gauss-seidel", steps=None, record=None):
    """Run the master in-process: (column names, array with time first, one row per step)."""
    master = Master(structure, step_size=structure.step_size, start_time=structure.start_time,
                    algorithm=algorithm, record=record)
    try:
        master.initialize(stop_time=structure.stop_time)
        n = steps if steps is not None else round((structure.stop_time - structure.start_time)
                                                  / structure.step_size)
        rows = [[master.time] + master.values()]
        for _ in range(n):
            master.do_step()
            rows.append([master.time] + master.values())
    finally:
        master.terminate()
    return ["time"] + list(master.record), np.array(rows)


def column(names, data, name):
    return data[:, names.index(name)]


# ------------------------------------------------------------------------ gain chain, units
G1_Y = 2.0 * 3000.0                   # g1: gain 2, u = 3000 m (g1.ssv)           [m]
G2_U = 10.0 * (G1_Y / 1000.0) + 1.0   # m -> km, then LinearTransformation 10 x + 1 [km]
G2_Y = 0.5 * G2_U                     # g2: gain 0.5 (inline)                     [km]
G3_Y = 1.0 * (G2_Y * 1000.0) + 1.0    # km -> m; g3: gain 1, bias 0.001 km = 1 m  [m]


def test_gain_chain_resolves_unit_conversion_and_linear_transformation(fmus, tmp_path):
    s = load(make_case("gain_chain", tmp_path, fmus))
    assert list(s.components) == ["g1", "g2", "g3"]
    c12, c23 = s.connections
    # value_end = factor * value_start + offset: (1/1000 then * 10), + 1; and * 1000
    assert (c12.start_element, c12.start_connector, c12.end_element, c12.end_connector) == ("g1", "y", "g2", "u")
    assert c12.factor == pytest.approx(10.0 / 1000.0, rel=1e-15) and c12.offset == 1.0
    assert c23.factor == pytest.approx(1000.0, rel=1e-15) and c23.offset == 0.0
    # the parameter given in km is converted to the FMU's m
    bias = s.components["g3"].parameters["bias"]
    assert bias.value == pytest.approx(1.0, rel=1e-12) and bias.unit == "m"
    assert s.step_size == 0.1 and s.stop_time == 1.0 and s.start_time == 0.0


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_gain_chain_matches_the_analytic_values(fmus, tmp_path, algorithm):
    names, data = simulate(load(make_case("gain_chain", tmp_path, fmus)), algorithm)
    assert names == ["time", "g1.y", "g2.y", "g3.y"]
    assert data.shape == (11, 4)
    np.testing.assert_allclose(data[:, 0], 0.1 * np.arange(11), rtol=0, atol=1e-12)
    # every row, t = 0 included: the gains have direct feedthrough and the master propagates
    # the connections in initialisation mode, so the chain is settled before the first step
    for name, truth in (("g1.y", G1_Y), ("g2.y", G2_Y), ("g3.y", G3_Y)):
        np.testing.assert_allclose(column(names, data, name), truth, rtol=1e-12)


def test_linear_transformation_is_applied_after_unit_conversion(fmus, tmp_path):
    """With the transformation in the start unit (the wrong order) g2.u would be 60.001 km."""
    s = load(make_case("gain_chain", tmp_path, fmus))
    wrong_g2_u = (10.0 * G1_Y + 1.0) / 1000.0
    c12 = s.connections[0]
    assert c12.factor * G1_Y + c12.offset == pytest.approx(G2_U, rel=1e-14)
    assert abs(G2_U - wrong_g2_u) > 0.5          # 61 km vs 60.001 km


def test_suppress_unit_conversion(fmus, tmp_path):
    folder = make_case("gain_chain", tmp_path, fmus, edits={"SystemStructure.ssd": [(
        'endElement="g3" endConnector="u"/>', 'endElement="g3" endConnector="u" suppressUnitConversion="true"/>')]})
    s = load(folder)
    assert (s.connections[1].factor, s.connections[1].offset) == (1.0, 0.0)
    names, data = simulate(s, steps=2)
    np.testing.assert_allclose(column(names, data, "g3.y")[-1], G2_Y + 1.0, rtol=1e-12)


def test_compiled_input_gather_matches_the_plan():
    """The master gathers a component's inputs with one generated list display per component
    (runs of one source's consecutive outputs as slices).  Truth: the plan read entry by entry,
    ``[lists[j][i] for j, i in plan]``, on random plans with runs, repeats, reversals and
    single entries, and the empty plan; the same float objects, not only equal values."""
    import random
    from orchestrator.master import compile_gather
    rng = random.Random(11)
    lists = [[float(100 * j + i) + 0.5 for i in range(30)] for j in range(4)]
    plans = [[], [(1, 4)], [(0, 0), (0, 1), (0, 2)], [(2, 5), (2, 4), (2, 3)], [(3, 0), (3, 0)]]
    for _ in range(200):
        plan = []
        while len(plan) < rng.randint(1, 40):
            j, i = rng.randrange(4), rng.randrange(30)
            plan += [(j, k) for k in range(i, min(30, i + rng.choice((1, 1, 2, 3, 6))))]
        plans.append(plan)
    for plan in plans:
        got = compile_gather(plan)(lists)
        want = [lists[j][i] for j, i in plan]
        assert got == want and all(a is b for a, b in zip(got, want)), compile_gather(plan).source
    assert compile_gather([(1, 6), (1, 7), (1, 8), (2, 0)]).source.endswith("[*L[1][6:9], L[2][0]]")


@pytest.mark.parametrize("frm, to, factor, offset", [
    ("km", "m", 1000.0, 0.0),
    ("m", "km", 1e-3, 0.0),
    ("deg/s", "rad/s", math.pi / 180.0, 0.0),
    ("degC", "K", 1.0, 273.15),
    ("degF", "degC", 5.0 / 9.0, -160.0 / 9.0),      # C = (F - 32) * 5 / 9
])
def test_unit_conversion_factors(frm, to, factor, offset):
    temp = (0, 0, 0, 0, 1, 0, 0, 0)
    units = {"m": Unit("m", (0, 1, 0, 0, 0, 0, 0, 0)),
             "km": Unit("km", (0, 1, 0, 0, 0, 0, 0, 0), 1000.0),
             "rad/s": Unit("rad/s", (0, 0, -1, 0, 0, 0, 0, 1)),
             "deg/s": Unit("deg/s", (0, 0, -1, 0, 0, 0, 0, 1), math.pi / 180.0),
             "K": Unit("K", temp), "degC": Unit("degC", temp, 1.0, 273.15),
             "degF": Unit("degF", temp, 5.0 / 9.0, 459.67 * 5.0 / 9.0)}
    f, o = unit_conversion(frm, to, units, "here")
    assert f == pytest.approx(factor, rel=1e-14)
    assert o == pytest.approx(offset, rel=1e-12, abs=1e-12)


def test_unit_conversion_rejects_mismatch_and_undefined_units():
    units = {"m": Unit("m", (0, 1, 0, 0, 0, 0, 0, 0)), "s": Unit("s", (0, 0, 1, 0, 0, 0, 0, 0))}
    with pytest.raises(SSPError, match=r"^here: unit mismatch: 'm' cannot be converted to 's'$"):
        unit_conversion("m", "s", units, "here")
    with pytest.raises(SSPError, match=r"^here: unit 'furlong' is not defined in ssd:Units$"):
        unit_conversion("furlong", "m", units, "here")
    assert unit_conversion("m", None, units, "here") == (1.0, 0.0)


# ------------------------------------------------------------------------ driven oscillator
def fmpy_oscillator(fmu, lead_steps):
    """fmpy.simulate_fmu of the oscillator alone; the input over [t_k, t_k+1] is the source's
    value at t_(k + lead_steps) (F.x = f, F.y = -0.5 f + 0.1, the SSD's connections; F.z = 0,
    the FMU's start value, unconnected)."""
    t = H_OSC * np.arange(N_OSC + 1)
    f = AMPLITUDE * np.sin(OMEGA * (t + lead_steps * H_OSC))
    signals = np.array(list(zip(t, f, -0.5 * f + 0.1, 0.0 * t)),
                       dtype=[("time", float), ("F.x", float), ("F.y", float), ("F.z", float)])
    result = simulate_fmu(str(fmu), start_time=0.0, stop_time=N_OSC * H_OSC, output_interval=H_OSC,
                          start_values=dict(OSC_START), input=signals, output=OSC_OUT)
    return result


@pytest.mark.parametrize("algorithm, lead_steps", [("gauss-seidel", 1), ("jacobi", 0)])
def test_oscillator_driven_by_source_matches_fmpy(fmus, tmp_path, algorithm, lead_steps):
    """Gauss-Seidel feeds the oscillator the source's value at the end of the step (lead 1),
    Jacobi the value at its start (lead 0): Jacobi lags one step behind Gauss-Seidel."""
    folder = make_case("oscillator", tmp_path, fmus)
    names, data = simulate(load(folder), algorithm)
    ref = fmpy_oscillator(folder / "resources" / "ExampleOscillator.fmu", lead_steps)
    assert len(ref) == N_OSC + 1 == len(data)
    np.testing.assert_allclose(data[:, 0], ref["time"], rtol=0, atol=1e-12)
    for var in OSC_OUT:
        np.testing.assert_allclose(column(names, data, f"osc.{var}"), ref[var], rtol=0, atol=1e-12,
                                   err_msg=f"osc.{var} ({algorithm})")
    # the bindings reached the FMU: r0.x, v0.y at t = 0; and the source's own output
    assert column(names, data, "osc.r.x")[0] == 0.2 and column(names, data, "osc.v.y")[0] == -0.1
    np.testing.assert_allclose(column(names, data, "src.force"),
                               AMPLITUDE * np.sin(OMEGA * data[:, 0]), rtol=0, atol=1e-12)
    # the other algorithm's input timing gives a clearly different answer (the test can tell)
    other = fmpy_oscillator(folder / "resources" / "ExampleOscillator.fmu", 1 - lead_steps)
    assert np.max(np.abs(column(names, data, "osc.r.x") - other["r.x"])) > 1e-5


def test_step_order_is_topological_not_ssd_order(fmus, tmp_path):
    """The oscillator listed first in the SSD still steps after its source (Gauss-Seidel)."""
    folder = make_case("oscillator", tmp_path, fmus)
    ssd = folder / "SystemStructure.ssd"
    text = ssd.read_text()
    start, mid = text.index('      <ssd:Component name="src"'), text.index('      <ssd:Component name="osc"')
    end = text.index("    </ssd:Elements>")
    ssd.write_text(text[:start] + text[mid:end] + text[start:mid] + text[end:])
    s = load(folder)
    assert list(s.components) == ["osc", "src"]
    master = Master(s, step_size=s.step_size)
    try:
        master.initialize(stop_time=s.stop_time)
        assert master.order == ["src", "osc"]
    finally:
        master.terminate()


# ------------------------------------------------------------------------ parameter precedence
def test_parameter_precedence(fmus, tmp_path):
    """See the comment at the top of tests/fixtures/ssp_precedence/SystemStructure.ssd."""
    s = load(make_case("precedence", tmp_path, fmus))
    g, h = s.components["g"].parameters, s.components["h"].parameters
    assert g["gain"].value == 3.0 and "inline ParameterSet" in g["gain"].origin     # later binding
    assert g["copies"].value == 7 and g["copies"].type == "Integer"                  # system level
    assert g["copies"].origin.startswith(str(s.root / "resources" / "system.ssv"))
    assert g["u"].value == 20.0 and "g_override.ssv" in g["u"].origin               # prefix "g."
    assert g["bias"].value == pytest.approx(6.0, rel=1e-12) and g["bias"].unit == "m"  # later system binding, km -> m
    assert h["gain"].value == 9.0 and set(h) == {"gain"}
    names, data = simulate(s, steps=2)
    np.testing.assert_allclose(column(names, data, "g.y"), 3.0 * 20.0 + 6.0, rtol=1e-12)


def test_prefix_is_prepended_to_the_names_of_the_source(fmus, tmp_path):
    """Without prefix="g." the bare names of g_override.ssv name no component: an error, or
    ignored (the standard's behaviour) with allow_unknown_parameters."""
    folder = make_case("precedence", tmp_path, fmus, edits={
        "SystemStructure.ssd": [(' prefix="g."', "")]})
    with pytest.raises(SSPError) as err:
        load(folder)
    text = str(err.value)
    assert "g_override.ssv: Parameter 'u'" in text
    assert "system-level parameter must be named 'component.variable'" in text and "got 'u'" in text
    s = load(folder, allow_unknown_parameters=True)
    g = s.components["g"].parameters
    assert (g["gain"].value, g["bias"].value, g["u"].value) == (3.0, 5.0, 10.0)


def test_component_level_prefix(fmus, tmp_path):
    """A component-level prefix also prepends: "r0." + "x" binds the oscillator's r0.x."""
    folder = make_case("oscillator", tmp_path, fmus, edits={
        "SystemStructure.ssd": [('<ssd:ParameterBinding source="resources/osc.ssv"/>',
                                 '<ssd:ParameterBinding source="resources/osc.ssv"/>'
                                 '<ssd:ParameterBinding source="resources/r0.ssv" prefix="r0."/>')]})
    (folder / "resources" / "r0.ssv").write_text(
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        '<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" '
        'version="1.0" name="r0"><ssv:Parameters>'
        '<ssv:Parameter name="x"><ssv:Real value="-0.3"/></ssv:Parameter>'
        '</ssv:Parameters></ssv:ParameterSet>\n')
    p = load(folder).components["osc"].parameters
    assert p["r0.x"].value == -0.3 and "r0.ssv" in p["r0.x"].origin and p["mass"].value == 1.5


def test_unknown_parameter_is_an_error_unless_allowed(fmus, tmp_path):
    folder = make_case("gain_chain", tmp_path, fmus, edits={
        "resources/g1.ssv": [('name="gain"', 'name="gian"')]})
    with pytest.raises(SSPError) as err:
        load(folder)
    assert str(err.value) == (f"{folder / 'resources' / 'g1.ssv'}: Parameter 'gian': component 'g1' "
                              "(FMU 'resources/OrchGain.fmu') has no variable 'gian'")
    s = load(folder, allow_unknown_parameters=True)
    assert set(s.components["g1"].parameters) == {"u"}
    names, data = simulate(s, steps=1)
    np.testing.assert_allclose(column(names, data, "g1.y"), 1.0 * 3000.0, rtol=1e-12)  # gain's start value 1


def test_same_name_twice_in_one_parameter_set_last_wins(fmus, tmp_path):
    folder = make_case("gain_chain", tmp_path, fmus, edits={"resources/g1.ssv": [(
        '<ssv:Parameter name="gain"><ssv:Real value="2.0" unit="1"/></ssv:Parameter>',
        '<ssv:Parameter name="gain"><ssv:Real value="2.0" unit="1"/></ssv:Parameter>'
        '<ssv:Parameter name="gain"><ssv:Real value="4.0" unit="1"/></ssv:Parameter>')]})
    assert load(folder).components["g1"].parameters["gain"].value == 4.0


def test_parameter_unit_falls_back_to_the_fmus_unit_definitions(fmus, tmp_path):
    """A mass in g (defined in the SSV) for the FMU's kg converts although neither the SSD nor
    the SSV defines kg (the FMU's UnitDefinitions do); an undefined unit is an error naming it."""
    grams = ('<ssv:Parameter name="mass"><ssv:Real value="1500.0" unit="g"/></ssv:Parameter>',
             '<ssv:Units><ssc:Unit name="g"><ssc:BaseUnit kg="1" factor="0.001"/></ssc:Unit></ssv:Units>')
    edits = {"resources/osc.ssv": [
        ('<ssv:Parameter name="mass"><ssv:Real value="1.5" unit="kg"/></ssv:Parameter>', grams[0]),
        ("</ssv:Parameters>", "</ssv:Parameters>" + grams[1])]}
    folder = make_case("oscillator", tmp_path, fmus, edits=edits)
    assert "kg" not in load(folder).units
    mass = load(folder).components["osc"].parameters["mass"]
    assert mass.value == pytest.approx(1.5, rel=1e-12) and mass.unit == "kg"
    folder = make_case("gain_chain", tmp_path / "b", fmus, edits={
        "resources/g3.ssv": [('unit="km"/>', 'unit="mile"/>')]})
    with pytest.raises(SSPError, match=r"g3\.ssv: Parameter 'bias': unit 'mile' is not defined"):
        load(folder)


# ------------------------------------------------------------------------ containers
def test_archive_folder_and_ssd_file_load_alike(fmus, tmp_path):
    from tools.pack_ssp import pack
    folder = make_case("oscillator", tmp_path, fmus)
    archive = pack(folder, folder / "resources", tmp_path / "oscillator.ssp")
    a = load(archive, extract_dir=tmp_path / "x")
    b = load(folder)
    c = load(folder / "SystemStructure.ssd")
    for other in (b, c):
        assert other.connections == a.connections and list(other.components) == list(a.components)
        assert ({n: {k: p.value for k, p in comp.parameters.items()} for n, comp in other.components.items()}
                == {n: {k: p.value for k, p in comp.parameters.items()} for n, comp in a.components.items()})
    assert a.root == tmp_path / "x" and (tmp_path / "x" / "resources" / "OrchSource.fmu").is_file()


def test_archive_member_escaping_the_folder_is_refused(tmp_path):
    import zipfile
    bad = tmp_path / "bad.ssp"
    with zipfile.ZipFile(bad, "w") as zf:
        zf.writestr("SystemStructure.ssd", "<x/>")
        zf.writestr("../evil.txt", "x")
    with pytest.raises(SSPError, match=r"archive member '\.\./evil\.txt' escapes the archive folder"):
        load(bad, extract_dir=tmp_path / "x")


@pytest.mark.parametrize("content, message", [
    (None, "no such file or folder"),
    (b"not a zip", "not an SSP archive (zip), an .ssd file or a folder"),
])
def test_bad_container(tmp_path, content, message):
    path = tmp_path / "case.ssp"
    if content is not None:
        path.write_bytes(content)
    with pytest.raises(SSPError) as err:
        load(path)
    assert str(err.value) == f"{path}: {message}"


# ------------------------------------------------- connections from parameters: set once, held
def test_parameter_sources_are_transferred_once_and_held(tmp_path):
    """Connections may start at parameters (variability fixed): in a copy of ssp/ariane4 whose
    chaser feeds its mass, inertia and coil radius to the controller and the target from its
    parameters (eight connections; the case itself connects outputs only).  The master
    transfers them during initialisation only (FMI 2.0: an input keeps its value until it is set
    again); after steps, every such input of the controller and the target still equals its
    source, read from the FMUs themselves, and the per-step transfers leave them out."""
    import zipfile
    ssp = Path(__file__).resolve().parents[1] / "ssp" / "ariane4.ssp"
    if not ssp.is_file():
        pytest.skip("ssp/ariane4.ssp not built (make ssp)")
    with zipfile.ZipFile(ssp) as z:
        z.extractall(tmp_path)
    ssd = tmp_path / "SystemStructure.ssd"
    text = ssd.read_text()
    pairs = [("mass_out_kg", "mass_kg", "kg"), ("coil_loop_radius_m", "coil_radius_m", "m")] + [
        (f"inertia_out_C_{c}", f"inertia_C_{c}", "kg.m2") for c in ("xx", "yy", "zz", "xy", "xz", "yz")]
    for out, param, unit in pairs:
        text = text.replace(f'startElement="chaser" startConnector="{out}"', f'startElement="chaser" startConnector="{param}"')
        text = text.replace(f'<ssd:Connector name="{out}" kind="output"><ssc:Real unit="{unit}"/></ssd:Connector>',
                            f'<ssd:Connector name="{param}" kind="parameter"><ssc:Real unit="{unit}"/></ssd:Connector>')
    ssd.write_text(text)
    s = load(tmp_path)
    master = Master(s, step_size=s.step_size, start_time=s.start_time)
    try:
        master.initialize(stop_time=s.stop_time)
        for _ in range(20):
            master.do_step()
        fixed = [c for c in s.connections
                 if master.slaves[c.start_element].vars[c.start_connector].variability == "fixed"]
        assert len(fixed) == 8
        for c in fixed:
            src, dst = master.slaves[c.start_element], master.slaves[c.end_element]
            value = src.fmu.getReal([src.vr(c.start_connector)])[0]
            assert dst.fmu.getReal([dst.vr(c.end_connector)])[0] == c.factor * value + c.offset
            assert dst.inputs.index(c.end_connector) >= dst.n_in_step
        ctrl = master.slaves["controller"]
        assert ctrl.n_in - ctrl.n_in_step == sum(c.end_element == "controller" for c in fixed)
    finally:
        master.terminate()
