"""Build the FMI 3.0 variants of the project's FMUs into fmus/fmi3/ (``make fmus3``).

    python tools/build_fmus3.py [--out fmus/fmi3] [names...]

``names`` are ``target``, ``chaser``, ``controller`` (default: all three): the scripts
``src/*_fmu/*_fmi3.py`` built with pythonfmu3 by ``tools/fmu_build.py`` (``build_fmu3``); each
must pass ``fmpy validate`` with zero problems.  docs/interop.md, section "FMI 3.0".
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from tools.fmu_build import FMI3_OUT, FmuBuildError, build_fmu3  # noqa: E402
from tools.fmu_build import PROJECT_SCRIPTS3 as FMI3_SCRIPTS  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", help=f"FMUs to build: {', '.join(FMI3_SCRIPTS)} (default: all)")
    parser.add_argument("--out", type=Path, default=FMI3_OUT, help="output folder (fmus/fmi3/)")
    args = parser.parse_args(argv)
    unknown = [n for n in args.names if n not in FMI3_SCRIPTS]
    if unknown:
        parser.error(f"unknown FMU name(s) {unknown}; choose from {sorted(FMI3_SCRIPTS)}")
    failed = 0
    for name in args.names or list(FMI3_SCRIPTS):
        t0 = time.perf_counter()
        try:
            fmu = build_fmu3(FMI3_SCRIPTS[name], args.out)
        except FmuBuildError as exc:
            failed += 1
            print(f"FAILED {name}: {exc}", file=sys.stderr)
            continue
        print(f"built {fmu} in {time.perf_counter() - t0:.2f} s (fmpy validate: 0 problems)")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
