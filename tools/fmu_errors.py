"""The one error of the FMU build (tools/fmu_build.py and the modules it is made of:
tools/fmu_shim.py, tools/fmu_resources.py, tools/fmu_model_description.py)."""


class FmuBuildError(RuntimeError):
    """The FMU could not be built or does not pass the checks; the message says why."""
