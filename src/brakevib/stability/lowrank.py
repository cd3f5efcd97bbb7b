"""The eigenvalues of a Jacobian along a parameter on which it depends affinely, with a
slope of low rank: a large model's stability map row by row at the cost of one
eigendecomposition a row.

Along a map's first parameter ``a`` (the others fixed) the Jacobian of steady sliding is
often ``J(a) = J(a0) + (a - a0) D`` with ``D`` of small rank ``r``: a matrix model's brake
force ``p`` enters only through the normal forces of steady sliding (linear in ``p``) times
the friction slope, one rank-one term per contact. :func:`affine_family` finds this from
the numbers alone (``J`` at three values of the row: exact affinity to rounding, the rank
of the slope by its singular values), then, with ``J(a0) = X diag(lambda) X^-1``, the
eigenvalues at ``a`` are those of ``diag(lambda) + s U W^T`` (``s = a - a0``, ``U = X^-1
U_D``, ``W^T = V_D^T X``): the roots of::

    f(z) = prod_i (z - lambda_i) det(I_r - s W^T (z - diag(lambda))^-1 U)

found all at once by the Aberth-Ehrlich iteration (Ehrlich 1967; Aberth 1973; on the
secular form of diagonal plus low rank as in Bini & Robol 2014), started from the roots at
the previous value of the row. Modes the update leaves alone (a row of ``U`` or a column
of ``W^T`` below rounding) are deflated: their eigenvalue is ``lambda_i``.

Every point is checked before it is used (:meth:`AffineFamily.eigenvalues`): the Jacobian
computed at the point equals the affine one to rounding; the roots' sum and the sum of
their squares are ``trace J`` and ``trace J^2`` to 1e-10 relative; the least stable root
is an eigenvalue of the point's own Jacobian (backward error of its eigenvector below
1e-10). A point that fails any check gets None, and its caller the dense eigenvalues.

References: L. W. Ehrlich, A modified Newton method for polynomials, Comm. ACM 10 (1967)
107-108. O. Aberth, Iteration methods for finding all zeros of a polynomial
simultaneously, Math. Comp. 27 (1973) 339-344. D. A. Bini, L. Robol, Solving secular and
polynomial equations: a multiprecision algorithm, J. Comput. Appl. Math. 272 (2014) 276-292.
"""

from __future__ import annotations

from typing import Callable, Sequence

import numpy as np

EPS = float(np.finfo(float).eps)
CHECK_RTOL = 1e-10
"""The relative tolerance of the trace identities and of the least stable root's
backward error."""
MAX_ITERATIONS = 60


class AffineFamily:
    """``J(a) = J(a0) + (a - a0) U_D V_D^T`` along one row, with ``J(a0)`` diagonalised
    (see the module docstring); built by :func:`affine_family`."""

    def __init__(self, a0: float, J0: np.ndarray, US: np.ndarray, Vt: np.ndarray, reach: float):
        self.a0, self.J0, self.US, self.Vt = a0, J0, US, Vt
        self.poles, X = np.linalg.eig(J0)
        self.X = X
        n, r = J0.shape[0], US.shape[1]
        U = np.linalg.solve(X, US.astype(complex))  # n x r
        Wt = Vt @ X  # r x n
        # a mode is left alone when its coupling, at the farthest value of the row, is below rounding
        size = np.linalg.norm(J0) + reach * np.linalg.norm(US) * np.linalg.norm(Vt)
        coupling = reach * np.minimum(np.linalg.norm(U, axis=1) * np.linalg.norm(Wt),
                                      np.linalg.norm(Wt, axis=0) * np.linalg.norm(U))  # fmt: skip
        self.kept = coupling > 4 * EPS * size
        self.U, self.Wt = U, Wt
        kept = self.kept
        # G_i = W_i U_i^T (r x r, flattened): M(z) = I - s sum_i G_i / (z - lambda_i)
        self.G = (Wt[:, kept].T[:, :, None] * U[kept][:, None, :]).reshape(int(kept.sum()), r * r)
        self.r, self.n = r, n

    def start(self, a: float) -> np.ndarray:
        """First-order roots at ``a`` (the diagonal of the update added to the poles):
        the start of a row."""
        s = a - self.a0
        return self.poles + s * np.einsum("ir,ri->i", self.U, self.Wt)

    def roots(self, a: float, start: np.ndarray) -> np.ndarray | None:
        """Every eigenvalue of the affine Jacobian at ``a`` by Aberth's iteration from
        ``start`` (n values); None if it does not converge."""
        s = a - self.a0
        z = np.array(start, dtype=complex)
        kept = self.kept
        if self.r == 0 or s == 0.0 or not kept.any():
            return self.poles.copy()
        poles, G, r = self.poles[kept], self.G, self.r
        w = z[kept]
        w = _apart(w, poles)
        eye = np.eye(r)
        active = np.ones(w.size, dtype=bool)
        last = np.full(w.size, np.inf)
        for _ in range(MAX_ITERATIONS):
            idx = np.flatnonzero(active)
            wa = w[idx]
            with np.errstate(divide="ignore", invalid="ignore"):
                Q = 1.0 / (wa[:, None] - poles[None, :])
                M = eye - s * (Q @ G).reshape(-1, r, r)
                dM = s * ((Q * Q) @ G).reshape(-1, r, r)
                logd = Q.sum(axis=1) + _trace_solve(M, dM)
                newton = 1.0 / logd
                diff = wa[:, None] - w[None, :]
                diff[np.arange(idx.size), idx] = np.inf
                repel = (1.0 / diff).sum(axis=1)
                step = newton / (1.0 - newton * repel)
            if not np.all(np.isfinite(step)):
                return None
            w[idx] = wa - step
            size = np.abs(step)
            wn = np.abs(w[idx])
            done = (size <= 4 * EPS * wn) | ((size <= 1e-11 * wn) & (size >= 0.5 * last[idx]))
            # a root on a pole to rounding (a mode the update barely moves) is that pole
            done |= np.min(np.abs(w[idx][:, None] - poles[None, :]), axis=1) <= 4 * EPS * wn
            last[idx] = size
            active[idx[done]] = False
            if not active.any():
                out = self.poles.copy()
                out[kept] = w
                return out
        return None

    def check(self, a: float, z: np.ndarray, J: np.ndarray) -> bool:
        """Whether ``z`` (every root at ``a``) passes the module docstring's checks against
        ``J``, the Jacobian computed at ``a``."""
        s = a - self.a0
        if s == 0.0:
            return bool(np.array_equal(J, self.J0))  # LAPACK's eigenvalues of this very matrix
        size = np.linalg.norm(J)
        if np.linalg.norm(J - self.J0 - s * (self.US @ self.Vt)) > 16 * self.n * EPS * size:
            return False
        trace, trace2 = np.trace(J), np.sum(J * J.T)
        if abs(z.sum() - trace) > CHECK_RTOL * np.abs(z).sum():
            return False
        if abs((z * z).sum() - trace2) > CHECK_RTOL * (np.abs(z) ** 2).sum():
            return False
        k = int(np.argmax(z.real))
        if not self.kept[k] or self.r == 0:
            return True  # an eigenvalue of J(a0) that the update leaves alone
        lam = z[k]
        with np.errstate(divide="ignore", invalid="ignore"):
            q = 1.0 / (lam - self.poles)
        if not np.all(np.isfinite(q)):
            return False
        M = np.eye(self.r) - s * (self.Wt * q[None, :]) @ self.U
        c = np.linalg.svd(M)[2][-1].conj()
        x = self.X @ (q * (self.U @ c))
        residual = np.linalg.norm(J @ x - lam * x)
        return bool(residual <= CHECK_RTOL * (size + abs(lam)) * np.linalg.norm(x))

    def eigenvalues(self, a: float, J: np.ndarray, start: np.ndarray) -> np.ndarray | None:
        """Every eigenvalue at ``a`` (``J``: the Jacobian computed there), from ``start``;
        None where the iteration or a check fails."""
        z = self.roots(a, start)
        if z is None or not self.check(a, z, J):
            return None
        return z


def _trace_solve(M: np.ndarray, dM: np.ndarray) -> np.ndarray:
    """trace(M_k^-1 dM_k) for each k: d/dz log det M at each root; infinite where M_k is
    singular (the root is exact: its Newton step is zero), NaN where M_k is not finite."""
    try:
        return np.trace(np.linalg.solve(M, dM), axis1=1, axis2=2)
    except np.linalg.LinAlgError:
        out = np.empty(M.shape[0], dtype=complex)
        for k in range(M.shape[0]):
            try:
                out[k] = np.trace(np.linalg.solve(M[k], dM[k]))
            except np.linalg.LinAlgError:
                out[k] = np.inf if np.all(np.isfinite(M[k])) else np.nan
        return out


def _apart(w: np.ndarray, poles: np.ndarray) -> np.ndarray:
    """``w`` with the starts that sit on a pole or on another start moved off it by a
    relative 1e-7 in a direction of their own (the iteration divides by both distances)."""
    w = w.copy()
    for _ in range(4):
        order = np.argsort(w.real, kind="stable")
        ws = w[order]
        close = np.zeros(w.size, dtype=bool)
        close[order[1:]] = np.abs(np.diff(ws)) <= 1e-9 * np.abs(ws[1:])
        close |= np.min(np.abs(w[:, None] - poles[None, :]), axis=1) <= 1e-9 * np.abs(w)
        if not close.any():
            break
        k = np.flatnonzero(close)
        w[k] += 1e-7 * np.abs(w[k]) * np.exp(2j * np.pi * (k + 1) / (w.size + 1.5))
    return w


def affine_family(jacobian: Callable[[float], np.ndarray], values: Sequence[float],
                  max_rank: int | None = None) -> AffineFamily | None:  # fmt: skip
    """The :class:`AffineFamily` of ``jacobian`` over ``values`` (a row of a map), or None
    when ``J`` is not affine in the row's parameter to rounding (at its first, middle and
    last values), or its slope's rank exceeds ``max_rank`` (default an eighth of the
    dimension)."""
    values = np.asarray(values, dtype=float)
    a0, a1, a2 = values[0], values[values.size // 2], values[-1]
    if a1 in (a0, a2) or a0 == a2:
        return None
    J0, J1, J2 = jacobian(a0), jacobian(a1), jacobian(a2)
    n = J0.shape[0]
    D = (J2 - J0) / (a2 - a0)
    size = max(np.linalg.norm(J0), np.linalg.norm(J1), np.linalg.norm(J2))
    if np.linalg.norm(J1 - J0 - (a1 - a0) * D) > 16 * n * EPS * size:
        return None
    reach = float(np.max(np.abs(values - a0)))
    rows, cols = np.flatnonzero(np.any(D != 0, axis=1)), np.flatnonzero(np.any(D != 0, axis=0))
    U, sigma, Vt = np.linalg.svd(D[np.ix_(rows, cols)])  # the slope's nonzero block: a few contacts' rows
    r = int(np.sum(sigma * reach > EPS * size))
    if r > (max_rank if max_rank is not None else n // 8):
        return None
    US, V = np.zeros((n, r)), np.zeros((r, n))
    US[rows] = U[:, :r] * sigma[:r]
    V[:, cols] = Vt[:r]
    return AffineFamily(float(a0), J0, US, V, reach)
