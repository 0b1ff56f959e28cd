"""Build the compiled hot path of the physics core (``make ccore``, run by ``make fmus``).

    python tools/build_ccore.py [--out DIR] [--sanitize]

Each ``src/eddybrake/csrc/_cNAME.c`` is one CPython extension module ``eddybrake._cNAME``
(it may include the headers of ``csrc/``), compiled with this interpreter's headers and
extension suffix by the machine's C compiler, warnings as errors, into ``src/eddybrake/``
(default) or ``--out``.  ``--sanitize``: a debug build (-O1 -g) with AddressSanitizer and
UndefinedBehaviorSanitizer, for the test suite's sanitizer run.  The default build also makes
the master's compiled Gauss-Seidel step, ``orchestrator/_gs_step.so`` from
``orchestrator/csrc/gs_step.c`` (plain C loaded with ctypes; orchestrator/master.py).
See ``src/eddybrake/compiled.py`` for how the models choose between it and the Python reference.
"""
from __future__ import annotations

import argparse
import os
import shlex
import subprocess
import sys
import sysconfig
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
CSRC = REPO / "src" / "eddybrake" / "csrc"
PACKAGE = REPO / "src" / "eddybrake"

#: IEEE double arithmetic in the order the C is written (no FMA contraction, no fast-math):
#: the condition for the compiled path to give the Python reference's bits.
COMMON_FLAGS = ["-std=c99", "-fPIC", "-shared", "-Wall", "-Wextra", "-Werror",
                "-ffp-contract=off", "-fno-strict-aliasing"]
RELEASE_FLAGS = ["-O2"]
SANITIZE_FLAGS = ["-O1", "-g", "-fno-omit-frame-pointer", "-fsanitize=address,undefined",
                  "-fno-sanitize-recover=undefined"]


def sources() -> list[Path]:
    """The module sources ``csrc/_c*.c``, sorted."""
    return sorted(CSRC.glob("_c*.c"))


def compiler() -> list[str]:
    return shlex.split(os.environ.get("CC") or sysconfig.get_config_var("CC") or "cc")


def build(out: Path = PACKAGE, sanitize: bool = False, quiet: bool = False) -> list[Path]:
    """Compile every module into ``out``; returns the built files.  ``CalledProcessError`` on a
    compiler error (its output on stderr)."""
    out.mkdir(parents=True, exist_ok=True)
    suffix = sysconfig.get_config_var("EXT_SUFFIX")
    include = sysconfig.get_paths()["include"]
    built = []
    for src in sources():
        target = out / (src.stem + suffix)
        built.append(_compile(compiler() + COMMON_FLAGS + (SANITIZE_FLAGS if sanitize else RELEASE_FLAGS)
                              + [f"-I{include}", f"-I{CSRC}", str(src)], target, quiet))
    return built


def _compile(args: list[str], target: Path, quiet: bool) -> Path:
    """Run ``args -o target -lm`` (printed unless ``quiet``), into a new file then renamed over
    ``target``: a process that has the old module loaded keeps its mapping intact (writing into
    the loaded file could crash it)."""
    if not quiet:
        print(" ".join(shlex.quote(c) for c in args + ["-o", str(target), "-lm"]))
    tmp = target.with_name(f".{target.name}.{os.getpid()}.tmp")
    try:
        subprocess.run(args + ["-o", str(tmp), "-lm"], check=True)
        os.replace(tmp, target)
    finally:
        if tmp.exists():
            tmp.unlink()
    return target


#: The master's compiled Gauss-Seidel step (plain C, loaded with ctypes; orchestrator/master.py).
MASTER_STEP_SOURCE = REPO / "orchestrator" / "csrc" / "gs_step.c"
MASTER_STEP = REPO / "orchestrator" / "_gs_step.so"


def build_master_step(target: Path = MASTER_STEP, quiet: bool = False) -> Path:
    """Compile the master's step (no Python headers: a plain shared library), warnings as
    errors, into ``target`` (written under another name, then renamed)."""
    return _compile(compiler() + COMMON_FLAGS + RELEASE_FLAGS + [str(MASTER_STEP_SOURCE)], target, quiet)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=PACKAGE, help="output folder (src/eddybrake/)")
    parser.add_argument("--sanitize", action="store_true",
                        help="debug build with AddressSanitizer and UndefinedBehaviorSanitizer")
    args = parser.parse_args(argv)
    try:
        built = build(args.out, args.sanitize)
        if not args.sanitize and args.out == PACKAGE and MASTER_STEP_SOURCE.is_file():
            built.append(build_master_step())
    except subprocess.CalledProcessError as exc:
        print(f"error: the C compiler failed (exit {exc.returncode}) on the command above",
              file=sys.stderr)
        return 1
    except FileNotFoundError as exc:
        print(f"error: no C compiler: {exc}", file=sys.stderr)
        return 1
    for b in built:
        print(f"built {b}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
