"""The compiled right-hand side and Jacobian of every matrix model (one pair of kernels
for all of them: the model is in the packed vector, :mod:`.layout`).

State z = [q (n), dq (n)]. THE arithmetic (the SIMD lanes reproduce it bit for bit)::

    g_j  = sum_i n_j[i] q[i]        (s = 0.0; for i in 0..n-1: s += n_j[i] * q[i])
    dg_j = sum_i n_j[i] dq[i]       (same loop)
    N_j  = k_j g_j + c_j dg_j ;  unilateral: if N_j < 0: N_j = 0.0
    vr_j = (sum_i t_j[i] dq[i]) - v      (v = v(t): :func:`~.layout.sliding_speed`)
    mu_j = friction_coefficient(code_j, vr_j, mu_s, mu_m, alpha, beta, eps, delta_j)
           alpha = 1.5 (mu_s - mu_m) / v_m, beta = 0.5 (mu_s - mu_m) / v_m^3
    F_j  = mu_j N_j
    ddq_i: a = 0.0; for k in row i of A_K (stored order): a += data[k] * q[idx[k]]
           b = 0.0; for k in row i of A_C: b += data[k] * dq[idx[k]]
           r = pressure * Ml[i] - a - b
           for j in 0..nc-1: r += F_j * Mt_j[i] - N_j * Mn_j[i]
           ddq_i = r
    dz[0:n] = dq ; dz[n:2n] = ddq

i.e. M q'' + C q' + K q = p l + sum_j (-N_j n_j + mu(vr_j) N_j t_j) (:mod:`.file`).
The kernels write r into dz[n + i] and add the contacts one after the other: the same
operations in the same order, without a workspace.

Jacobian: J = [[0, I], [Jq, Jdq]], Jq = -A_K + sum_j (mu_j Mt_j - Mn_j) k_j n_j^T,
Jdq = -A_C + sum_j [(mu_j Mt_j - Mn_j) c_j n_j^T + N_j mu'_j Mt_j t_j^T], over the
contacts that carry load (N_j > 0, or not unilateral).
"""

from __future__ import annotations

import numba as nb

from ..friction import friction_coefficient, friction_coefficient_slope
from ..system import jacobian_kernel, rhs_kernel
from .layout import EPS, PRESSURE, contact_vectors, csr_row_product, dot, friction_parameters, offsets, sliding_speed


@nb.njit(cache=True, inline="always")
def contact_state(p, z, n, T, V, j, v, eps):
    """(N, mu, vr) of contact ``j`` at state ``z`` (module docstring)."""
    ni, ti, _, _ = contact_vectors(n, V, j)
    k, c, mu_s, mu_m, alpha, beta, delta = friction_parameters(p, j)
    N = k * dot(p, ni, n, z, 0) + c * dot(p, ni, n, z, n)
    if p[T + 3 + 2 * j] != 0.0 and N < 0.0:
        N = 0.0
    vr = dot(p, ti, n, z, n) - v
    mu = friction_coefficient(int(p[T + 2 + 2 * j]), vr, mu_s, mu_m, alpha, beta, eps, delta)
    return N, mu, vr


@nb.njit(cache=True, inline="always")
def structure_accelerations(p, z, n, V, SK, SC, dz):
    """dz[0:n] = dq, dz[n + i] = pressure Ml[i] - (A_K q)[i] - (A_C dq)[i]."""
    pressure = p[PRESSURE]
    for i in range(n):
        dz[i] = z[n + i]
    for i in range(n):
        a = csr_row_product(p, SK, n, i, z, 0)
        b = csr_row_product(p, SC, n, i, z, n)
        dz[n + i] = pressure * p[V + i] - a - b


@rhs_kernel
def matrix_rhs(t, z, p, dz):
    n, nc, T, V, SK, SC, SD = offsets(p)
    v, _ = sliding_speed(t, p, T)
    eps = p[EPS]
    structure_accelerations(p, z, n, V, SK, SC, dz)
    for j in range(nc):
        N, mu, vr = contact_state(p, z, n, T, V, j, v, eps)
        F = mu * N
        _, _, mn, mt = contact_vectors(n, V, j)
        for i in range(n):
            dz[n + i] += F * p[mt + i] - N * p[mn + i]


@nb.njit(cache=True, inline="always")
def structure_jacobian(p, n, SK, SC, J):
    """J = [[0, I], [-A_K, -A_C]]: the Jacobian without the contacts."""
    J[:, :] = 0.0
    for i in range(n):
        J[i, n + i] = 1.0
    for S, col in ((SK, 0), (SC, n)):
        idx = S + 2 + n
        dat = idx + int(p[S])
        for i in range(n):
            for k in range(int(p[S + 1 + i]), int(p[S + 2 + i])):
                J[n + i, col + int(p[idx + k])] = -p[dat + k]


@nb.njit(cache=True, inline="always")
def add_contact_jacobian(p, n, V, j, N, mu, slope, k, c, J):
    """J[n:, :] += contact ``j``'s terms at normal force N, friction coefficient mu and
    its slope: (mu Mt_j - Mn_j) (k n_j^T, c n_j^T) + N slope Mt_j (0, t_j^T)."""
    ni, ti, mn, mt = contact_vectors(n, V, j)
    for i in range(n):
        w = mu * p[mt + i] - p[mn + i]
        s = N * slope * p[mt + i]
        for m in range(n):
            nm = p[ni + m]
            if nm != 0.0:
                J[n + i, m] += w * k * nm
                J[n + i, n + m] += w * c * nm
            tm = p[ti + m]
            if tm != 0.0:
                J[n + i, n + m] += s * tm


@jacobian_kernel
def matrix_jacobian(t, z, p, J):
    n, nc, T, V, SK, SC, SD = offsets(p)
    v, _ = sliding_speed(t, p, T)
    eps = p[EPS]
    structure_jacobian(p, n, SK, SC, J)
    for j in range(nc):
        N, mu, vr = contact_state(p, z, n, T, V, j, v, eps)
        if p[T + 3 + 2 * j] != 0.0 and not N > 0.0:
            continue  # open: no force, no slope
        k, c, mu_s, mu_m, alpha, beta, delta = friction_parameters(p, j)
        slope = friction_coefficient_slope(int(p[T + 2 + 2 * j]), vr, mu_s, mu_m, alpha, beta, eps, delta)
        add_contact_jacobian(p, n, V, j, N, mu, slope, k, c, J)
