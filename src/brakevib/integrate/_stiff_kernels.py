"""Compiled pieces of the tangent-extended system of :mod:`.stiff`, y = (z, the k tangent
vectors column after column, the integral of trace J): the parts of its right-hand side
and Newton matrix that follow from the Jacobian, on plain arrays (the system's own kernels
are called from Python: a kernel taking them as arguments costs ~90 us a call from there)."""

from __future__ import annotations

from numba import types

from ..model.system import compiled_on_first_use

f8, i8 = types.float64, types.int64
vec, mat = types.float64[::1], types.float64[:, ::1]


@compiled_on_first_use(types.void(mat, vec, i8, vec))
def tangent_tail(J, y, k, out):
    """The tangent part of dy/dt into ``out`` (its state part written already): J w_j for
    each tangent vector w_j, then trace J."""
    n = J.shape[0]
    trace = 0.0
    for i in range(n):
        trace += J[i, i]
        for j in range(k):
            s = 0.0
            for q in range(n):
                s += J[i, q] * y[n + j * n + q]
            out[n + j * n + i] = s
    out[n + n * k] = trace


@compiled_on_first_use(types.void(mat, types.float64[:, :, ::1], vec, vec, i8, mat))
def tangent_newton(J, Jh, h, y, k, A):
    """The Newton matrix d(dy/dt)/dy into ``A`` (zeroed first): J on the diagonal blocks of
    the state and of each tangent vector, and in the state's columns d(J w_j)/dz_c and
    d(trace J)/dz_c by forward differences, ``Jh[c]`` the Jacobian at z + ``h[c]`` e_c."""
    n = J.shape[0]
    m = A.shape[0]
    for i in range(m):
        for j in range(m):
            A[i, j] = 0.0
    for b in range(k + 1):
        for i in range(n):
            for j in range(n):
                A[b * n + i, b * n + j] = J[i, j]
    for c in range(n):
        dtrace = 0.0
        for i in range(n):
            dtrace += Jh[c, i, i] - J[i, i]
            for j in range(k):
                s = 0.0
                for q in range(n):
                    s += (Jh[c, i, q] - J[i, q]) * y[n + j * n + q]
                A[n + j * n + i, c] = s / h[c]
        A[m - 1, c] = dtrace / h[c]
