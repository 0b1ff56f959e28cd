"""docs/validation.md in parts: rows (paper numbers, 2D models, case runs), grid (stability grid and
perturbation runs), figures, report (the Markdown writer); orchestrator/validate.py runs them."""
