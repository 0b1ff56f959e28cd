"""Shared support for the project's pythonfmu slaves (shipped inside each FMU's resources).

See :mod:`fmu_common.slave` and ``docs/fmu_build.md``.
"""

from eddybrake import PackagePath  # shipped beside fmu_common in every FMU

__path__ = PackagePath(__name__, __path__)  # noqa: F821 (see eddybrake.PackagePath)

from .slave import (FINITE, FMI_DISCARD, FMI_ERROR, FMI_FATAL, FMI_OK, FMI_WARNING, NON_NEGATIVE,
                    POSITIVE, SHIM_MARKER, STATUS_VALUE_REFERENCE, STATUS_VARIABLE, FmuSlave, Range,
                    RealWithUnit, rng_state_from_json, rng_state_to_json, symmetric_tensor)

__all__ = ["FINITE", "FMI_DISCARD", "FMI_ERROR", "FMI_FATAL", "FMI_OK", "FMI_WARNING",
           "NON_NEGATIVE", "POSITIVE", "SHIM_MARKER", "STATUS_VALUE_REFERENCE", "STATUS_VARIABLE",
           "FmuSlave", "Range", "RealWithUnit", "rng_state_from_json", "rng_state_to_json",
           "symmetric_tensor"]
