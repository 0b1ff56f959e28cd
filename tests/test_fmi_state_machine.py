"""FMI 2.0 state machine conformance of our three FMUs, driven by a C host (docs/interop.md,
"State machine").

``tests/fixtures/fmi_fsm_host.c`` (compiled here with the machine's ``cc`` against fmpy's FMI 2.0
headers) ``dlopen``s an extracted FMU's ``binaries/linux64/<modelIdentifier>.so`` and runs
seeded random call sequences, legal and illegal per the co-simulation state table of FMI 2.0.4
(section 4.2.4): doStep before initialisation or after terminate, set after terminate, gets and
sets of unknown value references, sets of parameters in states that do not allow them, NaN, inf
and out-of-range parameters and inputs, bad step sizes, fmi2Instantiate with a wrong GUID or
type, fmi2FreeInstance(NULL), FMU state get/set/free and serialize round trips (also of
corrupted buffers), reset, status inquiries.  The host keeps its own model of the instance (the
state and which values are bad) and checks each answer: fmi2Error with a message for every
illegal call, fmi2Error naming the variable for a bad value, fmi2OK/fmi2Warning otherwise, no
crash, no hang (a per-sequence alarm).  Every ``REF_EVERY`` sequences and at the end a fresh
instance makes the reference run, which must equal bit for bit the one made before any fuzzing.

What "legal" means is computed here from fmpy's reading of the modelDescription.xml with the
standard's rules (which variables may be set in which state), independently of the FMU's status
shim, which applies the same table from its own reading of the file.

Cost: pythonfmu embeds CPython in the process, once; every fmi2Instantiate creates one more Python
slave object in that interpreter (the modules are imported once), so one process per FMU runs all
its sequences, the three FMUs in parallel.  ``SEQUENCES`` per FMU, seed ``SEED``: the figures of a
run are in docs/interop.md.  A failing sequence k replays alone with
``fmi_fsm_host BINARY SPEC SEED k 1``.
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import time
import zipfile
from pathlib import Path

import pytest

from tests.sanitizer_support import (assert_asan_build, build_sanitized_ccore, c_compiler, preload_env,
                                     sanitizer_report)

REPO = Path(__file__).resolve().parents[1]
FIXTURES = Path(__file__).resolve().parent / "fixtures"
FMUS = ("TargetBody", "ChaserBody", "PdController")
SCRIPT_OF = {"TargetBody": "target", "ChaserBody": "chaser", "PdController": "controller"}
SEED = 20261220
SEQUENCES = int(os.environ.get("EDDYBRAKE_FSM_SEQUENCES", "10000"))   # per FMU
SANITIZER_SEQUENCES = int(os.environ.get("EDDYBRAKE_FSM_SANITIZER_SEQUENCES", "3000"))   # per FMU
REF_EVERY = 500
REF_STEPS, REF_H = 20, 1.0
TIMEOUT_S = 30            # per sequence (alarm in the host)

_DEFAULT_INITIAL = {"parameter": "exact", "calculatedParameter": "calculated", "input": None,
                    "independent": None}


def settable(causality: str, variability: str, initial: str | None) -> tuple[int, int, int]:
    """FMI 2.0.4 section 4.2.4, the footnotes of fmi2SetXXX for co-simulation: may the host set
    the variable in (Instantiated, InitializationMode, StepComplete)?  Inputs also in
    Instantiated (their start values)."""
    if initial is None:
        initial = "exact" if variability == "constant" else _DEFAULT_INITIAL.get(causality, "calculated")
    if variability == "constant" or causality == "independent":
        return 0, 0, 0
    is_input = causality == "input"
    return (int(is_input or initial in ("exact", "approx")), int(is_input or initial == "exact"),
            int(is_input or (causality == "parameter" and variability == "tunable")))


def _number(value) -> str:
    if value is None or value == "":
        return "nan"
    if isinstance(value, str) and value.lower() in ("true", "false"):
        return "1" if value.lower() == "true" else "0"
    try:
        return repr(float(value))
    except ValueError:
        return "nan"


def write_spec(folder: Path, path: Path) -> dict:
    """The host's description of the FMU (see the fixture's header); returns counts."""
    from fmpy import read_model_description
    md = read_model_description(str(folder))
    types = {"Real": 0, "Integer": 1, "Enumeration": 1, "Boolean": 2, "String": 3}
    lines = [f"guid {md.guid}", f"resources {(folder / 'resources').as_uri()}", f"timeout {TIMEOUT_S}",
             f"refsteps {REF_STEPS} {REF_H!r}", f"refevery {REF_EVERY}"]
    counts = {"variables": 0, "outputs": 0}
    for v in md.modelVariables:
        kind = {"parameter": 1, "input": 2}.get(v.causality, 0)
        flags = settable(v.causality, v.variability, v.initial)
        lines.append(f"var {types[v.type]} {v.valueReference} {flags[0]} {flags[1]} {flags[2]} {kind} "
                     f"{_number(v.start) if v.type != 'String' else 'nan'} {_number(v.min)} {_number(v.max)} {v.name}")
        counts["variables"] += 1
        if v.type == "Real" and v.causality == "output":
            lines.append(f"out {v.valueReference}")
            counts["outputs"] += 1
    path.write_text("\n".join(lines) + "\n")
    return counts


def _cc() -> str:
    cc = c_compiler()
    if cc is None:
        if os.environ.get("CI"):
            pytest.fail("no C compiler in CI")
        pytest.skip("no C compiler")
    return cc


def compile_host(out: Path, sanitize: bool = False) -> Path:
    import fmpy
    flags = ["-O1", "-g", "-fno-omit-frame-pointer", "-fsanitize=address,undefined"] if sanitize else ["-O2"]
    subprocess.run([_cc(), *flags, "-Wall", "-Wextra", "-Werror", f"-I{Path(fmpy.__file__).parent / 'c-code'}",
                    str(FIXTURES / "fmi_fsm_host.c"), "-o", str(out), "-ldl", "-lm"], check=True)
    return out


def _fmu_files(project_fmus_factory) -> dict[str, Path]:
    """fmus/<Name>.fmu when its shim is the current tools/fmi2_shim source, else fresh builds."""
    from tools.fmu_build import compile_shim
    shim = compile_shim().read_bytes()
    found = {}
    for name in FMUS:
        fmu = REPO / "fmus" / f"{name}.fmu"
        if fmu.is_file():
            with zipfile.ZipFile(fmu) as z:
                if z.read(f"binaries/linux64/{name}.so") == shim:
                    found[name] = fmu
    if len(found) < len(FMUS):
        built = project_fmus_factory()
        found = {name: built[SCRIPT_OF[name]] for name in FMUS}
    return found


@pytest.fixture(scope="module")
def fmus(request, tmp_path_factory) -> dict[str, Path]:
    return _fmu_files(lambda: request.getfixturevalue("project_fmus"))


def extract(fmu: Path, folder: Path) -> Path:
    with zipfile.ZipFile(fmu) as z:
        z.extractall(folder)
    return folder


def run_hosts(host: Path, folders: dict[str, Path], sequences: int, env: dict, tmp: Path) -> dict[str, dict]:
    """One host process per FMU, in parallel; returns {name: {returncode, stdout, stderr, figures}}."""
    procs = {}
    for name, folder in folders.items():
        spec = tmp / f"{name}.spec"
        write_spec(folder, spec)
        out, err = open(tmp / f"{name}.out", "w"), open(tmp / f"{name}.err", "w")
        procs[name] = (subprocess.Popen([str(host), str(folder / "binaries" / "linux64" / f"{name}.so"), str(spec),
                                         str(SEED), "0", str(sequences)], stdout=out, stderr=err, env=env,
                                        cwd=str(folder)), out, err)
    results = {}
    deadline = time.monotonic() + 60 + sequences * 0.5
    for name, (proc, out, err) in procs.items():
        try:
            proc.wait(timeout=max(1.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        out.close()
        err.close()
        stdout, stderr = (tmp / f"{name}.out").read_text(), (tmp / f"{name}.err").read_text()
        m = re.search(r"done sequences (\d+) calls (\d+) illegal (\d+) failures (\d+) refruns (\d+) seconds ([\d.]+)",
                      stdout)
        figures = dict(zip(("sequences", "calls", "illegal", "failures", "refruns", "seconds"),
                           (float(x) for x in m.groups()))) if m else None
        results[name] = {"returncode": proc.returncode, "stdout": stdout, "stderr": stderr, "figures": figures}
    return results


def _explain(name: str, r: dict) -> str:
    last = re.findall(r"^seq (\d+)$", r["stdout"], re.M)
    hint = ""
    if r["returncode"] is not None and r["returncode"] < 0:
        hint = f" (signal {-r['returncode']}, in the 1000 sequences from seq {last[-1] if last else '?'})"
    return (f"{name}: exit {r['returncode']}{hint}\n" + "\n".join(r["stdout"].splitlines()[-30:])
            + "\n--- stderr\n" + r["stderr"][-4000:])


def _clean_env() -> dict:
    return {k: v for k, v in os.environ.items()
            if k not in ("PYTHONPATH", "LD_PRELOAD", "EDDYBRAKE_PURE_PYTHON", "EDDYBRAKE_CCORE_DIR",
                         "EDDYBRAKE_FMI_FAST", "FMU_LIBPYTHON")}


def test_settable_rules_follow_the_standard():
    """The oracle's own table (section 4.2.4 footnotes) on the cases our FMUs have."""
    assert settable("parameter", "fixed", None) == (1, 1, 0)
    assert settable("parameter", "tunable", None) == (1, 1, 1)
    assert settable("input", "continuous", None) == (1, 1, 1)
    assert settable("output", "continuous", None) == (0, 0, 0)
    assert settable("calculatedParameter", "fixed", None) == (0, 0, 0)
    assert settable("local", "discrete", "exact") == (1, 1, 0)
    assert settable("output", "constant", None) == (0, 0, 0)
    assert settable("output", "continuous", "approx") == (1, 0, 0)


@pytest.mark.slow
def test_random_call_sequences_on_the_three_fmus(fmus, tmp_path):
    """SEQUENCES sequences per FMU: no failure, no crash, no hang; the reference runs agree."""
    host = compile_host(tmp_path / "fmi_fsm_host")
    folders = {name: extract(fmu, tmp_path / name) for name, fmu in fmus.items()}
    started = time.monotonic()
    results = run_hosts(host, folders, SEQUENCES, _clean_env(), tmp_path)
    wall = time.monotonic() - started
    for name, r in results.items():
        assert r["returncode"] == 0 and r["figures"] is not None, _explain(name, r)
        f = r["figures"]
        assert f["sequences"] == SEQUENCES and f["failures"] == 0, _explain(name, r)
        assert f["refruns"] >= SEQUENCES // REF_EVERY + 1
        assert f["illegal"] > SEQUENCES, f           # illegal calls are a large part of the mix
    total = sum(r["figures"]["sequences"] for r in results.values())
    calls = sum(r["figures"]["calls"] for r in results.values())
    illegal = sum(r["figures"]["illegal"] for r in results.values())
    print(f"\nFSM fuzz: {total:.0f} sequences, {calls:.0f} calls ({illegal:.0f} illegal), "
          f"{wall:.1f} s wall for the three FMUs in parallel; per FMU: "
          + ", ".join(f"{n} {r['figures']['seconds']:.1f} s" for n, r in results.items()))


@pytest.mark.slow
def test_random_call_sequences_under_asan_and_ubsan(fmus, tmp_path):
    """The same host, itself instrumented, against the FMUs with their shim and compiled core
    rebuilt with AddressSanitizer + UndefinedBehaviorSanitizer: no report.  CPython and
    pythonfmu's binary are not instrumented; ASAN_OPTIONS=detect_leaks=0 because the embedded
    interpreter keeps its memory until exit by design (pythonfmu never finalizes it)."""
    env = preload_env(_clean_env())
    import fmpy
    from tools.fmu_build import libpython_path
    ccore = build_sanitized_ccore(tmp_path / "ccore")
    shim = tmp_path / "shim_asan.so"
    subprocess.run([_cc(), "-O1", "-g", "-fno-omit-frame-pointer", "-fsanitize=address,undefined",
                    "-fno-sanitize-recover=undefined", "-shared", "-fPIC", "-fvisibility=hidden",
                    "-Wl,-z,nodelete", "-Wall", "-Werror", f"-I{Path(fmpy.__file__).parent / 'c-code'}",
                    f'-DSHIM_LIBPYTHON="{libpython_path()}"', str(REPO / "tools" / "fmi2_shim" / "fmi2_status_shim.c"),
                    "-o", str(shim), "-ldl", "-lpthread"], check=True)
    folders = {}
    for name, fmu in fmus.items():
        folder = extract(fmu, tmp_path / name)
        shutil.copy2(shim, folder / "binaries" / "linux64" / f"{name}.so")
        shipped = sorted((folder / "resources" / "eddybrake").glob("_c*.so"))
        assert shipped, f"{name} ships no compiled core"
        for module in shipped:
            shutil.copy2(ccore / module.name, module)
        assert_asan_build(shipped[0], str(shipped[0]))
        folders[name] = folder
    host = compile_host(tmp_path / "fmi_fsm_host_asan", sanitize=True)
    results = run_hosts(host, folders, SANITIZER_SEQUENCES, env, tmp_path)
    for name, r in results.items():
        report = sanitizer_report(r["stderr"])
        assert not report and r["returncode"] == 0 and r["figures"] is not None, _explain(name, r)
        assert r["figures"]["failures"] == 0, _explain(name, r)
        # the instrumented modules were the ones loaded: no fall-back to the Python core (its
        # warning is among the first warnings the host prints)
        assert "physics core" not in r["stdout"], _explain(name, r)
    print("\nFSM fuzz under ASan+UBSan: " + ", ".join(
        f"{n} {r['figures']['sequences']:.0f} sequences {r['figures']['seconds']:.1f} s" for n, r in results.items()))
