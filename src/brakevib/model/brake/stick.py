"""The brake in stick-slip modes (consistent formulation): the mode forces, right-hand
side, Jacobian and contact functions of :data:`BRAKE_CONTACTS`."""

from __future__ import annotations

import numba as nb
import numpy as np

from ..contacts import SMOOTH, STICK, ContactSystem, contact_kernel, mode_jacobian_kernel, mode_rhs_kernel
from ..friction import friction_coefficient, friction_coefficient_slope, sliding_friction, sliding_friction_slope
from .scalar import C1, C12, C23, C2X, C3, DELTA, EPS, K1, K12, K23, K2X, K3, LAW, M1, M2, M3, MU_S, _PAD_DX, _PAD_X, _check_event_formulation, _directed_jacobian, _equations, _friction_coefficients, _frictionless_jacobian, _smooth_rhs, disc_speed
from ..system import NO_REFCOUNT, rhs_kernel
from .scalar import C2Y, PRESSURE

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
    normal = (p[K12] * (z[1] - z[3]) + p[C12] * (z[7] - z[9]), p[K23] * (z[3] - z[5]) + p[C23] * (z[9] - z[11]))
    for j in range(2):
        ia = 1 if j == 0 else 3
        k = p[K12] if j == 0 else p[K23]
        c = p[C12] if j == 0 else p[C23]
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
        # d vr_j/dt = (F_j - B_j)/m_j + (F1 + F3 + B2)/m2 - dv/dt = 0, B = c dx + k x; r_j
        # and its gradient (row j of dr: k_j/m_j, c_j/m_j at the pad's x, dx, -k2x/m2,
        # -c2x/m2 at the disc's, 0 elsewhere: _stick_gradient) without allocating
        r0 = dv + (cx[0] * z[_PAD_DX[0]] + kx[0] * z[_PAD_X[0]]) / m[0] - b2 * inv2
        r1 = dv + (cx[1] * z[_PAD_DX[1]] + kx[1] * z[_PAD_X[1]]) / m[1] - b2 * inv2
        d2, c2 = 0.0 - p[K2X] * inv2, 0.0 - p[C2X] * inv2
        k0, c0, k1, c1 = 0.0 + kx[0] / m[0], 0.0 + cx[0] / m[0], 0.0 + kx[1] / m[1], 0.0 + cx[1] / m[1]
        if stick0 and stick1:
            a, b, d = 1.0 / m[0] + inv2, inv2, 1.0 / m[1] + inv2
            det = a * d - b * b
            F[0] = (d * r0 - b * r1) / det
            F[1] = (a * r1 - b * r0) / det
            for i in range(12):
                dr0 = _stick_gradient(i, _PAD_X[0], _PAD_DX[0], k0, c0, d2, c2)
                dr1 = _stick_gradient(i, _PAD_X[1], _PAD_DX[1], k1, c1, d2, c2)
                G[0, i] = (d * dr0 - b * dr1) / det
                G[1, i] = (a * dr1 - b * dr0) / det
        else:
            j = 0 if stick0 else 1
            o = 1 - j
            a = 1.0 / m[j] + inv2
            F[j] = ((r0 if j == 0 else r1) - F[o] * inv2) / a
            for i in range(12):
                drj = _stick_gradient(i, _PAD_X[j], _PAD_DX[j], k0 if j == 0 else k1, c0 if j == 0 else c1, d2, c2)
                G[j, i] = (drj - G[o, i] * inv2) / a
    out[0, 1], out[1, 1] = F[0], F[1]
    return normal[0], normal[1]


@nb.njit(cache=True, inline="always")
def _stick_gradient(i, x, dx, k, c, k2, c2):
    """Entry i of the gradient of a pad's d vr/dt without its force (:func:`_mode_forces`):
    k at the pad's x, c at its dx, k2 and c2 at the disc's x and dx (index 2, 8), else 0."""
    if i == x:
        return k
    if i == dx:
        return c
    if i == 2:
        return k2
    if i == 8:
        return c2
    return 0.0


@nb.njit(cache=True, inline="always")
def _mode_force_values(t, z, p, modes):
    """(F1, F3, N1, N3) [N] of :func:`_mode_forces`, the same arithmetic, without the
    gradients and without allocating: what the right-hand side needs, at every stage."""
    mu_s, mu_m, alpha, beta = _friction_coefficients(p)
    v, dv = disc_speed(t, p)
    law, eps, delta = int(p[LAW]), p[EPS], p[DELTA]
    n1 = p[K12] * (z[1] - z[3]) + p[C12] * (z[7] - z[9])
    n3 = p[K23] * (z[3] - z[5]) + p[C23] * (z[9] - z[11])
    f1 = _sliding_force(law, modes[0], z[6] - v - z[8], n1, mu_s, mu_m, alpha, beta, eps, delta)
    f3 = _sliding_force(law, modes[1], z[10] - v - z[8], n3, mu_s, mu_m, alpha, beta, eps, delta)
    stick1, stick3 = modes[0] == STICK, modes[1] == STICK
    if stick1 or stick3:
        inv2 = 1.0 / p[M2]
        b2 = p[C2X] * z[8] + p[K2X] * z[2]
        r1 = dv + (p[C1] * z[6] + p[K1] * z[0]) / p[M1] - b2 * inv2
        r3 = dv + (p[C3] * z[10] + p[K3] * z[4]) / p[M3] - b2 * inv2
        if stick1 and stick3:
            a, b, d = 1.0 / p[M1] + inv2, inv2, 1.0 / p[M3] + inv2
            det = a * d - b * b
            f1, f3 = (d * r1 - b * r3) / det, (a * r3 - b * r1) / det
        elif stick1:
            f1 = (r1 - f3 * inv2) / (1.0 / p[M1] + inv2)
        else:
            f3 = (r3 - f1 * inv2) / (1.0 / p[M3] + inv2)
    return f1, f3, n1, n3


@nb.njit(cache=True, inline="always")
def _sliding_force(law, mode, vr, normal, mu_s, mu_m, alpha, beta, eps, delta):
    """mu N of a contact in ``mode`` (0.0 sticking: the stick force is solved for after)."""
    if mode == STICK:
        return 0.0
    if mode == SMOOTH:
        return friction_coefficient(law, vr, mu_s, mu_m, alpha, beta, eps, delta) * normal
    return sliding_friction(law, vr, float(mode), mu_s, mu_m, alpha, beta, delta) * normal


@nb.njit(cache=True, inline="always")
def _mode_rhs(t, z, p, modes, dz):
    if modes[0] == SMOOTH and modes[1] == SMOOTH:
        _smooth_rhs(t, z, p, dz)
        return
    f1, f3, n1, n3 = _mode_force_values(t, z, p, modes)
    _equations(z, p, f1, f1, f3, f3, n1, n3, n3, dz)


@nb.njit(cache=True, **NO_REFCOUNT)
def mode_rhs(t, z, p, modes, dz):
    """dz/dt in ``modes`` (:func:`brake_mode_rhs`), for kernels that call it directly; not
    inlined by numba (its copies at every call site cost minutes of compile time)."""
    _mode_rhs(t, z, p, modes, dz)


@nb.njit(cache=True, **NO_REFCOUNT)
def modes_hold(t, z, p, modes):
    """Whether every event function of :func:`brake_contact` in ``modes`` is positive at
    ``z`` (same arithmetic, no gradients): each sticking pad's force strictly inside the
    cone mu_s N - |F| > 0, each sliding one's vr of its mode's sign."""
    f1, f3, n1, n3 = _mode_force_values(t, z, p, modes)
    v, _ = disc_speed(t, p)
    mu_s = p[MU_S]
    g1 = mu_s * n1 - abs(f1) if modes[0] == STICK else modes[0] * (z[6] - v - z[8])
    g3 = mu_s * n3 - abs(f3) if modes[1] == STICK else modes[1] * (z[10] - v - z[8])
    return g1 > 0.0 and g3 > 0.0


@mode_rhs_kernel(**NO_REFCOUNT)
def brake_mode_rhs(t, z, p, modes, dz):
    _mode_rhs(t, z, p, modes, dz)


@mode_jacobian_kernel
def brake_mode_jacobian(t, z, p, modes, J):
    if modes[0] != STICK and modes[1] != STICK:  # sliding (or smooth): brake_jacobian's arithmetic, the modes' directions
        _directed_jacobian(t, z, p, 0.0 if modes[0] == SMOOTH else float(modes[0]),
                           0.0 if modes[1] == SMOOTH else float(modes[1]), J)  # fmt: skip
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


@contact_kernel(**NO_REFCOUNT)
def brake_contact(t, z, p, modes, out, grad):
    grad[:, :, :] = 0.0
    # the forces and their gradients straight into their place (column 1 of out, row 1 of
    # grad): nothing allocated (this runs a few dozen times per located switch)
    _mode_forces(t, z, p, modes, out[:, 1], grad[:, 1, :], out)
    for j in range(2):
        ia = 1 if j == 0 else 3
        k = p[K12] if j == 0 else p[K23]
        c = p[C12] if j == 0 else p[C23]
        grad[j, 0, _PAD_DX[j]] = 1.0
        grad[j, 0, 8] = -1.0
        grad[j, 2, ia] = p[MU_S] * k
        grad[j, 2, ia + 2] = -p[MU_S] * k
        grad[j, 2, ia + 6] = p[MU_S] * c
        grad[j, 2, ia + 8] = -p[MU_S] * c


@rhs_kernel(**NO_REFCOUNT)
def brake_velocities(t, z, p, vr):
    """vr of both pads [m/s], :func:`_mode_forces`'s arithmetic."""
    v, _ = disc_speed(t, p)
    for j in range(2):
        vr[j] = z[_PAD_DX[j]] - v - z[8]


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



BRAKE_CONTACTS = ContactSystem(
    contact_names=("pad1", "pad3"),
    rhs=brake_mode_rhs,
    jacobian=brake_mode_jacobian,
    contact=brake_contact,
    power=brake_power,
    power_names=("friction_power", "damping_power", "pressure_power", "friction_heat", "drive_power"),
    observed=2,
    velocity_index=8,
    check=_check_event_formulation,
    velocities=brake_velocities,
)
"""The brake as a contact system (pad 1 and pad 3 on the disc) for :mod:`brakevib.stickslip`;
extrema are recorded for the disc's tangential displacement x2."""
