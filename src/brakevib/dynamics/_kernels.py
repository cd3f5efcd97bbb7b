"""Compiled loops of the nonlinear-dynamics algorithms.

Every kernel takes the system's right-hand side (and Jacobian) as first-class function
arguments with explicit numba signatures (:data:`~brakevib.model.system.RhsType`,
:data:`~brakevib.model.system.JacobianType`) and is cached on disk, so it is compiled
once for every system. No ``fastmath``: the exponents of a chaotic system are sensitive
to reassociation, and results must be reproducible bit for bit.

Each kernel returns -1 on success or the number of RK4 steps done when the state became
NaN/inf or left the box ``|z_i| <= bound``.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from numba import types

from ..integrate.rk4 import rk4_step
from ..model.system import JacobianType, RhsType, compiled_on_first_use

f8, i8 = types.float64, types.int64
vec, mat = types.float64[::1], types.float64[:, ::1]


@nb.njit(cache=True, inline="always")
def _in_box(z, bound):
    for i in range(z.size):
        if not (abs(z[i]) <= bound):
            return False
    return True


@nb.njit(cache=True, inline="always")
def _matmul(J, W, out):
    n, k = W.shape
    for i in range(n):
        for j in range(k):
            s = 0.0
            for m in range(n):
                s += J[i, m] * W[m, j]
            out[i, j] = s


@nb.njit(cache=True)
def gram_schmidt(W, weights, logs, row):
    """Orthonormalise the columns of ``W`` in place in the inner product
    <a, b> = sum_i weights_i a_i b_i (modified Gram-Schmidt, two passes for stability);
    ``logs[row, j]`` += log of the j-th diagonal entry of R. Returns False when a column
    collapsed (zero or non-finite norm)."""
    n, k = W.shape
    for j in range(k):
        for _ in range(2):
            for i in range(j):
                r = 0.0
                for m in range(n):
                    r += weights[m] * W[m, i] * W[m, j]
                for m in range(n):
                    W[m, j] -= r * W[m, i]
        norm = 0.0
        for m in range(n):
            norm += weights[m] * W[m, j] * W[m, j]
        norm = math.sqrt(norm)
        if not (norm > 0.0 and norm < math.inf):
            return False
        for m in range(n):
            W[m, j] /= norm
        if row >= 0:
            logs[row, j] += math.log(norm)
    return True


_TANGENT_SIGNATURE = i8(RhsType, JacobianType, vec, mat, vec, f8, f8, i8, i8, vec, mat, vec, f8)


@compiled_on_first_use(_TANGENT_SIGNATURE)
def tangent_segment(rhs, jac, z, W, p, t0, dt, n_intervals, every, weights, logs, divergence, bound):
    """Advance the state ``z`` and the tangent vectors (columns of ``W``) together.

    The tangent vectors obey dW/dt = J(t, z(t)) W and are advanced in the *same* RK4
    stages as the state: each stage evaluates the Jacobian at that stage's state, so the
    pair (z, W) is RK4 applied to the extended system. After every ``every`` steps the
    columns are re-orthonormalised (Gram-Schmidt = QR, in the norm weighted by
    ``weights``, see :func:`gram_schmidt`) and ``logs[interval, j]`` gets
    log R_jj, the stretching of direction j over the interval. ``divergence[interval]``
    gets the integral of trace J over the interval by the same RK4 weights.
    """
    n, k = W.shape
    k1, k2, k3, k4, tmp = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    K1, K2, K3, K4 = np.empty((n, k)), np.empty((n, k)), np.empty((n, k)), np.empty((n, k))
    tmpW = np.empty((n, k))
    J = np.zeros((n, n))
    half = 0.5 * dt
    sixth = dt / 6.0
    step = 0
    for interval in range(n_intervals):
        div = 0.0
        for _ in range(every):
            t = t0 + step * dt
            jac(t, z, p, J)
            rhs(t, z, p, k1)
            _matmul(J, W, K1)
            tr1 = 0.0
            for i in range(n):
                tr1 += J[i, i]
            for i in range(n):
                tmp[i] = z[i] + half * k1[i]
                for j in range(k):
                    tmpW[i, j] = W[i, j] + half * K1[i, j]
            jac(t + half, tmp, p, J)
            rhs(t + half, tmp, p, k2)
            _matmul(J, tmpW, K2)
            tr2 = 0.0
            for i in range(n):
                tr2 += J[i, i]
            for i in range(n):
                tmp[i] = z[i] + half * k2[i]
                for j in range(k):
                    tmpW[i, j] = W[i, j] + half * K2[i, j]
            jac(t + half, tmp, p, J)
            rhs(t + half, tmp, p, k3)
            _matmul(J, tmpW, K3)
            tr3 = 0.0
            for i in range(n):
                tr3 += J[i, i]
            for i in range(n):
                tmp[i] = z[i] + dt * k3[i]
                for j in range(k):
                    tmpW[i, j] = W[i, j] + dt * K3[i, j]
            jac(t + dt, tmp, p, J)
            rhs(t + dt, tmp, p, k4)
            _matmul(J, tmpW, K4)
            tr4 = 0.0
            for i in range(n):
                tr4 += J[i, i]
            for i in range(n):
                z[i] += sixth * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i])
                for j in range(k):
                    W[i, j] += sixth * (K1[i, j] + 2.0 * (K2[i, j] + K3[i, j]) + K4[i, j])
            div += sixth * (tr1 + 2.0 * (tr2 + tr3) + tr4)
            step += 1
            if not _in_box(z, bound):
                return step
        divergence[interval] = div
        for j in range(k):
            logs[interval, j] = 0.0
        if not gram_schmidt(W, weights, logs, interval):
            return step
    return -1


_TWO_TRAJECTORY_SIGNATURE = i8(RhsType, vec, vec, vec, f8, f8, i8, i8, f8, vec, vec, f8)


@compiled_on_first_use(_TWO_TRAJECTORY_SIGNATURE)
def two_trajectory_segment(rhs, z, zp, p, t0, dt, n_intervals, every, d0, weights, logs, bound):
    """Benettin's two-trajectory method: advance a reference ``z`` and a neighbour ``zp``
    (at distance ``d0``) with RK4; after every ``every`` steps ``logs[interval]`` gets
    log(d / d0) of their distance d = sqrt(sum_i weights_i (zp_i - z_i)^2) and ``zp``
    is pulled back to distance
    ``d0`` along the current separation."""
    n = z.size
    k1, k2, k3, k4, tmp = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    step = 0
    for interval in range(n_intervals):
        for _ in range(every):
            t = t0 + step * dt
            rk4_step(rhs, z, p, t, dt, k1, k2, k3, k4, tmp)
            rk4_step(rhs, zp, p, t, dt, k1, k2, k3, k4, tmp)
            step += 1
            if not (_in_box(z, bound) and _in_box(zp, bound)):
                return step
        d = 0.0
        for i in range(n):
            d += weights[i] * (zp[i] - z[i]) * (zp[i] - z[i])
        d = math.sqrt(d)
        if not (d > 0.0 and d < math.inf):
            return step
        logs[interval] = math.log(d / d0)
        scale = d0 / d
        for i in range(n):
            zp[i] = z[i] + (zp[i] - z[i]) * scale
    return -1


@nb.njit(cache=True, inline="always")
def _hermite(x0, x1, f0, f1, dt, s):
    """Cubic Hermite interpolant at fraction ``s`` of a step from (x0, f0) to (x1, f1)."""
    s2 = s * s
    s3 = s2 * s
    return (2 * s3 - 3 * s2 + 1) * x0 + (s3 - 2 * s2 + s) * dt * f0 + (3 * s2 - 2 * s3) * x1 + (s3 - s2) * dt * f1


@nb.njit(cache=True)
def _hermite_root(z0, z1, f0, f1, dt, normal, offset, guess):
    """Fraction of the step where normal . z(s) = offset on the Hermite interpolant:
    Newton's method from the linear-interpolation ``guess``, kept inside [0, 1]."""
    s = guess
    for _ in range(8):
        s2 = s * s
        g = -offset
        dg = 0.0
        for i in range(z0.size):
            if normal[i] != 0.0:
                g += normal[i] * _hermite(z0[i], z1[i], f0[i], f1[i], dt, s)
                dg += normal[i] * ((6 * s2 - 6 * s) * z0[i] + (3 * s2 - 4 * s + 1) * dt * f0[i]
                                   + (6 * s - 6 * s2) * z1[i] + (3 * s2 - 2 * s) * dt * f1[i])  # fmt: skip
        if dg == 0.0:
            break
        step = g / dg
        s = min(1.0, max(0.0, s - step))
        if abs(step) < 1e-14:
            break
    return s


MAXIMA, POINCARE, STROBE = 0, 1, 2
_ORBIT_SIGNATURE = i8(RhsType, vec, vec, f8, f8, i8, i8, i8, vec, f8, i8, i8, vec, vec, mat, mat, types.int64[::1], f8)


@compiled_on_first_use(_ORBIT_SIGNATURE)
def orbit_segment(rhs, z, p, t0, dt, n_steps, mode, coordinate, normal, offset, direction, strobe_every,
                  sample_values, sample_times, observables, ranges, count, bound):  # fmt: skip
    """Advance ``z`` by ``n_steps`` RK4 steps from ``t0`` and record samples of state
    ``coordinate`` on the fly (nothing else is stored):

    * ``MAXIMA``: local maxima, located by the parabola through three consecutive steps;
    * ``POINCARE``: crossings of the hyperplane normal . z = offset in ``direction``
      (+1 increasing, -1 decreasing, 0 both), located on the cubic Hermite interpolant
      of the step (values and derivatives at both ends, error O(dt^4));
    * ``STROBE``: the value every ``strobe_every`` steps.

    Samples go to ``sample_values``/``sample_times`` from index ``count[0]`` on (which is
    advanced; samples beyond the arrays' length are counted but not stored). For each row
    of ``observables`` (linear functionals of the state) ``ranges[row]`` keeps the
    running (min, max). State ``z`` is the last step's on return; the run fails when it
    leaves the box ``|z_i| <= bound``.
    """
    n = z.size
    k1, k2, k3, k4, tmp = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    z_prev = np.empty(n)
    capacity = sample_values.size
    n_obs = observables.shape[0]
    prev2 = z[coordinate]
    prev1 = z[coordinate]
    g_prev = 0.0
    for i in range(n):
        g_prev += normal[i] * z[i]
    g_prev -= offset
    c_prev = z[coordinate]
    for step in range(n_steps):
        t = t0 + (step + 1) * dt
        for i in range(n):
            z_prev[i] = z[i]
        rk4_step(rhs, z, p, t - dt, dt, k1, k2, k3, k4, tmp)  # k1 keeps dz/dt at the start
        if not _in_box(z, bound):
            return step + 1
        for r in range(n_obs):
            v = 0.0
            for i in range(n):
                v += observables[r, i] * z[i]
            if v < ranges[r, 0]:
                ranges[r, 0] = v
            if v > ranges[r, 1]:
                ranges[r, 1] = v
        c = z[coordinate]
        found = False
        value = 0.0
        when = 0.0
        if mode == MAXIMA:
            if step >= 1 and prev1 > prev2 and prev1 >= c:
                # vertex of the parabola through (-1, prev2), (0, prev1), (1, c)
                curv = prev2 - 2.0 * prev1 + c
                shift = 0.0 if curv == 0.0 else 0.5 * (prev2 - c) / curv
                value = prev1 - 0.25 * (prev2 - c) * shift
                when = t - dt + shift * dt
                found = True
            prev2 = prev1
            prev1 = c
        elif mode == POINCARE:
            g = -offset
            for i in range(n):
                g += normal[i] * z[i]
            up = g_prev < 0.0 and g >= 0.0
            down = g_prev > 0.0 and g <= 0.0
            if (up and direction >= 0) or (down and direction <= 0):
                rhs(t, z, p, k2)  # dz/dt at the end of the step
                frac = _hermite_root(z_prev, z, k1, k2, dt, normal, offset, g_prev / (g_prev - g))
                value = _hermite(z_prev[coordinate], z[coordinate], k1[coordinate], k2[coordinate], dt, frac)
                when = t - dt + frac * dt
                found = True
            g_prev = g
            c_prev = c
        else:
            if (step + 1) % strobe_every == 0:
                value = c
                when = t
                found = True
        if found:
            if count[0] < capacity:
                sample_values[count[0]] = value
                sample_times[count[0]] = when
            count[0] += 1
    return -1
