"""A two-degree-of-freedom mode-coupling friction oscillator (Hoffmann type).

The minimal model of Hoffmann, Fischer, Gaul and Wagner, "A minimal model for studying
properties of the mode-coupling type instability in friction induced oscillations",
Mech. Res. Commun. 29 (2002) 197-205: a mass m pressed onto a belt moving at
``belt_speed`` in +x, held by two linear springs k1, k2 inclined at ``angle1``,
``angle2`` to the sliding direction, with a linear contact spring k3 (normal force
N = k3 y, y the penetration) and Coulomb friction of coefficient ``mu``:

    m x'' + c x' + k11 x + k12 y = -mu sgn(x' - v) k3 y
    m y'' + c y' + k12 x + (k22 + k3) y = normal_load

    k11 = k1 cos^2 a1 + k2 cos^2 a2,  k12 = k1 cos a1 sin a1 + k2 cos a2 sin a2,
    k22 = k1 sin^2 a1 + k2 sin^2 a2.

While sliding (x' < v) the stiffness matrix [[k11, k12 - mu k3], [k12, k22 + k3]] is
not symmetric: friction couples the two modes, and they merge (flutter) at

    mu_c = (delta^2 + k12^2 + c^2 (k11 + k22 + k3) / (2 m)) / (k12 k3),
    delta = (k11 - k22 - k3) / 2,

at the frequency sqrt((k11 + k22 + k3) / (2 m)) / 2 pi (:func:`flutter_friction`,
valid for k12 > 0; with c = 0 this is Hoffmann's merging point). Unlike the brake,
whose sliding instability is negative damping, this one needs no falling friction
law. State z = (x, y, dx, dy); angles in degrees.
"""

from __future__ import annotations

import math

import numpy as np

from .system import RunSettings, System, jacobian_kernel, rhs_kernel

PARAMETER_NAMES = ("m", "c", "k1", "k2", "k3", "angle1", "angle2", "mu", "normal_load", "belt_speed")
DEFAULTS = (1.0, 10.0, 1.0e6, 5.0e5, 1.0e6, 30.0, 150.0, 0.2, 1000.0, 1.0)
PARAMETER_UNITS = ("kg", "N s/m", "N/m", "N/m", "N/m", "deg", "deg", "", "N", "m/s")
M, C, K1, K2, K3, A1, A2, MU, LOAD, V = range(len(PARAMETER_NAMES))


def stiffness_terms(p: np.ndarray) -> tuple[float, float, float]:
    """(k11, k12, k22) of the inclined support springs for parameter vector ``p``."""
    a1, a2 = math.radians(p[A1]), math.radians(p[A2])
    k11 = p[K1] * math.cos(a1) ** 2 + p[K2] * math.cos(a2) ** 2
    k12 = p[K1] * math.cos(a1) * math.sin(a1) + p[K2] * math.cos(a2) * math.sin(a2)
    k22 = p[K1] * math.sin(a1) ** 2 + p[K2] * math.sin(a2) ** 2
    return k11, k12, k22


@rhs_kernel
def coupled_rhs(t, z, p, dz):
    a1, a2 = p[A1] * math.pi / 180.0, p[A2] * math.pi / 180.0
    k11 = p[K1] * math.cos(a1) ** 2 + p[K2] * math.cos(a2) ** 2
    k12 = p[K1] * math.cos(a1) * math.sin(a1) + p[K2] * math.cos(a2) * math.sin(a2)
    k22 = p[K1] * math.sin(a1) ** 2 + p[K2] * math.sin(a2) ** 2
    x, y, dx, dy = z[0], z[1], z[2], z[3]
    friction = -p[MU] * np.sign(dx - p[V]) * p[K3] * y
    dz[0] = dx
    dz[1] = dy
    dz[2] = (friction - p[C] * dx - k11 * x - k12 * y) / p[M]
    dz[3] = (p[LOAD] - p[C] * dy - k12 * x - (k22 + p[K3]) * y) / p[M]


@jacobian_kernel
def coupled_jacobian(t, z, p, J):
    a1, a2 = p[A1] * math.pi / 180.0, p[A2] * math.pi / 180.0
    k11 = p[K1] * math.cos(a1) ** 2 + p[K2] * math.cos(a2) ** 2
    k12 = p[K1] * math.cos(a1) * math.sin(a1) + p[K2] * math.cos(a2) * math.sin(a2)
    k22 = p[K1] * math.sin(a1) ** 2 + p[K2] * math.sin(a2) ** 2
    m = p[M]
    J[:, :] = 0.0
    J[0, 2] = 1.0
    J[1, 3] = 1.0
    # the sgn jump at dx = v is left out, as for the other friction laws
    J[2, 0] = -k11 / m
    J[2, 1] = (-p[MU] * np.sign(z[2] - p[V]) * p[K3] - k12) / m
    J[2, 2] = -p[C] / m
    J[3, 0] = -k12 / m
    J[3, 1] = -(k22 + p[K3]) / m
    J[3, 3] = -p[C] / m




def coupled_equilibrium(p: np.ndarray) -> np.ndarray:
    """Steady sliding (dx = dy = 0 < belt_speed): the static solution of K z = (0, load)."""
    k11, k12, k22 = stiffness_terms(p)
    sliding = -np.sign(-p[V])  # friction on the mass along +x when the belt runs in +x
    K = np.array([[k11, k12 - sliding * p[MU] * p[K3]], [k12, k22 + p[K3]]])
    x, y = np.linalg.solve(K, [0.0, p[LOAD]])
    return np.array([x, y, 0.0, 0.0])


def flutter_friction(p: np.ndarray) -> float:
    """The closed-form friction coefficient at which the two modes merge and steady
    sliding loses stability (module docstring); nan when k12 <= 0 (no flutter for mu > 0)."""
    k11, k12, k22 = stiffness_terms(p)
    if k12 <= 0:
        return math.nan
    delta = 0.5 * (k11 - k22 - p[K3])
    return (delta**2 + k12**2 + p[C] ** 2 * (k11 + k22 + p[K3]) / (2 * p[M])) / (k12 * p[K3])


def flutter_frequency_hz(p: np.ndarray) -> float:
    """Frequency [Hz] of the merged mode at the flutter point."""
    k11, _, k22 = stiffness_terms(p)
    return math.sqrt((k11 + k22 + p[K3]) / (2 * p[M])) / (2 * math.pi)


COUPLED = System(
    name="coupled",
    state_names=("x", "y", "dx", "dy"),
    state_units=("m", "m", "m/s", "m/s"),
    state_long_names=("tangential displacement", "normal displacement", "tangential velocity", "normal velocity"),
    parameter_names=PARAMETER_NAMES,
    defaults=DEFAULTS,
    rhs=coupled_rhs,
    jacobian=coupled_jacobian,
    description="2-DOF mode-coupling friction oscillator (Hoffmann et al. 2002) on a moving belt",
    sliding_speed="belt_speed",
    parameter_units=("kg", "N*s/m", "N/m", "N/m", "N/m", "deg", "deg", "", "N", "m/s"),
    time_unit="s",
    # the modes of the defaults are near 190 Hz
    run=RunSettings(dt=1e-5, duration=1.0, transient=0.5, initial=(0.0, 0.0, 0.0, 0.0), coordinate="x",
                    window=0.05, amplitude=1e-4),  # fmt: skip
    steady=coupled_equilibrium,
)
