"""The compiled core of the event-driven integrator: DOP853 with dense output, fixed
contact modes, stopping at the first stick/slip transition located on the interpolant.

Dormand & Prince's 8(5,3) pair with its 7th-order dense output (Hairer, Norsett & Wanner,
*Solving Ordinary Differential Equations I*, 2nd ed., Springer 1993, Sec. II.10), with the
coefficients and the step-size control of scipy's ``DOP853``. One call of
:func:`event_segment` integrates from the current time with the contact modes fixed until
``t_end`` or until an event function of a contact changes sign (sliding: s vr, s the mode's
direction; sticking: mu_s N - |F|); the crossing is located by the Illinois method on the
step's interpolant and the call returns there. Along the way it writes output samples,
records the extrema of one coordinate (zero crossings of its velocity), integrates the
model's power integrands with 5-point Gauss-Legendre on each step's interpolant, and, when
``k > 0``, carries k tangent vectors W (dW/dt = J(z) W) in the same stages.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from numba import types
from scipy.integrate._ivp import dop853_coefficients as _coefficients

from ..model.contacts import SMOOTH, STICK, ContactType, ModeJacobianType, ModeRhsType
from ..model.system import compiled_on_first_use

_A = np.ascontiguousarray(_coefficients.A, dtype=np.float64)
_B = np.ascontiguousarray(_coefficients.B, dtype=np.float64)
_C = np.ascontiguousarray(_coefficients.C, dtype=np.float64)
_E3 = np.ascontiguousarray(_coefficients.E3, dtype=np.float64)
_E5 = np.ascontiguousarray(_coefficients.E5, dtype=np.float64)
_D = np.ascontiguousarray(_coefficients.D, dtype=np.float64)
_GAUSS_X, _GAUSS_W = (np.ascontiguousarray(a) for a in np.polynomial.legendre.leggauss(5))

REACHED_END, DIVERGED, STEP_UNDERFLOW, TOO_MANY_STEPS, TURNED_BACK = -1, -2, -3, -4, -5
"""Return codes of :func:`event_segment` besides a contact's index; TURNED_BACK - j: contact
j, sliding off vr = 0, turned back to it at once (within the state's rounding)."""

_SIGNATURE = types.int64(
    ModeRhsType, ModeJacobianType, ContactType, ModeRhsType,
    types.float64[::1], types.int64, types.int64, types.float64[::1], types.int64[::1],
    types.float64[::1], types.float64, types.float64[::1], types.float64, types.float64, types.float64,
    types.float64[::1], types.float64[:, ::1], types.int64[:, ::1], types.int64[::1],
    types.float64[::1], types.int64, types.int64, types.float64, types.int64, types.float64[::1], types.float64[::1],
    types.int64[::1], types.float64, types.int64, types.int64[::1],
)  # fmt: skip


@nb.njit(cache=True)
def _augmented(rhs, jac, t, y, n, k, p, modes, dy, z, dz, J):
    for i in range(n):
        z[i] = y[i]
    rhs(t, z, p, modes, dz)
    for i in range(n):
        dy[i] = dz[i]
    if k > 0:
        jac(t, z, p, modes, J)
        for i in range(n):
            for c in range(k):
                s = 0.0
                for m in range(n):
                    s += J[i, m] * y[n + m * k + c]
                dy[n + i * k + c] = s


@nb.njit(cache=True)
def _interpolate(t_old, h, y_old, F, tq, count, out):
    """The dense output at ``tq`` for the first ``count`` components (scipy's form)."""
    x = (tq - t_old) / h
    rows = F.shape[0]
    for i in range(count):
        acc = 0.0
        for r in range(rows):
            acc += F[rows - 1 - r, i]
            if r % 2 == 0:
                acc *= x
            else:
                acc *= 1.0 - x
        out[i] = acc + y_old[i]


@nb.njit(inline="always")
def illinois(a, ga, b, gb, side, m, gm):
    """One Illinois update of the bracket [a, b] (g(a) > 0 >= g(b)) by the trial ``m``
    with g(m) = ``gm``: the side that stays twice in a row has its value halved. Returns
    ``(a, ga, b, gb, side)``."""
    if gm > 0.0:
        a, ga = m, gm
        if side == -1:
            gb *= 0.5
        side = -1
    else:
        b, gb = m, gm
        if side == 1:
            ga *= 0.5
        side = 1
    return a, ga, b, gb, side


@nb.njit(cache=True)
def _event_values(contact, t, z, p, modes, cout, cgrad, g):
    """g_j: s vr while sliding in direction s, mu_s N - |F| while sticking, +1 for SMOOTH."""
    contact(t, z, p, modes, cout, cgrad)
    for j in range(modes.size):
        m = modes[j]
        if m == SMOOTH:
            g[j] = 1.0
        elif m == STICK:
            g[j] = cout[j, 2] - abs(cout[j, 1])
        else:
            g[j] = m * cout[j, 0]


@compiled_on_first_use(_SIGNATURE)
def event_segment(rhs, jac, contact, power, y, n, k, p, modes, tcur, t_end, hcur, rtol, atol, hmax,
                  out_times, out_states, out_modes, out_pos, quad, vel_index, obs_index, level, direction,
                  ext_t, ext_v, ext_count, bound, max_steps, stats):  # fmt: skip
    """Advance ``y`` (state, then k tangent vectors row-major) from ``tcur[0]`` with
    ``modes`` fixed; return REACHED_END at ``t_end``, the index of the contact whose event
    function crossed zero first (``tcur``/``y`` then hold the crossing), TURNED_BACK - j
    (contact j, just set sliding off vr = 0, turned back at once: ``tcur``/``y`` hold the
    step's start), or a failure code.
    ``hcur[0]`` is the step to try (<= 0: choose one); ``quad`` accumulates the integrals
    of ``power`` (its length says how many); ``stats`` counts steps, rejections, rhs calls.
    Where state ``vel_index`` crosses ``level`` (``direction`` +1 upwards, -1 downwards, 0
    both) the time and the value of state ``obs_index`` go to the ring ``ext_t``/``ext_v``
    (with level 0 and the observed coordinate's velocity: its extrema).
    """
    N = y.size
    nc = modes.size
    nq = quad.size
    K = np.zeros((16, N))
    Fd = np.zeros((7, N))
    ytmp = np.empty(N)
    ynew = np.empty(N)
    z = np.empty(n)
    dz = np.empty(n)
    zi = np.empty(n)
    J = np.zeros((n, n))
    cout = np.zeros((max(nc, 1), 3))
    cgrad = np.zeros((max(nc, 1), 3, n))
    g_old = np.empty(max(nc, 1))
    g_new = np.empty(max(nc, 1))
    g_mid = np.empty(max(nc, 1))
    returning = np.zeros(max(nc, 1), dtype=np.bool_)
    pw = np.empty(max(nq, 1))
    t = tcur[0]
    for i in range(n):
        z[i] = y[i]
    _event_values(contact, t, z, p, modes, cout, cgrad, g_old)
    f = np.empty(N)
    _augmented(rhs, jac, t, y, n, k, p, modes, f, z, dz, J)
    stats[2] += 1
    h = hcur[0]
    if h <= 0.0:
        # scipy's select_initial_step on the state part
        d0 = 0.0
        d1 = 0.0
        for i in range(n):
            sc = atol + abs(y[i]) * rtol
            d0 += (y[i] / sc) ** 2
            d1 += (f[i] / sc) ** 2
        d0 = math.sqrt(d0 / n)
        d1 = math.sqrt(d1 / n)
        h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
        h0 = min(h0, t_end - t)
        for i in range(N):
            ytmp[i] = y[i] + h0 * f[i]
        _augmented(rhs, jac, t + h0, ytmp, n, k, p, modes, ynew, z, dz, J)
        stats[2] += 1
        d2 = 0.0
        for i in range(n):
            sc = atol + abs(y[i]) * rtol
            d2 += ((ynew[i] - f[i]) / sc) ** 2
        d2 = math.sqrt(d2 / n) / h0
        if d1 <= 1e-15 and d2 <= 1e-15:
            h1 = max(1e-6, h0 * 1e-3)
        else:
            h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
        h = min(100.0 * h0, h1)
    rejected = False
    steps = 0
    while t < t_end:
        if steps >= max_steps:
            tcur[0] = t
            return TOO_MANY_STEPS
        h = min(h, hmax)
        h_full = h
        last = False
        if t + h >= t_end:
            h = t_end - t
            last = True
        if h <= 10.0 * np.finfo(np.float64).eps * max(abs(t), 1e-300):
            tcur[0] = t
            return STEP_UNDERFLOW
        # -- one DOP853 step --------------------------------------------------------
        for i in range(N):
            K[0, i] = f[i]
        for s in range(1, 12):
            for i in range(N):
                acc = 0.0
                for j in range(s):
                    acc += _A[s, j] * K[j, i]
                ytmp[i] = y[i] + h * acc
            _augmented(rhs, jac, t + _C[s] * h, ytmp, n, k, p, modes, K[s], z, dz, J)
        for i in range(N):
            acc = 0.0
            for j in range(12):
                acc += _B[j] * K[j, i]
            ynew[i] = y[i] + h * acc
        _augmented(rhs, jac, t + h, ynew, n, k, p, modes, K[12], z, dz, J)
        stats[2] += 12
        e5 = 0.0
        e3 = 0.0
        finite = True
        for i in range(n):
            sc = atol + max(abs(y[i]), abs(ynew[i])) * rtol
            a5 = 0.0
            a3 = 0.0
            for j in range(13):
                a5 += _E5[j] * K[j, i]
                a3 += _E3[j] * K[j, i]
            e5 += (a5 / sc) ** 2
            e3 += (a3 / sc) ** 2
            if not (abs(ynew[i]) <= bound):
                finite = False
        if e5 == 0.0 and e3 == 0.0:
            err = 0.0
        else:
            err = abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * n)
        if not (err < 1.0) or not finite:
            if not finite and h < 1e-12 * max(abs(t), 1.0):
                tcur[0] = t
                return DIVERGED
            factor = 0.2 if not (err < math.inf) else max(0.2, 0.9 * err ** (-1.0 / 8.0))
            h *= factor
            rejected = True
            stats[1] += 1
            continue
        # -- a contact that started the step sliding its own way off vr = 0 (just
        # switched: s vr <= 0 to rounding) and ends it past vr = 0 again, heading on
        # (grad g . f < 0), turned inside the step: a short slip that the step straddles
        # (a return near grazing). While it left at the start (grad g . f > 0) the step is
        # halved until it ends with s vr > 0, so that the return is a crossing; if none
        # does down to the time resolution (the slip is below the state's rounding), or it
        # did not leave at all, the contact turned back at once: TURNED_BACK - j.
        for i in range(n):
            z[i] = ynew[i]
        _event_values(contact, t + h, z, p, modes, cout, cgrad, g_new)
        back = -1
        for j in range(nc):
            returning[j] = False
            if modes[j] != STICK and modes[j] != SMOOTH and g_old[j] <= 0.0 and g_new[j] < 0.0:
                rate = 0.0
                for i in range(n):
                    rate += modes[j] * cgrad[j, 0, i] * K[12, i]
                returning[j] = rate < 0.0
                if returning[j] and back < 0:
                    back = j
        if back >= 0:
            for i in range(n):
                z[i] = y[i]
            _event_values(contact, t, z, p, modes, cout, cgrad, g_mid)
            leaving = False
            for j in range(nc):
                if returning[j]:
                    rate = 0.0
                    for i in range(n):
                        rate += modes[j] * cgrad[j, 0, i] * K[0, i]
                    leaving |= rate > 0.0
            if leaving and 0.5 * h > 100.0 * np.finfo(np.float64).eps * max(abs(t), 1.0):
                h *= 0.5
                rejected = True
                stats[1] += 1
                continue
            tcur[0] = t
            return TURNED_BACK - back
        steps += 1
        stats[0] += 1
        factor = 10.0 if err == 0.0 else min(10.0, 0.9 * err ** (-1.0 / 8.0))
        if rejected:
            factor = min(1.0, factor)
        rejected = False
        # -- dense output -------------------------------------------------------------
        for s in range(13, 16):
            for i in range(N):
                acc = 0.0
                for j in range(s):
                    acc += _A[s, j] * K[j, i]
                ytmp[i] = y[i] + h * acc
            _augmented(rhs, jac, t + _C[s] * h, ytmp, n, k, p, modes, K[s], z, dz, J)
        stats[2] += 3
        for i in range(N):
            dyi = ynew[i] - y[i]
            Fd[0, i] = dyi
            Fd[1, i] = h * K[0, i] - dyi
            Fd[2, i] = 2.0 * dyi - h * (K[12, i] + K[0, i])
            for r in range(4):
                acc = 0.0
                for j in range(16):
                    acc += _D[r, j] * K[j, i]
                Fd[3 + r, i] = h * acc
        # -- events: the earliest contact whose function crosses to <= 0 ----------------
        t_stop = t + h
        which = -1
        for j in range(nc):
            if (g_old[j] > 0.0 and g_new[j] <= 0.0) or (modes[j] == STICK and g_old[j] == 0.0 and g_new[j] < 0.0):
                a, b = t, t + h
                ga, gb = g_old[j], g_new[j]
                side = 0
                for _ in range(200):
                    if b - a <= 4.0 * np.finfo(np.float64).eps * max(abs(b), 1e-300):
                        break
                    m = (a * gb - b * ga) / (gb - ga)
                    if not (a < m < b):
                        m = 0.5 * (a + b)
                    _interpolate(t, h, y, Fd, m, n, zi)
                    _event_values(contact, m, zi, p, modes, cout, cgrad, g_mid)
                    a, ga, b, gb, side = illinois(a, ga, b, gb, side, m, g_mid[j])
                if b < t_stop:
                    t_stop = b
                    which = j
        # -- what happened inside [t, t_stop] ------------------------------------------------
        if vel_index >= 0:
            _interpolate(t, h, y, Fd, t_stop, n, zi)
            va, vb = y[vel_index] - level, zi[vel_index] - level
            if ((va < 0.0 <= vb) and direction >= 0) or ((va > 0.0 >= vb) and direction <= 0):
                a, b = t, t_stop
                side = 0
                for _ in range(200):
                    if b - a <= 4.0 * np.finfo(np.float64).eps * max(abs(b), 1e-300):
                        break
                    m = (a * vb - b * va) / (vb - va)
                    if not (a < m < b):
                        m = 0.5 * (a + b)
                    _interpolate(t, h, y, Fd, m, n, zi)
                    vm = zi[vel_index] - level
                    if (vm < 0.0) == (va < 0.0) and vm != 0.0:
                        a, va = m, vm
                        if side == -1:
                            vb *= 0.5
                        side = -1
                    else:
                        b, vb = m, vm
                        if side == 1:
                            va *= 0.5
                        side = 1
                _interpolate(t, h, y, Fd, b, n, zi)
                slot = ext_count[0] % ext_t.size
                ext_t[slot] = b
                ext_v[slot] = zi[obs_index]
                ext_count[0] += 1
        if nq > 0:
            half = 0.5 * (t_stop - t)
            for g in range(5):
                tg = t + half * (1.0 + _GAUSS_X[g])
                _interpolate(t, h, y, Fd, tg, n, zi)
                power(tg, zi, p, modes, pw)
                for q in range(nq):
                    quad[q] += half * _GAUSS_W[g] * pw[q]
        while out_pos[0] < out_times.size and out_times[out_pos[0]] <= t_stop:
            row = out_pos[0]
            _interpolate(t, h, y, Fd, out_times[row], n, zi)
            for i in range(n):
                out_states[row, i] = zi[i]
            for j in range(nc):
                out_modes[row, j] = modes[j]
            out_pos[0] += 1
        if which >= 0:
            _interpolate(t, h, y, Fd, t_stop, N, ytmp)
            for i in range(N):
                y[i] = ytmp[i]
            tcur[0] = t_stop
            hcur[0] = h
            return which
        for i in range(N):
            y[i] = ynew[i]
            f[i] = K[12, i]
        for j in range(nc):
            g_old[j] = g_new[j]
        t = t_end if last else t + h
        hcur[0] = h_full if last else h * factor
        h = h * factor
    tcur[0] = t
    return REACHED_END
