#!/usr/bin/env python3
"""``python orchestrator/sweep.py {grid,random,montecarlo,optimise,rank,plot,report} --help``

The script of the sweep package ``orchestrator/sweep/`` (its ``__init__`` describes the sweeps;
``python -m orchestrator.sweep`` is the same command line).  ``import orchestrator.sweep`` always
finds the package: Python prefers a package folder to a module file of the same name.
"""
import sys
from pathlib import Path

if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))   # make the repository importable
    from orchestrator.sweep.cli import main    # the functions shipped to the workers live in the package
    sys.exit(main())
