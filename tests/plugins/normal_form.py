"""The supercritical Hopf normal form, written as a user's plug-in (brakevib has its own
``hopf``; this copy checks that the periodic-orbit tools need nothing but the file):

    x' = x (mu - r^2) - omega y,    y' = y (mu - r^2) + omega x,    r^2 = x^2 + y^2

For mu > 0 the only cycle is the circle r = sqrt(mu), of period 2 pi / omega, with
the radial Floquet multiplier exp(-2 mu T); the origin loses stability at mu = 0 with
the eigenvalues mu +- i omega.
"""

import math

import numpy as np

from brakevib.model import Quantity, RunSettings, System
from brakevib.model.system import jacobian_kernel, rhs_kernel


@rhs_kernel
def normal_form_rhs(t, z, p, dz):
    g = p[0] - (z[0] * z[0] + z[1] * z[1])
    dz[0] = z[0] * g - p[1] * z[1]
    dz[1] = z[1] * g + p[1] * z[0]


@jacobian_kernel
def normal_form_jacobian(t, z, p, J):
    g = p[0] - (z[0] * z[0] + z[1] * z[1])
    J[0, 0] = g - 2.0 * z[0] * z[0]
    J[0, 1] = -2.0 * z[0] * z[1] - p[1]
    J[1, 0] = -2.0 * z[0] * z[1] + p[1]
    J[1, 1] = g - 2.0 * z[1] * z[1]


NORMAL_FORM = System(
    name="normal_form",
    state_names=("x", "y"),
    state_units=("", ""),
    state_long_names=("x", "y"),
    parameter_names=("mu", "omega"),
    defaults=(0.25, 2.0),
    rhs=normal_form_rhs,
    jacobian=normal_form_jacobian,
    description="supercritical Hopf normal form (a user's copy)",
    run=RunSettings(dt=0.01, duration=100.0, transient=50.0, initial=(0.1, 0.0), coordinate="x", window=20.0),
    quantities=(Quantity("mu", "", "bifurcation parameter mu", span=(-0.5, 1.0)),),
    steady=lambda p: np.zeros(2),
)
"""Defaults: mu = 0.25 (cycle radius 0.5), omega = 2 (period pi)."""
