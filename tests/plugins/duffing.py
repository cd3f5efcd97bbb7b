"""A Duffing oscillator, written as a user of brakevib writes a system of their own: one
file outside the package, loaded with ``--system path/to/duffing.py:DUFFING``.

    x'' + delta x' + alpha x + beta x^3 = gamma cos(omega t)

State z = (x, v = x'). With gamma = 0 the origin is an equilibrium; its Jacobian
[[0, 1], [-alpha, -delta]] has the eigenvalues -delta/2 +- sqrt(delta^2/4 - alpha), so
for alpha > delta^2/4 it is a stable focus whose two Lyapunov exponents both equal
-delta/2 (the tests check every command against these closed forms). delta may be
negative (negative damping: an unstable focus), so that a sweep over delta crosses the
Hopf point delta = 0.
"""

import math

import numpy as np

from brakevib.model import Quantity, RunSettings, System
from brakevib.model.system import jacobian_kernel, rhs_kernel

DELTA, ALPHA, BETA, GAMMA, OMEGA = range(5)


@rhs_kernel
def duffing_rhs(t, z, p, dz):
    dz[0] = z[1]
    dz[1] = (-p[DELTA] * z[1] - p[ALPHA] * z[0] - p[BETA] * z[0] * z[0] * z[0]
             + p[GAMMA] * math.cos(p[OMEGA] * t))  # fmt: skip


@jacobian_kernel
def duffing_jacobian(t, z, p, J):
    J[0, 0] = 0.0
    J[0, 1] = 1.0
    J[1, 0] = -p[ALPHA] - 3.0 * p[BETA] * z[0] * z[0]
    J[1, 1] = -p[DELTA]


def rest(p):
    """The equilibrium of the unforced oscillator (gamma = 0, alpha > 0): the origin."""
    return np.zeros(2)


DUFFING = System(
    name="duffing",
    state_names=("x", "v"),
    state_units=("m", "m/s"),
    state_long_names=("displacement", "velocity"),
    parameter_names=("delta", "alpha", "beta", "gamma", "omega"),
    defaults=(0.2, 1.0, 1.0, 0.0, 1.2),
    rhs=duffing_rhs,
    jacobian=duffing_jacobian,
    description="Duffing oscillator x'' + delta x' + alpha x + beta x^3 = gamma cos(omega t)",
    parameter_units=("1/s", "1/s**2", "1/(m**2*s**2)", "m/s**2", "rad/s"),
    time_unit="s",
    parameter_long_names=("damping rate", "linear stiffness per mass", "cubic stiffness per mass",
                          "forcing amplitude", "forcing frequency"),  # fmt: skip
    run=RunSettings(dt=0.01, duration=200.0, transient=100.0, initial=(0.1, 0.0), coordinate="x", window=60.0),
    quantities=(
        Quantity("delta", "1/s", "damping rate delta", span=(0.05, 1.0), aliases=("damping",)),
        Quantity("alpha", "1/s**2", "linear stiffness alpha", span=(0.5, 2.0), aliases=("stiffness",)),
    ),
    steady=rest,
)
"""The Duffing oscillator (defaults: a stable focus at the origin, unforced)."""

NOT_A_SYSTEM = {"name": "duffing"}
"""Not a :class:`System` (the loader's error names its type)."""
