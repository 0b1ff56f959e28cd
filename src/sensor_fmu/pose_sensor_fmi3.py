"""The pose-sensor FMU as FMI 3.0 co-simulation (pythonfmu3): the variables, checks and physics of
``pose_sensor.py``, declared there once; vectors are Float64 arrays (fmu_common/fmi3.py,
docs/interop.md "FMI 3.0").  Built by ``tools/fmu_build.py`` (build_fmu3) into fmus/fmi3/."""
from fmu_common.fmi3 import Fmi3Slave, FmuSlave3
from pose_sensor import PoseSensor as PoseSensorFmi2


class PoseSensor(PoseSensorFmi2, FmuSlave3, Fmi3Slave):
    """PoseSensor as an FMI 3.0 FMU (same model identifier, variables and physics as FMI 2.0)."""
