"""A 2-DOF friction oscillator with one frictional contact, written as a user of brakevib
writes a system of their own (``--system path/to/friction2dof.py:FRICTION2DOF``).

Mass 1 rides on a belt moving at ``belt_speed`` and is tied to the wall (k1, c1) and to
mass 2 (k12); mass 2 is tied to the wall (k2, c2):

    m1 x1'' + c1 x1' + k1 x1 + k12 (x1 - x2) = F
    m2 x2'' + c2 x2' + k2 x2 + k12 (x2 - x1) = 0

F = -N mu(|vr|) sgn(vr), vr = x1' - belt_speed, with a Stribeck law
mu(u) = mu_k + (mu_s - mu_k) exp(-u / v_s) (``eps`` > 0: tanh(vr / eps) for sgn).
State z = (x1, v1, x2, v2).

Steady sliding (closed form): v1 = v2 = 0, F0 = N mu(belt_speed),
x2 = k12 x1 / (k2 + k12), x1 = F0 / (k1 + k12 - k12^2 / (k2 + k12)). The falling law
adds the damping N mu'(belt_speed) < 0 on mass 1, so steady sliding loses stability
below a critical belt speed.

The contact for the event-driven treatment follows :mod:`brakevib.model.contacts`:
modes -1 / +1 slide with that sign of vr, 0 sticks (x1' = belt_speed held), 2 is the
smooth law.
"""

import math

import numpy as np
from numba import njit

from brakevib.model import Quantity, RunSettings, System
from brakevib.model.contacts import SMOOTH, STICK, ContactSystem, contact_kernel, mode_jacobian_kernel, mode_rhs_kernel
from brakevib.model.system import jacobian_kernel, rhs_kernel

NAMES = ("m1", "m2", "k1", "k2", "k12", "c1", "c2", "N", "belt_speed", "mu_s", "mu_k", "v_s", "eps")
DEFAULTS = (1.0, 2.0, 1.0, 3.0, 0.5, 0.05, 0.02, 1.0, 1.5, 0.6, 0.3, 0.3, 0.0)
UNITS = ("kg", "kg", "N/m", "N/m", "N/m", "N*s/m", "N*s/m", "N", "m/s", "", "", "m/s", "m/s")
M1, M2, K1, K2, K12, C1, C2, N, V, MU_S, MU_K, V_S, EPS = range(len(NAMES))


@njit(cache=True)
def mu(p, u):
    """The Stribeck coefficient at sliding speed u >= 0."""
    return p[MU_K] + (p[MU_S] - p[MU_K]) * math.exp(-u / p[V_S])


@njit(cache=True)
def mu_slope(p, u):
    return -(p[MU_S] - p[MU_K]) / p[V_S] * math.exp(-u / p[V_S])


@njit(cache=True)
def friction(z, p, mode):
    """(F, dF/dx1, dF/dx2, dF/dv1) on mass 1 in ``mode``."""
    vr = z[1] - p[V]
    if mode == STICK:  # the force that holds x1'' = 0 at x1' = belt_speed
        return p[C1] * z[1] + p[K1] * z[0] + p[K12] * (z[0] - z[2]), p[K1] + p[K12], -p[K12], p[C1]
    if mode == SMOOTH:
        if p[EPS] > 0.0:
            s = math.tanh(vr / p[EPS])
            ds = (1.0 - s * s) / p[EPS]
        else:
            s = 1.0 if vr > 0.0 else (-1.0 if vr < 0.0 else 0.0)
            ds = 0.0
        u = abs(vr)
        sign = 1.0 if vr >= 0.0 else -1.0
        return -p[N] * mu(p, u) * s, 0.0, 0.0, -p[N] * (mu_slope(p, u) * sign * s + mu(p, u) * ds)
    s = float(mode)  # sliding with a known sign: no jump inside the phase
    return -p[N] * mu(p, s * vr) * s, 0.0, 0.0, -p[N] * mu_slope(p, s * vr)


@njit(cache=True)
def equations(z, p, force, dz):
    dz[0] = z[1]
    dz[1] = (force - p[C1] * z[1] - p[K1] * z[0] - p[K12] * (z[0] - z[2])) / p[M1]
    dz[2] = z[3]
    dz[3] = (-p[C2] * z[3] - p[K2] * z[2] - p[K12] * (z[2] - z[0])) / p[M2]


@njit(cache=True)
def jacobian(z, p, dx1, dx2, dv1, J):
    for i in range(4):
        for j in range(4):
            J[i, j] = 0.0
    J[0, 1] = 1.0
    J[1, 0] = (dx1 - p[K1] - p[K12]) / p[M1]
    J[1, 1] = (dv1 - p[C1]) / p[M1]
    J[1, 2] = (dx2 + p[K12]) / p[M1]
    J[2, 3] = 1.0
    J[3, 0] = p[K12] / p[M2]
    J[3, 2] = -(p[K2] + p[K12]) / p[M2]
    J[3, 3] = -p[C2] / p[M2]


@rhs_kernel
def friction_rhs(t, z, p, dz):
    force, _, _, _ = friction(z, p, SMOOTH)
    equations(z, p, force, dz)


@jacobian_kernel
def friction_jacobian(t, z, p, J):
    _, dx1, dx2, dv1 = friction(z, p, SMOOTH)
    jacobian(z, p, dx1, dx2, dv1, J)


@mode_rhs_kernel
def mode_rhs(t, z, p, modes, dz):
    force, _, _, _ = friction(z, p, modes[0])
    equations(z, p, force, dz)


@mode_jacobian_kernel
def mode_jacobian(t, z, p, modes, J):
    _, dx1, dx2, dv1 = friction(z, p, modes[0])
    jacobian(z, p, dx1, dx2, dv1, J)


@contact_kernel
def contact(t, z, p, modes, out, grad):
    force, dx1, dx2, dv1 = friction(z, p, modes[0])
    out[0, 0] = z[1] - p[V]
    out[0, 1] = force
    out[0, 2] = p[MU_S] * p[N]
    for i in range(3):
        for j in range(4):
            grad[0, i, j] = 0.0
    grad[0, 0, 1] = 1.0
    grad[0, 1, 0], grad[0, 1, 1], grad[0, 1, 2] = dx1, dv1, dx2


@mode_rhs_kernel
def power(t, z, p, modes, out):
    """(friction power on mass 1, damper power, heat at the contact, belt drive)."""
    force, _, _, _ = friction(z, p, modes[0])
    out[0] = force * z[1]
    out[1] = p[C1] * z[1] * z[1] + p[C2] * z[3] * z[3]
    out[2] = -force * (z[1] - p[V])
    out[3] = force * p[V]


def steady_sliding(p):
    """Steady sliding in closed form (module docstring)."""
    f0 = p[N] * (p[MU_K] + (p[MU_S] - p[MU_K]) * math.exp(-p[V] / p[V_S]))
    x1 = f0 / (p[K1] + p[K12] - p[K12] ** 2 / (p[K2] + p[K12]))
    return np.array([x1, 0.0, p[K12] * x1 / (p[K2] + p[K12]), 0.0])


CONTACTS = ContactSystem(
    contact_names=("belt",),
    rhs=mode_rhs,
    jacobian=mode_jacobian,
    contact=contact,
    power=power,
    power_names=("friction_power", "damping_power", "friction_heat", "drive_power"),
    observed=0,
    velocity_index=1,
)

FRICTION2DOF = System(
    name="friction2dof",
    state_names=("x1", "v1", "x2", "v2"),
    state_units=("m", "m/s", "m", "m/s"),
    state_long_names=("mass 1 displacement", "mass 1 velocity", "mass 2 displacement", "mass 2 velocity"),
    parameter_names=NAMES,
    defaults=DEFAULTS,
    rhs=friction_rhs,
    jacobian=friction_jacobian,
    description="2-DOF oscillator, mass 1 on a belt with Stribeck friction",
    parameter_units=UNITS,
    sliding_speed="belt_speed",
    time_unit="s",
    run=RunSettings(dt=1e-3, duration=100.0, transient=50.0, coordinate="x1", window=60.0),
    quantities=(
        Quantity("belt_speed", "m/s", "belt speed", bounds=(0.0, math.inf), span=(0.3, 1.5)),
        Quantity("N", "N", "normal force", bounds=(0.0, math.inf), aliases=("normal_force",)),
    ),
    steady=steady_sliding,
    contacts=CONTACTS,
)
"""The 2-DOF friction oscillator (defaults: steady sliding is stable at 1.5 m/s)."""
