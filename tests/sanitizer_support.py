"""The AddressSanitizer + UndefinedBehaviorSanitizer runs of the tests, in one place.

Used by tests/test_compiled_fmus.py (the agreement tests against the sanitizer build of the
compiled core) and tests/test_fmi_state_machine.py (random FMI call sequences against FMUs whose
shim and compiled core are sanitizer builds).  Both run a child process with the sanitizer
runtimes preloaded, since CPython itself is not instrumented: :func:`preload_env` (the runtimes
found with the C compiler's ``-print-file-name``; without libasan the test skips, and fails when
``CI`` is set), :func:`build_sanitized_ccore` (``tools/build_ccore.py --sanitize``),
:func:`assert_asan_build` (the module really is instrumented) and :func:`sanitizer_report`
(a report in the child's output).

Leak detection is off (``detect_leaks=0``): the embedded interpreter keeps its memory until exit
by design (pythonfmu never finalizes it).  Any report aborts the child (``halt_on_error=1``).
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
ASAN_OPTIONS = "detect_leaks=0:abort_on_error=1:halt_on_error=1"
UBSAN_OPTIONS = "print_stacktrace=1:halt_on_error=1"


def c_compiler() -> str | None:
    """The C compiler: ``$CC`` (default ``cc``), else ``gcc``; None when there is none."""
    return shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")


def runtime(name: str) -> str | None:
    """The absolute path of the compiler's runtime library ``name`` (``libasan.so``), or None."""
    cc = c_compiler()
    if cc is None:
        return None
    path = subprocess.run([cc, f"-print-file-name={name}"], capture_output=True, text=True).stdout.strip()
    return path if os.path.isabs(path) and os.path.isfile(path) else None


def preload_env(env: dict) -> dict:
    """``env`` with the sanitizer runtimes preloaded (``LD_PRELOAD``) and their options set;
    skips the test without libasan, fails instead when ``CI`` is set."""
    libasan, libubsan = runtime("libasan.so"), runtime("libubsan.so")
    if libasan is None:
        if os.environ.get("CI"):
            pytest.fail("no libasan for the sanitizer run (cc -print-file-name=libasan.so)")
        pytest.skip("no libasan (cc -print-file-name=libasan.so)")
    return dict(env, LD_PRELOAD=":".join(p for p in (libasan, libubsan) if p),
                ASAN_OPTIONS=ASAN_OPTIONS, UBSAN_OPTIONS=UBSAN_OPTIONS)


def build_sanitized_ccore(out: Path) -> Path:
    """The compiled core's modules built with ASan + UBSan into ``out`` (tools/build_ccore.py
    --sanitize); the test fails with the build's output when it does not build."""
    build = subprocess.run([sys.executable, str(REPO / "tools" / "build_ccore.py"), "--sanitize", "--out", str(out)],
                           capture_output=True, text=True, cwd=str(REPO))
    assert build.returncode == 0, build.stdout + build.stderr
    return out


def assert_asan_build(path: Path, what: str) -> None:
    """``path`` (a shared library) calls the ASan runtime (checked when ``nm`` is there)."""
    nm = subprocess.run(["nm", "-D", "--undefined-only", str(path)], capture_output=True, text=True)
    if nm.returncode == 0:
        assert "__asan_" in nm.stdout, f"{what} is not an ASan build"


def sanitizer_report(text: str) -> bool:
    """Whether ``text`` (a child's output) holds an ASan or a UBSan report."""
    return "ERROR: AddressSanitizer" in text or "runtime error:" in text
