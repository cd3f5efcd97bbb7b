"""The brake's equations for one trajectory: the packed parameter vector, the disc speed,
the right-hand side and its analytic Jacobian (:data:`BRAKE`), steady sliding."""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ...errors import ParameterError
from ..friction import FrictionLaw, friction_coefficient, friction_coefficient_slope, sliding_friction, sliding_friction_slope
from ..parameters import BrakeParameters
from ..speed_profile import SpeedProfile, braking_speed
from ..system import jacobian_kernel, pack_parameters, rhs_kernel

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
PARAMETER_NAMES = PHYSICAL_NAMES + ("friction_law", "eps", "formulation", "deceleration", "delta")
(M1, M2, M3, K1, K3, K2X, K2Y, K12, K23, C1, C3, C2X, C2Y, C12, C23, MU_S, MU_M, V_M, PRESSURE, SPEED,
 LAW, EPS, FORM, DECELERATION, DELTA) = range(len(PARAMETER_NAMES))  # fmt: skip
"""``deceleration`` [m/s^2]: the disc speed falls as v(t) = max(speed - deceleration t, 0)
(a braking stop; 0 keeps it constant). ``delta`` [s/m]: rate of the decaying law."""
PROFILE = len(PARAMETER_NAMES)
"""Index where a given speed profile starts in a parameter vector longer than the named
parameters: ``[n, t_1 .. t_n, v_1 .. v_n]`` (:mod:`.speed_profile`)."""

_PAD_X, _PAD_DX = (0, 4), (6, 10)
"""State indices of the pads' tangential displacement and velocity, by contact (pad 1, pad 3)."""


@nb.njit(cache=True, inline="always")
def _profile_speed(t, p):
    """(v, dv/dt) of the piecewise-linear profile packed from ``p[PROFILE]`` on: held before
    the first knot and after the last; at a knot the slope of the segment that starts there."""
    n = int(p[PROFILE])
    times = PROFILE + 1
    speeds = times + n
    if t < p[times]:
        return p[speeds], 0.0
    if t >= p[times + n - 1]:
        return p[speeds + n - 1], 0.0
    lo, hi = 0, n - 1
    while hi - lo > 1:  # t_lo <= t < t_hi
        mid = (lo + hi) // 2
        if p[times + mid] <= t:
            lo = mid
        else:
            hi = mid
    t0, v0 = p[times + lo], p[speeds + lo]
    slope = (p[speeds + lo + 1] - v0) / (p[times + lo + 1] - t0)
    return v0 + slope * (t - t0), slope


@nb.njit(cache=True, inline="always")
def disc_speed(t, p):
    """(v, dv/dt) of the disc surface at time ``t`` [m/s, m/s^2]: constant, a constant
    deceleration to rest, or the speed profile packed after the named parameters."""
    if p.size > PROFILE:
        return _profile_speed(t, p)
    return braking_speed(t, p[SPEED], p[DECELERATION])


@nb.njit(cache=True)
def disc_speeds(times, p):
    """v [m/s] of the disc surface at each of ``times`` (:func:`disc_speed`)."""
    out = np.empty(times.size)
    for i in range(times.size):
        out[i], _ = disc_speed(times[i], p)
    return out


def stop_time(p: np.ndarray) -> float:
    """When the disc comes to rest [s] (inf at constant speed)."""
    if p.size > PROFILE:
        return SpeedProfile.from_packed(p[PROFILE:]).stop_time
    return p[SPEED] / p[DECELERATION] if p[DECELERATION] > 0 else math.inf


def speed_breakpoints(p: np.ndarray) -> list[float]:
    """Times where the disc speed has a kink (the knots of a profile, the end of a stop)."""
    if p.size > PROFILE:
        return [float(t) for t in SpeedProfile.from_packed(p[PROFILE:]).times]
    return [stop_time(p)] if math.isfinite(stop_time(p)) else []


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


@nb.njit(cache=True, inline="always")
def _friction_coefficients(p):
    mu_s, mu_m, v_m = p[MU_S], p[MU_M], p[V_M]
    return mu_s, mu_m, 1.5 * (mu_s - mu_m) / v_m, 0.5 * (mu_s - mu_m) / (v_m * v_m * v_m)


@nb.njit(cache=True, inline="always")
def _equations(z, p, f1, f1_disc, f3, f3_disc, n1, n3, n3_disc, dz):
    """The equations of motion (module doc) with the friction forces given: f on the pads,
    f_disc as the disc feels them (they differ only in the printed formulation)."""
    for i in range(6):
        dz[i] = z[6 + i]
    dz[6] = (f1 - p[C1] * z[6] - p[K1] * z[0]) / p[M1]
    dz[7] = (p[PRESSURE] - n1) / p[M1]
    dz[8] = (-f1_disc - f3_disc - p[C2X] * z[8] - p[K2X] * z[2]) / p[M2]
    dz[9] = (n1 - n3_disc - p[C2Y] * z[9] - p[K2Y] * z[3]) / p[M2]
    dz[10] = (f3 - p[C3] * z[10] - p[K3] * z[4]) / p[M3]
    dz[11] = (-p[PRESSURE] + n3) / p[M3]


@nb.njit(cache=True, inline="always")
def _smooth_rhs(t, z, p, dz):
    y1, y2, y3 = z[1], z[3], z[5]
    dx1, dy1, dx2, dy2, dx3, dy3 = z[6], z[7], z[8], z[9], z[10], z[11]
    mu_s, mu_m, alpha, beta = _friction_coefficients(p)
    v, _ = disc_speed(t, p)
    law, eps, delta = int(p[LAW]), p[EPS], p[DELTA]
    sd1, sk3, c23_disc = _printed_signs(p)

    n1 = _contact(p[K12], p[C12], 1.0, -1.0, y1, y2, dy1, dy2)
    n3 = _contact(p[K23], p[C23], 1.0, -1.0, y2, y3, dy2, dy3)
    n3_disc = _contact(p[K23], c23_disc, 1.0, -1.0, y2, y3, dy2, dy3)
    mu1 = friction_coefficient(law, dx1 - v - dx2, mu_s, mu_m, alpha, beta, eps, delta)
    mu3 = friction_coefficient(law, dx3 - v - dx2, mu_s, mu_m, alpha, beta, eps, delta)
    f1 = mu1 * _contact(p[K12], p[C12], 1.0, sd1, y1, y2, dy1, dy2)
    f3 = mu3 * _contact(p[K23], p[C23], sk3, -1.0, y2, y3, dy2, dy3)
    _equations(z, p, f1, mu1 * n1, f3, mu3 * n3_disc, n1, n3, n3_disc, dz)


@rhs_kernel
def brake_rhs(t, z, p, dz):
    _smooth_rhs(t, z, p, dz)



@nb.njit(cache=True, inline="always")
def _pad_friction(law, vr, direction, mu_s, mu_m, alpha, beta, eps, delta):
    """mu and d mu / d vr of one pad: the law's own sgn/tanh treatment (``direction`` 0.0)
    or sliding in ``direction`` (+-1.0, :func:`sliding_friction`: a slip mode)."""
    if direction == 0.0:
        return (friction_coefficient(law, vr, mu_s, mu_m, alpha, beta, eps, delta),
                friction_coefficient_slope(law, vr, mu_s, mu_m, alpha, beta, eps, delta))  # fmt: skip
    return (sliding_friction(law, vr, direction, mu_s, mu_m, alpha, beta, delta),
            sliding_friction_slope(law, vr, direction, mu_s, mu_m, alpha, beta, delta))  # fmt: skip


@nb.njit(cache=True, inline="always")
def _friction_slopes(law, y1, y2, y3, dx1, dy1, dx2, dy2, dx3, dy3, v, mu_s, mu_m, alpha, beta, eps, delta, k12, c12,
                     k23, c23, sd1, sk3, c23_disc, d1, d3):  # fmt: skip
    """What the Jacobian's friction rows need (:func:`_smooth_jacobian` and its lane form
    :func:`brake_lane_tangent`): mu and d mu / d vr at both contacts (pad directions
    ``d1``, ``d3`` as :func:`_pad_friction` takes them), the normal forces inside F1 and
    F3 (a1, a3) and the ones the disc feels (n1, n3_disc)."""
    vr1, vr3 = dx1 - v - dx2, dx3 - v - dx2
    mu1, s1 = _pad_friction(law, vr1, d1, mu_s, mu_m, alpha, beta, eps, delta)
    mu3, s3 = _pad_friction(law, vr3, d3, mu_s, mu_m, alpha, beta, eps, delta)
    a1 = _contact(k12, c12, 1.0, sd1, y1, y2, dy1, dy2)
    a3 = _contact(k23, c23, sk3, -1.0, y2, y3, dy2, dy3)
    n1 = _contact(k12, c12, 1.0, -1.0, y1, y2, dy1, dy2)
    n3_disc = _contact(k23, c23_disc, 1.0, -1.0, y2, y3, dy2, dy3)
    return mu1, mu3, s1, s3, a1, a3, n1, n3_disc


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


@nb.njit(cache=True, inline="always")
def _frictionless_jacobian(p, c23_disc, J):
    """The Jacobian of the equations of motion without friction (they are linear)."""
    k12, c12, k23, c23 = p[K12], p[C12], p[K23], p[C23]
    m1, m2, m3 = p[M1], p[M2], p[M3]
    J[:, :] = 0.0
    for i in range(6):
        J[i, 6 + i] = 1.0
    J[6, 0] = -p[K1] / m1
    J[6, 6] = -p[C1] / m1
    # pad 1 normal: (p - N1) / m1
    J[7, 1], J[7, 3], J[7, 7], J[7, 9] = -k12 / m1, k12 / m1, -c12 / m1, c12 / m1
    J[8, 2] = -p[K2X] / m2
    J[8, 8] = -p[C2X] / m2
    # disc normal: (N1 - N3 - c2y dy2 - k2y y2) / m2
    J[9, 1] = k12 / m2
    J[9, 3] = (-k12 - k23 - p[K2Y]) / m2
    J[9, 5] = k23 / m2
    J[9, 7] = c12 / m2
    J[9, 9] = (-c12 - c23_disc - p[C2Y]) / m2
    J[9, 11] = c23_disc / m2
    J[10, 4] = -p[K3] / m3
    J[10, 10] = -p[C3] / m3
    # pad 3 normal: (-p + N3) / m3
    J[11, 3], J[11, 5], J[11, 9], J[11, 11] = k23 / m3, -k23 / m3, c23 / m3, -c23 / m3


@nb.njit(cache=True, inline="always")
def _smooth_jacobian(t, z, p, J):
    _directed_jacobian(t, z, p, 0.0, 0.0, J)


@nb.njit(cache=True, inline="always")
def _directed_jacobian(t, z, p, d1, d3, J):
    """The Jacobian with each pad's friction as :func:`_pad_friction` takes its direction
    (0.0: the law's own treatment, :func:`brake_jacobian`; +-1.0: sliding that way, the
    slip modes' Jacobian): one arithmetic for both, so that where each vr has its slip
    mode's sign the slip modes' Jacobian is the sgn one bit for bit."""
    y1, y2, y3 = z[1], z[3], z[5]
    dx1, dy1, dx2, dy2, dx3, dy3 = z[6], z[7], z[8], z[9], z[10], z[11]
    mu_s, mu_m, alpha, beta = _friction_coefficients(p)
    v, _ = disc_speed(t, p)
    law, eps, delta = int(p[LAW]), p[EPS], p[DELTA]
    sd1, sk3, c23_disc = _printed_signs(p)
    k12, c12, k23, c23 = p[K12], p[C12], p[K23], p[C23]
    m1, m2, m3 = p[M1], p[M2], p[M3]

    mu1, mu3, s1, s3, a1, a3, n1, n3_disc = _friction_slopes(
        law, y1, y2, y3, dx1, dy1, dx2, dy2, dx3, dy3, v, mu_s, mu_m, alpha, beta, eps, delta, k12, c12, k23, c23, sd1,
        sk3, c23_disc, d1, d3,
    )  # fmt: skip

    _frictionless_jacobian(p, c23_disc, J)
    _add_friction_row(J, 6, 1.0 / m1, mu1, s1, a1, k12, c12, 1.0, sd1, 1, 3, 6)
    _add_friction_row(J, 8, -1.0 / m2, mu1, s1, n1, k12, c12, 1.0, -1.0, 1, 3, 6)
    _add_friction_row(J, 8, -1.0 / m2, mu3, s3, n3_disc, k23, c23_disc, 1.0, -1.0, 3, 5, 10)
    _add_friction_row(J, 10, 1.0 / m3, mu3, s3, a3, k23, c23, sk3, -1.0, 3, 5, 10)


@jacobian_kernel
def brake_jacobian(t, z, p, J):
    _smooth_jacobian(t, z, p, J)


# -- stick-slip modes (consistent formulation) ------------------------------------------



def _check_event_formulation(p: np.ndarray) -> None:
    if int(p[FORM]) != CONSISTENT:
        raise ParameterError("contact modes (the auto and event friction treatments) need the consistent "
                             "formulation, not the printed one (its pad and disc feel different friction "
                             "forces)")  # fmt: skip


DEFAULTS = tuple(BrakeParameters().model_dump().values()) + (0.0, 1e-3, 0.0, 0.0, 0.0)
"""Default packed parameters: Table 1, the cubic law with sgn, consistent equations."""


def pack(
    params: BrakeParameters,
    friction: FrictionLaw | None = None,
    formulation: str = "consistent",
    deceleration: float = 0.0,
    speed_profile: SpeedProfile | None = None,
) -> np.ndarray:
    """The parameter vector of :data:`BRAKE` for these parameters, law and formulation;
    ``deceleration`` [m/s^2] > 0 makes the run a braking stop from ``params.speed``, a
    ``speed_profile`` (:class:`~.speed_profile.SpeedProfile`, starting at ``params.speed``)
    one along that profile: its knots follow the named parameters (:data:`PROFILE`)."""
    friction = friction or FrictionLaw()
    if formulation not in FORMULATIONS:
        raise ParameterError(f"unknown formulation {formulation!r}; known: {', '.join(FORMULATIONS)}")
    if not (math.isfinite(deceleration) and deceleration >= 0):
        raise ParameterError(f"deceleration = {deceleration!r}: must be a non-negative rate in m/s^2")
    values = params.model_dump()
    values.update(friction_law=friction.code, eps=friction.eps, formulation=FORMULATIONS[formulation],
                  deceleration=deceleration, delta=friction.delta)  # fmt: skip
    p = pack_parameters("brake", PARAMETER_NAMES, DEFAULTS, values)
    if speed_profile is None:
        return p
    if deceleration:
        raise ParameterError("give a deceleration or a speed profile, not both")
    start = speed_profile.initial_speed
    if abs(params.speed - start) > 1e-12 * max(1.0, start):
        raise ParameterError(f"speed = {params.speed!r} m/s differs from {start!r} m/s, where "
                             f"{speed_profile.source} starts")  # fmt: skip
    return np.concatenate([p, speed_profile.packed()])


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




def natural_frequencies_hz(params: BrakeParameters) -> dict[str, float]:
    """Uncoupled support frequencies sqrt(k/m) / 2 pi [Hz] (MODEL.md's 'facts')."""
    two_pi = 2 * math.pi
    return {
        "disc_tangential": math.sqrt(params.k2x / params.m2) / two_pi,
        "pad1_tangential": math.sqrt(params.k1 / params.m1) / two_pi,
        "pad3_tangential": math.sqrt(params.k3 / params.m3) / two_pi,
    }
