"""A system of your own: the damped Duffing oscillator q'' + delta q' + alpha q + beta q^3 = 0."""

from brakevib.model import RunSettings, System
from brakevib.model.system import jacobian_kernel, rhs_kernel


@rhs_kernel
def duffing_rhs(t, z, p, dz):  # p = (delta, alpha, beta)
    dz[0] = z[1]
    dz[1] = -p[0] * z[1] - p[1] * z[0] - p[2] * z[0] ** 3


@jacobian_kernel
def duffing_jacobian(t, z, p, J):
    J[0, 0] = 0.0
    J[0, 1] = 1.0
    J[1, 0] = -p[1] - 3.0 * p[2] * z[0] ** 2
    J[1, 1] = -p[0]


DUFFING = System(
    name="duffing", state_names=("q", "dq"), state_units=("", ""), state_long_names=("q", "dq"),
    parameter_names=("delta", "alpha", "beta"), defaults=(0.1, -1.0, 1.0),
    rhs=duffing_rhs, jacobian=duffing_jacobian,
    # optional: how the commands run it when no option says otherwise
    run=RunSettings(dt=0.01, duration=500.0, transient=100.0, initial=(0.5, 0.0), coordinate="q"),
)
