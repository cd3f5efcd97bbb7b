"""The brake's energy books: mechanical energy, the powers that change it, and the
integrands the event-driven runs accumulate (:func:`brake_power`)."""

from __future__ import annotations

import numpy as np

from ..friction import FrictionLaw
from ..parameters import BrakeParameters


def relative_velocities(states: np.ndarray, speed: float) -> tuple[np.ndarray, np.ndarray]:
    """Sliding velocities (vr1, vr3) of the pads on the disc for states of shape (..., 12)."""
    dx1, dx2, dx3 = states[..., 6], states[..., 8], states[..., 10]
    return dx1 - speed - dx2, dx3 - speed - dx2


def normal_forces(states: np.ndarray, params: BrakeParameters) -> tuple[np.ndarray, np.ndarray]:
    """Contact forces (N1, N3) [N], compression positive, for states of shape (..., 12)."""
    s = states
    n1 = params.k12 * (s[..., 1] - s[..., 3]) + params.c12 * (s[..., 7] - s[..., 9])
    n3 = params.k23 * (s[..., 3] - s[..., 5]) + params.c23 * (s[..., 9] - s[..., 11])
    return n1, n3


def energy_budget(states: np.ndarray, params: BrakeParameters, friction: FrictionLaw | None = None) -> dict:
    """Mechanical energy [J] and the powers [W] that change it, along states (n, 12).

    For the consistent equations dE/dt = P_pressure + P_friction - P_damping, with
    E = kinetic + potential energy. Returned arrays: ``energy``, ``pressure_power``,
    ``friction_power``, ``damping_power``.
    """
    friction = friction or FrictionLaw()
    q, dq = states[..., :6], states[..., 6:]
    x1, y1, x2, y2, x3, y3 = (q[..., i] for i in range(6))
    dx1, dy1, dx2, dy2, dx3, dy3 = (dq[..., i] for i in range(6))
    P = params
    masses = np.array([P.m1, P.m1, P.m2, P.m2, P.m3, P.m3])
    kinetic = 0.5 * np.sum(masses * dq**2, axis=-1)
    potential = 0.5 * (
        P.k1 * x1**2 + P.k3 * x3**2 + P.k2x * x2**2 + P.k2y * y2**2 + P.k12 * (y1 - y2) ** 2 + P.k23 * (y2 - y3) ** 2
    )
    damping = (
        P.c1 * dx1**2 + P.c3 * dx3**2 + P.c2x * dx2**2 + P.c2y * dy2**2
        + P.c12 * (dy1 - dy2) ** 2 + P.c23 * (dy2 - dy3) ** 2
    )  # fmt: skip
    n1, n3 = normal_forces(states, P)
    vr1, vr3 = relative_velocities(states, P.speed)
    f1 = friction(vr1, P.mu_s, P.mu_m, P.v_m) * n1
    f3 = friction(vr3, P.mu_s, P.mu_m, P.v_m) * n3
    return {
        "energy": kinetic + potential,
        "pressure_power": P.pressure * (dy1 - dy3),
        "friction_power": f1 * (dx1 - dx2) + f3 * (dx3 - dx2),
        "damping_power": damping,
    }



def mechanical_energy(states: np.ndarray, params: BrakeParameters) -> np.ndarray:
    """Kinetic plus potential energy [J] along states (..., 12)."""
    q, dq = states[..., :6], states[..., 6:]
    x1, y1, x2, y2, x3, y3 = (q[..., i] for i in range(6))
    P = params
    masses = np.array([P.m1, P.m1, P.m2, P.m2, P.m3, P.m3])
    kinetic = 0.5 * np.sum(masses * dq**2, axis=-1)
    potential = 0.5 * (
        P.k1 * x1**2 + P.k3 * x3**2 + P.k2x * x2**2 + P.k2y * y2**2 + P.k12 * (y1 - y2) ** 2 + P.k23 * (y2 - y3) ** 2
    )
    return kinetic + potential


def kinetic_and_potential(p: np.ndarray, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(kinetic, potential) energy [J] along states (..., 12) at the packed ``p``: the
    brake's :attr:`~brakevib.model.system.System.energy` (potential = total - kinetic of
    :func:`mechanical_energy`)."""
    from .system import parameters_of

    params = parameters_of(p)
    masses = np.array([params.m1, params.m1, params.m2, params.m2, params.m3, params.m3])
    kinetic = 0.5 * np.sum(masses * states[..., 6:] ** 2, axis=-1)
    return kinetic, mechanical_energy(states, params) - kinetic
