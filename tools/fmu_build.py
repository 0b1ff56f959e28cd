"""Build a pythonfmu 0.7 slave script into a self-contained, validated FMI 2.0 CS FMU.

Steps of :func:`build_fmu` (details in docs/fmu_build.md):

1. ``pythonfmu.builder.FmuBuilder.build_FMU`` packs the script, pythonfmu's own Python files
   and the project packages ``src/eddybrake`` and ``src/fmu_common`` into ``resources/`` (the
   FMU's Python puts ``resources/`` first on ``sys.path``, so they import with only CPython and
   the standard library), with ``canGetAndSetFMUstate`` and ``canSerializeFMUstate`` on.
2. :func:`postprocess_model_description` adds what pythonfmu does not write:
   ``UnitDefinitions`` (SI base-unit exponents, tools/fmu_units.py), checks that every Real
   has a ``unit`` and every variable a ``description``, rebuilds ``ModelStructure`` (Outputs
   and InitialUnknowns), makes sure there is a ``DefaultExperiment`` and writes
   ``generationDateAndTime`` as ``YYYY-MM-DDThh:mm:ssZ`` (UTC, as FMI 2.0 and VDMCheck want).
   The compiled modules of the physics core (``eddybrake/_c*<EXT_SUFFIX>``, built from
   ``src/eddybrake/csrc`` by tools/build_ccore.py, again here when missing or older than their
   sources) are shipped in ``resources/eddybrake/`` for this interpreter and platform; the C
   sources (``csrc/``) and modules built for other interpreters are not (an importing machine
   cannot rebuild them without a compiler and this Python's headers: where the shipped module
   does not load it runs the pure-Python reference, src/eddybrake/compiled.py).  Offline tools
   (``eddybrake/tensor_fem.py``, numpy/scipy; ``data/_make_igrf14.py``) and, in an FMI 2.0 FMU,
   ``fmu_common/fmi3.py`` are left out: an FMU ships only what it runs (OFFLINE_RESOURCES).
3. The linux64 binary is replaced by the status shim (tools/fmi2_shim/fmi2_status_shim.c,
   compiled with ``cc`` and cached in build/fmi2_shim/), which loads the untouched pythonfmu
   binary shipped next to it as ``pythonfmu-export.so``; ``documentation/index.html`` lists
   the variables; the FMU is re-zipped.
4. ``fmpy.validation.validate_fmu`` must report no problem, else :class:`FmuBuildError`.
"""
from __future__ import annotations

import hashlib
import html
import io
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import zipfile
from pathlib import Path
from typing import Iterable, Optional, Sequence
from xml.etree import ElementTree as ET

REPO = Path(__file__).resolve().parents[1]
SRC = REPO / "src"
SHIM_SOURCE = REPO / "tools" / "fmi2_shim" / "fmi2_status_shim.c"
SHIM_CACHE = REPO / "build" / "fmi2_shim"
DEFAULT_PACKAGES = (SRC / "eddybrake", SRC / "fmu_common")
INNER_BINARY_NAME = "pythonfmu-export.so"   # must match SHIM_INNER_NAME in the C source
SHIM_MARKER = "fmi2_status_shim.txt"        # must match fmu_common.slave.SHIM_MARKER
#: The project's FMI 2.0 FMU scripts by short name (make fmus, the tests' and benches' builds);
#: the FMI 3.0 twins are PROJECT_SCRIPTS3 (``<script>_fmi3.py`` beside each).
PROJECT_SCRIPTS = {
    "target": SRC / "target_fmu" / "target_body.py",
    "chaser": SRC / "chaser_fmu" / "chaser_body.py",
    "controller": SRC / "controller_fmu" / "pd_controller.py",
    "sensor": SRC / "sensor_fmu" / "pose_sensor.py",
}
PROJECT_SCRIPTS3 = {name: script.with_name(script.stem + "_fmi3.py") for name, script in PROJECT_SCRIPTS.items()}

try:
    from tools import build_ccore
    from tools.fmu_units import unit_definitions
except ImportError:  # run as a script from tools/
    import build_ccore
    from fmu_units import unit_definitions

# FMI 2.0 order of the children of fmiModelDescription
_ROOT_ORDER = ("ModelExchange", "CoSimulation", "UnitDefinitions", "TypeDefinitions",
               "LogCategories", "DefaultExperiment", "VendorAnnotations", "ModelVariables",
               "ModelStructure")


class FmuBuildError(RuntimeError):
    """The FMU could not be built or does not pass the checks; the message says why."""


# ---------------------------------------------------------------------------- shim
def libpython_path() -> str:
    """Path of the shared libpython of this interpreter (baked into the shim as a fallback)."""
    soname = sysconfig.get_config_var("INSTSONAME") or sysconfig.get_config_var("LDLIBRARY") or ""
    libdir = sysconfig.get_config_var("LIBDIR") or ""
    candidate = Path(libdir) / soname
    if soname and candidate.is_file():
        return str(candidate)
    return soname or f"libpython{sys.version_info.major}.{sys.version_info.minor}.so"


def fmi_headers_dir() -> Path:
    """Directory with the FMI 2.0 C headers (fmpy ships them, BSD-2 licensed)."""
    import fmpy
    path = Path(fmpy.__file__).parent / "c-code"
    if not (path / "fmi2Functions.h").is_file():
        raise FmuBuildError(f"FMI 2.0 headers not found in {path}")
    return path


def compile_shim(cache_dir: Path = SHIM_CACHE, cc: Optional[str] = None) -> Path:
    """Compile the status shim (cached by source, compiler and libpython path)."""
    cc = cc or os.environ.get("CC") or "cc"
    if shutil.which(cc) is None:
        raise FmuBuildError(f"C compiler {cc!r} not found: the FMI status shim needs one "
                            "(set CC, install gcc, or build with shim=False / --no-shim)")
    headers = fmi_headers_dir()
    libpython = libpython_path()
    key = hashlib.sha256(SHIM_SOURCE.read_bytes() + cc.encode() + libpython.encode()
                         + (headers / "fmi2FunctionTypes.h").read_bytes()).hexdigest()[:16]
    target = Path(cache_dir) / f"fmi2_status_shim-{key}.so"
    if target.is_file():
        return target
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_suffix(f".{os.getpid()}.tmp")
    command = [cc, "-O2", "-shared", "-fPIC", "-fvisibility=hidden", "-Wl,-z,nodelete", "-Wall",
               f"-I{headers}",
               f'-DSHIM_LIBPYTHON="{libpython}"', str(SHIM_SOURCE), "-o", str(tmp), "-ldl", "-lpthread"]
    result = subprocess.run(command, capture_output=True, text=True)
    if result.returncode != 0:
        raise FmuBuildError(f"compiling the FMI status shim failed:\n{' '.join(command)}\n"
                            f"{result.stderr}")
    os.replace(tmp, target)
    return target


# ---------------------------------------------------------------------------- compiled core
#: Where the compiled modules of the physics core go inside an FMU (next to the Python modules).
CCORE_RESOURCES = "resources/eddybrake/"


def _is_compiled_module(name: str) -> bool:
    """``resources/eddybrake/_cNAME.<anything>.so`` (for any interpreter) or the C sources."""
    if not name.startswith(CCORE_RESOURCES):
        return False
    rest = name[len(CCORE_RESOURCES):]
    return rest.startswith("csrc/") or ("/" not in rest and rest.startswith("_c")
                                        and rest.endswith((".so", ".pyd", ".dylib")))


#: Files of the project packages that no FMU runs: offline tools and generators (numpy/scipy or a
#: source file the FMU does not have).  They are left out of ``resources/`` so that every module an
#: FMU ships imports under its runtime with only the standard library (tests/test_fmu_resources.py).
OFFLINE_RESOURCES = frozenset({
    "resources/eddybrake/tensor_fem.py",          # offline FEM of the coil tensor (numpy, scipy)
    "resources/eddybrake/data/_make_igrf14.py",   # writes data/igrf14.py from IGRF14.shc
})
#: FMI 3.0 support an FMI 2.0 FMU does not run (it needs pythonfmu3, shipped only in FMI 3.0 FMUs).
FMI3_ONLY_RESOURCES = frozenset({"resources/fmu_common/fmi3.py"})


def _offline(name: str, fmi3: bool = False) -> bool:
    """True for an archive member that the FMU does not run (see OFFLINE_RESOURCES)."""
    return name in OFFLINE_RESOURCES or (not fmi3 and name in FMI3_ONLY_RESOURCES)


def compiled_modules(package: Path = SRC / "eddybrake") -> list[Path]:
    """The compiled modules of the physics core for this interpreter
    (``package/_cNAME<EXT_SUFFIX>``, one per ``csrc/_cNAME.c``), built first (tools/build_ccore.py)
    when one is missing or older than its source, a header of ``csrc/`` or the build script.

    Raises
    ------
    FmuBuildError
        The C compiler failed (its messages are on stderr) or is missing.
    """
    sources = build_ccore.sources()
    if not sources:
        return []
    suffix = sysconfig.get_config_var("EXT_SUFFIX")
    shared = [*build_ccore.CSRC.glob("*.h"), Path(build_ccore.__file__)]
    newest_shared = max((p.stat().st_mtime for p in shared), default=0.0)
    targets = [package / (src.stem + suffix) for src in sources]
    stale = [t for src, t in zip(sources, targets)
             if not t.is_file() or t.stat().st_mtime < max(src.stat().st_mtime, newest_shared)]
    if stale:
        try:
            build_ccore.build(package, quiet=True)
        except subprocess.CalledProcessError as exc:
            raise FmuBuildError(f"building the compiled physics core failed (exit {exc.returncode}): "
                                f"{' '.join(map(str, exc.cmd))}") from None
        except FileNotFoundError as exc:
            raise FmuBuildError(f"no C compiler for the compiled physics core: {exc}") from None
    return targets


# ---------------------------------------------------------------------------- model description
def _effective_initial(causality: str, variability: str, initial: Optional[str]) -> Optional[str]:
    """FMI 2.0 default of ``initial`` (spec table p. 50) when the attribute is absent."""
    if initial:
        return initial
    if causality in ("parameter", "input"):
        return "exact" if causality == "parameter" else None
    if causality == "output":
        return "exact" if variability == "constant" else "calculated"
    if causality == "calculatedParameter":
        return "calculated"
    if causality == "local":
        return "exact" if variability == "constant" else "calculated"
    return None


def fmi2_date_and_time(value: str) -> str:
    """``generationDateAndTime`` as FMI 2.0 (section 2.2.1) asks: UTC, ``YYYY-MM-DDThh:mm:ssZ``.

    pythonfmu writes ``datetime.isoformat`` (``2026-12-20T10:09:22+00:00``), which VDMCheck
    rejects; any ISO 8601 time with a UTC offset is converted to UTC, seconds truncated.
    """
    from datetime import datetime, timezone
    try:
        moment = datetime.fromisoformat(value.strip())
    except ValueError:
        raise FmuBuildError(f"modelDescription.xml: generationDateAndTime {value!r} is not an "
                            "ISO 8601 date and time") from None
    if moment.tzinfo is None:
        raise FmuBuildError(f"modelDescription.xml: generationDateAndTime {value!r} has no time "
                            "zone, so it cannot be written in UTC")
    return moment.astimezone(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


def postprocess_model_description(xml: bytes, default_experiment: Optional[dict] = None) -> bytes:
    """Return modelDescription.xml with units, descriptions checked and a full ModelStructure.

    Parameters
    ----------
    xml : bytes
        modelDescription.xml as written by pythonfmu.
    default_experiment : dict, optional
        ``{"startTime": .., "stopTime": .., "stepSize": .., "tolerance": ..}`` used only when
        the slave class declares no ``default_experiment``.

    Raises
    ------
    FmuBuildError
        A Real without ``unit``, a variable without ``description``, an unknown unit, or no
        DefaultExperiment.
    """
    root = ET.fromstring(xml)
    variables = root.find("ModelVariables")
    problems, units = [], []
    entries = list(variables.findall("ScalarVariable"))
    for sv in entries:
        name = sv.get("name")
        if not (sv.get("description") or "").strip():
            problems.append(f"variable {name!r} has no description")
        real = sv.find("Real")
        if real is not None:
            unit = real.get("unit")
            if not unit:
                problems.append(f"Real variable {name!r} has no unit")
            else:
                units.append(unit)
    if problems:
        raise FmuBuildError("modelDescription.xml: " + "; ".join(problems))
    unit_element = _unit_definitions(units)

    if root.find("DefaultExperiment") is None:
        if not default_experiment:
            raise FmuBuildError("no DefaultExperiment: set default_experiment on the slave class "
                                "(pythonfmu.default_experiment.DefaultExperiment) or pass one")
        ET.SubElement(root, "DefaultExperiment", {k: repr(float(v)) for k, v in
                                                  default_experiment.items() if v is not None})

    structure = root.find("ModelStructure")
    if structure is not None:
        root.remove(structure)
    structure = ET.SubElement(root, "ModelStructure")
    outputs, initial_unknowns = [], []
    for index, sv in enumerate(entries, start=1):
        causality = sv.get("causality", "local")
        variability = sv.get("variability", "continuous")
        initial = _effective_initial(causality, variability, sv.get("initial"))
        if causality == "output":
            outputs.append(index)
            if initial in ("approx", "calculated"):
                initial_unknowns.append(index)
        elif causality == "calculatedParameter":
            initial_unknowns.append(index)
    if outputs:
        node = ET.SubElement(structure, "Outputs")
        for index in outputs:
            ET.SubElement(node, "Unknown", {"index": str(index)})
    if initial_unknowns:
        node = ET.SubElement(structure, "InitialUnknowns")
        for index in initial_unknowns:
            ET.SubElement(node, "Unknown", {"index": str(index)})

    if root.get("generationDateAndTime") is not None:
        root.set("generationDateAndTime", fmi2_date_and_time(root.get("generationDateAndTime")))
    return _finish_model_description(root, unit_element if units else None, _ROOT_ORDER, "PythonFMU")


def _unit_definitions(units: Sequence[str]) -> ET.Element:
    """``UnitDefinitions`` of ``units`` (tools/fmu_units.py); an unknown unit is a FmuBuildError."""
    try:
        return unit_definitions(units)
    except ValueError as exc:
        raise FmuBuildError(str(exc)) from None


def _finish_model_description(root: ET.Element, unit_element: Optional[ET.Element],
                              order: Sequence[str], default_tool: str) -> bytes:
    """The last steps of both post-processings: ``unit_element`` replaces the UnitDefinitions,
    the children of the root in the standard's ``order``, our name in ``generationTool``,
    indented UTF-8 with a final newline."""
    for old in root.findall("UnitDefinitions"):
        root.remove(old)
    if unit_element is not None:
        root.append(unit_element)
    children = sorted(list(root), key=lambda e: order.index(e.tag) if e.tag in order else len(order))
    for child in list(root):
        root.remove(child)
    root.extend(children)
    tool = root.get("generationTool", default_tool)
    if "fmu_build" not in tool:
        root.set("generationTool", f"{tool} + eddybrake tools/fmu_build.py")
    ET.indent(root, space="  ")
    buffer = io.BytesIO()
    ET.ElementTree(root).write(buffer, encoding="UTF-8", xml_declaration=True)
    return buffer.getvalue() + b"\n"


def documentation_html(xml: bytes) -> str:
    """``documentation/index.html``: the model, its experiment, units and variables."""
    root = ET.fromstring(xml)
    e = html.escape
    name = root.get("modelName", "")
    rows = []
    for vr_index, sv in enumerate(root.find("ModelVariables").findall("ScalarVariable"), start=1):
        typed = next(iter(sv))
        rows.append("<tr>" + "".join(f"<td>{e(str(x))}</td>" for x in (
            sv.get("name"), sv.get("valueReference"), typed.tag, sv.get("causality", "local"),
            sv.get("variability", "continuous"), typed.get("unit", ""), typed.get("start", ""),
            typed.get("min", ""), typed.get("max", ""), sv.get("description", ""))) + "</tr>")
    unit_rows = []
    units = root.find("UnitDefinitions")
    for unit in ([] if units is None else units.findall("Unit")):
        base = unit.find("BaseUnit")
        text = " ".join(f"{k}^{v}" for k, v in base.attrib.items()
                        if k not in ("factor", "offset")) or "(dimensionless)"
        factor = base.get("factor")
        unit_rows.append(f"<tr><td>{e(unit.get('name'))}</td><td>{e(text)}</td>"
                         f"<td>{e(factor or '1')}</td></tr>")
    experiment = root.find("DefaultExperiment")
    exp_text = ", ".join(f"{k}={v}" for k, v in (experiment.attrib.items() if experiment is not None else []))
    cs = root.find("CoSimulation")
    caps = ", ".join(f"{k}={v}" for k, v in cs.attrib.items())
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{e(name)}</title>
<style>body{{font-family:sans-serif}} table{{border-collapse:collapse}}
td,th{{border:1px solid #999;padding:2px 6px;font-size:90%}} th{{background:#eee}}</style></head>
<body>
<h1>{e(name)}</h1>
<p>{e(root.get('description', ''))}</p>
<p>FMI {e(root.get('fmiVersion', ''))} co-simulation, generated by {e(root.get('generationTool', ''))},
GUID {e(root.get('guid', ''))}.</p>
<h2>Default experiment</h2><p>{e(exp_text)}</p>
<h2>Capabilities</h2><p>{e(caps)}</p>
<h2>Status and errors</h2>
<p>Bad parameters or inputs (outside the range below, NaN or infinite) make
fmi2ExitInitializationMode or the next fmi2DoStep return fmi2Error with a log message naming the
variable, its allowed range and the value; the instance stays usable for fmi2GetXXX,
fmi2SetFMUstate, fmi2Reset and fmi2FreeInstance. Messages of status warning and worse reach the
host's logger even with loggingOn=false. The variable <code>fmi_status</code> holds the slave's
status.</p>
<p>Runtime: needs CPython {sys.version_info.major}.{sys.version_info.minor} (the FMU runs in the
host's interpreter, or loads libpython when the host is not Python) and its standard library only.</p>
<h2>Variables</h2>
<table><tr><th>name</th><th>vr</th><th>type</th><th>causality</th><th>variability</th><th>unit</th>
<th>start</th><th>min</th><th>max</th><th>description</th></tr>
{chr(10).join(rows)}
</table>
<h2>Units</h2>
<table><tr><th>unit</th><th>SI base units</th><th>factor</th></tr>
{chr(10).join(unit_rows)}
</table>
</body></html>
"""


# ---------------------------------------------------------------------------- build
def _installed_pythonfmu_in_use() -> bool:
    """The imported ``pythonfmu`` is the installed package (it has the binaries the builder packs),
    not the copy an FMU loaded into this process ships in its ``resources/``."""
    import pythonfmu
    return (Path(pythonfmu.__file__).parent / "resources" / "binaries").is_dir()


def _build_in_child(script, out_dir, packages, extra_files, default_experiment, shim, validate) -> Path:
    """:func:`build_fmu` in a fresh Python process (same arguments); its errors as FmuBuildError."""
    args = {"script": str(script), "out_dir": str(out_dir), "packages": [str(p) for p in packages],
            "extra_files": [str(p) for p in extra_files], "default_experiment": default_experiment,
            "shim": shim, "validate": validate}
    return _run_in_child("build_fmu", args, f"building {script} in a child process failed")


def _run_in_child(function: str, args: dict, failure: str) -> Path:
    """``tools.fmu_build.<function>(**args)`` in a fresh Python process; the FMU path it prints,
    or a FmuBuildError with the child's message (``failure (exit N)`` when it has none)."""
    import json
    code = ("import json, sys; sys.path[:0] = [sys.argv[2], sys.argv[3]]\n"
            f"from tools.fmu_build import {function}, FmuBuildError\n"
            f"try:\n    print({function}(**json.loads(sys.argv[1])))\n"
            "except FmuBuildError as exc:\n    print(exc, file=sys.stderr); sys.exit(3)\n")
    done = subprocess.run([sys.executable, "-c", code, json.dumps(args), str(REPO), str(SRC)],
                          capture_output=True, text=True, cwd=str(REPO))
    if done.returncode != 0:
        raise FmuBuildError(done.stderr.strip() or f"{failure} (exit {done.returncode})")
    return Path(done.stdout.strip().splitlines()[-1])


def build_fmu(script: Path | str, out_dir: Path | str = REPO / "fmus",
              packages: Sequence[Path | str] = DEFAULT_PACKAGES,
              extra_files: Iterable[Path | str] = (),
              default_experiment: Optional[dict] = None,
              shim: bool = True, validate: bool = True) -> Path:
    """Build ``script`` (a pythonfmu slave) into ``out_dir/<modelIdentifier>.fmu``.

    Parameters
    ----------
    script : path
        Python file with exactly one most-derived ``Fmi2Slave`` subclass.  Its module name
        (file stem) must be unique among the FMUs loaded into one process.
    out_dir : path
        Destination folder (created).
    packages : sequence of paths
        Package folders copied into ``resources/`` (default ``src/eddybrake``,
        ``src/fmu_common``).
    extra_files : iterable of paths
        More files or folders for ``resources/``.
    default_experiment : dict, optional
        Used when the slave class defines none (see :func:`postprocess_model_description`).
    shim : bool
        Install the FMI status shim as the linux64 binary (needs ``cc``).  Without it pythonfmu
        reports bad parameters as fmi2Fatal and bad inputs as fmi2Discard.
    validate : bool
        Run ``fmpy.validation.validate_fmu`` and raise on any problem.

    Returns
    -------
    Path
        The FMU file.
    """
    if not _installed_pythonfmu_in_use():
        # this process has loaded one of our FMUs: its `pythonfmu` is the FMU's copy (no
        # binaries), and its fmu_common / eddybrake may be too; build in a clean process instead
        return _build_in_child(script, out_dir, packages, extra_files, default_experiment, shim, validate)
    from pythonfmu.builder import FmuBuilder

    script = Path(script).resolve()
    if not script.is_file():
        raise FmuBuildError(f"FMU script {script} does not exist")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    module_name = script.stem
    project_files = [Path(p).resolve() for p in packages] + [Path(p).resolve() for p in extra_files]
    for path in project_files:
        if not path.exists():
            raise FmuBuildError(f"project file {path} does not exist")
    shim_binary = compile_shim() if shim else None
    ships_core = (SRC / "eddybrake").resolve() in project_files
    ccore = compiled_modules() if ships_core else []

    added_paths = [str(SRC), str(script.parent)]
    for path in added_paths:
        sys.path.insert(0, path)
    stale = sys.modules.pop(module_name, None)
    try:
        with tempfile.TemporaryDirectory(prefix="fmu_build_") as tmp:
            try:
                raw_fmu = FmuBuilder.build_FMU(script, dest=tmp, project_files=project_files,
                                               canGetAndSetFMUstate=True, canSerializeFMUstate=True)
            except Exception as exc:
                raise FmuBuildError(f"pythonfmu could not build {script}: "
                                    f"{type(exc).__name__}: {exc}") from exc
            raw_fmu = Path(raw_fmu)
            target = out_dir / raw_fmu.name
            _repack(raw_fmu, target, default_experiment, shim_binary, ccore)
    finally:
        for path in added_paths:
            try:
                sys.path.remove(path)
            except ValueError:
                pass
        sys.modules.pop(module_name, None)   # a later FMU load must import the FMU's copy
        if stale is not None:
            sys.modules[module_name] = stale
    return _validated(target) if validate else target


def _validated(target: Path) -> Path:
    """``target`` if ``fmpy validate`` finds no problem in it, else a FmuBuildError listing them."""
    from fmpy.validation import validate_fmu
    problems = validate_fmu(str(target))
    if problems:
        raise FmuBuildError(f"fmpy validate found {len(problems)} problem(s) in {target}:\n  "
                            + "\n  ".join(problems))
    return target


def _check_status_variable(xml: bytes) -> None:
    """The shim reads the Integer at value reference 0: it must be FmuSlave's fmi_status."""
    first = ET.fromstring(xml).find("ModelVariables/ScalarVariable")
    if (first is None or first.get("name") != "fmi_status" or first.get("valueReference") != "0"
            or first.find("Integer") is None):
        raise FmuBuildError("the FMI status shim needs a slave derived from fmu_common.FmuSlave "
                            "(Integer fmi_status at value reference 0); build with shim=False "
                            "(--no-shim) for a plain pythonfmu slave")


def _repack(raw_fmu: Path, target: Path, default_experiment: Optional[dict],
            shim_binary: Optional[Path], ccore: Sequence[Path] = ()) -> None:
    with zipfile.ZipFile(raw_fmu) as zin:
        raw_xml = zin.read("modelDescription.xml")
        if shim_binary is not None:
            _check_status_variable(raw_xml)
        xml = postprocess_model_description(raw_xml, default_experiment)
        model_identifier = ET.fromstring(xml).find("CoSimulation").get("modelIdentifier")
        linux_binary = f"binaries/linux64/{model_identifier}.so"
        tmp_target = target.with_suffix(f".{os.getpid()}.tmp")
        with zipfile.ZipFile(tmp_target, "w", compression=zipfile.ZIP_DEFLATED) as zout:
            zout.writestr("modelDescription.xml", xml)
            for info in zin.infolist():
                name = info.filename
                if name == "modelDescription.xml" or name.startswith("documentation/"):
                    continue
                if ("/__pycache__/" in name or name.endswith(".pyc") or _is_compiled_module(name)
                        or _offline(name)):
                    continue
                data = zin.read(name)
                if shim_binary is not None and name == linux_binary:
                    zout.writestr(f"binaries/linux64/{INNER_BINARY_NAME}", data)
                    zout.write(shim_binary, linux_binary)
                    continue
                zout.writestr(name, data)
            for module in ccore:      # this interpreter's build only (see the module docstring)
                zout.write(module, CCORE_RESOURCES + module.name)
            if shim_binary is not None:
                zout.writestr(f"resources/{SHIM_MARKER}",
                              "The linux64 binary is the eddybrake FMI status shim "
                              "(tools/fmi2_shim); pythonfmu's binary is pythonfmu-export.so.\n")
            zout.writestr("documentation/index.html", documentation_html(xml))
    os.replace(tmp_target, target)


# ---------------------------------------------------------------------------- FMI 3.0
#: Where the FMI 3.0 FMUs go (tools/build_fmus3.py, ``make fmus3``); the FMI 2.0 twins are in fmus/.
FMI3_OUT = REPO / "fmus" / "fmi3"
#: FMI 3.0 order of the children of fmiModelDescription
_ROOT_ORDER3 = ("ModelExchange", "CoSimulation", "ScheduledExecution", "UnitDefinitions",
                "TypeDefinitions", "LogCategories", "DefaultExperiment", "ModelVariables",
                "ModelStructure")
_FMI3_TYPES = ("Float32", "Float64", "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64",
               "UInt64", "Boolean", "String", "Binary", "Enumeration", "Clock")


def postprocess_model_description3(xml: bytes) -> bytes:
    """FMI 3.0 modelDescription.xml of pythonfmu3 with ``UnitDefinitions`` (tools/fmu_units.py,
    as the FMI 2.0 build) and the checks of :func:`postprocess_model_description`: every variable
    has a description, every Float64 a known unit, and there is a DefaultExperiment."""
    root = ET.fromstring(xml)
    problems, units = [], []
    for var in root.find("ModelVariables"):
        name = var.get("name")
        if var.tag not in _FMI3_TYPES:
            problems.append(f"variable {name!r} has the unknown type {var.tag}")
        if not (var.get("description") or "").strip():
            problems.append(f"variable {name!r} has no description")
        if var.tag == "Float64":
            if not var.get("unit"):
                problems.append(f"Float64 variable {name!r} has no unit")
            else:
                units.append(var.get("unit"))
    if root.find("DefaultExperiment") is None:
        problems.append("no DefaultExperiment (set default_experiment on the slave class)")
    if problems:
        raise FmuBuildError("modelDescription.xml (FMI 3.0): " + "; ".join(problems))
    unit_element = _unit_definitions(units)
    return _finish_model_description(root, unit_element if units else None, _ROOT_ORDER3, "PythonFMU3")


def fmi2_script_of(script3: Path) -> Path:
    """``src/target_fmu/target_body_fmi3.py`` -> ``src/target_fmu/target_body.py`` (the FMI 2.0
    script that declares the variables; shipped beside the FMI 3.0 one)."""
    script3 = Path(script3)
    if not script3.stem.endswith("_fmi3"):
        raise FmuBuildError(f"an FMI 3.0 script is named <fmi2 script>_fmi3.py, got {script3.name}")
    return script3.with_name(script3.stem[:-len("_fmi3")] + ".py")


def build_fmu3(script: Path | str, out_dir: Path | str = FMI3_OUT, validate: bool = True) -> Path:
    """Build an FMI 3.0 script (``src/*_fmu/*_fmi3.py``, fmu_common/fmi3.py) with pythonfmu3
    into ``out_dir/<modelIdentifier>.fmu``, in a fresh Python process (pythonfmu3 imports the
    script; this process may hold an FMU's copies of the packages).

    ``resources/`` gets the script, its FMI 2.0 script, ``src/eddybrake`` (with the compiled core
    modules of this interpreter, as :func:`build_fmu`), ``src/fmu_common`` and pythonfmu's Python
    files (FmuSlave derives from pythonfmu's Fmi2Slave); modelDescription.xml gets units
    (:func:`postprocess_model_description3`); ``canGetAndSetFMUState``,
    ``canSerializeFMUState`` and ``canHandleVariableCommunicationStepSize`` are on (pythonfmu3
    writes the last one false unless asked); ``fmpy validate`` must find no problem.
    """
    args = {"script": str(script), "out_dir": str(out_dir), "validate": validate}
    return _run_in_child("_build_fmu3_here", args, f"building {script} failed")


def _build_fmu3_here(script: str, out_dir: str, validate: bool = True) -> Path:
    import pythonfmu
    from pythonfmu3 import FmuBuilder as Fmu3Builder

    script = Path(script).resolve()
    script2 = fmi2_script_of(script)
    for path in (script, script2):
        if not path.is_file():
            raise FmuBuildError(f"FMU script {path} does not exist")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    ccore = compiled_modules()
    with tempfile.TemporaryDirectory(prefix="fmu_build3_") as tmp:
        fmi2_framework = Path(tmp) / "pythonfmu"
        fmi2_framework.mkdir()
        for file in Path(pythonfmu.__file__).parent.glob("*.py"):
            shutil.copy2(file, fmi2_framework)
        project_files = [SRC / "eddybrake", SRC / "fmu_common", script2, fmi2_framework]
        sys.path.insert(0, str(SRC))
        try:
            raw_fmu = Path(Fmu3Builder.build_FMU(script, dest=tmp, project_files=project_files,
                                                 canGetAndSetFMUState=True,
                                                 canSerializeFMUState=True,
                                                 canHandleVariableCommunicationStepSize=True))
        except Exception as exc:
            raise FmuBuildError(f"pythonfmu3 could not build {script}: "
                                f"{type(exc).__name__}: {exc}") from exc
        finally:
            sys.path.remove(str(SRC))
        target = out_dir / raw_fmu.name
        tmp_target = target.with_suffix(f".{os.getpid()}.tmp")
        with zipfile.ZipFile(raw_fmu) as zin, \
                zipfile.ZipFile(tmp_target, "w", compression=zipfile.ZIP_DEFLATED) as zout:
            zout.writestr("modelDescription.xml",
                          postprocess_model_description3(zin.read("modelDescription.xml")))
            for info in zin.infolist():
                name = info.filename
                if (name == "modelDescription.xml" or "/__pycache__/" in name
                        or name.endswith(".pyc") or _is_compiled_module(name)
                        or _offline(name, fmi3=True)):
                    continue
                zout.writestr(name, zin.read(name))
            for module in ccore:      # this interpreter's build only, as build_fmu
                zout.write(module, CCORE_RESOURCES + module.name)
        os.replace(tmp_target, target)
    return _validated(target) if validate else target

