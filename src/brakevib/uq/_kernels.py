"""The one compiled loop of the batched CEA: a system's right-hand side and Jacobian
kernels at many (state, parameter) rows in one call, without the GIL, for
:func:`brakevib.uq.cea.linearised` (Newton's steps on the whole batch, then the
Jacobians at the steady states)."""

from __future__ import annotations

from numba import types

from ..model.system import JacobianType, RhsType, compiled_on_first_use

_ROWS = types.float64[:, ::1]
_SIGNATURE = types.void(RhsType, JacobianType, _ROWS, _ROWS, _ROWS, types.float64[:, :, ::1], types.int64[::1],
                        types.boolean)  # fmt: skip


@compiled_on_first_use(_SIGNATURE, nogil=True)
def evaluate_rows(rhs, jac, Z, P, F, J, rows, with_rhs):
    """For each i in ``rows``: ``F[i] = f(0, Z[i], P[i])`` (if ``with_rhs``) and ``J[i]``
    the Jacobian there, zeroed first (a Jacobian kernel writes only its nonzero entries,
    as :meth:`~brakevib.model.system.System.jac` zeroes its array)."""
    n = Z.shape[1]
    for k in range(rows.size):
        i = rows[k]
        if with_rhs:
            rhs(0.0, Z[i], P[i], F[i])
        Ji = J[i]
        for a in range(n):
            for b in range(n):
                Ji[a, b] = 0.0
        jac(0.0, Z[i], P[i], Ji)
