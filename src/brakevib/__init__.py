"""brakevib: friction-induced vibration of disc brakes.

The 6-DOF disc brake model of the paper (``brakevib.model``), integrated by fixed-step
RK4 or an adaptive reference (``brakevib.integrate``), analysed (``brakevib.analysis``),
plotted (``brakevib.plots``) and driven from the ``brakevib`` command.
"""

from ._lazy import lazy_exports
from ._version import __version__
from .errors import BrakevibError, ConfigError, DivergenceError, ParameterError, StepSizeError

__getattr__, __dir__ = lazy_exports(globals(), {
    ".model.brake": ("BRAKE", "steady_sliding"),
    ".model.friction": ("FrictionLaw",),
    ".model.parameters": ("PRESETS", "BrakeParameters"),
    ".model.system": ("System", "jacobian_kernel", "rhs_kernel"),
    ".simulation": ("simulate",),
})  # fmt: skip

__all__ = [
    "BRAKE", "PRESETS", "BrakeParameters", "BrakevibError", "ConfigError", "DivergenceError", "FrictionLaw",
    "ParameterError", "StepSizeError", "System", "__version__", "jacobian_kernel", "rhs_kernel", "simulate",
    "steady_sliding",
]  # fmt: skip
