"""brakevib: friction-induced vibration of disc brakes.

The 6-DOF disc brake model of the paper (``brakevib.model``), integrated by fixed-step
RK4 or an adaptive reference (``brakevib.integrate``), analysed (``brakevib.analysis``),
plotted (``brakevib.plots``) and driven from the ``brakevib`` command.
"""

from ._version import __version__
from .errors import BrakevibError, ConfigError, DivergenceError, ParameterError, StepSizeError
from .model.brake import BRAKE, steady_sliding
from .model.friction import FrictionLaw
from .model.parameters import PRESETS, BrakeParameters
from .model.system import System, jacobian_kernel, rhs_kernel
from .simulation import simulate

__all__ = [
    "BRAKE", "PRESETS", "BrakeParameters", "BrakevibError", "ConfigError", "DivergenceError", "FrictionLaw",
    "ParameterError", "StepSizeError", "System", "__version__", "jacobian_kernel", "rhs_kernel", "simulate",
    "steady_sliding",
]  # fmt: skip
