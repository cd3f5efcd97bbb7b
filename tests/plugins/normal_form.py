"""The Hopf normal form, written as a user's plug-in (brakevib has its own ``hopf``; this
copy checks that the periodic-orbit tools need nothing but the file):

    x' = x g - omega y,    y' = y g + omega x,    g = mu + a r^2 + b r^4,    r^2 = x^2 + y^2

i.e. r' = r g, theta' = omega. With the defaults a = -1, b = 0 (supercritical) and mu > 0
the only cycle is the circle r = sqrt(mu), of period 2 pi / omega, with the radial Floquet
multiplier exp(-2 mu T); for b = 0, a < 0 it is r = sqrt(mu / -a) with the same multiplier.
The origin loses stability at mu = 0 with the eigenvalues mu +- i omega.
"""

import math

import numpy as np

from brakevib.model import Quantity, RunSettings, System
from brakevib.model.system import jacobian_kernel, rhs_kernel


MU, OMEGA, A, B = range(4)


@rhs_kernel
def normal_form_rhs(t, z, p, dz):
    r2 = z[0] * z[0] + z[1] * z[1]
    g = p[MU] + p[A] * r2 + p[B] * r2 * r2
    dz[0] = z[0] * g - p[OMEGA] * z[1]
    dz[1] = z[1] * g + p[OMEGA] * z[0]


@jacobian_kernel
def normal_form_jacobian(t, z, p, J):
    r2 = z[0] * z[0] + z[1] * z[1]
    g = p[MU] + p[A] * r2 + p[B] * r2 * r2
    dg = p[A] + 2.0 * p[B] * r2  # d g / d r^2
    J[0, 0] = g + 2.0 * z[0] * z[0] * dg
    J[0, 1] = 2.0 * z[0] * z[1] * dg - p[OMEGA]
    J[1, 0] = 2.0 * z[0] * z[1] * dg + p[OMEGA]
    J[1, 1] = g + 2.0 * z[1] * z[1] * dg


NORMAL_FORM = System(
    name="normal_form",
    state_names=("x", "y"),
    state_units=("", ""),
    state_long_names=("x", "y"),
    parameter_names=("mu", "omega", "a", "b"),
    defaults=(0.25, 2.0, -1.0, 0.0),
    rhs=normal_form_rhs,
    jacobian=normal_form_jacobian,
    description="Hopf normal form r' = r (mu + a r^2 + b r^4), theta' = omega (a user's copy)",
    run=RunSettings(dt=0.01, duration=100.0, transient=50.0, initial=(0.1, 0.0), coordinate="x", window=20.0),
    quantities=(Quantity("mu", "", "bifurcation parameter mu", span=(-0.5, 1.0)),),
    steady=lambda p: np.zeros(2),
)
"""Defaults: mu = 0.25 (cycle radius 0.5), omega = 2 (period pi), a = -1, b = 0 (supercritical)."""
