"""``python -m orchestrator.sweep ...``: the same command line as ``python orchestrator/sweep.py``."""
import sys

from orchestrator.sweep.cli import main

sys.exit(main())
