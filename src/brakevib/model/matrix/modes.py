"""The contact modes of a matrix model (:mod:`brakevib.model.contacts`): the kernels that
the ``auto`` (switching RK4) and ``event`` treatments run, for any number of contacts.

Contact j in mode

* :data:`~brakevib.model.contacts.SMOOTH`: the run's sgn/tanh law, the arithmetic of
  :func:`~.kernels.matrix_rhs` and :func:`~.kernels.matrix_jacobian` (all contacts SMOOTH:
  bit for bit those kernels);
* slip -1 / +1: mu = :func:`~brakevib.model.friction.sliding_friction` in the mode's
  direction, F_j = mu N_j, the same operations as the sgn law's (a contact that slides in
  the direction of its vr gives the sgn right-hand side and Jacobian bit for bit);
* :data:`~brakevib.model.contacts.STICK`: F_j is the force that holds vr_j = t_j . dq - v
  at zero. With ddq = a + sum_{b in S} F_b Mt_b, where a holds the structure, the load,
  every normal force and the sliding contacts' friction, d vr_a/dt = t_a . ddq - dv/dt = 0
  (v = v(t), :func:`~.layout.sliding_speed`: dv/dt = -deceleration during a braking stop)
  for the set S of sticking contacts is the small dense system

      G F_S = dv/dt - T_S a,     G_ab = t_a . M^-1 t_b = t_a . Mt_b,

  solved by Gaussian elimination with partial pivoting; its gradient dF_S/dz = -G^-1 R with
  R_a = t_a^T da/dz (:func:`_free_rows`). G is positive definite wherever the contacts'
  tangential vectors are independent (:func:`check_modes` refuses models where they are not).

A unilateral contact that is open (N_j = 0) carries no friction force in a slip mode and
has bound mu_s N_j = 0, so it cannot stick: asked to, the force that would hold it exceeds
its bound and the engine releases it. N_j, vr_j and the law's treatment are those of
:func:`~.kernels.contact_state`; the gradients of an open contact's forces are zero, as in
the smooth Jacobian.

The energy books (:func:`matrix_power`) are the brake's five integrands: friction power on
the bodies sum_j F_j t_j . dq, damping power dq . C dq + the contacts' dissipation, the
pressure power p l . dq, the friction heat -sum_j F_j vr_j and the drive power sum_j F_j v
(v = v(t) in a braking stop);
with the mechanical energy E of :func:`mechanical_energy`, drive + pressure = heat +
damping + dE/dt. The dissipation of contact j is (N_j - k_j g_j) dg_j for a bilateral
contact (c_j dg_j^2) and (N_j - k_j max(g_j, 0)) dg_j for a unilateral one, whose spring
stores k_j max(g_j, 0)^2 / 2: never negative (an open contact that separates faster than
its damper lets it push, N = 0 < k g, loses its spring's energy).
"""

from __future__ import annotations

import functools

import numba as nb
import numpy as np

from ...errors import ParameterError
from ..contacts import SMOOTH, STICK, ContactSystem, contact_kernel, mode_jacobian_kernel, mode_rhs_kernel
from ..friction import friction_coefficient_slope, sliding_friction, sliding_friction_slope
from ..system import rhs_kernel
from .kernels import add_contact_jacobian, contact_state, structure_accelerations, structure_jacobian
from .layout import (
    EPS, PRESSURE, contact_vectors, csr_row_product, dot, friction_parameters, load_start, offsets, sliding_speed,
    unpack,
)  # fmt: skip

POWER_NAMES = ("friction_power", "damping_power", "pressure_power", "friction_heat", "drive_power")
"""The energy books' integrands of :func:`matrix_power` (the brake's names)."""


@nb.njit(cache=True, inline="always")
def _loaded(p, T, j, N):
    """Whether contact ``j`` carries load: bilateral, or unilateral and closed (N > 0)."""
    return p[T + 3 + 2 * j] == 0.0 or N > 0.0


@nb.njit(cache=True)
def mode_contact(p, z, n, T, V, j, v, eps, mode):
    """(N, mu, vr) of contact ``j`` in ``mode``: N and vr of :func:`~.kernels.contact_state`,
    mu its law (SMOOTH), the law sliding in the mode's direction (slip), 0.0 sticking (the
    stick force is solved for: :func:`_stick_forces`)."""
    N, mu, vr = contact_state(p, z, n, T, V, j, v, eps)
    if mode == STICK:
        return N, 0.0, vr
    if mode != SMOOTH:
        _, _, mu_s, mu_m, alpha, beta, delta = friction_parameters(p, j)
        mu = sliding_friction(int(p[T + 2 + 2 * j]), vr, float(mode), mu_s, mu_m, alpha, beta, delta)
    return N, mu, vr


@nb.njit(cache=True)
def mode_slope(p, T, j, mode, vr, eps):
    """d mu / d vr of :func:`mode_contact`'s mu (0.0 sticking)."""
    if mode == STICK:
        return 0.0
    _, _, mu_s, mu_m, alpha, beta, delta = friction_parameters(p, j)
    code = int(p[T + 2 + 2 * j])
    if mode == SMOOTH:
        return friction_coefficient_slope(code, vr, mu_s, mu_m, alpha, beta, eps, delta)
    return sliding_friction_slope(code, vr, float(mode), mu_s, mu_m, alpha, beta, delta)


@nb.njit(cache=True)
def _free_accelerations(p, z, modes, n, nc, T, V, SK, SC, v, dz):
    """dz/dt in ``modes`` at speed ``v`` without the stick forces (matrix_rhs's operations,
    the mode's mu); returns how many contacts stick."""
    eps = p[EPS]
    structure_accelerations(p, z, n, V, SK, SC, dz)
    stuck = 0
    for j in range(nc):
        N, mu, vr = mode_contact(p, z, n, T, V, j, v, eps, modes[j])
        F = mu * N
        _, _, mn, mt = contact_vectors(n, V, j)
        for i in range(n):
            dz[n + i] += F * p[mt + i] - N * p[mn + i]
        if modes[j] == STICK:
            stuck += 1
    return stuck


@nb.njit(cache=True)
def _solve(G, B):
    """B <- G^-1 B (Gaussian elimination with partial pivoting; G is overwritten)."""
    m = G.shape[0]
    for c in range(m):
        r = c
        for i in range(c + 1, m):
            if abs(G[i, c]) > abs(G[r, c]):
                r = i
        if r != c:
            for k in range(m):
                G[c, k], G[r, k] = G[r, k], G[c, k]
            for k in range(B.shape[1]):
                B[c, k], B[r, k] = B[r, k], B[c, k]
        for i in range(c + 1, m):
            f = G[i, c] / G[c, c]
            for k in range(c, m):
                G[i, k] -= f * G[c, k]
            for k in range(B.shape[1]):
                B[i, k] -= f * B[c, k]
    for c in range(m - 1, -1, -1):
        for k in range(B.shape[1]):
            s = B[c, k]
            for i in range(c + 1, m):
                s -= G[c, i] * B[i, k]
            B[c, k] = s / G[c, c]


@nb.njit(cache=True)
def _stuck(p, n, V, modes, count):
    """The sticking contacts (indices, in order) and their G_ab = t_a . Mt_b."""
    idx = np.empty(count, dtype=np.int64)
    s = 0
    for j in range(modes.size):
        if modes[j] == STICK:
            idx[s] = j
            s += 1
    G = np.empty((count, count))
    for a in range(count):
        ta = contact_vectors(n, V, idx[a])[1]
        for b in range(count):
            G[a, b] = dot(p, ta, n, p, contact_vectors(n, V, idx[b])[3])
    return idx, G


@nb.njit(cache=True)
def _stick_forces(p, n, V, idx, G, dv, dz):
    """The stick forces F_S (column 0 of the result): G F_S = dv/dt - T_S a, a = ``dz[n:]``,
    ``dv`` = dv/dt."""
    F = np.empty((idx.size, 1))
    for a in range(idx.size):
        F[a, 0] = -dot(p, contact_vectors(n, V, idx[a])[1], n, dz, n)
        if dv != 0.0:  # a braking stop's (at constant speed the operations of before)
            F[a, 0] += dv
    _solve(G.copy(), F)
    return F


@nb.njit(cache=True)
def _free_rows(p, z, modes, n, nc, T, V, SK, SC, v, idx):
    """R (len(idx), 2n): R_a = t_a^T da/dz, a the accelerations without the stick forces
    (:func:`_free_accelerations`) at speed ``v``, for the sticking contacts ``idx``."""
    eps = p[EPS]
    R = np.zeros((idx.size, 2 * n))
    for a in range(idx.size):
        ta = contact_vectors(n, V, idx[a])[1]
        for i in range(n):
            w = p[ta + i]
            if w == 0.0:
                continue
            for S, col in ((SK, 0), (SC, n)):
                ind = S + 2 + n
                dat = ind + int(p[S])
                for k in range(int(p[S + 1 + i]), int(p[S + 2 + i])):
                    R[a, col + int(p[ind + k])] -= w * p[dat + k]
    for j in range(nc):
        N, mu, vr = mode_contact(p, z, n, T, V, j, v, eps, modes[j])
        if not _loaded(p, T, j, N):
            continue
        k, c, _, _, _, _, _ = friction_parameters(p, j)
        slope = mode_slope(p, T, j, modes[j], vr, eps)
        nj, tj, mn, mt = contact_vectors(n, V, j)
        for a in range(idx.size):
            ta = contact_vectors(n, V, idx[a])[1]
            tmt = dot(p, ta, n, p, mt)
            w = mu * tmt - dot(p, ta, n, p, mn)
            s = N * slope * tmt
            for m in range(n):
                R[a, m] += w * k * p[nj + m]
                R[a, n + m] += w * c * p[nj + m] + s * p[tj + m]
    return R


@nb.njit(cache=True)
def _stick_gradients(p, z, modes, n, nc, T, V, SK, SC, v, idx, G):
    """dF_S/dz (len(idx), 2n) = -G^-1 R (:func:`_free_rows`; dv/dt does not depend on z)."""
    R = _free_rows(p, z, modes, n, nc, T, V, SK, SC, v, idx)
    for a in range(R.shape[0]):
        for m in range(R.shape[1]):
            R[a, m] = -R[a, m]
    _solve(G.copy(), R)
    return R


@nb.njit(cache=True, inline="always")
def _mode_rhs(t, p, z, modes, dz):
    n, nc, T, V, SK, SC, SD = offsets(p)
    v, dv = sliding_speed(t, p, T)
    stuck = _free_accelerations(p, z, modes, n, nc, T, V, SK, SC, v, dz)
    if stuck:
        idx, G = _stuck(p, n, V, modes, stuck)
        F = _stick_forces(p, n, V, idx, G, dv, dz)
        for a in range(stuck):
            mt = contact_vectors(n, V, idx[a])[3]
            for i in range(n):
                dz[n + i] += F[a, 0] * p[mt + i]


@nb.njit(cache=True)
def _forces(p, z, modes, n, nc, T, V, SK, SC, v, dv, F):
    """F[j] = the friction force of every contact in ``modes`` at speed ``v`` (sticking:
    the stick force, with dv/dt = ``dv``); returns (the sticking contacts, their G), for
    gradients."""
    eps = p[EPS]
    for j in range(nc):
        N, mu, vr = mode_contact(p, z, n, T, V, j, v, eps, modes[j])
        F[j] = mu * N
    dz = np.empty(2 * n)
    stuck = _free_accelerations(p, z, modes, n, nc, T, V, SK, SC, v, dz)
    idx, G = _stuck(p, n, V, modes, stuck)
    if stuck:
        FS = _stick_forces(p, n, V, idx, G, dv, dz)
        for a in range(stuck):
            F[idx[a]] = FS[a, 0]
    return idx, G


@mode_rhs_kernel
def matrix_mode_rhs(t, z, p, modes, dz):
    _mode_rhs(t, p, z, modes, dz)


@mode_jacobian_kernel
def matrix_mode_jacobian(t, z, p, modes, J):
    """J = [[0, I], [Jq, Jdq]]: matrix_jacobian's operations with the modes' mu and slope,
    plus Mt_b dF_b/dz for the sticking contacts b."""
    n, nc, T, V, SK, SC, SD = offsets(p)
    v, _ = sliding_speed(t, p, T)
    eps = p[EPS]
    structure_jacobian(p, n, SK, SC, J)
    stuck = 0
    for j in range(nc):
        if modes[j] == STICK:
            stuck += 1
        N, mu, vr = mode_contact(p, z, n, T, V, j, v, eps, modes[j])
        if not _loaded(p, T, j, N):
            continue  # open: no force, no slope
        k, c, _, _, _, _, _ = friction_parameters(p, j)
        add_contact_jacobian(p, n, V, j, N, mu, mode_slope(p, T, j, modes[j], vr, eps), k, c, J)
    if stuck:
        held, G = _stuck(p, n, V, modes, stuck)
        dF = _stick_gradients(p, z, modes, n, nc, T, V, SK, SC, v, held, G)
        for a in range(stuck):
            mt = contact_vectors(n, V, held[a])[3]
            for i in range(n):
                w = p[mt + i]
                if w != 0.0:
                    for m in range(2 * n):
                        J[n + i, m] += w * dF[a, m]


@contact_kernel
def matrix_contact(t, z, p, modes, out, grad):
    """Per contact j: (vr, F, mu_s N) and their gradients (:mod:`brakevib.model.contacts`)."""
    n, nc, T, V, SK, SC, SD = offsets(p)
    v, dv = sliding_speed(t, p, T)
    eps = p[EPS]
    grad[:, :, :] = 0.0
    for j in range(nc):
        N, mu, vr = mode_contact(p, z, n, T, V, j, v, eps, modes[j])
        k, c, mu_s, _, _, _, _ = friction_parameters(p, j)
        out[j, 0] = vr
        out[j, 1] = mu * N
        out[j, 2] = mu_s * N
        ni, ti, _, _ = contact_vectors(n, V, j)
        for i in range(n):
            grad[j, 0, n + i] = p[ti + i]
        if not _loaded(p, T, j, N):
            continue
        slope = mode_slope(p, T, j, modes[j], vr, eps)
        for i in range(n):
            nm = p[ni + i]
            grad[j, 1, i] = mu * k * nm
            grad[j, 1, n + i] = mu * c * nm + N * slope * p[ti + i]
            grad[j, 2, i] = mu_s * k * nm
            grad[j, 2, n + i] = mu_s * c * nm
    stuck = 0
    for j in range(nc):
        if modes[j] == STICK:
            stuck += 1
    if stuck:
        dz = np.empty(2 * n)
        _free_accelerations(p, z, modes, n, nc, T, V, SK, SC, v, dz)
        held, G = _stuck(p, n, V, modes, stuck)
        F = _stick_forces(p, n, V, held, G, dv, dz)
        dF = _stick_gradients(p, z, modes, n, nc, T, V, SK, SC, v, held, G)
        for a in range(stuck):
            j = held[a]
            out[j, 1] = F[a, 0]
            for m in range(2 * n):
                grad[j, 1, m] = dF[a, m]


@rhs_kernel
def matrix_velocities(t, z, p, vr):
    """vr of every contact [m/s], :func:`~.kernels.contact_state`'s arithmetic."""
    n, nc, T, V, SK, SC, SD = offsets(p)
    v, _ = sliding_speed(t, p, T)
    for j in range(nc):
        vr[j] = dot(p, contact_vectors(n, V, j)[1], n, z, n) - v


@mode_rhs_kernel
def matrix_power(t, z, p, modes, out):
    """The integrands of the energy books [W] (:data:`POWER_NAMES`, module docstring)."""
    n, nc, T, V, SK, SC, SD = offsets(p)
    v, dv = sliding_speed(t, p, T)
    F = np.empty(nc)
    _forces(p, z, modes, n, nc, T, V, SK, SC, v, dv, F)
    damping = 0.0
    for i in range(n):
        damping += z[n + i] * csr_row_product(p, SD, n, i, z, n)
    friction, heat, drive = 0.0, 0.0, 0.0
    for j in range(nc):
        k, c, _, _, _, _, _ = friction_parameters(p, j)
        nj, tj, _, _ = contact_vectors(n, V, j)
        g, dg = dot(p, nj, n, z, 0), dot(p, nj, n, z, n)
        slide = dot(p, tj, n, z, n)
        friction += F[j] * slide
        heat -= F[j] * (slide - v)
        drive += F[j] * v
        if p[T + 3 + 2 * j] == 0.0:
            damping += c * dg * dg
        else:
            N = k * g + c * dg
            if N > 0.0:
                damping += c * dg * dg if g > 0.0 else N * dg
            elif g > 0.0:
                damping -= k * g * dg
    out[0] = friction
    out[1] = damping
    out[2] = p[PRESSURE] * dot(p, load_start(p, n, SD), n, z, n)
    out[3] = heat
    out[4] = drive


def mechanical_energy(model, p: np.ndarray, states: np.ndarray) -> np.ndarray:
    """E = dq . M dq / 2 + q . K q / 2 + sum_j k_j g_j^2 / 2 [J] along ``states`` (..., 2n)
    of the matrix model ``model`` (:class:`~.file.MatrixModel`; K symmetric) at the packed
    ``p`` (its contact stiffnesses); a unilateral contact's spring stores only while
    compressed (g_j > 0). With :func:`matrix_power`'s books, drive + pressure = heat +
    damping + dE/dt."""
    from . import layout

    n = model.n
    q, dq = states[..., :n], states[..., n:]
    E = 0.5 * np.einsum("...i,ij,...j->...", dq, model.mass, dq) + 0.5 * np.einsum("...i,ij,...j->...", q,
                                                                                    model.stiffness, q)  # fmt: skip
    for j, contact in enumerate(model.contacts):
        g = q @ contact.normal
        if contact.unilateral:
            g = np.maximum(g, 0.0)
        E = E + 0.5 * p[layout.CONTACT0 + layout.CONTACT_BLOCK * j + layout.K] * g * g
    return E


def kinetic_and_potential(model, p: np.ndarray, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(kinetic dq . M dq / 2, potential) energy [J] along ``states`` (..., 2n): the
    split of :func:`mechanical_energy` a matrix system's
    :attr:`~brakevib.model.system.System.energy` gives."""
    dq = states[..., model.n:]
    kinetic = 0.5 * np.einsum("...i,ij,...j->...", dq, model.mass, dq)
    return kinetic, mechanical_energy(model, p, states) - kinetic


def check_modes(names: tuple[str, ...], p: np.ndarray) -> None:
    """A :class:`ParameterError` where the contact modes of a matrix model with contacts
    ``names`` cannot run at ``p``: where G = T M^-1 T^T (the stick forces' matrix, module
    docstring) is singular, the tangential vectors of the contacts it names being dependent
    (through M^-1), so that their stick forces are not unique."""
    d = unpack(p)
    G = d["tangential"] @ d["Mt"].T
    scale = np.sqrt(np.abs(np.diag(G)))
    w, vectors = np.linalg.eigh(0.5 * (G + G.T) / np.outer(scale, scale))
    if w[0] > 1e-10:
        return
    null = np.abs(vectors[:, 0])
    culprits = [names[j] for j in range(len(names)) if null[j] > 1e-3 * null.max()]
    raise ParameterError(f"contact modes need independent tangential vectors: those of contacts "
                         f"{', '.join(culprits)} are dependent (through M^-1), so their stick forces "
                         "are not unique")  # fmt: skip


def matrix_contacts(model) -> ContactSystem | None:
    """The :class:`~brakevib.model.contacts.ContactSystem` of the matrix model ``model``
    (:class:`~.file.MatrixModel`), None without contacts: the kernels of this module (one
    set for every model), extrema recorded for the ``observed`` dof."""
    if not model.contacts:
        return None
    names = tuple(c.name for c in model.contacts)
    observed = model.dofs.index(model.observed)
    return ContactSystem(
        contact_names=names,
        rhs=matrix_mode_rhs,
        jacobian=matrix_mode_jacobian,
        contact=matrix_contact,
        power=matrix_power,
        power_names=POWER_NAMES,
        observed=observed,
        velocity_index=model.n + observed,
        check=functools.partial(check_modes, names),
        velocities=matrix_velocities,
    )
