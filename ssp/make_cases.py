#!/usr/bin/env python3
"""Write the SSP sources of the papers' case studies: ``ssp/<case>/SystemStructure.ssd`` and
``ssp/<case>/resources/<component>.ssv``.

    python ssp/make_cases.py [CASE ...] [--list]

The written files are the readable, hand-editable sources of each case (parameter values in the
FMUs' own units, with a comment giving the paper's number and its source).  Edit them directly to
change a mass, a characteristic time, the delay or the initial rate; re-run this script (after
editing ``CASES`` below) to change the geometry (orbit, distance, formation), since the initial
ECI states of both bodies are computed from it here.  ``tools/pack_ssp.py`` (``make ssp``) packs
each folder with the FMUs into ``ssp/<case>.ssp``.

The Ariane-4 case and the derivation of a coupled case's parameter values (initial states from
the geometry) live in ``src/fmu_common/cases.py``, imported here: the three FMUs take the
Ariane-4 values from there as their parameter start values, so an engine that ignores the .ssv
runs the Ariane-4 case (docs/fmu_interface.md).  Edit the Ariane-4 case there; its .ssv written
here and the FMUs' start values then change together (``make fmus ssp``).

The shape is one every engine we tried runs as it is (docs/interop.md): every connection goes
from an output to an input (libcosim and FMU Manipulation Toolbox connect nothing else), and
every parameter set of a case is named after the case (an engine that applies one set by name,
such as ecos, then applies the whole case).

Cases with ``system="target"`` (seed 001: ``envisat``, ``envisat_gg_*``, ``flat_satellite_gg``)
are systems of one component, the target FMU alone, with no connections and only
``resources/target.ssv``; their annotation has no stop condition and names target variables only.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from xml.sax.saxutils import escape

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "src"))

from eddybrake import energy, geomag, orbit  # noqa: E402
from eddybrake.vec import dcm_to_quat, mat_mul, mat_t_vec  # noqa: E402
# the coupled cases' parameter values and geometry, the Ariane-4 case itself and the connections of
# the three-component system: declared once in fmu_common.cases, whose Ariane-4 values are also the
# FMUs' start values (docs/fmu_interface.md) and whose connections orchestrator/monolithic.py reads
from fmu_common.cases import (AGORA, ARIANE4, COIL, DEG, LAWS, MU, chaser_attitude,  # noqa: E402,F401
                              chaser_behind, connections, coupled_parameters, quat4, target_state, vec3)
from fmu_common.cases import sensor_connections  # noqa: E402

# Failure conditions (run.py: the run stops, exit status 3) and warnings (reported once, the run
# goes on) of every case, in the org.eddybrake.run annotation; docs/ssp.md, docs/errors.md.
STOP_FAILURE = [
    ("controller.distance_m < 3", "bodies closer than 3 m (collision risk; the coil radius is 1.65 m)"),
    ("abs(controller.eps_r) > 0.5", "distance error |eps_r| > 0.5 (lost distance control)"),
    ("controller.pointing_angle_deg > 30", "pointing angle > 30 deg (lost pointing control)"),
]
STOP_WARNING = [
    ("controller.pointing_angle_deg > 10", "pointing angle > 10 deg (the failure bound is 30 deg)"),
] + [(f"abs({' + '.join(f'{c}.{q}_{k} ** 2' for k in 'wxyz')} - 1) > 1e-9",
      f"{c} attitude quaternion {q} not normalised (||q|^2 - 1| > 1e-9)")
     for c, q in (("target", "q_TN"), ("chaser", "q_CN"))]

CASES: dict[str, dict] = {
    "ariane4": ARIANE4,                 # fmu_common.cases: also the FMUs' start values
    "ariane4_paper": dict(
        title="Ariane-4 H10 with the paper's cosine pointing law and characteristic times (seed 000 sec. V.A)",
        base="ariane4", law="cosine", tau_m=(20.0, 2000.0, 700.0, 2.0, 1e-4),
        tau_note="the paper's optimised times, seed 000 sec. V.A",
        stop_time_s=3.0e6),
    "ariane5": dict(
        title="Ariane-5 EPS upper stage in GTO 250 x 35786 km (seed 000 sec. V.B), stable configuration",
        target=dict(mass_kg=3055.3, inertia=(11148.0, 8058.0, 6479.0), tensor=(1.73e5, 1.73e5, 1.73e5),
                    omega0_deg_s=(6.0, 4.0, 7.0), mu_eff=0.95),
        orbit=dict(kind="perigee_apogee", perigee_altitude_m=250e3, apogee_altitude_m=35786e3,
                   inclination_deg=6.0, note="inclination not given by the paper: 6 deg (a typical "
                   "Ariane-5 GTO from Kourou), RAAN = argument of perigee = 0, start at perigee"),
        distance_m=10.0, delay_s=2.0, chi_cm=0.01, d_th_m=1.65,
        law="vector", tau_m=(50.0, 30.0, 3000.0, 10.0, 6.0),
        tau_note="chosen by the sampled-data analysis of docs/cases.md (h = 1 s, delay 2 s): distance loop "
                 "spectral radius 0.983, pointing loop 0.868; tau_m1, tau_m3 as the paper",
        step_s=1.0, stop_time_s=2.0e7, output_interval_s=600.0,
        goal=("target.omega_norm_deg_s <= 6", "target |omega| <= 6 deg/s (seed 000 sec. V.B; 4 deg/s: --until)")),
    "ariane5_paper": dict(
        title="Ariane-5 EPS with the paper's cosine pointing law and characteristic times (seed 000 sec. V.B)",
        base="ariane5", law="cosine", tau_m=(50.0, 3000.0, 3000.0, 5.0, 1e-4),
        tau_note="the paper's optimised times, seed 000 sec. V.B"),
    "sphere2d": dict(
        title="2D example: aluminium spherical shell R = 2 m, e = 3 mm, 800 km circular equatorial orbit "
              "(seed 000 sec. IV.D; R = 2 m per SEED-NOTES fact 1)",
        target=dict(mass_kg=407.15, inertia=(1085.7, 1085.7, 1085.7),
                    tensor=(3.5187e6, 3.5187e6, 3.5187e6), omega0_deg_s=(0.0, 0.0, 10.0), mu_eff=0.95,
                    note="thin shell: m = 4 pi R^2 e rho = 407.15 kg (rho = 2700 kg/m3), I = 2/3 m R^2, "
                         "M = (2 pi / 3) sigma R^4 e = 3.5187e6 S m4 (x mu_eff 0.95 = 3.343e6, eq 69)"),
        orbit=dict(kind="circular", altitude_m=800e3, inclination_deg=0.0),
        distance_m=10.0, delay_s=0.0, chi_cm=0.0, d_th_m=1.65,
        law="linear2d", tau_m=(5.0, 1000.0, 500.0, 0.1, 0.1), tau_note="the paper's times, seed 000 sec. IV.D",
        coil_field_model=1, gravity_gradient_on=0,
        step_s=0.01, stop_time_s=3600.0, output_interval_s=1.0,
        goal=None),
}

# --- the target alone (seed 001): Envisat in the Earth's gravity gradient and magnetic field ----
# One-component systems (system="target"): no chaser, no controller, no connections.  Attitude:
# the 1-3-2 angles (yaw, pitch, roll) of seed 001 eq (1) relative to the orbital frame O
# (eddybrake.energy, docs/physics/energy.md reading 1); initial rates "in the inertial reference
# frame" read as the components of omega_TN in O (omega_frame "O", energy.md reading 4) or in the
# body axes (omega_frame "T").
ENVISAT = dict(mass_kg=7827.9, inertia=(129180.25, 124801.21, 16979.74), tensor=(1.059e6, 1.059e6, 0.9315e6),
               mu_eff=1.0,
               note="Envisat: mass 7827.9 kg (seed 001 sec. 4.4), principal inertia eq (43), magnetic tensor "
                    "eq (58) of the bar-grid model (src/eddybrake/tensor_fem.py); mu_eff = 1: eq (58) is "
                    "already the effective tensor of the connected metal (seed 001 uses no efficiency factor)")
ENVISAT_ORBIT = dict(kind="circular", altitude_m=770e3, inclination_deg=98.4, ltan_h=22.0,
                     note="770 km, 98.4 deg (seed 001 sec. 4.4); RAAN from Envisat's 10:00 descending node "
                          "(22:00 ascending) and the Sun at the epoch, start at the ascending node (the paper "
                          "gives neither); no J2, so the node stays fixed in ECI (sun-synchronous drift 0.99 "
                          "deg/day not modelled)")
EPOCH_2013 = (2013, 9, 25)
SINGLE: dict[str, dict] = {
    "envisat": dict(
        title="Envisat alone, 770 km, 98.4 deg, from 2013-09-25 for 20 days: gravity gradient and eddy currents "
              "in the IGRF (seed 001 sec. 4.4)",
        target=dict(ENVISAT, euler132_deg=(90.0, 62.0, 0.0), omega0_deg_s=(1.2535, 0.0, 2.3575), omega_frame="O"),
        orbit=ENVISAT_ORBIT, epoch=EPOCH_2013, gravity_gradient_on=1, earth_field_model=2,
        step_s=1.0, stop_time_s=1728000.0, output_interval_s=60.0),
    "envisat_gg_case1": dict(
        title="Envisat, gravity gradient only, seed 001 sec. 3.4.1 case 1 (the paper's bounded example), rates "
              "read in the orbital frame",
        target=dict(ENVISAT, euler132_deg=(0.3, 1.0, 88.0), omega0_deg_s=(0.05, 0.05, 0.05), omega_frame="O"),
        orbit=ENVISAT_ORBIT, epoch=EPOCH_2013, gravity_gradient_on=1, earth_field_model=0,
        step_s=1.0, stop_time_s=20 * 6000.0, output_interval_s=10.0),
    "envisat_gg_case1_body": dict(
        title="Envisat, gravity gradient only, seed 001 sec. 3.4.1 case 1 with the rates read in the body axes "
              "(bounded; docs/physics/energy.md)",
        base="envisat_gg_case1",
        target=dict(ENVISAT, euler132_deg=(0.3, 1.0, 88.0), omega0_deg_s=(0.05, 0.05, 0.05), omega_frame="T")),
    "envisat_gg_case2": dict(
        title="Envisat, gravity gradient only, seed 001 sec. 3.4.1 case 2 (the paper's unbounded example)",
        base="envisat_gg_case1",
        target=dict(ENVISAT, euler132_deg=(0.3, 100.0, 88.0), omega0_deg_s=(1.0, 1.0, 1.0), omega_frame="O")),
    "envisat_gg_2013": dict(
        title="Envisat, gravity gradient only, the 2013 state of seed 001 sec. 3.4.1 (Figs 10-11, unbounded)",
        base="envisat_gg_case1",
        target=dict(ENVISAT, euler132_deg=(90.0, 62.0, 0.0), omega0_deg_s=(1.2535, 0.0, 2.3575), omega_frame="O")),
    "flat_satellite_gg": dict(
        title="Spin-stabilised (flat) satellite, thin disc diag(5000, 5000, 10000) kg m2, 760 km, gravity gradient "
              "only (seed 001 sec. 3.4.2, Figs 12-14; eq 45 prints diag(1000, 1000, 10000), which no body has)",
        target=dict(mass_kg=1000.0, inertia=(5000.0, 5000.0, 10000.0), tensor=(0.0, 0.0, 0.0), mu_eff=1.0,
                    euler132_deg=(0.1, 0.1, 0.1), omega0_deg_s=(0.5, 0.5, 0.5), omega_frame="O",
                    note="eq (45) prints diag(1000, 1000, 10000) kg m2, which violates I1 + I2 >= I3 (the FMU "
                         "refuses it): the thin disc I3 = I1 + I2 keeps the paper's I_max and its symmetry "
                         "I1 = I2 < I3 (equilibria on linear varieties); the mass (not given, irrelevant to the "
                         "attitude) 1000 kg; no tensor"),
        orbit=dict(kind="circular", altitude_m=760e3, inclination_deg=98.4,
                   note="760 km (seed 001 sec. 3.4.2); the inclination is not given and does not matter under "
                        "the gravity gradient alone: 98.4 deg, RAAN 0, start at the node"),
        epoch=EPOCH_2013, gravity_gradient_on=1, earth_field_model=0,
        step_s=1.0, stop_time_s=20 * 6000.0, output_interval_s=10.0),
}
CASES.update({k: dict(v, system="target") for k, v in SINGLE.items()})

# --- configuration perpendicular (seed 000 sec. IV.A.1, Fig. 3): docs/perpendicular.md -------------
# The Ariane-4 case with the coil axis perpendicular to the line of sight: body y of the chaser
# (= -radial at the start, chaser_attitude), held there by the vector law at theta_d = pi/2 (the coil
# pointed at guidance.desired_coil_axis: perpendicular to the line of sight, in the chaser's orbital
# plane); the pointing failure and warning bounds are on the angle from 90 deg.
CASES["ariane4_perp"] = dict(
    title="Ariane-4 H10 as ariane4 with the coil axis perpendicular to the line of sight (configuration "
          "perpendicular, seed 000 sec. IV.A.1)",
    base="ariane4", coil_axis_C=((0.0, 1.0, 0.0), "coil axis along body y: perpendicular to the line of sight "
                                 "(body x), along -radial at the start (configuration perpendicular)"),
    desired_angle_rad=(math.pi / 2, "theta_d = pi/2: configuration perpendicular (vector law toward the "
                                    "direction perpendicular to the line of sight in the orbital plane)"),
    stop_time_s=1.5e7,
    failure=[STOP_FAILURE[0], STOP_FAILURE[1],
             ("abs(controller.pointing_angle_deg - 90) > 30",
              "pointing angle more than 30 deg from 90 deg (lost pointing control)")],
    warning=[("abs(controller.pointing_angle_deg - 90) > 10",
              "pointing angle more than 10 deg from 90 deg (the failure bound is 30 deg)")] + STOP_WARNING[1:])

# --- the pose sensors of seed 000 Table 1 (issue 19 point 4): ariane4 with a fourth FMU ---------
# src/sensor_fmu between the bodies and the controller (fmu_common.cases.sensor_connections); all
# else as ariane4 (the controller's chi_cm = 0.01 of eqs 44-46 stays: it stands for the actuators
# too).  The presets and their readings of Table 1: eddybrake.sensors; docs/sensors.md.
SENSOR_CASES = {"avgs": "AVGS (NASA)", "dragoneye": "DragonEye 3D Flash LIDAR (ASC)",
                "tridar": "TriDAR (Neptec)", "vns": "VNS Flash LIDAR (Ball Aerospace)"}
CASES.update({f"ariane4_{k}": dict(base="ariane4", sensor=k,
                                   title=f"Ariane-4 H10 (as ariane4) sensed by the {v} pose sensor of seed 000 "
                                         f"Table 1 (src/sensor_fmu)")
              for k, v in SENSOR_CASES.items()})
SENSOR_FILE = {"sensor": "PoseSensor.fmu"}
SENSOR_RECORDED = {"sensor": [("valid", "1"), ("invalid_samples", "1"), ("samples", "1"), ("range_m", "m"),
                              ("off_boresight_deg", "deg")],
                   }
# (the controller's own flags measurement_held / held_samples are FMI Integers, which the master
# neither records nor evaluates: the warning reads the sensor's flag, which the controller receives)
SENSOR_WARNING = [("sensor.valid < 0.5",
                   "invalid pose measurement (target outside the sensor's field of view or range): the "
                   "controller holds its last command")]
SENSOR_SUMMARY = (("invalid_samples", "sensor.invalid_samples"), ("sensor_samples", "sensor.samples"))

def resolve(name: str) -> dict:
    case = dict(CASES[name])
    if "base" in case:
        base = resolve(case.pop("base"))
        base.update(case)
        case = base
    return case


# --- XML writers ------------------------------------------------------------------------------

UNITS = {  # name: (BaseUnit attributes)
    "1": {}, "m": {"m": 1}, "s": {"s": 1}, "kg": {"kg": 1}, "A": {"A": 1}, "rad": {"rad": 1},
    "deg": {"rad": 1, "factor": math.pi / 180.0}, "m/s": {"m": 1, "s": -1}, "rad/s": {"rad": 1, "s": -1},
    "deg/s": {"rad": 1, "s": -1, "factor": math.pi / 180.0}, "N": {"kg": 1, "m": 1, "s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2}, "kg.m2": {"kg": 1, "m": 2}, "Hz": {"s": -1}, "T": {"kg": 1, "s": -2, "A": -1},
    "J": {"kg": 1, "m": 2, "s": -2}, "m3/s2": {"m": 3, "s": -2}, "S.m4": {"kg": -1, "m": 2, "s": 3, "A": 2},
    "A.m2": {"A": 1, "m": 2},
}


def unit_xml(name: str, prefix: str) -> str:
    attrs = " ".join(f'{k}="{v!r}"' if isinstance(v, float) else f'{k}="{v}"' for k, v in UNITS[name].items())
    return f'<{prefix}:Unit name="{name}"><{prefix}:BaseUnit {attrs}/></{prefix}:Unit>'


# extra outputs that get a connector (recorded by other engines that only see connectors)
RECORDED = {
    "target": [("omega_norm_deg_s", "deg/s"), ("a_m", "m"), ("e", "1"), ("i_deg", "deg"), ("K_J", "J")],
    "chaser": [("omega_norm_deg_s", "deg/s"), ("a_m", "m"), ("e", "1"), ("i_deg", "deg")],
    "controller": [("eps_r", "1"), ("eps_theta", "1"), ("pointing_angle_deg", "deg"), ("distance_m", "m"),
                   ("dv_sum_m_s", "m/s"), ("dv_combined_m_s", "m/s"), ("omega_c_deg_s", "deg/s")]
                  + [(v, "N") for v in vec3("F1_N") + vec3("F2_N")],
}
# SSD element order = the Gauss-Seidel step order of our master where the connections form a
# cycle: the controller (sensing at t), then the target (coil pose at t), then the chaser (the
# target's reaction over the same step): docs/fmu_interface.md.
FMU_FILES = {"controller": "PdController.fmu", "target": "TargetBody.fmu", "chaser": "ChaserBody.fmu"}


def ssd(name: str, case: dict) -> str:
    sensor = bool(case.get("sensor"))          # the pose sensor first: it senses at t for the controller
    conns = sensor_connections() if sensor else connections()
    files = dict(SENSOR_FILE, **FMU_FILES) if sensor else FMU_FILES
    connectors: dict[str, dict[str, tuple[str, str]]] = {c: {} for c in files}
    for sc, sv, ec, ev, u in conns:
        connectors[sc][sv] = ("output", u)         # every connection: output -> input
        connectors[ec][ev] = ("input", u)
    for comp, items in list(RECORDED.items()) + (list(SENSOR_RECORDED.items()) if sensor else []):
        for v, u in items:
            connectors[comp].setdefault(v, ("output", u))
    used_units = sorted({u for c in connectors.values() for _, u in c.values()} | {"rad/s", "deg/s"})
    L = ['<?xml version="1.0" encoding="UTF-8"?>',
         f"<!-- {escape(case['title'])}",
         "     Generated by ssp/make_cases.py; hand-editable. Parameter values: resources/*.ssv. -->",
         '<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"',
         '    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"',
         '    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"',
         '    xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations"',
         '    xmlns:eb="https://eddybrake.org/SSP/RunAnnotations"',
         f'    name="{name}" version="1.0">',
         f'  <ssd:System name="{name}" description="{escape(case["title"], {chr(34): "&quot;"})}">',
         "    <ssd:Elements>"]
    for comp, fmu in files.items():
        L.append(f'      <ssd:Component name="{comp}" source="resources/{fmu}" type="application/x-fmu-sharedlibrary">')
        L.append("        <ssd:Connectors>")
        for v, (kind, u) in connectors[comp].items():
            L.append(f'          <ssd:Connector name="{v}" kind="{kind}"><ssc:Real unit="{u}"/></ssd:Connector>')
        L.append("        </ssd:Connectors>")
        L.append("        <ssd:ParameterBindings>")
        L.append(f'          <ssd:ParameterBinding source="resources/{comp}.ssv"/>')
        L.append("        </ssd:ParameterBindings>")
        L.append("      </ssd:Component>")
    L.append("    </ssd:Elements>")
    L.append("    <ssd:Connections>")
    for sc, sv, ec, ev, _ in conns:
        L.append(f'      <ssd:Connection startElement="{sc}" startConnector="{sv}" endElement="{ec}" endConnector="{ev}"/>')
    L.append("    </ssd:Connections>")
    L.append("  </ssd:System>")
    L.append("  <ssd:Units>")
    L += [f"    {unit_xml(u, 'ssc')}" for u in used_units]
    L.append("  </ssd:Units>")
    L.append(f'  <ssd:DefaultExperiment startTime="0.0" stopTime="{case["stop_time_s"]!r}">')
    L.append("    <ssd:Annotations>")
    L.append(f'      <ssc:Annotation type="com.opensimulationplatform"><osp:Algorithm>'
             f'<osp:FixedStepAlgorithm baseStepSize="{case["step_s"]!r}"/></osp:Algorithm></ssc:Annotation>')
    L.append('      <ssc:Annotation type="org.eddybrake.run">')
    L.append("        <eb:Run>")
    L.append(f'          <eb:Output interval="{case["output_interval_s"]!r}"/>')
    # the Gauss-Seidel order of the cycle controller -> bodies -> controller, named (docs/master.md)
    L.append(f'          <eb:StepOrder components="{",".join(files)}"/>')
    if case.get("goal"):
        expr, reason = case["goal"]
        L.append(f'          <eb:StopCondition kind="goal" expr="{escape(expr)}" reason="{escape(reason)}"/>')
    for kind, items in (("failure", case.get("failure", STOP_FAILURE)),
                        ("warning", case.get("warning", STOP_WARNING) + (SENSOR_WARNING if sensor else []))):
        for expr, reason in items:
            L.append(f'          <eb:StopCondition kind="{kind}" expr="{escape(expr, {">": "&gt;"})}" '
                     f'reason="{escape(reason, {">": "&gt;"})}"/>')
    for key, var in (("omega_target_final_deg_s", "target.omega_norm_deg_s"),
                     ("delta_v_m_s", "controller.dv_sum_m_s"), ("delta_v_combined_m_s", "controller.dv_combined_m_s"),
                     ("distance_final_m", "controller.distance_m")) + (SENSOR_SUMMARY if sensor else ()):
        L.append(f'          <eb:Summary key="{key}" variable="{var}"/>')
    L.append("        </eb:Run>")
    L.append("      </ssc:Annotation>")
    L.append("    </ssd:Annotations>")
    L.append("  </ssd:DefaultExperiment>")
    L.append("</ssd:SystemStructureDescription>")
    return "\n".join(L) + "\n"


def ssv(name: str, params: list[tuple[str, float, str, str]]) -> str:
    """params: (name, value, unit, comment); Integer when the unit is None."""
    units = sorted({u for _, v, u, _ in params if u is not None})
    L = ['<?xml version="1.0" encoding="UTF-8"?>',
         '<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"',
         '    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"',
         f'    version="1.0" name="{name}">',
         "  <ssv:Parameters>"]
    for pname, value, unit_, comment in params:
        if comment:
            L.append(f"    <!-- {escape(comment)} -->")
        if unit_ is None:
            L.append(f'    <ssv:Parameter name="{pname}"><ssv:Integer value="{int(value)}"/></ssv:Parameter>')
        else:
            L.append(f'    <ssv:Parameter name="{pname}"><ssv:Real value="{float(value)!r}" unit="{unit_}"/></ssv:Parameter>')
    L.append("  </ssv:Parameters>")
    L.append("  <ssv:Units>")
    L += [f"    {unit_xml(u, 'ssc')}" for u in units]
    L.append("  </ssv:Units>")
    L.append("</ssv:ParameterSet>")
    return "\n".join(L) + "\n"


def write_case(name: str) -> Path:
    case = resolve(name)
    if case.get("system") == "target":
        return write_target_only_case(name)
    params = coupled_parameters(case)
    folder = HERE / name
    (folder / "resources").mkdir(parents=True, exist_ok=True)
    (folder / "SystemStructure.ssd").write_text(ssd(name, case))
    # every parameter set of a case is named after the case: an engine that applies one set by
    # name (ecos: init(parameter_set=...), `ecos simulate --parameterSet ariane4`) applies them all
    for comp in ("target", "chaser", "controller") + (("sensor",) if "sensor" in params else ()):
        (folder / "resources" / f"{comp}.ssv").write_text(ssv(name, params[comp]))
    return folder


# --- one-component systems: the target alone ----------------------------------------------------

#: target outputs that get a connector in a one-component system (recorded by other tools)
TARGET_ONLY_CONNECTORS = ([(v, "m") for v in vec3("r_TN_N")] + [(v, "m/s") for v in vec3("v_TN_N")]
                          + [(v, "1") for v in quat4("q_TN")] + [(v, "rad/s") for v in vec3("omega_TN_T")]
                          + [("omega_norm_deg_s", "deg/s"), ("K_J", "J"), ("K_NI_J", "J"), ("U_NI_J", "J")]
                          + [(v, "T") for v in vec3("B_earth_N")]
                          + [("a_m", "m"), ("e", "1"), ("i_deg", "deg")])


def sun_right_ascension(jd: float) -> float:
    """Right ascension of the Sun [rad], low-precision formula of the Astronomical Almanac
    (about 0.01 deg over 1950-2050): mean longitude, mean anomaly, ecliptic longitude."""
    n = jd - geomag.JD_J2000
    L = (280.460 + 0.9856474 * n) * DEG
    g = (357.528 + 0.9856003 * n) * DEG
    lam = L + (1.915 * math.sin(g) + 0.020 * math.sin(2.0 * g)) * DEG
    eps = (23.439 - 4e-7 * n) * DEG
    return math.atan2(math.cos(eps) * math.sin(lam), math.cos(lam)) % (2.0 * math.pi)


def target_only_state(case: dict):
    """ECI position, velocity, attitude quaternion q_TN and body rate of the one-component cases:
    the 1-3-2 angles are relative to the orbital frame O of seed 001 (eddybrake.energy.dcm_NO)."""
    o, tg = case["orbit"], case["target"]
    jd = geomag.julian_date(*case["epoch"])
    raan = 0.0
    if "ltan_h" in o:                  # ascending node at local time ltan_h: RAAN = RA_sun + 15 deg/h (ltan - 12)
        raan = (sun_right_ascension(jd) + (o["ltan_h"] - 12.0) * 15.0 * DEG) % (2.0 * math.pi)
    r, v = orbit.circular_orbit_state(o["altitude_m"], o["inclination_deg"] * DEG, raan)
    dcm_OT = energy.dcm_OT_euler132(*(a * DEG for a in tg["euler132_deg"]))
    q = dcm_to_quat(mat_mul(energy.dcm_NO(r, v), dcm_OT))
    w = tuple(x * DEG for x in tg["omega0_deg_s"])
    if tg["omega_frame"] == "O":
        w = mat_t_vec(dcm_OT, w)      # O components -> body components
    elif tg["omega_frame"] != "T":
        raise ValueError(f"omega_frame must be 'O' or 'T', got {tg['omega_frame']!r}")
    return tuple(r), tuple(v), q, tuple(w), raan, jd


def ssd_target_only(name: str, case: dict) -> str:
    """SSD of a system of one component, the target FMU (no connections)."""
    used_units = sorted({u for _, u in TARGET_ONLY_CONNECTORS})
    L = ['<?xml version="1.0" encoding="UTF-8"?>',
         f"<!-- {escape(case['title'])}",
         "     Generated by ssp/make_cases.py; hand-editable. Parameter values: resources/target.ssv. -->",
         '<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"',
         '    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"',
         '    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"',
         '    xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations"',
         '    xmlns:eb="https://eddybrake.org/SSP/RunAnnotations"',
         f'    name="{name}" version="1.0">',
         f'  <ssd:System name="{name}" description="{escape(case["title"], {chr(34): "&quot;"})}">',
         "    <ssd:Elements>",
         f'      <ssd:Component name="target" source="resources/{FMU_FILES["target"]}" '
         'type="application/x-fmu-sharedlibrary">',
         "        <ssd:Connectors>"]
    for v, u in TARGET_ONLY_CONNECTORS:
        L.append(f'          <ssd:Connector name="{v}" kind="output"><ssc:Real unit="{u}"/></ssd:Connector>')
    L += ["        </ssd:Connectors>",
          "        <ssd:ParameterBindings>",
          '          <ssd:ParameterBinding source="resources/target.ssv"/>',
          "        </ssd:ParameterBindings>",
          "      </ssd:Component>",
          "    </ssd:Elements>",
          "  </ssd:System>",
          "  <ssd:Units>"]
    L += [f"    {unit_xml(u, 'ssc')}" for u in used_units]
    L += ["  </ssd:Units>",
          f'  <ssd:DefaultExperiment startTime="0.0" stopTime="{case["stop_time_s"]!r}">',
          "    <ssd:Annotations>",
          f'      <ssc:Annotation type="com.opensimulationplatform"><osp:Algorithm>'
          f'<osp:FixedStepAlgorithm baseStepSize="{case["step_s"]!r}"/></osp:Algorithm></ssc:Annotation>',
          '      <ssc:Annotation type="org.eddybrake.run">',
          "        <eb:Run>",
          f'          <eb:Output interval="{case["output_interval_s"]!r}"/>']
    # no goal, no failure (no controller); summary keys name target variables only.  The summary
    # variables are read every step (Master.watch), so only cheap, non-lazy outputs are used.
    L.append('          <eb:Summary key="omega_target_final_deg_s" variable="target.omega_norm_deg_s"/>')
    L += ["        </eb:Run>",
          "      </ssc:Annotation>",
          "    </ssd:Annotations>",
          "  </ssd:DefaultExperiment>",
          "</ssd:SystemStructureDescription>"]
    return "\n".join(L) + "\n"


def write_target_only_case(name: str) -> Path:
    case = resolve(name)
    tg, o = case["target"], case["orbit"]
    r, v, q, w, raan, jd = target_only_state(case)
    epoch_s = (jd - geomag.JD_J2000) * 86400.0
    I_t, M_t = tg["inertia"], tg["tensor"]
    y, mo, d = case["epoch"]
    params = [("mass_kg", tg["mass_kg"], "kg", tg.get("note", ""))]
    params += [(f"inertia_T_{c}", x, "kg.m2", "principal inertia, body axes T" if k == 0 else "")
               for k, (c, x) in enumerate(zip(("xx", "yy", "zz"), I_t))]
    params += [(f"inertia_T_{c}", 0.0, "kg.m2", "") for c in ("xy", "xz", "yz")]
    params += [(f"tensor_T_{c}", x, "S.m4", "magnetic tensor M in target axes (before mu_eff)" if k == 0 else "")
               for k, (c, x) in enumerate(zip(("xx", "yy", "zz"), M_t))]
    params += [(f"tensor_T_{c}", 0.0, "S.m4", "") for c in ("xy", "xz", "yz")]
    params += [("mu_eff", tg["mu_eff"], "1", "efficiency factor of the tensor"),
               ("mu_m3_s2", MU, "m3/s2", "398600.44 km3/s2 (seed 000 eq 22)"),
               ("internal_step_s", case["step_s"], "s", "RK4 step inside the FMU"),
               ("gravity_gradient_on", case["gravity_gradient_on"], None, "gravity-gradient torque: 1 on, 0 off"),
               ("coil_eddy_on", 0, None, "no chaser, no coil"),
               ("earth_field_model", case["earth_field_model"], None,
                "Earth-field eddy torque (seed 001 eq 50): 0 off, 1 dipole, 2 IGRF-14 (the paper: IGRF-11)"),
               ("epoch_J2000_s", epoch_s, "s", f"{y:04d}-{mo:02d}-{d:02d} 00:00 UTC, seconds since J2000")]
    params += [(n, x, "m", f"initial position: {o['altitude_m'] / 1e3:g} km circular, i = {o['inclination_deg']:g} "
                f"deg, RAAN = {raan / DEG:.4f} deg, ECI; {o.get('note', '')}" if k == 0 else "")
               for k, (n, x) in enumerate(zip(vec3("r0_TN_N"), r))]
    params += [(n, x, "m/s", "initial velocity, ECI" if k == 0 else "") for k, (n, x) in enumerate(zip(vec3("v0_TN_N"), v))]
    params += [(n, x, "1", f"initial attitude: (yaw, pitch, roll) = {tg['euler132_deg']} deg, 1-3-2 relative to "
                "the orbital frame (seed 001 eq 1, eddybrake.energy)" if k == 0 else "")
               for k, (n, x) in enumerate(zip(quat4("q0_TN"), q))]
    frame = "orbital-frame" if tg["omega_frame"] == "O" else "body-axis"
    params += [(n, x, "rad/s", f"initial rate: omega_TN = {tg['omega0_deg_s']} deg/s read as {frame} components "
                "(docs/physics/energy.md reading 4), here in body axes" if k == 0 else "")
               for k, (n, x) in enumerate(zip(vec3("omega0_TN_T"), w))]
    folder = HERE / name
    (folder / "resources").mkdir(parents=True, exist_ok=True)
    (folder / "SystemStructure.ssd").write_text(ssd_target_only(name, case))
    (folder / "resources" / "target.ssv").write_text(ssv(name, params))     # named after the case
    return folder


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("cases", nargs="*", help=f"cases to write (default: all): {', '.join(CASES)}")
    p.add_argument("--list", action="store_true", help="list the cases and exit")
    args = p.parse_args(argv)
    if args.list:
        for n in CASES:
            print(f"{n:15s} {resolve(n)['title']}")
        return 0
    unknown = [c for c in args.cases if c not in CASES]
    if unknown:
        p.error(f"unknown case(s) {unknown}; choose from {list(CASES)}")
    for n in args.cases or CASES:
        print(f"wrote {write_case(n)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
