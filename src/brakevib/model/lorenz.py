"""The Lorenz-63 system, a validation case with a literature Lyapunov spectrum.

    dx/dt = sigma (y - x),   dy/dt = x (rho - z) - y,   dz/dt = x y - beta z

At the classic values sigma = 10, rho = 28, beta = 8/3 the spectrum is about
(0.9056, 0, -14.5723) (Sprott, *Chaos and Time-Series Analysis*, 2003) and it sums to the
constant divergence -(sigma + 1 + beta). For 1 < rho < 24.74 the two equilibria
C+- = (+-sqrt(beta (rho - 1)), +-sqrt(beta (rho - 1)), rho - 1) are stable.
"""

from __future__ import annotations

import math

import numpy as np

from .system import RunSettings, System, jacobian_kernel, rhs_kernel

PARAMETER_NAMES = ("sigma", "rho", "beta")
DEFAULTS = (10.0, 28.0, 8.0 / 3.0)
SIGMA, RHO, BETA = range(3)


@rhs_kernel
def lorenz_rhs(t, z, p, dz):
    dz[0] = p[SIGMA] * (z[1] - z[0])
    dz[1] = z[0] * (p[RHO] - z[2]) - z[1]
    dz[2] = z[0] * z[1] - p[BETA] * z[2]


@jacobian_kernel
def lorenz_jacobian(t, z, p, J):
    J[0, 0] = -p[SIGMA]
    J[0, 1] = p[SIGMA]
    J[0, 2] = 0.0
    J[1, 0] = p[RHO] - z[2]
    J[1, 1] = -1.0
    J[1, 2] = -z[0]
    J[2, 0] = z[1]
    J[2, 1] = z[0]
    J[2, 2] = -p[BETA]


LORENZ = System(
    name="lorenz",
    state_names=("x", "y", "z"),
    state_units=("", "", ""),
    state_long_names=("convection intensity x", "temperature difference y", "temperature profile z"),
    parameter_names=PARAMETER_NAMES,
    defaults=DEFAULTS,
    rhs=lorenz_rhs,
    jacobian=lorenz_jacobian,
    description="Lorenz-63 convection model (validation system)",
    run=RunSettings(dt=0.01, duration=1000.0, transient=50.0, initial=(1.0, 1.0, 1.0), coordinate="z"),
)


def lorenz_equilibrium(p: np.ndarray, sign: float = 1.0) -> np.ndarray:
    """The equilibrium C+ (``sign`` = 1) or C- (-1); needs rho > 1."""
    r = math.sqrt(p[BETA] * (p[RHO] - 1.0))
    return np.array([sign * r, sign * r, p[RHO] - 1.0])
