"""Build the project's FMUs into fmus/ (``make fmus``).

    python tools/build_fmus.py [--out fmus/] [--no-shim] [--no-cross-check] [--script FILE ...]
                               [names...]

``names`` are ``target``, ``chaser``, ``controller``, ``sensor`` (default: all four).  A project FMU whose
script does not exist yet is skipped with a message.  ``--script`` builds any other slave
script (e.g. tests/fixtures/example_oscillator.py).  Each FMU gets ``src/eddybrake`` and
``src/fmu_common`` in its resources, units, ModelStructure, documentation and the FMI status
shim, and must pass ``fmpy validate`` with zero problems (tools/fmu_build.py,
docs/fmu_build.md).  Unless ``--no-cross-check``, every project FMU built also gets its FMI
cross-check folder under ``<out>/cross-check/fmus/2.0/cs/linux64/PythonFMU/<version>/<Model>/``
(the FMU, ``_in.csv``, ``_ref.csv``, ``_ref.opt``, ``_cc.sh``, ``ReadMe.md``) from a 600 s
scenario simulated with fmpy and checked with fmpy's cross-check validator
(tools/fmu_crosscheck.py: ``make_project_cross_check``).  Exit status 1 when any build or
cross-check fails.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from tools.fmu_build import PROJECT_SCRIPTS as PROJECT_FMUS  # noqa: E402
from tools.fmu_build import FmuBuildError, build_fmu  # noqa: E402
from tools.fmu_crosscheck import CrossCheckError, make_project_cross_check  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", help=f"FMUs to build: {', '.join(PROJECT_FMUS)} "
                                                  "(default: all)")
    parser.add_argument("--out", type=Path, default=REPO / "fmus", help="output folder (fmus/)")
    parser.add_argument("--script", type=Path, action="append", default=[],
                        help="build this slave script too (repeatable)")
    parser.add_argument("--no-shim", action="store_true",
                        help="keep pythonfmu's plain binary (no C compiler needed; bad "
                             "parameters then give fmi2Fatal, bad inputs fmi2Discard)")
    parser.add_argument("--no-cross-check", action="store_true",
                        help="do not write the cross-check folders of the project FMUs "
                             "(<out>/cross-check/)")
    args = parser.parse_args(argv)

    unknown = [n for n in args.names if n not in PROJECT_FMUS]
    if unknown:
        parser.error(f"unknown FMU name(s) {unknown}; choose from {sorted(PROJECT_FMUS)}")
    names = args.names or ([] if args.script else list(PROJECT_FMUS))
    jobs = []
    for name in names:
        script = PROJECT_FMUS[name]
        if script.is_file():
            jobs.append(script)
        else:
            print(f"skip {name}: {script.relative_to(REPO)} does not exist yet")
    jobs += args.script

    stems = [s.stem for s in jobs]
    duplicates = sorted({s for s in stems if stems.count(s) > 1})
    if duplicates:
        print(f"error: script module names must be unique in one process, repeated: {duplicates}",
              file=sys.stderr)
        return 1

    project_scripts = {s.resolve() for s in PROJECT_FMUS.values()}
    failed = 0
    for script in jobs:
        t0 = time.perf_counter()
        try:
            fmu = build_fmu(script, args.out, shim=not args.no_shim)
        except FmuBuildError as exc:
            failed += 1
            print(f"FAILED {script}: {exc}", file=sys.stderr)
            continue
        print(f"built {fmu} in {time.perf_counter() - t0:.2f} s (fmpy validate: 0 problems)")
        if args.no_cross_check or script.resolve() not in project_scripts:
            continue
        t0 = time.perf_counter()
        try:
            folder = make_project_cross_check(fmu, args.out / "cross-check")
        except CrossCheckError as exc:
            failed += 1
            print(f"FAILED cross-check of {fmu}: {exc}", file=sys.stderr)
            continue
        print(f"  cross-check {folder} in {time.perf_counter() - t0:.2f} s "
              "(fmpy cross-check validator: 0 problems)")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
