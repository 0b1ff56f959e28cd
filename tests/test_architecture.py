"""The layers of docs/architecture.md hold: ``src/`` <- ``orchestrator/`` <- ``tools/`` <- ``bench/``.

Every ``import`` in a layer's Python files (at module level or inside functions, parsed with
``ast``, not executed) names only its own layer or a lower one.  A module is placed in a layer
by where its file lives: ``src/<pkg>/`` (eddybrake, fmu_common, the FMU scripts), ``orchestrator/``,
``tools/``, ``bench/``; the scripts of ``ssp/`` (make_cases.py) stand with ``tools/``.  Bare imports
of a sibling script (``import cases_bench`` in bench/, run with its folder on ``sys.path``) count
as the sibling's layer.  Third-party and standard-library modules belong to no layer.

The same parse keeps the code free of unused imports (pyflakes' F401, without pyflakes): a name an
``import`` binds must be used in the module, listed in its ``__all__`` (a re-export) or marked
``# noqa: F401`` on the statement; ``__init__.py`` files (package interfaces) are not checked.
"""
from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
LAYERS = ["src", "orchestrator", "tools", "bench"]
RANK = {name: i for i, name in enumerate(LAYERS)}
# folder -> layer its .py files belong to
FOLDERS = {"src": "src", "orchestrator": "orchestrator", "tools": "tools", "bench": "bench", "ssp": "tools"}


def _files(folder):
    return sorted(p for p in (REPO / folder).rglob("*.py") if ".venv" not in p.parts and "build" not in p.parts)


def _module_layers():
    """Top-level importable name -> layer (packages and scripts of every layer folder)."""
    names = {"orchestrator": "orchestrator", "tools": "tools", "bench": "bench"}
    for pkg in (REPO / "src").iterdir():
        if pkg.is_dir() and any(pkg.glob("*.py")):
            names[pkg.name] = "src"                        # eddybrake, fmu_common, chaser_fmu, ...
            for script in pkg.glob("*.py"):                # FMU scripts import their siblings bare
                names.setdefault(script.stem, "src")
    for folder, layer in FOLDERS.items():
        if folder == "src":
            continue
        for script in (REPO / folder).glob("*.py"):
            if script.stem != "__init__":
                names.setdefault(script.stem, layer)
    return names


def _imports(path):
    """(line, module) of every absolute import in ``path``."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.lineno, node.module


def _violations():
    names = _module_layers()
    found = []
    for folder, layer in FOLDERS.items():
        for path in _files(folder):
            for line, module in _imports(path):
                target = names.get(module.split(".")[0])
                if target is not None and RANK[target] > RANK[layer]:
                    found.append(f"{path.relative_to(REPO)}:{line}: {layer} imports {module} ({target})")
    return found


def _unused_imports(path):
    """(line, name) of every name bound by an import of ``path`` and never used (see above)."""
    text = path.read_text(encoding="utf-8")
    tree = ast.parse(text, filename=str(path))
    lines = text.splitlines()
    bound = {}
    for node in ast.walk(tree):
        if not isinstance(node, (ast.Import, ast.ImportFrom)):
            continue
        if isinstance(node, ast.ImportFrom) and node.module == "__future__":
            continue
        statement = " ".join(lines[node.lineno - 1:node.end_lineno])
        if re.search(r"#\s*noqa(?!:)|#\s*noqa:[^#]*F401", statement):
            continue
        for alias in node.names:
            if alias.name != "*":
                bound.setdefault(alias.asname or alias.name.split(".")[0], node.lineno)
    used = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Name):
            used.add(node.id)
        elif isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "__all__"
                                                  for t in node.targets):
            used.update(c.value for c in ast.walk(node.value) if isinstance(c, ast.Constant))
        annotations = []
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            annotations = [a.annotation for a in node.args.args + node.args.kwonlyargs
                           + node.args.posonlyargs] + [node.returns]
        elif isinstance(node, (ast.AnnAssign, ast.arg)):
            annotations = [node.annotation]
        for a in annotations:                      # quoted annotations: "Path | None"
            if isinstance(a, ast.Constant) and isinstance(a.value, str):
                used.update(re.findall(r"[A-Za-z_]\w*", a.value))
    return sorted((line, name) for name, line in bound.items() if name not in used)


CHECKED = ["src", "orchestrator", "tools", "bench", "ssp", "tests"]


def test_no_unused_imports():
    bad = [f"{p.relative_to(REPO)}:{line}: '{name}' imported but unused"
           for folder in CHECKED for p in _files(folder) if p.name != "__init__.py"
           for line, name in _unused_imports(p)]
    assert not bad, "\n".join(bad)


def test_the_unused_import_check_sees_one(tmp_path):
    f = tmp_path / "m.py"
    f.write_text("import os\nimport sys  # noqa: F401\nfrom a import (b,\n    c)\nimport json\n"
                 "__all__ = ['b']\ndef f(x: 'c') -> None:\n    return json\n")
    assert _unused_imports(f) == [(1, "os")]


def test_layer_map_names_every_package():
    names = _module_layers()
    for pkg in ("eddybrake", "fmu_common", "orchestrator", "tools", "bench"):
        assert pkg in names
    assert names["eddybrake"] == "src" and names["pack_ssp"] == "tools"


def test_nothing_imports_upward():
    bad = _violations()
    assert not bad, "upward imports (docs/architecture.md, Layers):\n" + "\n".join(bad)


def test_the_check_sees_an_upward_import(tmp_path, monkeypatch):
    """The parser finds an import inside a function (the form the old validate.py -> tools one had)."""
    f = tmp_path / "m.py"
    f.write_text("def f():\n    from tools.pack_ssp import pack\n")
    assert list(_imports(f)) == [(2, "tools.pack_ssp")]


def test_docs_architecture_matches_the_code():
    """docs/architecture.md states the layers in this order and every file it names exists."""
    doc = (REPO / "docs" / "architecture.md").read_text(encoding="utf-8")
    assert "    " + "  <-  ".join(LAYERS) + "\n" in doc
    named = set(re.findall(r"`?((?:src|orchestrator|tools|bench|ssp|tests|docs)/[\w/]+\.(?:py|md|c))`?", doc))
    named |= {f"orchestrator/{m}" for m in re.findall(r"`(\w+\.py)`", doc)
              if not any(n.endswith("/" + m) for n in named)}
    missing = []
    for path in sorted(named):
        if not (REPO / path).exists() and not any(REPO.glob(f"*/{path.split('/')[-1]}")) \
                and not any(REPO.glob(f"*/*/{path.split('/')[-1]}")):
            missing.append(path)
    assert len(named) > 20 and not missing, f"docs/architecture.md names files that do not exist: {missing}"


@pytest.mark.parametrize("layer", LAYERS)
def test_every_layer_folder_exists(layer):
    assert (REPO / layer).is_dir()
