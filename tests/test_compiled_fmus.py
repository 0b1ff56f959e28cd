"""The compiled physics core inside the FMUs: the fall-back, the forced Python path, the sanitizers.

* (a) An FMU whose compiled modules were removed from ``resources/eddybrake/`` still runs, on the
  pure-Python reference: ``physics_core`` reads ``python``, the reason is logged once (status
  warning), and its outputs equal those of the same FMU with ``EDDYBRAKE_PURE_PYTHON=1`` (the same
  Python code) and those of the compiled run (the compiled core follows the reference operation
  for operation: equal bits, ``tests/test_compiled_*.py``).
* (b) ``EDDYBRAKE_PURE_PYTHON=1`` forces the Python path of an FMU that ships the module.
* (c) The agreement tests ``tests/test_compiled_*.py`` once against an AddressSanitizer +
  UndefinedBehaviorSanitizer debug build of the modules (``tools/build_ccore.py --sanitize``),
  loaded from its own folder (``EDDYBRAKE_CCORE_DIR``) with the sanitizer runtimes preloaded.

The FMUs run in fresh interpreters without any other copy of ``eddybrake`` on ``sys.path`` (the
venv's editable install puts the repository's ``src/`` there, and ``eddybrake.PackagePath`` would
then find its modules), so each one runs on what its own ``resources/`` holds.  Without a compiled module in the
repository (not built, no compiler) the tests that need one skip, and fail when ``CI`` is set.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

from tests.sanitizer_support import (assert_asan_build, build_sanitized_ccore, preload_env,
                                     sanitizer_report)

REPO = Path(__file__).resolve().parents[1]
SRC = REPO / "src"
CSRC = SRC / "eddybrake" / "csrc"
CCORE_PREFIX = "resources/eddybrake/_c"
STEPS = 20
#: Relative tolerance of compiled against Python outputs: the compiled core gives the reference's
#: bits (same operations in the same order, -ffp-contract=off; tests/test_compiled_*.py assert
#: exact equality per step), so none.
AGREEMENT_RTOL = 0.0

#: Runs the FMUs of argv[1] (JSON list of paths) side by side, standalone (their own start
#: values, no connections), STEPS steps of 1 s; prints JSON: per FMU physics_core, the log
#: (status, category, text), the Real outputs after every step, and which eddybrake._c* modules
#: the process loaded (their files).
RUNNER = r"""
import json, os, sys
# no eddybrake but the FMUs' own: drop every entry with the package (the repository's src/, where
# the venv's editable install points, or any other copy)
sys.path[:] = [p for p in sys.path if not os.path.isfile(os.path.join(p or ".", "eddybrake", "__init__.py"))]
from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2StepFinishedTYPE)
paths, steps = json.loads(sys.argv[1]), int(sys.argv[2])
runs, keep = [], []
for k, path in enumerate(paths):
    md = read_model_description(path)
    byname = {v.name: v for v in md.modelVariables}
    log = []
    def on_log(env, instance, status, category, message, log=log):
        log.append([status, category.decode(), message.decode()])
    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(on_log)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    cb.stepFinished = fmi2StepFinishedTYPE()
    keep.append(cb)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName=f"fmu{k}")
    fmu.instantiate(callbacks=cb, loggingOn=False)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    outs = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    core = fmu.getString([byname["physics_core"].valueReference])[0].decode()
    runs.append(dict(fmu=fmu, outs=outs, log=log, core=core, rows=[]))
for step in range(steps):
    for r in runs:
        status = r["fmu"].doStep(float(step), 1.0)
        assert status in (0, None), (status, r["log"])
        r["rows"].append(r["fmu"].getReal(r["outs"]))
loaded = sorted(getattr(m, "__file__", "") or n for n, m in list(sys.modules.items()) if n.startswith("eddybrake._c"))
for r in runs:
    r["fmu"].terminate()
    r["fmu"].freeInstance()
print(json.dumps({"runs": [dict(core=r["core"], log=r["log"], rows=r["rows"]) for r in runs], "loaded": loaded}))
"""


def compiled_sources() -> list[Path]:
    return sorted(CSRC.glob("_c*.c"))


def need_compiled(what: str, names=("_cbodies", "_ccontroller")) -> None:
    """Skip (fail under CI) when the compiled modules ``names`` (default: those the FMUs' models
    use) have no source yet or are not built in the repository."""
    suffix = sysconfig.get_config_var("EXT_SUFFIX")
    no_source = [n for n in names if not (CSRC / f"{n}.c").is_file()]
    missing = [n for n in names if n not in no_source and not (SRC / "eddybrake" / (n + suffix)).is_file()]
    reason = None
    if no_source:
        reason = f"{what}: no source src/eddybrake/csrc/{{{','.join(no_source)}}}.c yet"
    elif missing:
        reason = f"{what}: compiled modules {missing} not built (make ccore)"
    if reason:
        if os.environ.get("CI"):
            pytest.fail(reason + " (CI is set: the compiled path must be tested)")
        pytest.skip(reason)


def strip_compiled(fmu: Path, out: Path) -> tuple[Path, list[str]]:
    """A copy of ``fmu`` in ``out`` without ``resources/eddybrake/_c*`` (the compiled modules)."""
    out.mkdir(parents=True, exist_ok=True)
    target = out / fmu.name
    removed = []
    with zipfile.ZipFile(fmu) as zin, zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as zout:
        for info in zin.infolist():
            if info.filename.startswith(CCORE_PREFIX):
                removed.append(info.filename)
                continue
            zout.writestr(info, zin.read(info.filename))
    return target, removed


def run_fmus(paths: list[Path], tmp: Path, pure_python: bool = False) -> dict:
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "EDDYBRAKE_PURE_PYTHON", "EDDYBRAKE_CCORE_DIR", "EDDYBRAKE_FMI_FAST")}
    if pure_python:
        env["EDDYBRAKE_PURE_PYTHON"] = "1"
    tmp.mkdir(parents=True, exist_ok=True)
    done = subprocess.run([sys.executable, "-c", RUNNER, json.dumps([str(p) for p in paths]), str(STEPS), str(REPO)],
                          capture_output=True, text=True, cwd=str(tmp), env=env, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


def core_messages(log: list) -> list:
    return [entry for entry in log if "physics core" in entry[2]]


#: The FMUs in the order the tests run them, and the compiled module each one's model uses.
NAMES = ("target", "chaser", "controller")
MODULE = {"target": "_cbodies", "chaser": "_cbodies", "controller": "_ccontroller"}


@pytest.fixture(scope="module")
def fmus(project_fmus) -> list[Path]:
    return [project_fmus[n] for n in NAMES]


@pytest.fixture(scope="module")
def stripped(fmus, tmp_path_factory) -> list[Path]:
    out = tmp_path_factory.mktemp("stripped")
    paths = []
    for fmu in fmus:
        path, removed = strip_compiled(fmu, out)
        if compiled_sources():
            assert removed, f"{fmu.name} ships no compiled module to remove"
        paths.append(path)
    return paths


def test_fmus_ship_this_interpreters_modules_only(fmus):
    """Each FMU carries one compiled module per csrc/_c*.c, built for this interpreter, and no C
    sources (tools/fmu_build.py)."""
    need_compiled("shipping", [p.stem for p in compiled_sources()] or ["_c*"])
    suffix = sysconfig.get_config_var("EXT_SUFFIX")
    expected = sorted(f"{CCORE_PREFIX}{s.stem[2:]}{suffix}" for s in compiled_sources())
    for fmu in fmus:
        names = zipfile.ZipFile(fmu).namelist()
        assert sorted(n for n in names if n.startswith(CCORE_PREFIX)) == expected, fmu.name
        assert not [n for n in names if n.startswith("resources/eddybrake/csrc/")], fmu.name


def test_without_the_module_the_fmus_run_the_reference_and_say_so_once(fmus, stripped, tmp_path):
    """(a) The FMUs with their compiled modules removed run on the Python reference: outputs
    equal to the same FMUs forced to Python and to the compiled run; physics_core 'python'; one
    warning with the reason."""
    bare = run_fmus(stripped, tmp_path / "stripped")
    assert bare["loaded"] == [], "a compiled module was found although it was removed"
    forced = run_fmus(fmus, tmp_path / "forced", pure_python=True)
    for name, fmu, b, f in zip(NAMES, fmus, bare["runs"], forced["runs"]):
        assert b["core"] == "python", fmu.name
        assert b["rows"] == f["rows"], f"{fmu.name}: the fall-back differs from the Python reference"
        messages = core_messages(b["log"])
        assert len(messages) == 1, (fmu.name, b["log"])
        status, category, text = messages[0]
        assert status == 1 and category == "logStatusWarning", messages
        if (CSRC / f"{MODULE[name]}.c").is_file():
            assert f"eddybrake.{MODULE[name]} cannot be loaded" in text, text
    need_compiled("compiled against fall-back")
    compiled = run_fmus(fmus, tmp_path / "compiled")
    assert compiled["loaded"], "the FMUs loaded no compiled module"
    assert not [f for f in compiled["loaded"] if Path(f).resolve().is_relative_to(REPO)], compiled["loaded"]
    for fmu, b, c in zip(fmus, bare["runs"], compiled["runs"]):
        assert c["core"] == "compiled", fmu.name
        assert core_messages(c["log"]) == [], c["log"]
        if AGREEMENT_RTOL == 0.0:
            assert c["rows"] == b["rows"], f"{fmu.name}: compiled and Python outputs differ"
        else:
            for rc, rb in zip(c["rows"], b["rows"]):
                assert all(abs(x - y) <= AGREEMENT_RTOL * max(abs(x), abs(y)) for x, y in zip(rc, rb))


def test_environment_variable_forces_the_python_path(fmus, tmp_path):
    """(b) EDDYBRAKE_PURE_PYTHON=1: physics_core 'python' although the module is shipped, and the
    reason logged once with status OK (it was asked for)."""
    forced = run_fmus(fmus, tmp_path, pure_python=True)
    assert forced["loaded"] == []
    for fmu, run in zip(fmus, forced["runs"]):
        assert run["core"] == "python", fmu.name
        messages = core_messages(run["log"])
        # loggingOn=False: an OK-status message is not handed to the host (the shim filters it)
        assert all(status == 0 for status, _, _ in messages) and len(messages) <= 1, messages


# ------------------------------------------------------------------------------------- sanitizers
@pytest.mark.slow
def test_agreement_tests_under_asan_and_ubsan(tmp_path):
    """(c) tests/test_compiled_*.py against the ASan + UBSan build, in a child with the runtimes
    preloaded (CPython itself is not instrumented; leak detection off: the interpreter keeps
    memory until exit by design).  CI=1 in the child: a module that does not load fails."""
    need_compiled("sanitizers", [p.stem for p in compiled_sources()] or ["_c*"])
    env = preload_env({k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "EDDYBRAKE_PURE_PYTHON")})
    out = build_sanitized_ccore(tmp_path / "asan")
    names = [s.stem for s in compiled_sources()]
    env.update(EDDYBRAKE_CCORE_DIR=str(out), CI="1")
    probe = ("import sys; sys.path.insert(0, 'src'); from eddybrake import compiled\n"
             f"for name in {names!r}:\n"
             "    module, reason = compiled.load(name)\n"
             "    assert module is not None, reason\n"
             "    print(module.__file__)\n")
    loaded = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, cwd=str(REPO), env=env,
                            timeout=120)
    assert loaded.returncode == 0, loaded.stderr[-3000:]
    files = loaded.stdout.split()
    assert len(files) == len(names) and all(Path(f).parent == out for f in files), files
    assert_asan_build(Path(files[0]), "the module in the sanitizer folder")
    tests = sorted(str(p.relative_to(REPO)) for p in (REPO / "tests").glob("test_compiled_*.py")
                   if p.name != Path(__file__).name)
    if not tests:
        pytest.skip("no agreement tests (tests/test_compiled_*.py) yet")
    done = subprocess.run([sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *tests],
                          capture_output=True, text=True, cwd=str(REPO), env=env, timeout=900)
    tail = (done.stdout[-4000:] + done.stderr[-4000:])
    assert done.returncode == 0, tail
    assert not sanitizer_report(tail), tail
    assert " skipped" not in done.stdout.splitlines()[-1], tail


# ------------------------------------------------------------------------------------- run.py
def _summary(tmp: Path, pure_python: bool) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("EDDYBRAKE_PURE_PYTHON", "EDDYBRAKE_CCORE_DIR")}
    if pure_python:
        env["EDDYBRAKE_PURE_PYTHON"] = "1"
    subprocess.run([sys.executable, str(REPO / "orchestrator" / "run.py"), str(REPO / "ssp" / "ariane4.ssp"),
                    "--stop-time", "3", "--output-dir", str(tmp), "--quiet", "--no-plots"],
                   check=True, env=env, cwd=str(REPO), timeout=300)
    return json.loads((tmp / "summary.json").read_text())


def test_run_summary_tells_the_path_of_each_fmu(tmp_path):
    """summary.json's physics_core: each FMU's variable after initialization."""
    if not (REPO / "ssp" / "ariane4.ssp").is_file():
        pytest.skip("ssp/ariane4.ssp not built (make ssp)")
    forced = _summary(tmp_path / "python", pure_python=True)
    assert forced["physics_core"] == {"controller": "python", "target": "python", "chaser": "python"}
    need_compiled("run.py on the compiled path")
    auto = _summary(tmp_path / "auto", pure_python=False)
    assert auto["physics_core"] == {"controller": "compiled", "target": "compiled", "chaser": "compiled"}
