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
from .contacts import SMOOTH, STICK, ContactSystem, contact_kernel, mode_jacobian_kernel, mode_rhs_kernel
from .friction import (
    FrictionLaw,
    friction_coefficient,
    friction_coefficient_slope,
    sliding_friction,
    sliding_friction_slope,
)
from .parameters import BrakeParameters
from .speed_profile import SpeedProfile
from .system import System, jacobian_kernel, rhs_kernel
from .system import lane_value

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
    v0, a = p[SPEED], p[DECELERATION]
    if a > 0.0:
        v = v0 - a * t
        if v > 0.0:
            return v, -a
        return 0.0, 0.0
    return v0, 0.0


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
def _lane_friction(w, j, t, law):
    """What the lane forms share of trajectory ``j``'s parameters (rows of the block
    workspace ``w``, :func:`~.system.lane_value`): the friction coefficients of
    :func:`_friction_coefficients`, the disc speed of :func:`disc_speed` (constant or a
    constant deceleration), eps, delta, the law code (``law``, or the trajectory's own
    when it is -1), the contact constants and the signs of :func:`_printed_signs`."""
    mu_s, mu_m, v_m = lane_value(w, MU_S, j), lane_value(w, MU_M, j), lane_value(w, V_M, j)
    alpha = 1.5 * (mu_s - mu_m) / v_m
    beta = 0.5 * (mu_s - mu_m) / (v_m * v_m * v_m)
    v, a = lane_value(w, SPEED, j), lane_value(w, DECELERATION, j)
    if a > 0.0:  # disc_speed
        v = v - a * t
        if not v > 0.0:
            v = 0.0
    eps, delta = lane_value(w, EPS, j), lane_value(w, DELTA, j)
    if law < 0:  # not known to the caller: each trajectory's own
        law = int(lane_value(w, LAW, j))
    k12, c12, k23, c23 = lane_value(w, K12, j), lane_value(w, C12, j), lane_value(w, K23, j), lane_value(w, C23, j)
    printed = lane_value(w, FORM, j) == PRINTED  # _printed_signs
    sd1 = 1.0 if printed else -1.0
    sk3 = -1.0 if printed else 1.0
    c23_disc = c12 if printed else c23
    return mu_s, mu_m, alpha, beta, v, eps, delta, law, k12, c12, k23, c23, sd1, sk3, c23_disc


@nb.njit(cache=True, inline="always")
def brake_lane_accelerations(w, j, t, x1, y1, x2, y2, x3, y3, dx1, dy1, dx2, dy2, dx3, dy3, law):
    """The six accelerations (ddx1, ddy1, ddx2, ddy2, ddx3, ddy3) [m/s^2] of trajectory
    ``j`` of an ensemble block: :func:`_smooth_rhs` in scalar form, the parameters read
    from the rows of the block workspace ``w`` (:func:`~.system.lane_value`), the law code
    ``law`` a compile-time constant of the caller so that no branch on it is left (-1:
    each trajectory's own code from the workspace).

    The arithmetic is :func:`_smooth_rhs`'s, operation for operation (tests check the
    results bit for bit against :func:`brake_rhs` for every law and formulation); the
    ensemble kernel (:mod:`brakevib.ensemble.kernel`) vectorises it across trajectories.
    """
    mu_s, mu_m, alpha, beta, v, eps, delta, law, k12, c12, k23, c23, sd1, sk3, c23_disc = _lane_friction(w, j, t, law)

    n1 = _contact(k12, c12, 1.0, -1.0, y1, y2, dy1, dy2)
    n3 = _contact(k23, c23, 1.0, -1.0, y2, y3, dy2, dy3)
    n3_disc = _contact(k23, c23_disc, 1.0, -1.0, y2, y3, dy2, dy3)
    mu1 = friction_coefficient(law, dx1 - v - dx2, mu_s, mu_m, alpha, beta, eps, delta)
    mu3 = friction_coefficient(law, dx3 - v - dx2, mu_s, mu_m, alpha, beta, eps, delta)
    f1 = mu1 * _contact(k12, c12, 1.0, sd1, y1, y2, dy1, dy2)
    f3 = mu3 * _contact(k23, c23, sk3, -1.0, y2, y3, dy2, dy3)
    m1, m2, m3 = lane_value(w, M1, j), lane_value(w, M2, j), lane_value(w, M3, j)
    pressure = lane_value(w, PRESSURE, j)
    return (
        (f1 - lane_value(w, C1, j) * dx1 - lane_value(w, K1, j) * x1) / m1,
        (pressure - n1) / m1,
        (-(mu1 * n1) - mu3 * n3_disc - lane_value(w, C2X, j) * dx2 - lane_value(w, K2X, j) * x2) / m2,
        (n1 - n3_disc - lane_value(w, C2Y, j) * dy2 - lane_value(w, K2Y, j) * y2) / m2,
        (f3 - lane_value(w, C3, j) * dx3 - lane_value(w, K3, j) * x3) / m3,
        (-pressure + n3) / m3,
    )


@nb.njit(cache=True, inline="always")
def _friction_slopes(law, y1, y2, y3, dx1, dy1, dx2, dy2, dx3, dy3, v, mu_s, mu_m, alpha, beta, eps, delta, k12, c12,
                     k23, c23, sd1, sk3, c23_disc):  # fmt: skip
    """What the Jacobian's friction rows need (:func:`_smooth_jacobian` and its lane form
    :func:`brake_lane_tangent`): mu and d mu / d vr at both contacts, the normal forces
    inside F1 and F3 (a1, a3) and the ones the disc feels (n1, n3_disc)."""
    vr1, vr3 = dx1 - v - dx2, dx3 - v - dx2
    mu1 = friction_coefficient(law, vr1, mu_s, mu_m, alpha, beta, eps, delta)
    mu3 = friction_coefficient(law, vr3, mu_s, mu_m, alpha, beta, eps, delta)
    s1 = friction_coefficient_slope(law, vr1, mu_s, mu_m, alpha, beta, eps, delta)
    s3 = friction_coefficient_slope(law, vr3, mu_s, mu_m, alpha, beta, eps, delta)
    a1 = _contact(k12, c12, 1.0, sd1, y1, y2, dy1, dy2)
    a3 = _contact(k23, c23, sk3, -1.0, y2, y3, dy2, dy3)
    n1 = _contact(k12, c12, 1.0, -1.0, y1, y2, dy1, dy2)
    n3_disc = _contact(k23, c23_disc, 1.0, -1.0, y2, y3, dy2, dy3)
    return mu1, mu3, s1, s3, a1, a3, n1, n3_disc


@nb.njit(cache=True, inline="always")
def brake_lane_tangent(w, j, t, y1, y2, y3, dx1, dy1, dx2, dy2, dx3, dy3, v, law):
    """J(z) v, the Jacobian :func:`brake_jacobian` at the state of trajectory ``j`` of an
    ensemble block (the state entries it depends on) times the tangent vector ``v`` (12
    values), as a 12-tuple: the scalar form of :func:`_smooth_jacobian` (parameters read
    as in :func:`brake_lane_accelerations`, ``law`` likewise) followed by the product
    ``sum_m J[i, m] v[m]`` of :func:`brakevib.dynamics._kernels.tangent_segment`.

    Every entry is built operation for operation as :func:`_frictionless_jacobian` and
    :func:`_add_friction_row` build it (``+=`` on a zeroed entry is ``0.0 + ...``), and each
    row's sum starts at 0.0 and adds the entries column by column, skipping only the
    structural zeros (adding 0.0 * v_m = +-0 to a sum changes nothing for finite v), so the
    product is bit for bit the dense one (tests check it for every law and formulation).
    """
    mu_s, mu_m, alpha, beta, vd, eps, delta, law, k12, c12, k23, c23, sd1, sk3, c23_disc = _lane_friction(w, j, t, law)
    m1, m2, m3 = lane_value(w, M1, j), lane_value(w, M2, j), lane_value(w, M3, j)

    mu1, mu3, s1, s3, a1, a3, n1, n3_disc = _friction_slopes(
        law, y1, y2, y3, dx1, dy1, dx2, dy2, dx3, dy3, vd, mu_s, mu_m, alpha, beta, eps, delta, k12, c12, k23, c23, sd1,
        sk3, c23_disc,
    )  # fmt: skip

    # row 6: pad 1 tangential, _add_friction_row(J, 6, 1/m1, mu1, s1, a1, k12, c12, 1, sd1, 1, 3, 6)
    sc = 1.0 / m1
    stiff, damp, slip = sc * mu1 * 1.0 * k12, sc * mu1 * c12, sc * a1 * s1
    r6 = 0.0 + (-lane_value(w, K1, j) / m1) * v[0]
    r6 += (0.0 + stiff) * v[1]
    r6 += (0.0 - stiff) * v[3]
    r6 += (-lane_value(w, C1, j) / m1 + slip) * v[6]
    r6 += (0.0 + damp) * v[7]
    r6 += (0.0 - slip) * v[8]
    r6 += (0.0 + damp * sd1) * v[9]
    # row 7: pad 1 normal
    r7 = 0.0 + (-k12 / m1) * v[1]
    r7 += (k12 / m1) * v[3]
    r7 += (-c12 / m1) * v[7]
    r7 += (c12 / m1) * v[9]
    # row 8: disc tangential, both friction rows (scale -1/m2)
    sc = -1.0 / m2
    stiff1, damp1, slip1 = sc * mu1 * 1.0 * k12, sc * mu1 * c12, sc * n1 * s1
    stiff3, damp3, slip3 = sc * mu3 * 1.0 * k23, sc * mu3 * c23_disc, sc * n3_disc * s3
    r8 = 0.0 + (0.0 + stiff1) * v[1]
    r8 += (-lane_value(w, K2X, j) / m2) * v[2]
    r8 += (0.0 - stiff1 + stiff3) * v[3]
    r8 += (0.0 - stiff3) * v[5]
    r8 += (0.0 + slip1) * v[6]
    r8 += (0.0 + damp1) * v[7]
    r8 += (-lane_value(w, C2X, j) / m2 - slip1 - slip3) * v[8]
    r8 += (0.0 + damp1 * -1.0 + damp3) * v[9]
    r8 += (0.0 + slip3) * v[10]
    r8 += (0.0 + damp3 * -1.0) * v[11]
    # row 9: disc normal
    r9 = 0.0 + (k12 / m2) * v[1]
    r9 += ((-k12 - k23 - lane_value(w, K2Y, j)) / m2) * v[3]
    r9 += (k23 / m2) * v[5]
    r9 += (c12 / m2) * v[7]
    r9 += ((-c12 - c23_disc - lane_value(w, C2Y, j)) / m2) * v[9]
    r9 += (c23_disc / m2) * v[11]
    # row 10: pad 3 tangential, _add_friction_row(J, 10, 1/m3, mu3, s3, a3, k23, c23, sk3, -1, 3, 5, 10)
    sc = 1.0 / m3
    stiff, damp, slip = sc * mu3 * sk3 * k23, sc * mu3 * c23, sc * a3 * s3
    r10 = 0.0 + (0.0 + stiff) * v[3]
    r10 += (-lane_value(w, K3, j) / m3) * v[4]
    r10 += (0.0 - stiff) * v[5]
    r10 += (0.0 - slip) * v[8]
    r10 += (0.0 + damp) * v[9]
    r10 += (-lane_value(w, C3, j) / m3 + slip) * v[10]
    r10 += (0.0 + damp * -1.0) * v[11]
    # row 11: pad 3 normal
    r11 = 0.0 + (k23 / m3) * v[3]
    r11 += (-k23 / m3) * v[5]
    r11 += (c23 / m3) * v[9]
    r11 += (-c23 / m3) * v[11]
    return (0.0 + 1.0 * v[6], 0.0 + 1.0 * v[7], 0.0 + 1.0 * v[8], 0.0 + 1.0 * v[9], 0.0 + 1.0 * v[10],
            0.0 + 1.0 * v[11], r6, r7, r8, r9, r10, r11)  # fmt: skip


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
        sk3, c23_disc,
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


@nb.njit(cache=True)
def _mode_forces(t, z, p, modes, F, G, out):
    """Friction forces on the pads F = (F1, F3) [N] in ``modes`` and their gradients G
    (2, 12); ``out`` (2, 3) gets (vr, F, mu_s N) per contact. Sticking contacts get the
    force that keeps vr = 0 (d vr/dt = 0 solved for F); sliding ones mu(vr) N with the
    law's sgn replaced by the mode's direction; SMOOTH ones the run's sgn/tanh treatment.
    Consistent formulation (the pad and the disc feel the same force)."""
    mu_s, mu_m, alpha, beta = _friction_coefficients(p)
    v, dv = disc_speed(t, p)
    law, eps, delta = int(p[LAW]), p[EPS], p[DELTA]
    G[:, :] = 0.0
    normal = np.empty(2)
    for j in range(2):
        ia = 1 if j == 0 else 3
        k = p[K12] if j == 0 else p[K23]
        c = p[C12] if j == 0 else p[C23]
        normal[j] = k * (z[ia] - z[ia + 2]) + c * (z[ia + 6] - z[ia + 8])
        vr = z[_PAD_DX[j]] - v - z[8]
        out[j, 0] = vr
        out[j, 2] = mu_s * normal[j]
        mode = modes[j]
        if mode == STICK:
            continue
        if mode == SMOOTH:
            mu = friction_coefficient(law, vr, mu_s, mu_m, alpha, beta, eps, delta)
            slope = friction_coefficient_slope(law, vr, mu_s, mu_m, alpha, beta, eps, delta)
        else:
            mu = sliding_friction(law, vr, float(mode), mu_s, mu_m, alpha, beta, delta)
            slope = sliding_friction_slope(law, vr, float(mode), mu_s, mu_m, alpha, beta, delta)
        F[j] = mu * normal[j]
        G[j, ia] += mu * k
        G[j, ia + 2] -= mu * k
        G[j, ia + 6] += mu * c
        G[j, ia + 8] -= mu * c
        G[j, _PAD_DX[j]] += normal[j] * slope
        G[j, 8] -= normal[j] * slope
    stick0, stick1 = modes[0] == STICK, modes[1] == STICK
    if stick0 or stick1:
        m = (p[M1], p[M3])
        kx = (p[K1], p[K3])
        cx = (p[C1], p[C3])
        inv2 = 1.0 / p[M2]
        b2 = p[C2X] * z[8] + p[K2X] * z[2]
        # d vr_j/dt = (F_j - B_j)/m_j + (F1 + F3 + B2)/m2 - dv/dt = 0, B = c dx + k x
        r = np.empty(2)
        dr = np.zeros((2, 12))
        for j in range(2):
            r[j] = dv + (cx[j] * z[_PAD_DX[j]] + kx[j] * z[_PAD_X[j]]) / m[j] - b2 * inv2
            dr[j, _PAD_X[j]] += kx[j] / m[j]
            dr[j, _PAD_DX[j]] += cx[j] / m[j]
            dr[j, 2] -= p[K2X] * inv2
            dr[j, 8] -= p[C2X] * inv2
        if stick0 and stick1:
            a, b, d = 1.0 / m[0] + inv2, inv2, 1.0 / m[1] + inv2
            det = a * d - b * b
            F[0] = (d * r[0] - b * r[1]) / det
            F[1] = (a * r[1] - b * r[0]) / det
            for i in range(12):
                G[0, i] = (d * dr[0, i] - b * dr[1, i]) / det
                G[1, i] = (a * dr[1, i] - b * dr[0, i]) / det
        else:
            j = 0 if stick0 else 1
            o = 1 - j
            a = 1.0 / m[j] + inv2
            F[j] = (r[j] - F[o] * inv2) / a
            for i in range(12):
                G[j, i] = (dr[j, i] - G[o, i] * inv2) / a
    out[0, 1], out[1, 1] = F[0], F[1]
    return normal[0], normal[1]


@mode_rhs_kernel
def brake_mode_rhs(t, z, p, modes, dz):
    if modes[0] == SMOOTH and modes[1] == SMOOTH:
        _smooth_rhs(t, z, p, dz)
        return
    F = np.zeros(2)
    G = np.empty((2, 12))
    out = np.empty((2, 3))
    n1, n3 = _mode_forces(t, z, p, modes, F, G, out)
    _equations(z, p, F[0], F[0], F[1], F[1], n1, n3, n3, dz)


@mode_jacobian_kernel
def brake_mode_jacobian(t, z, p, modes, J):
    if modes[0] == SMOOTH and modes[1] == SMOOTH:
        _smooth_jacobian(t, z, p, J)
        return
    F = np.zeros(2)
    G = np.empty((2, 12))
    out = np.empty((2, 3))
    _mode_forces(t, z, p, modes, F, G, out)
    _frictionless_jacobian(p, p[C23], J)
    for i in range(12):
        J[6, i] += G[0, i] / p[M1]
        J[8, i] -= (G[0, i] + G[1, i]) / p[M2]
        J[10, i] += G[1, i] / p[M3]


@contact_kernel
def brake_contact(t, z, p, modes, out, grad):
    F = np.zeros(2)
    G = np.empty((2, 12))
    _mode_forces(t, z, p, modes, F, G, out)
    grad[:, :, :] = 0.0
    for j in range(2):
        ia = 1 if j == 0 else 3
        k = p[K12] if j == 0 else p[K23]
        c = p[C12] if j == 0 else p[C23]
        grad[j, 0, _PAD_DX[j]] = 1.0
        grad[j, 0, 8] = -1.0
        for i in range(12):
            grad[j, 1, i] = G[j, i]
        grad[j, 2, ia] = p[MU_S] * k
        grad[j, 2, ia + 2] = -p[MU_S] * k
        grad[j, 2, ia + 6] = p[MU_S] * c
        grad[j, 2, ia + 8] = -p[MU_S] * c


@mode_rhs_kernel
def brake_power(t, z, p, modes, out):
    """Integrands of the energy books [W] (consistent formulation): friction power on the
    bodies F1 (dx1 - dx2) + F3 (dx3 - dx2), damper power, pressure power p (dy1 - dy3),
    friction heat -(F1 vr1 + F3 vr3) and the drive power (F1 + F3) v the disc's rotation
    delivers; drive + pressure = heat + damping + dE/dt."""
    F = np.zeros(2)
    G = np.empty((2, 12))
    c = np.empty((2, 3))
    _mode_forces(t, z, p, modes, F, G, c)
    v, _ = disc_speed(t, p)
    dx1, dy1, dx2, dy2, dx3, dy3 = z[6], z[7], z[8], z[9], z[10], z[11]
    out[0] = F[0] * (dx1 - dx2) + F[1] * (dx3 - dx2)
    out[1] = (p[C1] * dx1 * dx1 + p[C3] * dx3 * dx3 + p[C2X] * dx2 * dx2 + p[C2Y] * dy2 * dy2
              + p[C12] * (dy1 - dy2) ** 2 + p[C23] * (dy2 - dy3) ** 2)  # fmt: skip
    out[2] = p[PRESSURE] * (dy1 - dy3)
    out[3] = -(F[0] * c[0, 0] + F[1] * c[1, 0])
    out[4] = (F[0] + F[1]) * v


def _check_event_formulation(p: np.ndarray) -> None:
    if int(p[FORM]) != CONSISTENT:
        raise ParameterError("the event-driven friction treatment needs the consistent formulation, "
                             "not the printed one (its pad and disc feel different friction forces)")  # fmt: skip


BRAKE = System(
    name="brake",
    state_names=STATE_NAMES,
    state_units=STATE_UNITS,
    state_long_names=STATE_LONG_NAMES,
    parameter_names=PARAMETER_NAMES,
    defaults=tuple(BrakeParameters().model_dump().values()) + (0.0, 1e-3, 0.0, 0.0, 0.0),
    rhs=brake_rhs,
    jacobian=brake_jacobian,
    description="6-DOF disc brake (two pads and the disc, tangential and normal) with Stribeck friction",
    sliding_speed="speed",
)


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
    p = BRAKE.pack(values)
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


BRAKE_CONTACTS = ContactSystem(
    system=BRAKE,
    contact_names=("pad1", "pad3"),
    rhs=brake_mode_rhs,
    jacobian=brake_mode_jacobian,
    contact=brake_contact,
    power=brake_power,
    power_names=("friction_power", "damping_power", "pressure_power", "friction_heat", "drive_power"),
    observed=2,
    velocity_index=8,
    check=_check_event_formulation,
)
"""The brake as a contact system (pad 1 and pad 3 on the disc) for :mod:`brakevib.stickslip`;
extrema are recorded for the disc's tangential displacement x2."""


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
