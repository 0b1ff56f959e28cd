"""The FMI 3.0 case against the FMI 2.0 one under our master (docs/interop.md "FMI 3.0").

    python tools/fmi3_compare.py [--steps 600] [--fmi2 ssp/ariane4.ssp] [--fmi3 ssp/ariane4_fmi3.ssp]

Runs both archives (``make ssp``) with orchestrator/master.py, Jacobi and Gauss-Seidel, and prints
per algorithm how many recorded values are bit-equal (an FMI 2.0 ``v.x`` is the FMI 3.0 ``v[1]``)
and the mean wall time of a macro step of each.
"""
from __future__ import annotations

import argparse
import struct
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from orchestrator import ssp  # noqa: E402
from orchestrator.fmi3 import load_ssp2  # noqa: E402
from orchestrator.master import Master  # noqa: E402


def fmi3_name(name: str) -> str:
    """FMI 2.0 'target.r_TN_N.x' -> FMI 3.0 'target.r_TN_N[1]'."""
    comp, _, var = name.partition(".")
    base, dot, c = var.rpartition(".")
    return f"{comp}.{base}[{'xyz'.index(c) + 1}]" if dot and c in "xyz" else name


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=600)
    p.add_argument("--fmi2", type=Path, default=REPO / "ssp" / "ariane4.ssp")
    p.add_argument("--fmi3", type=Path, default=REPO / "ssp" / "ariane4_fmi3.ssp")
    args = p.parse_args(argv)
    differ = 0
    for algorithm in ("jacobi", "gauss-seidel"):
        s2, s3 = ssp.load(args.fmi2), load_ssp2(args.fmi3)
        m2 = Master(s2, s2.step_size, algorithm=algorithm)
        m2.initialize()
        m3 = Master(s3, s3.step_size, algorithm=algorithm, record=[fmi3_name(n) for n in m2.record])
        m3.initialize()
        t2 = t3 = 0.0
        same = total = 0
        try:
            for _ in range(args.steps):
                a = time.perf_counter()
                m2.do_step()
                b = time.perf_counter()
                m3.do_step()
                c = time.perf_counter()
                t2, t3 = t2 + (b - a), t3 + (c - b)
                x, y = m2.values(), m3.values()
                same += sum(struct.pack("<d", u) == struct.pack("<d", v) for u, v in zip(x, y))
                total += len(x)
        finally:
            m2.terminate()
            m3.terminate()
        differ += total - same
        print(f"{algorithm}: {args.steps} steps, {len(m2.record)} recorded outputs, bit-equal {same}/{total}; "
              f"macro step {t2 / args.steps * 1e6:.0f} us (FMI 2.0) vs {t3 / args.steps * 1e6:.0f} us (FMI 3.0)")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
