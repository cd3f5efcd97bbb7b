"""A Duffing oscillator as a user writes one, in a file of its own outside the package
(the ensemble tests copy it into a temporary folder and load it with
``--system FILE.py:DUFFING``): x'' + delta x' + alpha x + beta x^3 = 0, state (x, v).
With beta = 0 it is the damped linear oscillator, whose closed forms the tests check."""

import numpy as np

from brakevib.model import Quantity, RunSettings, System
from brakevib.model.system import jacobian_kernel, rhs_kernel


@rhs_kernel
def rhs(t, z, p, dz):
    dz[0] = z[1]
    dz[1] = -p[0] * z[1] - p[1] * z[0] - p[2] * z[0] * z[0] * z[0]


@jacobian_kernel
def jacobian(t, z, p, J):
    J[0, 0] = 0.0
    J[0, 1] = 1.0
    J[1, 0] = -p[1] - 3.0 * p[2] * z[0] * z[0]
    J[1, 1] = -p[0]


DUFFING = System(
    name="duffing", state_names=("x", "v"), state_units=("m", "m/s"),
    state_long_names=("displacement", "velocity"), parameter_names=("delta", "alpha", "beta"),
    defaults=(0.2, 1.0, 1.0), rhs=rhs, jacobian=jacobian, parameter_units=("1/s", "1/s**2", "1/(m**2*s**2)"),
    time_unit="s", run=RunSettings(dt=0.01, duration=50.0, transient=10.0, initial=(0.1, 0.0), coordinate="x"),
    quantities=(Quantity("delta", "1/s", "damping rate", bounds=(0.0, float("inf")), aliases=("damping",)),),
    steady=lambda p: np.zeros(2),
)
