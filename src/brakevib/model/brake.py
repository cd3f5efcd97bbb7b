"""The six-degree-of-freedom disc brake of the paper: equations of motion, Jacobian,
steady sliding, energy.

State (MODEL.md): z = (x1, y1, x2, y2, x3, y3, dx1, dy1, dx2, dy2, dx3, dy3); body 1 is
the fixed pad, 2 the disc, 3 the movable pad; x tangential, y normal to the disc face.
With contact forces (compression positive)

    N1 = k12 (y1 - y2) + c12 (dy1 - dy2),     N3 = k23 (y2 - y3) + c23 (dy2 - dy3),

relative sliding velocities vr1 = dx1 - v - dx2, vr3 = dx3 - v - dx2 and friction forces
F1 = mu(vr1) N1, F3 = mu(vr3) N3, the consistent equations are

    m1 ddx1 + c1  dx1 + k1  x1 =  F1            m1 ddy1 =  p - N1
    m2 ddx2 + c2x dx2 + k2x x2 = -F1 - F3       m2 ddy2 + c2y dy2 + k2y y2 = N1 - N3
    m3 ddx3 + c3  dx3 + k3  x3 =  F3            m3 ddy3 = -p + N3

The ``printed`` formulation is Eq. (2) of the paper exactly as printed: the normal
force inside F1 has ``+ c12 dy2`` (instead of ``-``), the one inside F3 has its stiffness
term reversed, and the disc equations use c12 where c23 belongs (MODEL.md, errata).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..errors import ParameterError
from .friction import FrictionLaw, friction_mu, friction_slope
from .parameters import BrakeParameters
from .system import System, jacobian_kernel, rhs_kernel

CONSISTENT, PRINTED = 0, 1
FORMULATIONS = {"consistent": CONSISTENT, "printed": PRINTED}

COORDINATES = ("x1", "y1", "x2", "y2", "x3", "y3")
STATE_NAMES = COORDINATES + tuple("d" + c for c in COORDINATES)
_BODY = {"1": "fixed pad", "2": "disc", "3": "movable pad"}
_DIRECTION = {"x": "tangential", "y": "normal"}
STATE_LONG_NAMES = tuple(f"{_BODY[c[1]]} {_DIRECTION[c[0]]} displacement" for c in COORDINATES) + tuple(
    f"{_BODY[c[1]]} {_DIRECTION[c[0]]} velocity" for c in COORDINATES
)
STATE_UNITS = ("m",) * 6 + ("m/s",) * 6

PHYSICAL_NAMES = tuple(BrakeParameters.model_fields)
PARAMETER_NAMES = PHYSICAL_NAMES + ("friction_law", "eps", "formulation")
(M1, M2, M3, K1, K3, K2X, K2Y, K12, K23, C1, C3, C2X, C2Y, C12, C23, MU_S, MU_M, V_M, PRESSURE, SPEED,
 LAW, EPS, FORM) = range(len(PARAMETER_NAMES))  # fmt: skip


@nb.njit(cache=True, inline="always")
def _contact(k, c, sk, sd, ya, yb, dya, dyb):
    """Normal force sk k (ya - yb) + c (dya + sd dyb); sk = 1, sd = -1 is the physical one."""
    return sk * k * (ya - yb) + c * (dya + sd * dyb)


@nb.njit(cache=True, inline="always")
def _printed_signs(p):
    """(sd of F1's normal force, sk of F3's normal force, damping c23 seen by the disc)."""
    if p[FORM] == PRINTED:
        return 1.0, -1.0, p[C12]
    return -1.0, 1.0, p[C23]


@rhs_kernel
def brake_rhs(t, z, p, dz):
    y1, y2, y3 = z[1], z[3], z[5]
    dx1, dy1, dx2, dy2, dx3, dy3 = z[6], z[7], z[8], z[9], z[10], z[11]
    mu_s, mu_m, v_m, v = p[MU_S], p[MU_M], p[V_M], p[SPEED]
    alpha = 1.5 * (mu_s - mu_m) / v_m
    beta = 0.5 * (mu_s - mu_m) / (v_m * v_m * v_m)
    law, eps = int(p[LAW]), p[EPS]
    sd1, sk3, c23_disc = _printed_signs(p)

    n1 = _contact(p[K12], p[C12], 1.0, -1.0, y1, y2, dy1, dy2)
    n3 = _contact(p[K23], p[C23], 1.0, -1.0, y2, y3, dy2, dy3)
    n3_disc = _contact(p[K23], c23_disc, 1.0, -1.0, y2, y3, dy2, dy3)
    mu1 = friction_mu(law, dx1 - v - dx2, mu_s, mu_m, alpha, beta, eps)
    mu3 = friction_mu(law, dx3 - v - dx2, mu_s, mu_m, alpha, beta, eps)
    f1 = mu1 * _contact(p[K12], p[C12], 1.0, sd1, y1, y2, dy1, dy2)
    f3 = mu3 * _contact(p[K23], p[C23], sk3, -1.0, y2, y3, dy2, dy3)
    f1_disc = mu1 * n1
    f3_disc = mu3 * n3_disc

    for i in range(6):
        dz[i] = z[6 + i]
    dz[6] = (f1 - p[C1] * dx1 - p[K1] * z[0]) / p[M1]
    dz[7] = (p[PRESSURE] - n1) / p[M1]
    dz[8] = (-f1_disc - f3_disc - p[C2X] * dx2 - p[K2X] * z[2]) / p[M2]
    dz[9] = (n1 - n3_disc - p[C2Y] * dy2 - p[K2Y] * y2) / p[M2]
    dz[10] = (f3 - p[C3] * dx3 - p[K3] * z[4]) / p[M3]
    dz[11] = (-p[PRESSURE] + n3) / p[M3]


@nb.njit(cache=True, inline="always")
def _add_friction_row(J, row, scale, mu, slope, normal, k, c, sk, sd, ia, ib, pad_velocity):
    """Add scale * d(mu(vr) N)/dz to row ``row``; N = sk k (y_a - y_b) + c (dy_a + sd dy_b).

    ``ia``/``ib`` index the y of the two bodies in contact; vr = dx_pad - v - dx2.
    """
    J[row, ia] += scale * mu * sk * k
    J[row, ib] -= scale * mu * sk * k
    J[row, 6 + ia] += scale * mu * c
    J[row, 6 + ib] += scale * mu * c * sd
    J[row, pad_velocity] += scale * normal * slope
    J[row, 8] -= scale * normal * slope


@jacobian_kernel
def brake_jacobian(t, z, p, J):
    y1, y2, y3 = z[1], z[3], z[5]
    dx1, dy1, dx2, dy2, dx3, dy3 = z[6], z[7], z[8], z[9], z[10], z[11]
    mu_s, mu_m, v_m, v = p[MU_S], p[MU_M], p[V_M], p[SPEED]
    alpha = 1.5 * (mu_s - mu_m) / v_m
    beta = 0.5 * (mu_s - mu_m) / (v_m * v_m * v_m)
    law, eps = int(p[LAW]), p[EPS]
    sd1, sk3, c23_disc = _printed_signs(p)
    k12, c12, k23, c23 = p[K12], p[C12], p[K23], p[C23]
    m1, m2, m3 = p[M1], p[M2], p[M3]

    vr1, vr3 = dx1 - v - dx2, dx3 - v - dx2
    mu1 = friction_mu(law, vr1, mu_s, mu_m, alpha, beta, eps)
    mu3 = friction_mu(law, vr3, mu_s, mu_m, alpha, beta, eps)
    s1 = friction_slope(law, vr1, mu_s, mu_m, alpha, beta, eps)
    s3 = friction_slope(law, vr3, mu_s, mu_m, alpha, beta, eps)
    a1 = _contact(k12, c12, 1.0, sd1, y1, y2, dy1, dy2)
    a3 = _contact(k23, c23, sk3, -1.0, y2, y3, dy2, dy3)
    n1 = _contact(k12, c12, 1.0, -1.0, y1, y2, dy1, dy2)
    n3_disc = _contact(k23, c23_disc, 1.0, -1.0, y2, y3, dy2, dy3)

    J[:, :] = 0.0
    for i in range(6):
        J[i, 6 + i] = 1.0
    # pad 1 tangential
    J[6, 0] = -p[K1] / m1
    J[6, 6] = -p[C1] / m1
    _add_friction_row(J, 6, 1.0 / m1, mu1, s1, a1, k12, c12, 1.0, sd1, 1, 3, 6)
    # pad 1 normal: (p - N1) / m1
    J[7, 1], J[7, 3], J[7, 7], J[7, 9] = -k12 / m1, k12 / m1, -c12 / m1, c12 / m1
    # disc tangential
    J[8, 2] = -p[K2X] / m2
    J[8, 8] = -p[C2X] / m2
    _add_friction_row(J, 8, -1.0 / m2, mu1, s1, n1, k12, c12, 1.0, -1.0, 1, 3, 6)
    _add_friction_row(J, 8, -1.0 / m2, mu3, s3, n3_disc, k23, c23_disc, 1.0, -1.0, 3, 5, 10)
    # disc normal: (N1 - N3 - c2y dy2 - k2y y2) / m2
    J[9, 1] = k12 / m2
    J[9, 3] = (-k12 - k23 - p[K2Y]) / m2
    J[9, 5] = k23 / m2
    J[9, 7] = c12 / m2
    J[9, 9] = (-c12 - c23_disc - p[C2Y]) / m2
    J[9, 11] = c23_disc / m2
    # pad 3 tangential
    J[10, 4] = -p[K3] / m3
    J[10, 10] = -p[C3] / m3
    _add_friction_row(J, 10, 1.0 / m3, mu3, s3, a3, k23, c23, sk3, -1.0, 3, 5, 10)
    # pad 3 normal: (-p + N3) / m3
    J[11, 3], J[11, 5], J[11, 9], J[11, 11] = k23 / m3, -k23 / m3, c23 / m3, -c23 / m3


BRAKE = System(
    name="brake",
    state_names=STATE_NAMES,
    state_units=STATE_UNITS,
    state_long_names=STATE_LONG_NAMES,
    parameter_names=PARAMETER_NAMES,
    defaults=tuple(BrakeParameters().model_dump().values()) + (0.0, 1e-3, 0.0),
    rhs=brake_rhs,
    jacobian=brake_jacobian,
    description="6-DOF disc brake (two pads and the disc, tangential and normal) with Stribeck friction",
)


def pack(params: BrakeParameters, friction: FrictionLaw | None = None, formulation: str = "consistent") -> np.ndarray:
    """The parameter vector of :data:`BRAKE` for these parameters, law and formulation."""
    friction = friction or FrictionLaw()
    if formulation not in FORMULATIONS:
        raise ParameterError(f"unknown formulation {formulation!r}; known: {', '.join(FORMULATIONS)}")
    values = params.model_dump()
    values.update(friction_law=friction.code, eps=friction.eps, formulation=FORMULATIONS[formulation])
    return BRAKE.pack(values)


def steady_sliding(params: BrakeParameters, friction: FrictionLaw | None = None) -> np.ndarray:
    """The steady sliding equilibrium (MODEL.md), a 12-state vector, velocities zero.

    y2 = 0, y1 = p/k12, y3 = -p/k23, x1 = mu0 p/k1, x3 = mu0 p/k3, x2 = -2 mu0 p/k2x with
    mu0 = mu(-v). (With k1 != k3 or k12 != k23 the disc sees mu0 p from each pad.)
    """
    friction = friction or FrictionLaw()
    p = params.pressure
    mu0 = friction(-params.speed, params.mu_s, params.mu_m, params.v_m)
    z = np.zeros(12)
    z[0] = mu0 * p / params.k1
    z[1] = p / params.k12
    z[2] = -2.0 * mu0 * p / params.k2x
    z[3] = 0.0
    z[4] = mu0 * p / params.k3
    z[5] = -p / params.k23
    return z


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


def natural_frequencies_hz(params: BrakeParameters) -> dict[str, float]:
    """Uncoupled support frequencies sqrt(k/m) / 2 pi [Hz] (MODEL.md's 'facts')."""
    two_pi = 2 * math.pi
    return {
        "disc_tangential": math.sqrt(params.k2x / params.m2) / two_pi,
        "pad1_tangential": math.sqrt(params.k1 / params.m1) / two_pi,
        "pad3_tangential": math.sqrt(params.k3 / params.m3) / two_pi,
    }
