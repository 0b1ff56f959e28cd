"""What an FMU ships in ``resources/`` besides pythonfmu's packing (docs/architecture.md,
"What an FMU ships"): the compiled modules of the physics core for this interpreter, and not the
files no FMU runs (offline tools, C sources, caches, modules built for other interpreters).
"""
from __future__ import annotations

import subprocess
import sysconfig
import zipfile
from pathlib import Path
from typing import Sequence

try:
    from tools import build_ccore
    from tools.fmu_errors import FmuBuildError
except ImportError:  # run as a script from tools/
    import build_ccore
    from fmu_errors import FmuBuildError

SRC = Path(__file__).resolve().parents[1] / "src"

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


def left_out(name: str, fmi3: bool = False) -> bool:
    """True for a member of pythonfmu's raw FMU that ours does not ship: ``__pycache__`` and
    ``.pyc`` files, compiled core modules and their C sources (:func:`write_compiled_modules` adds
    this interpreter's), and the files of :data:`OFFLINE_RESOURCES` (and, unless ``fmi3``,
    :data:`FMI3_ONLY_RESOURCES`)."""
    return ("/__pycache__/" in name or name.endswith(".pyc") or _is_compiled_module(name)
            or _offline(name, fmi3))


def write_compiled_modules(zout: zipfile.ZipFile, modules: Sequence[Path]) -> None:
    """Add ``modules`` (:func:`compiled_modules`: this interpreter's build only) to the FMU."""
    for module in modules:
        zout.write(module, CCORE_RESOURCES + module.name)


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
