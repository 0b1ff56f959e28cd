"""Constants, paths and errors shared by the sweep modules."""
from __future__ import annotations

import math
from pathlib import Path


REPO = Path(__file__).resolve().parents[2]
DEFAULT_SSP = REPO / "ssp" / "ariane4.ssp"
TAU_NAMES = tuple(f"controller.tau_m{i}" for i in range(1, 6))
#: the stable configuration of ssp/ariane4.ssp (docs/cases.md)
BASELINE_TAU = (20.0, 12.0, 700.0, 10.0, 6.0)
#: the paper's optimised Ariane-4 times (seed 000 sec. V.A)
PAPER_TAU = (20.0, 2000.0, 700.0, 2.0, 1e-4)
#: search space of seed 000 sec. V: tau_mi in [1e-4, 5000] s
PAPER_BOUNDS = (1e-4, 5000.0)
PENALTY = 1.0e3
#: outcome columns of the table, in order (after the index, run id and the parameters)
OUTCOMES = ("status", "stop_kind", "stop_reason", "error", "exit_code", "delta_v_m_s", "delta_v_combined_m_s",
            "time_to_threshold_s", "sim_time_s", "omega0_deg_s", "omega_final_deg_s", "omega_reduction_deg_s",
            "dv_per_deg_s", "max_abs_eps_r", "max_abs_eps_theta", "max_pointing_deg", "max_omega_c_deg_s",
            "max_eps_a_dot_deg_s", "distance_final_m", "constraints_ok", "violated", "first_violation_s",
            "rho_distance", "rho_pointing", "objective", "steps", "wall_time_s")
#: columns that legitimately differ between two executions of the same sweep
VOLATILE = ("wall_time_s", "cached")


class UsageError(Exception):
    """Bad command-line input: one line on stderr, exit status 2."""


class ClusterError(Exception):
    """The Dask cluster could not be started or reached: exit status 1."""


def _number(text: str, what: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise UsageError(f"{what}: '{text}' is not a number") from None
    if not math.isfinite(v):
        raise UsageError(f"{what}: must be finite, got {text}")
    return v
