"""The Hopf normal form, a validation system with known branches of limit cycles.

    dx/dt = x (mu + a r^2 + b r^4) - omega y
    dy/dt = y (mu + a r^2 + b r^4) + omega x,     r^2 = x^2 + y^2

In polar form r' = r (mu + a r^2 + b r^4), theta' = omega: every cycle is a circle of
period 2 pi / omega, and its radial Floquet multiplier is exp(T d(r')/dr) (Kuznetsov,
*Elements of Applied Bifurcation Theory*, 3rd ed., Springer 2004, Sec. 3.4).

* supercritical (a = -1, b = 0, the defaults): a stable cycle of radius sqrt(mu) for
  mu > 0, multiplier exp(-2 mu T);
* subcritical (a = +1, b = -1): cycles at r^2 = (1 +- sqrt(1 + 4 mu)) / 2; the small one
  (unstable) is born at the Hopf point mu = 0 on the side mu < 0 and meets the large one
  (stable) in a fold of cycles at mu = -1/4, r^2 = 1/2.

A built-in system (``--system hopf`` in every command, :data:`brakevib.model.BUILTIN`).
"""

from __future__ import annotations

import numpy as np

from .quantity import Quantity
from .system import RunSettings, System, jacobian_kernel, rhs_kernel

PARAMETER_NAMES = ("mu", "omega", "a", "b")
DEFAULTS = (0.1, 1.0, -1.0, 0.0)
MU, OMEGA, A, B = range(4)


@rhs_kernel
def hopf_rhs(t, z, p, dz):
    r2 = z[0] * z[0] + z[1] * z[1]
    g = p[MU] + p[A] * r2 + p[B] * r2 * r2
    dz[0] = z[0] * g - p[OMEGA] * z[1]
    dz[1] = z[1] * g + p[OMEGA] * z[0]


@jacobian_kernel
def hopf_jacobian(t, z, p, J):
    r2 = z[0] * z[0] + z[1] * z[1]
    g = p[MU] + p[A] * r2 + p[B] * r2 * r2
    dg = p[A] + 2.0 * p[B] * r2  # dg / d(r^2)
    J[0, 0] = g + 2.0 * z[0] * z[0] * dg
    J[0, 1] = 2.0 * z[0] * z[1] * dg - p[OMEGA]
    J[1, 0] = 2.0 * z[0] * z[1] * dg + p[OMEGA]
    J[1, 1] = g + 2.0 * z[1] * z[1] * dg


def origin(p: np.ndarray) -> np.ndarray:
    """The equilibrium: the origin, for every parameter value."""
    return np.zeros(2)


HOPF = System(
    name="hopf",
    state_names=("x", "y"),
    state_units=("", ""),
    state_long_names=("x", "y"),
    parameter_names=PARAMETER_NAMES,
    defaults=DEFAULTS,
    rhs=hopf_rhs,
    jacobian=hopf_jacobian,
    description="Hopf normal form (validation system for limit-cycle continuation)",
    run=RunSettings(dt=0.01, duration=300.0, transient=200.0, initial=(0.1, 0.0), coordinate="x", window=60.0,
                    amplitude=0.1),  # fmt: skip
    quantities=(Quantity("mu", "", "bifurcation parameter mu", span=(-1.0, 1.0)),),
    steady=origin,
)

SUBCRITICAL = {"a": 1.0, "b": -1.0}
"""Parameters of the subcritical variant with its fold of cycles at mu = -1/4."""
