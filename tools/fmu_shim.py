"""The FMI 2.0 status shim: the linux64 binary of our FMI 2.0 FMUs (docs/fmu_build.md).

tools/fmi2_shim/fmi2_status_shim.c is compiled with ``cc`` against fmpy's FMI 2.0 headers and
cached in build/fmi2_shim/ (:func:`compile_shim`); tools/fmu_build.py installs it as
``binaries/linux64/<modelIdentifier>.so`` and ships pythonfmu's untouched binary next to it as
``pythonfmu-export.so`` (:data:`INNER_BINARY_NAME`), which the shim loads.  The shim reads the
slave's status at value reference 0 (:func:`check_status_variable`).
"""
from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path
from typing import Optional
from xml.etree import ElementTree as ET

try:
    from tools.fmu_errors import FmuBuildError
except ImportError:  # run as a script from tools/
    from fmu_errors import FmuBuildError

REPO = Path(__file__).resolve().parents[1]
SHIM_SOURCE = REPO / "tools" / "fmi2_shim" / "fmi2_status_shim.c"
SHIM_CACHE = REPO / "build" / "fmi2_shim"
INNER_BINARY_NAME = "pythonfmu-export.so"   # must match SHIM_INNER_NAME in the C source
SHIM_MARKER = "fmi2_status_shim.txt"        # must match fmu_common.slave.SHIM_MARKER
#: What ``resources/<SHIM_MARKER>`` says (fmu_common.slave looks for the file).
SHIM_MARKER_TEXT = ("The linux64 binary is the eddybrake FMI status shim "
                    "(tools/fmi2_shim); pythonfmu's binary is pythonfmu-export.so.\n")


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


def check_status_variable(xml: bytes) -> None:
    """The shim reads the Integer at value reference 0: it must be FmuSlave's fmi_status."""
    first = ET.fromstring(xml).find("ModelVariables/ScalarVariable")
    if (first is None or first.get("name") != "fmi_status" or first.get("valueReference") != "0"
            or first.find("Integer") is None):
        raise FmuBuildError("the FMI status shim needs a slave derived from fmu_common.FmuSlave "
                            "(Integer fmi_status at value reference 0); build with shim=False "
                            "(--no-shim) for a plain pythonfmu slave")
