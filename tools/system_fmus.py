#!/usr/bin/env python3
"""System FMUs: one FMI 2.0 co-simulation FMU per coupled case, built from its SSP archive with
FMU Manipulation Toolbox (PyPI ``fmu-manipulation-toolbox``, its ``fmucontainer``).

    python tools/system_fmus.py build [--out fmus/systems] [CASE|ARCHIVE.ssp ...]
    python tools/system_fmus.py run FMU --stop-time 600 [--step 1] [--output NAME ...] [--npz out.npz]
    python tools/system_fmus.py compare [--stop-time 600] [CASE ...]

``build`` makes ``fmus/systems/<case>.fmu`` for each case given (default: every coupled case of
``ssp/``, those whose SSD has the components ``controller``, ``target`` and ``chaser``) from
``ssp/<case>.ssp``.  The container FMU holds the three FMUs of the archive and:

* the case's parameters (every ``.ssv`` value bound in the SSD, resolved by
  :func:`orchestrator.ssp.load`, in the unit of the FMU variable) as **start values of the
  embedded FMUs** (``container.txt``): the toolbox's own SSP reader ignores parameter bindings,
  so the builder adds them with the toolbox's API (``AssemblyNode.add_start_value``), written
  as the shortest decimal string that reads back as the same double;
* the SSD's connections as the container's internal links (the toolbox links only outputs to
  inputs, with no unit conversion or transformation: a case that needs either is refused here
  with the connection named);
* the outputs of :data:`EXPOSED` as the container's outputs, named ``component.variable``
  (target |omega| and omega, distance, pointing angle, Delta-V, the maneuver force and torque...);
* the SSD's step (OSP ``FixedStepAlgorithm baseStepSize``) as its internal step and
  ``DefaultExperiment stepSize``, and the SSD's start and stop times in ``DefaultExperiment``;
* the units of the exposed outputs (the embedded variables' units and ``<Unit>`` definitions:
  the toolbox writes none).

The container steps its FMUs with a Jacobi scheme (its default "parallel" mode, mono-thread: every
FMU gets the outputs of the others at t, then every FMU steps from t to t + h, then every output
is read), as our ``Master(algorithm="jacobi")``; with ``--sequential``, the toolbox's sequential
mode (Gauss-Seidel in the SSD's order, as our ``Master(algorithm="gauss-seidel")``).  At ``fmi2ExitInitializationMode`` it leaves the
FMUs' initialization modes one after the other in a topological order of the links, the loop
cut before its first FMU, so that one starts from the inputs' start values; the first step uses
the outputs read after every FMU left its initialization mode, as our master's.  docs/interop.md,
"System FMUs", says what was measured.

``fmpy validate`` must report no problem for a built FMU, or the build fails.

``compare`` runs ``fmus/systems/<case>.fmu`` in fmpy and ``ssp/<case>.ssp`` under our Jacobi
master (``tools.engines.run_isolated("ours-jacobi", ...)``), and prints a Markdown table: steps,
outputs compared, outputs that differ, the largest difference (docs/interop.md's figures).

``run`` simulates a system FMU with fmpy (``fmpy.simulate_fmu``) and prints or saves the values
after every step (t = h, 2h, ..., stop).  :func:`simulate_isolated` does it in a fresh Python
process (the embedded pythonfmu FMUs run in the host's interpreter: one process per run).
"""
from __future__ import annotations

import argparse
import json
import logging
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np

REPO = Path(__file__).resolve().parents[1]
COUPLED = ("controller", "target", "chaser")

#: (component, variable) exposed as the container output ``component.variable``
EXPOSED = (
    [("target", "omega_norm_deg_s")]
    + [("target", f"omega_TN_T.{c}") for c in "xyz"]
    + [("target", f"q_TN_{c}") for c in "wxyz"]
    + [("target", "K_J")]
    + [("target", f"r_TN_N.{c}") for c in "xyz"]
    + [("chaser", f"r_CN_N.{c}") for c in "xyz"]
    + [("controller", n) for n in ("distance_m", "pointing_angle_deg", "eps_r", "eps_theta",
                                   "dv_sum_m_s", "dv_combined_m_s", "omega_c_deg_s")]
    + [("controller", f"F_man_N.{c}") for c in "xyz"]
    + [("controller", f"T_man_C.{c}") for c in "xyz"]
)


class SystemFmuError(RuntimeError):
    """A case that cannot become a system FMU, a failed build or a failed run."""


def exposed_names() -> list[str]:
    return [f"{comp}.{var}" for comp, var in EXPOSED]


def coupled_cases(ssp_dir: Path = REPO / "ssp") -> list[str]:
    """Names of the SSP 1.0 cases of ``ssp_dir`` (FMI 2.0 FMUs; the toolbox reads SSP 1.0, not the
    SSP 2.0 case of the FMI 3.0 FMUs) whose SSD has the three coupled components."""
    ns = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription"}
    cases = []
    for ssd in sorted(ssp_dir.glob("*/SystemStructure.ssd")):
        root = ET.parse(ssd).getroot()
        names = {c.get("name") for c in root.iterfind(".//ssd:Component", ns)}
        if root.get("version") in ("1.0", "1.0.1") and set(COUPLED) <= names:
            cases.append(ssd.parent.name)
    return cases


def _value_text(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)           # shortest string that parses (strtod) to the same double
    return str(value)


class _Collect(logging.Handler):
    def __init__(self):
        super().__init__(logging.WARNING)
        self.records: list[logging.LogRecord] = []

    def emit(self, record):
        self.records.append(record)


def build(archive: str | Path, out: str | Path, step_size: float | None = None,
          exposed=EXPOSED, verbose: bool = False, sequential: bool = False) -> Path:
    """Build the system FMU ``out`` from the SSP ``archive`` (see the module docstring).
    ``sequential``: the toolbox's sequential schedule (each FMU in the SSD's order gets its
    inputs, steps and gives its outputs: Gauss-Seidel in that order) instead of Jacobi."""
    sys.path.insert(0, str(REPO))
    from orchestrator.ssp import SSPError, load
    from fmu_manipulation_toolbox.assembly import Assembly, AssemblyError
    from fmu_manipulation_toolbox.container import FMUContainerError
    from fmpy import read_model_description

    archive, out = Path(archive).resolve(), Path(out).resolve()
    case = out.stem
    if not archive.is_file():
        raise SystemFmuError(f"{archive}: no such SSP archive (make ssp)")
    with tempfile.TemporaryDirectory(prefix=f"system-fmu-{case}-") as tmp:
        tmp = Path(tmp)
        try:
            structure = load(archive, extract_dir=tmp / "extracted")
        except SSPError as exc:
            raise SystemFmuError(str(exc)) from None
        h = step_size or structure.step_size
        if not h:
            raise SystemFmuError(f"{archive}: no step size (OSP FixedStepAlgorithm baseStepSize); give one")
        for c in structure.connections:
            kind = structure.components[c.start_element].connectors[c.start_connector].kind
            where = f"{archive}: connection {c.start_element}.{c.start_connector} -> {c.end_element}.{c.end_connector}"
            if kind != "output":
                raise SystemFmuError(f"{where}: starts at a {kind}; the toolbox links only outputs to inputs")
            if c.factor != 1.0 or c.offset != 0.0:
                raise SystemFmuError(f"{where}: converts (value * {c.factor} + {c.offset}); the toolbox "
                                     f"links without unit conversion or transformation")
        # the toolbox extracts next to the archive and writes the container there: a copy in tmp
        work = tmp / "build"
        work.mkdir()
        shutil.copyfile(archive, work / f"{case}.ssp")
        toolbox_log = logging.getLogger("fmu_manipulation_toolbox")
        collect = _Collect()
        toolbox_log.addHandler(collect)
        level = toolbox_log.level
        if not verbose:
            toolbox_log.setLevel(logging.WARNING)
        try:
            assembly = Assembly(f"{case}.ssp", default_step_size=h, fmu_directory=work)
            root = assembly.root
            root.sequential = sequential        # (its SSP reader ignores default_sequential)
            by_file = {Path(name).name: name for name in root.fmu_names_list}
            fmu_of = {}
            for comp in structure.components.values():
                fmu_of[comp.name] = by_file[Path(comp.source).name]
            if len(set(fmu_of.values())) != len(fmu_of):
                raise SystemFmuError(f"{archive}: two components share one FMU file: not handled")
            n_start = 0
            for comp in structure.components.values():
                for p in comp.parameters.values():
                    root.add_start_value(fmu_of[comp.name], p.name, _value_text(p.value))
                    n_start += 1
            # an input no connection drives (e.g. the controller's measurement_valid without a
            # sensor FMU) becomes an input of the container: the toolbox refuses a dangling one,
            # and a user of the system FMU can drive it (it keeps its start value otherwise)
            driven = {(c.end_element, c.end_connector) for c in structure.connections}
            for comp in structure.components.values():
                for v in read_model_description(str(comp.fmu_path)).modelVariables:
                    if v.causality == "input" and (comp.name, v.name) not in driven:
                        root.add_input(f"{comp.name}.{v.name}", fmu_of[comp.name], v.name)
            for comp, var in exposed:
                if comp not in fmu_of:
                    raise SystemFmuError(f"{archive}: no component '{comp}' for the output {comp}.{var}")
                root.add_output(fmu_of[comp], var, f"{comp}.{var}")
            assembly.make_fmu(fmi_version=2)
        except (AssemblyError, FMUContainerError) as exc:
            raise SystemFmuError(f"{archive}: FMU Manipulation Toolbox: {exc}") from None
        finally:
            toolbox_log.removeHandler(collect)
            toolbox_log.setLevel(level)
        errors = [r.getMessage() for r in collect.records if r.levelno >= logging.ERROR]
        if errors:
            raise SystemFmuError(f"{archive}: FMU Manipulation Toolbox: " + "; ".join(errors))
        built = work / f"{case}.fmu"
        _postprocess_model_description(built, structure, h, exposed)
        out.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(built, out)

    from fmpy.validation import validate_fmu
    problems = validate_fmu(str(out))
    if problems:
        out.unlink()
        raise SystemFmuError(f"{out}: fmpy validate: " + "; ".join(problems))
    if verbose:
        print(f"{out}: {n_start} start values, {len(exposed)} outputs, step {h} s")
    return out


def _postprocess_model_description(fmu: Path, structure, step: float, exposed) -> None:
    """Two things the toolbox's model description lacks: the SSD's DefaultExperiment (the
    toolbox takes the first embedded FMU's) and the units of the exposed outputs (it writes
    ``<Real/>``): each output gets its embedded variable's unit, and ``UnitDefinitions`` the
    ``<Unit>`` elements of those units as the embedded FMUs define them.  Every other entry of
    the archive is copied unchanged."""
    units, unit_elements = {}, {}
    for comp, var in exposed:
        with zipfile.ZipFile(structure.components[comp].fmu_path) as z:
            md = ET.fromstring(z.read("modelDescription.xml"))
        for u in md.iterfind("UnitDefinitions/Unit"):
            unit_elements.setdefault(u.get("name"), u)
        sv = next(v for v in md.iterfind("ModelVariables/ScalarVariable") if v.get("name") == var)
        real = sv.find("Real")
        if real is not None and real.get("unit"):
            units[f"{comp}.{var}"] = real.get("unit")
    tmp = fmu.with_suffix(".tmp")
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                root = ET.fromstring(data)
                experiment = root.find("DefaultExperiment")
                experiment.attrib.clear()
                experiment.set("startTime", repr(float(structure.start_time)))
                if structure.stop_time is not None:
                    experiment.set("stopTime", repr(float(structure.stop_time)))
                experiment.set("stepSize", repr(float(step)))
                for sv in root.iterfind("ModelVariables/ScalarVariable"):
                    if sv.get("causality") == "output" and sv.get("name") in units:
                        sv.find("Real").set("unit", units[sv.get("name")])
                if units:
                    if root.find("UnitDefinitions") is not None:
                        raise SystemFmuError(f"{fmu}: the toolbox wrote UnitDefinitions: not handled")
                    definitions = ET.Element("UnitDefinitions")
                    for name in sorted(set(units.values())):
                        if name not in unit_elements:
                            raise SystemFmuError(f"{fmu}: unit '{name}' is not defined by the embedded FMUs")
                        definitions.append(unit_elements[name])
                    position = list(root).index(root.find("CoSimulation")) + 1
                    root.insert(position, definitions)   # FMI 2.0 order: CoSimulation, UnitDefinitions, ...
                data = ET.tostring(root, encoding="UTF-8", xml_declaration=True)
            dst.writestr(item, data)
    tmp.replace(fmu)


# --- running a system FMU with fmpy --------------------------------------------------------------

def simulate(fmu: str | Path, names: list[str], stop_time: float, step_size: float | None = None):
    """``fmpy.simulate_fmu`` of ``fmu`` with communication step ``step_size`` (default: its
    DefaultExperiment stepSize).  Returns (times t = start + h, ..., {name: values}, failure):
    ``failure`` is None after a complete run; when a call fails, the rows recorded up to the
    last completed step and the error lines the FMU logged (the container passes on the
    embedded FMUs' messages)."""
    from fmpy import read_model_description, simulate_fmu
    from fmpy.fmi1 import FMICallException
    md = read_model_description(str(fmu))
    h = step_size or float(md.defaultExperiment.stepSize)
    start = float(md.defaultExperiment.startTime or 0.0)
    seen, errors = {}, []

    def step_finished(time, recorder):
        seen["recorder"] = recorder
        return True

    def logger(component, instance, status, category, message):
        if status >= 3:                           # fmi2Error, fmi2Fatal
            errors.append(message.decode(errors="replace") if isinstance(message, bytes) else str(message))

    failure = None
    try:
        result = simulate_fmu(str(fmu), start_time=start, stop_time=stop_time, output_interval=h,
                              output=names, step_finished=step_finished, logger=logger, debug_logging=False)
    except FMICallException as exc:
        if "recorder" not in seen:
            raise SystemFmuError(f"{fmu}: {exc}: {'; '.join(errors)}") from None
        result = seen["recorder"].result()
        failure = f"{exc}: {'; '.join(errors)}"
    n = round((stop_time - start) / h)
    if failure is None and len(result) != n + 1:
        raise SystemFmuError(f"{fmu}: fmpy recorded {len(result)} rows, expected {n + 1}")
    rows = result[1:]                    # row 0 holds the values at the start time
    return np.asarray(rows["time"]), {name: np.asarray(rows[name]) for name in names}, failure


def simulate_isolated(fmu, names: list[str], stop_time: float, step_size: float | None = None,
                      timeout: float = 600):
    """:func:`simulate` in a fresh Python process (same interpreter)."""
    with tempfile.TemporaryDirectory(prefix="system-fmu-run-") as tmp:
        npz = Path(tmp) / "run.npz"
        args = [sys.executable, str(Path(__file__).resolve()), "run", str(Path(fmu).resolve()),
                "--stop-time", repr(stop_time), "--npz", str(npz), "--output", *names]
        if step_size:
            args += ["--step", repr(step_size)]
        proc = subprocess.run(args, capture_output=True, text=True, timeout=timeout, cwd=tmp)
        if not npz.is_file():                  # (status 1 with the file: an FMU failed, see failure)
            tail = "\n".join((proc.stderr or proc.stdout).strip().splitlines()[-15:])
            raise SystemFmuError(f"fmpy run of {fmu} exited with status {proc.returncode}:\n{tail}")
        with np.load(npz) as data:
            failure = json.loads(str(data["meta"]))["failure"]
            return data["time"], {n: data[f"v{i}"] for i, n in enumerate(names)}, failure


def compare(cases: list[str], stop_time: float, systems: Path = REPO / "fmus" / "systems") -> list[str]:
    """Markdown rows: each case's system FMU in fmpy against our Jacobi master, every exposed output."""
    sys.path.insert(0, str(REPO))
    from tools.engines import run_isolated
    names = exposed_names()
    rows = ["| case | steps (h) | outputs | outputs that differ | max \\|difference\\| | fmpy run |",
            "| --- | ---: | ---: | ---: | ---: | --- |"]
    for case in cases:
        fmu = systems / f"{case}.fmu"
        times, values, failure = simulate_isolated(fmu, names, stop_time)
        ours = run_isolated("ours-jacobi", REPO / "ssp" / f"{case}.ssp", names, stop_time)
        if not np.array_equal(times, ours.time):
            raise SystemFmuError(f"{case}: the times differ from ours")
        diff = {n: float(np.max(np.abs(values[n] - ours.values[n]))) for n in names}
        h = float(times[1] - times[0])
        rows.append(f"| {case} | {len(times)} ({h:g} s) | {len(names)} | {sum(d != 0.0 for d in diff.values())} | "
                    f"{max(diff.values()):.3g} | {'complete' if failure is None else failure} |")
    return rows


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    b = sub.add_parser("build", help="build fmus/systems/<case>.fmu from ssp/<case>.ssp")
    b.add_argument("cases", nargs="*", help="case names or .ssp archives (default: every coupled case)")
    b.add_argument("--out", type=Path, default=REPO / "fmus" / "systems")
    b.add_argument("--step", type=float, default=None, help="step [s] (default: the SSD's)")
    b.add_argument("--sequential", action="store_true",
                   help="Gauss-Seidel in the SSD's order (default: Jacobi)")
    b.add_argument("-v", "--verbose", action="store_true", help="the toolbox's log")
    r = sub.add_parser("run", help="simulate a system FMU with fmpy")
    r.add_argument("fmu")
    r.add_argument("--stop-time", type=float, required=True)
    r.add_argument("--step", type=float, default=None)
    r.add_argument("--output", nargs="+", default=None, metavar="NAME")
    r.add_argument("--npz", help="save time and values here instead of printing them")
    c = sub.add_parser("compare", help="system FMUs in fmpy against our Jacobi master (Markdown table)")
    c.add_argument("cases", nargs="*")
    c.add_argument("--stop-time", type=float, default=600.0)
    args = p.parse_args(argv)
    try:
        if args.command == "build":
            for case in args.cases or coupled_cases():
                archive = Path(case) if case.endswith(".ssp") else REPO / "ssp" / f"{case}.ssp"
                out = build(archive, args.out / f"{archive.stem}.fmu", args.step, verbose=args.verbose,
                            sequential=args.sequential)
                print(f"built {out}")
            return 0
        if args.command == "compare":
            print("\n".join(compare(args.cases or coupled_cases(), args.stop_time)))
            return 0
        names = args.output or exposed_names()
        times, values, failure = simulate(args.fmu, names, args.stop_time, args.step)
        if args.npz:
            np.savez(args.npz, time=times, meta=json.dumps({"names": names, "failure": failure}),
                     **{f"v{i}": values[n] for i, n in enumerate(names)})
        else:
            print("time," + ",".join(names))
            for k, t in enumerate(times):
                print(f"{float(t)!r}," + ",".join(repr(float(values[n][k])) for n in names))
        if failure:
            print(f"error: the run stopped after t = {float(times[-1]) if len(times) else 0.0!r} s: {failure}",
                  file=sys.stderr)
            return 1
        return 0
    except SystemFmuError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
