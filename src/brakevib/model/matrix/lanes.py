"""A matrix model's equations for the ensemble lanes: dz/dt and the tangent map J(z) w of
the :data:`~brakevib.model.system.LANES` trajectories of a block at once, written so that
the compiled blocks vectorise across trajectories (:mod:`brakevib.ensemble.matrix`).

A block's trajectories share the model's matrices (the tail of the packed vector, read
from the first lane) and each has its own head (speed, pressure, the contacts' constants),
``head[parameter, lane]``. States are ``X[state, lane]``. Every product runs the rows and
the stored entries in the order of the scalar kernels with the lanes innermost, so each
lane's arithmetic is operation for operation the scalar right-hand side's (the contract of
the packed vector and of the arithmetic: :mod:`brakevib.model.matrix.kernels`):

* sparse rows (CSR, :func:`block_layout`): ``for k in row i: acc[lane] += data[k] *
  X[index[k], lane]``, the lanes one vector operation (:func:`lanes_axpy`);
* the Jacobian-vector product: each row's sum starts at 0.0 and adds the dense
  Jacobian's entries column by column, over a superset of its structural non-zeros
  (:func:`tangent_structure`): adding 0.0 * w_m = +-0 to such a sum changes nothing for
  finite w, so the product is bit for bit the dense one of
  :func:`brakevib.dynamics._kernels.tangent_segment`.
"""

from __future__ import annotations

import numba as nb
import numpy as np
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from ..friction import friction_coefficient, friction_coefficient_slope
from ..speed_profile import braking_speed
from ..system import LANES
from .layout import EPS, PRESSURE, SPEED, friction_parameters, offsets

L = LANES
FRICTION_ROWS = 7
"""Per contact and lane in :func:`lane_constants`: k, c, mu_s, mu_m, alpha, beta, delta."""


_VECTOR = ir.VectorType(ir.DoubleType(), L)


def _row_operation(scalar: bool, rows: int, combine, doc: str):
    """A compiled operation on rows of L float64 of 2-D C arrays, one vector instruction
    per arithmetic operation: ``f(out, i, [d,] X, m, ...)`` sets ``out[i, :L]`` to
    ``combine(builder, out[i], d, X[m], ...)`` (d broadcast). Per lane it is the scalar
    arithmetic (IEEE operations round alike in a vector; no contraction to FMA). The
    compiler cannot prove such rows apart, and leaves a loop over 8 lanes scalar."""

    def codegen(context, builder, signature, args):
        zero = context.get_constant(types.intp, 0)

        def row(k):
            aryty = signature.args[k]
            a = context.make_array(aryty)(context, builder, args[k])
            p = cgutils.get_item_pointer(context, builder, aryty, a, [args[k + 1], zero])
            return builder.bitcast(p, _VECTOR.as_pointer())

        out = row(0)
        first = 3 if scalar else 2
        d = None
        if scalar:
            d = builder.insert_element(ir.Constant(_VECTOR, ir.Undefined), args[2], ir.Constant(ir.IntType(32), 0))
            d = builder.shuffle_vector(d, ir.Constant(_VECTOR, ir.Undefined),
                                       ir.Constant(ir.VectorType(ir.IntType(32), L), [0] * L))  # fmt: skip
        operands = [builder.load(row(first + 2 * r), align=8) for r in range(rows)]
        builder.store(combine(builder, lambda: builder.load(out, align=8), d, *operands), out, align=8)
        return context.get_dummy_value()

    def typed(*args):
        return types.void(*args), codegen

    arity = 2 + (1 if scalar else 0) + 2 * rows  # numba's intrinsics take no *args
    define = {3: lambda typingctx, a, b, c: typed(a, b, c), 4: lambda typingctx, a, b, c, d: typed(a, b, c, d),
              5: lambda typingctx, a, b, c, d, e: typed(a, b, c, d, e),
              6: lambda typingctx, a, b, c, d, e, f: typed(a, b, c, d, e, f)}[arity]  # fmt: skip
    define.__name__ = define.__qualname__ = doc.split()[0]
    define.__doc__ = doc
    return intrinsic(define)


lanes_fill = _row_operation(True, 0, lambda b, o, d: d, "lanes_fill(out, i, d): out[i] = d")
lanes_copy = _row_operation(False, 1, lambda b, o, d, x: x, "lanes_copy(out, i, X, m): out[i] = X[m]")
lanes_scale = _row_operation(True, 1, lambda b, o, d, x: b.fmul(d, x), "lanes_scale(out, i, d, X, m): out[i] = d X[m]")
lanes_axpy = _row_operation(True, 1, lambda b, o, d, x: b.fadd(o(), b.fmul(d, x)),
                            "lanes_axpy(out, i, d, X, m): out[i] += d X[m]")
lanes_axmy = _row_operation(True, 1, lambda b, o, d, x: b.fsub(o(), b.fmul(d, x)),
                            "lanes_axmy(out, i, d, X, m): out[i] -= d X[m]")
lanes_add = _row_operation(False, 1, lambda b, o, d, x: b.fadd(o(), x), "lanes_add(out, i, X, m): out[i] += X[m]")
lanes_sub = _row_operation(False, 1, lambda b, o, d, x: b.fsub(o(), x), "lanes_sub(out, i, X, m): out[i] -= X[m]")
lanes_xmy = _row_operation(False, 2, lambda b, o, d, x, y: b.fadd(o(), b.fmul(x, y)),
                           "lanes_xmy(out, i, X, m, Y, r): out[i] += X[m] Y[r]")


@nb.njit(inline="always")
def _csr(p, at, n):
    """(indptr, indices, data offset) of the CSR matrix stored at ``p[at]``."""
    nnz = int(p[at])
    ptr = np.empty(n + 1, dtype=np.int64)
    for i in range(n + 1):
        ptr[i] = int(p[at + 1 + i])
    idx = np.empty(nnz, dtype=np.int64)
    for k in range(nnz):
        idx[k] = int(p[at + 2 + n + k])
    return ptr, idx, at + 2 + n + nnz


@nb.njit(inline="always")
def block_layout(p):
    """The model's structure from one packed vector ``p`` (the layout of
    :mod:`brakevib.model.matrix.layout`): (n, nc, codes, unilateral, V, (K's indptr,
    indices, data offset), (C's ...)), with V the offset of the vectors (M^-1 l, then per
    contact n, t, M^-1 n, M^-1 t) and the CSR matrices M^-1 K and M^-1 C."""
    n, nc, T, V, SK, SC, _ = offsets(p)
    codes = np.empty(nc, dtype=np.int64)
    unilateral = np.empty(nc, dtype=np.bool_)
    for c in range(nc):
        codes[c] = int(p[T + 2 + 2 * c])
        unilateral[c] = p[T + 3 + 2 * c] != 0.0
    return n, nc, codes, unilateral, V, _csr(p, SK, n), _csr(p, SC, n)


@nb.njit(inline="always")
def lane_constants(head, nc, fr):
    """Per contact and lane the friction law's constants into ``fr[contact, row, lane]``
    (:data:`FRICTION_ROWS`): the scalar kernels' :func:`~.layout.friction_parameters` of
    the lane's head."""
    for c in range(nc):
        for j in range(L):
            constants = friction_parameters(head[:, j], c)
            for r in range(FRICTION_ROWS):
                fr[c, r, j] = constants[r]


@nb.njit(inline="always")
def lane_speeds(t, head, speeds):
    """``speeds[0, lane]`` = each lane's sliding speed v(t) from its own head: its speed,
    or a braking stop at its deceleration (the head's last row) to rest, the arithmetic of
    :func:`~.layout.sliding_speed`."""
    last = head.shape[0] - 1
    for j in range(L):
        speeds[0, j] = braking_speed(t, head[SPEED, j], head[last, j])[0]


@nb.njit(inline="always")
def _contact_lanes(t, X, p, lay, head, fr, w, slopes):
    """Per contact and lane at time ``t``: N (``w[0]``), the friction force mu N
    (``w[1]``) and, with ``slopes``, whether the contact acts (``w[2]``: 1.0/0.0) and N
    mu'(vr) (``w[3]``); the lanes' sliding speeds v(t) in ``w[16]`` (:func:`lane_speeds`)."""
    n, nc, codes, unilateral, V = lay[:5]
    g, dg, vt, speeds = w[4], w[5], w[6], w[16]
    lane_speeds(t, head, speeds)
    for c in range(nc):
        on = V + n * (1 + 4 * c)
        ot = on + n
        for j in range(L):
            g[c, j] = 0.0
            dg[c, j] = 0.0
            vt[c, j] = 0.0
        for i in range(n):
            lanes_axpy(g, c, p[on + i], X, i)
            lanes_axpy(dg, c, p[on + i], X, n + i)
            lanes_axpy(vt, c, p[ot + i], X, n + i)
        code, one_sided = codes[c], unilateral[c]
        for j in range(L):
            N = fr[c, 0, j] * g[c, j] + fr[c, 1, j] * dg[c, j]
            if one_sided and N < 0.0:
                N = 0.0
            vr = vt[c, j] - speeds[0, j]
            mu = friction_coefficient(code, vr, fr[c, 2, j], fr[c, 3, j], fr[c, 4, j], fr[c, 5, j], head[EPS, j],
                                      fr[c, 6, j])  # fmt: skip
            w[0][c, j] = N
            w[1][c, j] = mu * N
            if slopes:
                w[2][c, j] = 1.0 if (not one_sided or N > 0.0) else 0.0
                w[3][c, j] = N * friction_coefficient_slope(code, vr, fr[c, 2, j], fr[c, 3, j], fr[c, 4, j],
                                                            fr[c, 5, j], head[EPS, j], fr[c, 6, j])  # fmt: skip
                w[7][c, j] = mu


@nb.njit(inline="always")
def lanes_rhs(t, X, D, p, lay, head, fr, w, slopes):
    """dz/dt of the block's lanes at time ``t`` and states ``X`` into ``D`` (both
    ``[state, lane]``);
    ``p``: the model's packed vector (its tail is read), ``lay``: :func:`block_layout`,
    ``head``/``fr``: the lanes' head and :func:`lane_constants`, ``w``: :func:`lane_work`;
    with ``slopes``, the contacts' terms of the Jacobian too (for :func:`lanes_tangent`)."""
    n, nc, V = lay[0], lay[1], lay[4]
    (kptr, kidx, kdat), (cptr, cidx, cdat) = lay[5], lay[6]
    _contact_lanes(t, X, p, lay, head, fr, w, slopes)
    N, F, a, b, tmp = w[0], w[1], w[12], w[13], w[15]
    for i in range(n):
        lanes_copy(D, i, X, n + i)
        lanes_fill(a, i, 0.0)
        lanes_fill(b, i, 0.0)
        for k in range(kptr[i], kptr[i + 1]):
            lanes_axpy(a, i, p[kdat + k], X, kidx[k])
        for k in range(cptr[i], cptr[i + 1]):
            lanes_axpy(b, i, p[cdat + k], X, n + cidx[k])
        r = n + i  # pressure Ml[i] - a - b, then the contacts' F Mt[i] - N Mn[i] one after the other
        lanes_scale(D, r, p[V + i], head, PRESSURE)
        lanes_sub(D, r, a, i)
        lanes_sub(D, r, b, i)
        for c in range(nc):
            on = V + n * (1 + 4 * c)
            lanes_scale(tmp, 0, p[on + 3 * n + i], F, c)
            lanes_axmy(tmp, 0, p[on + 2 * n + i], N, c)
            lanes_add(D, r, tmp, 0)


@nb.njit(inline="always")
def lane_work(n, nc):
    """Work arrays of :func:`lanes_rhs` and :func:`lanes_tangent` (allocate once per block)."""
    rows = np.empty((12, nc, L))  # per contact and lane: N, F, acts, N mu', g, dg, t.dq, mu, the tangent's terms
    # ... and last the lanes' sliding speeds v(t) (:func:`lane_speeds`)
    return (rows[0], rows[1], rows[2], rows[3], rows[4], rows[5], rows[6], rows[7], np.empty((1, L)), np.empty((1, L)),
            rows[8], rows[9], np.empty((n, L)), np.empty((n, L)), rows[10], np.empty((1, L)),
            np.empty((1, L)))  # fmt: skip


@nb.njit(inline="always")
def tangent_structure(p, lay):
    """Per row i of the acceleration block of the Jacobian, the columns of a superset of
    its structural non-zeros, ascending: the stored entries of row i of M^-1 K (columns
    m < n) and of M^-1 C (columns n + m), and every column where a contact's n (q and dq
    columns) or t (dq columns) is non-zero. Returns (indptr, columns, position of the
    entry in the stored matrix or -1)."""
    n, nc, V = lay[0], lay[1], lay[4]
    (kptr, kidx, _), (cptr, cidx, _) = lay[5], lay[6]
    touched_n = np.zeros(n, dtype=np.bool_)
    touched_t = np.zeros(n, dtype=np.bool_)
    for c in range(nc):
        on = V + n * (1 + 4 * c)
        for m in range(n):
            touched_n[m] = touched_n[m] or p[on + m] != 0.0
            touched_t[m] = touched_t[m] or p[on + n + m] != 0.0
    pos = np.full(2 * n, -1, dtype=np.int64)
    ptr = np.zeros(n + 1, dtype=np.int64)
    cols = np.empty(0, dtype=np.int64)
    where = np.empty(0, dtype=np.int64)
    for sweep in range(2):  # count, then fill
        count = 0
        for i in range(n):
            for k in range(kptr[i], kptr[i + 1]):
                pos[kidx[k]] = k
            for k in range(cptr[i], cptr[i + 1]):
                pos[n + cidx[k]] = k
            for m in range(2 * n):
                if pos[m] >= 0 or touched_n[m % n] or (m >= n and touched_t[m - n]):
                    if sweep == 1:
                        cols[count] = m
                        where[count] = pos[m]
                    count += 1
                pos[m] = -1
            ptr[i + 1] = count
        if sweep == 0:
            cols = np.empty(count, dtype=np.int64)
            where = np.empty(count, dtype=np.int64)
    return ptr, cols, where


@nb.njit(inline="always")
def lanes_tangent(t, X, W, D, DW, p, lay, head, fr, w, tangent):
    """dz/dt at time ``t`` into ``D`` (as :func:`lanes_rhs`) and J(X) W into ``DW``, each lane's
    Jacobian the scalar kernel's (PLAN: J = [[0, I], [Jq, Jdq]], Jq = -M^-1 K + sum_c
    (mu_c M^-1 t_c - M^-1 n_c) k_c n_c^T, Jdq = -M^-1 C + sum_c [(mu_c M^-1 t_c - M^-1
    n_c) c_c n_c^T + N_c mu'_c M^-1 t_c t_c^T], the contact terms where the contact
    acts), its rows summed over ``tangent`` (:func:`tangent_structure`)."""
    lanes_rhs(t, X, D, p, lay, head, fr, w, True)
    n, nc, V = lay[0], lay[1], lay[4]
    kdat, cdat = lay[5][2], lay[6][2]
    act, slope, mu, s, e, ck, cc, slm = w[2], w[3], w[7], w[8], w[9], w[10], w[11], w[14]
    tptr, tcol, tpos = tangent
    for i in range(n):  # the dense row sum of 0 * w_m and 1 * w_{n+i}
        lanes_fill(DW, i, 0.0)
        lanes_add(DW, i, W, n + i)
    for i in range(n):
        for c in range(nc):  # the row's factors, zero where the contact is open (adding +-0 changes no sum)
            on = V + n * (1 + 4 * c)
            mn, mt = p[on + 2 * n + i], p[on + 3 * n + i]
            for j in range(L):
                coef = mu[c, j] * mt - mn
                on_ = act[c, j] != 0.0
                ck[c, j] = coef * fr[c, 0, j] if on_ else 0.0
                cc[c, j] = coef * fr[c, 1, j] if on_ else 0.0
                slm[c, j] = slope[c, j] * mt if on_ else 0.0
        lanes_fill(s, 0, 0.0)
        for q in range(tptr[i], tptr[i + 1]):
            m, k = tcol[q], tpos[q]
            if m < n:
                lanes_fill(e, 0, 0.0 if k < 0 else -p[kdat + k])
                for c in range(nc):
                    lanes_axpy(e, 0, p[V + n * (1 + 4 * c) + m], ck, c)
            else:
                lanes_fill(e, 0, 0.0 if k < 0 else -p[cdat + k])
                for c in range(nc):
                    on = V + n * (1 + 4 * c)
                    lanes_axpy(e, 0, p[on + m - n], cc, c)
                    lanes_axpy(e, 0, p[on + m], slm, c)
            lanes_xmy(s, 0, e, 0, W, m)
        lanes_copy(DW, n + i, s, 0)
