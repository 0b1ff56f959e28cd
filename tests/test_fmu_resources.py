"""FMUs ship only what they run: every Python module in an FMU's ``resources/`` imports under the
FMU's runtime (this CPython with ``resources/`` first on ``sys.path``) with only the standard
library: ``python -I -S``, no site-packages, so no numpy, scipy or fmpy (tools/fmu_build.py,
OFFLINE_RESOURCES).  The FMUs are built fresh (conftest.project_fmus; one FMI 3.0 FMU here).
"""
from __future__ import annotations

import json
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest


_IMPORT_ALL = """
import importlib, json, sys
sys.path.insert(0, sys.argv[1])
bad = {}
for name in json.loads(sys.argv[2]):
    try:
        importlib.import_module(name)
    except BaseException as exc:          # SystemExit, ImportError, anything: the module does not run
        bad[name] = f"{type(exc).__name__}: {exc}"
print(json.dumps(bad))
"""


def _modules(resources: Path) -> list[str]:
    names = []
    for f in sorted(resources.rglob("*.py")):
        parts = list(f.relative_to(resources).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        if parts:
            names.append(".".join(parts))
    return names


def _unimportable(fmu: Path, tmp_path: Path) -> tuple[list[str], dict[str, str]]:
    folder = tmp_path / fmu.stem
    with zipfile.ZipFile(fmu) as zf:
        zf.extractall(folder)
    resources = folder / "resources"
    names = _modules(resources)
    out = subprocess.run([sys.executable, "-I", "-S", "-c", _IMPORT_ALL, str(resources), json.dumps(names)],
                         capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    return names, json.loads(out.stdout.splitlines()[-1])


def test_stdlib_only_interpreter_has_no_numpy():
    out = subprocess.run([sys.executable, "-I", "-S", "-c", "import numpy"], capture_output=True)
    assert out.returncode != 0


@pytest.mark.parametrize("name", ["target", "chaser", "controller"])
def test_every_module_of_an_fmi2_fmu_imports_with_only_the_stdlib(project_fmus, tmp_path, name):
    names, bad = _unimportable(project_fmus[name], tmp_path)
    assert "eddybrake" in names and "fmu_common.slave" in names and "pythonfmu.fmi2slave" in names
    assert "eddybrake.tensor_fem" not in names and "fmu_common.fmi3" not in names
    assert not bad, f"{project_fmus[name].name} ships modules it cannot import: {bad}"


def test_every_module_of_an_fmi3_fmu_imports_with_only_the_stdlib(tmp_path):
    pytest.importorskip("pythonfmu3")
    from tools.fmu_build import build_fmu3
    from tools.fmu_build import PROJECT_SCRIPTS3
    fmu = build_fmu3(PROJECT_SCRIPTS3["controller"], tmp_path / "fmus3")
    names, bad = _unimportable(fmu, tmp_path)
    assert "fmu_common.fmi3" in names and "eddybrake.tensor_fem" not in names
    assert not bad, f"{fmu.name} ships modules it cannot import: {bad}"
