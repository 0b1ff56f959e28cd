"""Build a pythonfmu 0.7 slave script into a self-contained, validated FMI 2.0 CS FMU.

Steps of :func:`build_fmu` (details in docs/fmu_build.md):

1. ``pythonfmu.builder.FmuBuilder.build_FMU`` packs the script, pythonfmu's own Python files
   and the project packages ``src/eddybrake`` and ``src/fmu_common`` into ``resources/`` (the
   FMU's Python puts ``resources/`` first on ``sys.path``, so they import with only CPython and
   the standard library), with ``canGetAndSetFMUstate`` and ``canSerializeFMUstate`` on.
2. :func:`postprocess_model_description` (tools/fmu_model_description.py) adds what pythonfmu
   does not write: ``UnitDefinitions`` (SI base-unit exponents, tools/fmu_units.py), checks that
   every Real has a ``unit`` and every variable a ``description``, rebuilds ``ModelStructure``
   (Outputs and InitialUnknowns), makes sure there is a ``DefaultExperiment`` and writes
   ``generationDateAndTime`` as ``YYYY-MM-DDThh:mm:ssZ`` (UTC, as FMI 2.0 and VDMCheck want).
   The compiled modules of the physics core (``eddybrake/_c*<EXT_SUFFIX>``, built from
   ``src/eddybrake/csrc`` by tools/build_ccore.py, again here when missing or older than their
   sources) are shipped in ``resources/eddybrake/`` for this interpreter and platform; the C
   sources (``csrc/``) and modules built for other interpreters are not (an importing machine
   cannot rebuild them without a compiler and this Python's headers: where the shipped module
   does not load it runs the pure-Python reference, src/eddybrake/compiled.py).  Offline tools
   (``eddybrake/tensor_fem.py``, numpy/scipy; ``data/_make_igrf14.py``) and, in an FMI 2.0 FMU,
   ``fmu_common/fmi3.py`` are left out: an FMU ships only what it runs (OFFLINE_RESOURCES;
   tools/fmu_resources.py says what is shipped).
3. The linux64 binary is replaced by the status shim (tools/fmi2_shim/fmi2_status_shim.c,
   compiled with ``cc`` and cached in build/fmi2_shim/ by tools/fmu_shim.py), which loads the
   untouched pythonfmu binary shipped next to it as ``pythonfmu-export.so``;
   ``documentation/index.html`` lists the variables; the FMU is re-zipped.
4. ``fmpy.validation.validate_fmu`` must report no problem, else :class:`FmuBuildError`
   (tools/fmu_errors.py).

:func:`build_fmu3` does the same for the FMI 3.0 twins with pythonfmu3.  This module is the
build; the names callers used to import from it when it held every step are re-exported
(``__all__``).
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path
from typing import Iterable, Optional, Sequence
from xml.etree import ElementTree as ET

try:
    from tools.fmu_errors import FmuBuildError
    from tools.fmu_model_description import (documentation_html, fmi2_date_and_time,
                                             postprocess_model_description,
                                             postprocess_model_description3)
    from tools.fmu_resources import (CCORE_RESOURCES, FMI3_ONLY_RESOURCES, OFFLINE_RESOURCES,
                                     compiled_modules, left_out, write_compiled_modules)
    from tools.fmu_shim import (INNER_BINARY_NAME, SHIM_MARKER, SHIM_MARKER_TEXT,
                                check_status_variable, compile_shim, fmi_headers_dir,
                                libpython_path)
except ImportError:  # run as a script from tools/
    from fmu_errors import FmuBuildError
    from fmu_model_description import (documentation_html, fmi2_date_and_time,
                                       postprocess_model_description,
                                       postprocess_model_description3)
    from fmu_resources import (CCORE_RESOURCES, FMI3_ONLY_RESOURCES, OFFLINE_RESOURCES,
                               compiled_modules, left_out, write_compiled_modules)
    from fmu_shim import (INNER_BINARY_NAME, SHIM_MARKER, SHIM_MARKER_TEXT, check_status_variable,
                          compile_shim, fmi_headers_dir, libpython_path)

#: The names callers import from here (the build, and those of the modules it is made of).
__all__ = ["PROJECT_SCRIPTS", "PROJECT_SCRIPTS3", "DEFAULT_PACKAGES", "FMI3_OUT", "FmuBuildError",
           "build_fmu", "build_fmu3", "fmi2_script_of",
           "postprocess_model_description", "postprocess_model_description3",
           "documentation_html", "fmi2_date_and_time",
           "compile_shim", "libpython_path", "fmi_headers_dir", "INNER_BINARY_NAME", "SHIM_MARKER",
           "compiled_modules", "CCORE_RESOURCES", "OFFLINE_RESOURCES", "FMI3_ONLY_RESOURCES"]

REPO = Path(__file__).resolve().parents[1]
SRC = REPO / "src"
DEFAULT_PACKAGES = (SRC / "eddybrake", SRC / "fmu_common")
#: The project's FMI 2.0 FMU scripts by short name (make fmus, the tests' and benches' builds);
#: the FMI 3.0 twins are PROJECT_SCRIPTS3 (``<script>_fmi3.py`` beside each).
PROJECT_SCRIPTS = {
    "target": SRC / "target_fmu" / "target_body.py",
    "chaser": SRC / "chaser_fmu" / "chaser_body.py",
    "controller": SRC / "controller_fmu" / "pd_controller.py",
    "sensor": SRC / "sensor_fmu" / "pose_sensor.py",
}
PROJECT_SCRIPTS3 = {name: script.with_name(script.stem + "_fmi3.py") for name, script in PROJECT_SCRIPTS.items()}

#: Where the FMI 3.0 FMUs go (tools/build_fmus3.py, ``make fmus3``); the FMI 2.0 twins are in fmus/.
FMI3_OUT = REPO / "fmus" / "fmi3"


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


def _repack(raw_fmu: Path, target: Path, default_experiment: Optional[dict],
            shim_binary: Optional[Path], ccore: Sequence[Path] = ()) -> None:
    with zipfile.ZipFile(raw_fmu) as zin:
        raw_xml = zin.read("modelDescription.xml")
        if shim_binary is not None:
            check_status_variable(raw_xml)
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
                if left_out(name):
                    continue
                data = zin.read(name)
                if shim_binary is not None and name == linux_binary:
                    zout.writestr(f"binaries/linux64/{INNER_BINARY_NAME}", data)
                    zout.write(shim_binary, linux_binary)
                    continue
                zout.writestr(name, data)
            write_compiled_modules(zout, ccore)   # this interpreter's build only (module docstring)
            if shim_binary is not None:
                zout.writestr(f"resources/{SHIM_MARKER}", SHIM_MARKER_TEXT)
            zout.writestr("documentation/index.html", documentation_html(xml))
    os.replace(tmp_target, target)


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
                if name == "modelDescription.xml" or left_out(name, fmi3=True):
                    continue
                zout.writestr(name, zin.read(name))
            write_compiled_modules(zout, ccore)   # this interpreter's build only, as build_fmu
        os.replace(tmp_target, target)
    return _validated(target) if validate else target
