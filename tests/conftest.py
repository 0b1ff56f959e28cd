"""Shared fixtures: the project's FMUs built once per test session into a temporary folder."""
from __future__ import annotations

from pathlib import Path

import pytest

from tools.fmu_build import PROJECT_SCRIPTS as SCRIPTS

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def project_fmus(tmp_path_factory) -> dict[str, Path]:
    """{'target': path, 'chaser': path, 'controller': path} of freshly built, validated FMUs."""
    from tools.fmu_build import build_fmu
    out = tmp_path_factory.mktemp("fmus")
    return {name: build_fmu(script, out) for name, script in SCRIPTS.items() if script.is_file()}
