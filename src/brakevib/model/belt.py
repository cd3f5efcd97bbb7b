"""A 1-DOF mass on a moving belt with friction, the classic stick-slip test system.

    m q'' + c q' + k q = N mu(q' - v_belt)

with any of the package's friction laws (:mod:`brakevib.model.friction`), vr = q' - v_belt
the sliding velocity (negative while the belt drags the mass). With the paper's cubic
law it loses steady sliding where the equivalent damping c - N mu'(-v_belt) crosses zero.
State z = (q, dq); parameters by name in :data:`BELT.parameter_names`.
"""

from __future__ import annotations

import numpy as np

from .friction import friction_mu, friction_slope
from .system import System, jacobian_kernel, rhs_kernel

PARAMETER_NAMES = ("m", "c", "k", "normal_force", "belt_speed", "mu_s", "mu_m", "v_m", "friction_law", "eps")
DEFAULTS = (1.0, 0.0, 1.0, 1.0, 0.2, 0.57, 0.35, 0.5, 0.0, 1e-3)
M, C, K, N, V, MU_S, MU_M, V_M, LAW, EPS = range(len(PARAMETER_NAMES))


@rhs_kernel
def belt_rhs(t, z, p, dz):
    mu_s, mu_m, v_m = p[MU_S], p[MU_M], p[V_M]
    alpha = 1.5 * (mu_s - mu_m) / v_m
    beta = 0.5 * (mu_s - mu_m) / (v_m * v_m * v_m)
    mu = friction_mu(int(p[LAW]), z[1] - p[V], mu_s, mu_m, alpha, beta, p[EPS])
    dz[0] = z[1]
    dz[1] = (p[N] * mu - p[C] * z[1] - p[K] * z[0]) / p[M]


@jacobian_kernel
def belt_jacobian(t, z, p, J):
    mu_s, mu_m, v_m = p[MU_S], p[MU_M], p[V_M]
    alpha = 1.5 * (mu_s - mu_m) / v_m
    beta = 0.5 * (mu_s - mu_m) / (v_m * v_m * v_m)
    slope = friction_slope(int(p[LAW]), z[1] - p[V], mu_s, mu_m, alpha, beta, p[EPS])
    J[0, 0] = 0.0
    J[0, 1] = 1.0
    J[1, 0] = -p[K] / p[M]
    J[1, 1] = (p[N] * slope - p[C]) / p[M]


BELT = System(
    name="belt",
    state_names=("q", "dq"),
    state_units=("m", "m/s"),
    state_long_names=("mass displacement", "mass velocity"),
    parameter_names=PARAMETER_NAMES,
    defaults=DEFAULTS,
    rhs=belt_rhs,
    jacobian=belt_jacobian,
    description="1-DOF mass on a moving belt with friction (stick-slip oscillator)",
)


def belt_equilibrium(p: np.ndarray) -> np.ndarray:
    """Steady sliding of the belt system: q = N mu(-v_belt) / k, dq = 0."""
    mu_s, mu_m, v_m = p[MU_S], p[MU_M], p[V_M]
    alpha = 1.5 * (mu_s - mu_m) / v_m
    beta = 0.5 * (mu_s - mu_m) / v_m**3
    mu = friction_mu.py_func(int(p[LAW]), -p[V], mu_s, mu_m, alpha, beta, p[EPS])
    return np.array([p[N] * mu / p[K], 0.0])
