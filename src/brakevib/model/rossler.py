"""The Rossler system, a validation case with a known Lyapunov exponent and a
period-doubling route to chaos.

    dx/dt = -y - z,   dy/dt = x + a y,   dz/dt = b + z (x - c)

At a = b = 0.2, c = 5.7 the largest exponent is about 0.071 (Sprott, *Chaos and
Time-Series Analysis*, 2003; spectrum 0.0714, 0, -5.3943). With a = b = 0.2 and c
increasing, the limit cycle doubles its period (1 -> 2 where a Floquet multiplier of the
cycle crosses -1, at c = 2.8115 by the computation in ``tests/sweep/test_bifurcation.py``;
2 -> 4 between c = 3.75 and 4) and the cascade ends in chaos near c = 4.2 (Strogatz,
*Nonlinear Dynamics and Chaos*, Sec. 12.3).
"""

from __future__ import annotations

from .system import RunSettings, System, jacobian_kernel, rhs_kernel

PARAMETER_NAMES = ("a", "b", "c")
DEFAULTS = (0.2, 0.2, 5.7)
A, B, C = range(3)


@rhs_kernel
def rossler_rhs(t, z, p, dz):
    dz[0] = -z[1] - z[2]
    dz[1] = z[0] + p[A] * z[1]
    dz[2] = p[B] + z[2] * (z[0] - p[C])


@jacobian_kernel
def rossler_jacobian(t, z, p, J):
    J[0, 0] = 0.0
    J[0, 1] = -1.0
    J[0, 2] = -1.0
    J[1, 0] = 1.0
    J[1, 1] = p[A]
    J[1, 2] = 0.0
    J[2, 0] = z[2]
    J[2, 1] = 0.0
    J[2, 2] = z[0] - p[C]


ROSSLER = System(
    name="rossler",
    state_names=("x", "y", "z"),
    state_units=("", "", ""),
    state_long_names=("x", "y", "z"),
    parameter_names=PARAMETER_NAMES,
    defaults=DEFAULTS,
    rhs=rossler_rhs,
    jacobian=rossler_jacobian,
    description="Rossler attractor (validation system)",
    run=RunSettings(dt=0.02, duration=2000.0, transient=200.0, initial=(1.0, 1.0, 0.0), coordinate="x"),
)
