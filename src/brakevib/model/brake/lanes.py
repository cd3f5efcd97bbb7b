"""The brake's equations for the ensemble lanes: accelerations and the tangent map of
one trajectory of a block (:func:`~brakevib.model.system.lane_value`), written so that
the compiled blocks vectorise across trajectories."""

from __future__ import annotations

import numba as nb

from ..friction import friction_coefficient, friction_coefficient_slope
from ..system import lane_value
from .scalar import (
    C1,
    C12,
    C23,
    C2X,
    C2Y,
    C3,
    DECELERATION,
    DELTA,
    EPS,
    FORM,
    K1,
    K12,
    K23,
    K2X,
    K2Y,
    K3,
    LAW,
    M1,
    M2,
    M3,
    MU_M,
    MU_S,
    PRESSURE,
    PRINTED,
    SPEED,
    V_M,
    _contact,
)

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
