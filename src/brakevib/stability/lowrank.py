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
computed at the point equals the affine one to rounding (both balanced as LAPACK balances
them); the roots' sum and the sum of their squares are ``trace J`` and ``trace J^2`` to
1e-10 relative; the least stable root equals, to 1e-10 relative, the two-sided Rayleigh
quotient ``w^H J x / w^H x`` of its right and left eigenvectors on the point's own
Jacobian (an estimate of the eigenvalue to second order in the vectors' error). A point
that fails any check gets None, and its caller the dense eigenvalues.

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
"""The relative tolerance of the trace identities and of the least stable root against
its two-sided Rayleigh quotient on the point's own Jacobian."""
ROUNDING = 1e-13
"""The affine form is exact when it is off the Jacobian by at most this times the
Jacobian, both balanced (:func:`_balanced_norm`): rounding of a few hundred operations."""
MAX_ITERATIONS = 60
TOLERANCE = 1e-14
"""A root whose Aberth step is below this relative to it has converged."""


class AffineFamily:
    """``J(a) = J(a0) + (a - a0) U_D V_D^T`` along one row, with ``J(a0)`` diagonalised
    (see the module docstring); built by :func:`affine_family`."""

    def __init__(self, a0: float, J0: np.ndarray, US: np.ndarray, Vt: np.ndarray, reach: float, scale: np.ndarray):
        self.a0, self.J0, self.US, self.Vt, self.scale = a0, J0, US, Vt, scale
        self.poles, X = np.linalg.eig(J0)
        self.X, self.Xinv = X, np.linalg.inv(X)
        n, r = J0.shape[0], US.shape[1]
        U = self.Xinv @ US  # n x r
        Wt = Vt @ X  # r x n
        # a mode is left alone when its coupling, at the farthest value of the row, is below
        # rounding of the spectrum (the balanced Jacobian's size, its eigenvalues' scale)
        size = np.max(np.abs(self.poles)) + reach * np.linalg.norm(U) * np.linalg.norm(Wt)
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
            # a step below 1e-14 leaves an error far below it (the iteration converges
            # cubically, linearly only in a cluster); a step that stops shrinking is rounding
            done = (size <= TOLERANCE * wn) | ((size <= 1e-11 * wn) & (size >= 0.5 * last[idx]))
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
        if _balanced_norm(J - self.J0 - s * (self.US @ self.Vt), self.scale) > ROUNDING * _balanced_norm(J, self.scale):
            return False
        trace, trace2 = np.trace(J), np.sum(J * J.T)
        if abs(z.sum() - trace) > CHECK_RTOL * np.abs(z).sum():
            return False
        if abs((z * z).sum() - trace2) > CHECK_RTOL * (np.abs(z) ** 2).sum():
            return False
        k = int(np.argmax(z.real))
        lam = z[k]
        vectors = self._vectors(k, lam, s)
        if vectors is None:
            return False
        x, w = self.X @ vectors[0], vectors[1] @ self.Xinv
        with np.errstate(divide="ignore", invalid="ignore"):
            quotient = (w @ (J @ x)) / (w @ x)  # two-sided Rayleigh quotient: lam to second order
        return bool(abs(quotient - lam) <= CHECK_RTOL * abs(lam) + EPS * np.max(np.abs(self.poles)))

    def _vectors(self, k: int, lam: complex, s: float) -> tuple[np.ndarray, np.ndarray] | None:
        """Right and left eigenvectors (eigen-coordinates of J(a0)) of root ``k`` at ``lam``:
        ``(lam - diag(poles))^-1 U c`` and ``d^H W^T (lam - diag(poles))^-1``, with c and d
        the right and left null vectors of ``M(lam)``; for a mode the update leaves alone,
        its unit vector."""
        if self.r == 0 or not self.kept[k]:
            unit = np.zeros(self.n, dtype=complex)
            unit[k] = 1.0
            return unit, unit
        gap = lam - self.poles
        floor = EPS * max(abs(lam), 1e-300)  # a root on a pole to rounding: that pole's vector
        q = 1.0 / np.where(np.abs(gap) < floor, floor, gap)
        if not np.all(np.isfinite(q)):
            return None
        left, _, right = np.linalg.svd(np.eye(self.r) - s * (self.Wt * q[None, :]) @ self.U)
        return q * (self.U @ right[-1].conj()), (left[:, -1].conj() @ self.Wt) * q

    def eigenvalues(self, a: float, J: np.ndarray, start: np.ndarray) -> np.ndarray | None:
        """Every eigenvalue at ``a`` (``J``: the Jacobian computed there), from ``start``;
        None where the iteration or a check fails."""
        z = self.roots(a, start)
        if z is None or not self.check(a, z, J):
            return None
        return z


def _balanced_norm(A: np.ndarray, scale: np.ndarray) -> float:
    """The Frobenius norm of ``diag(scale)^-1 A diag(scale)``: ``A`` in the coordinates
    LAPACK's eigenvalue solver balances a Jacobian into (its backward error is rounding
    of the balanced matrix)."""
    return float(np.linalg.norm(A * (scale[None, :] / scale[:, None])))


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
    """``w`` with the starts that sit exactly on a pole or on another start moved off it
    by a relative 1e-12 in a direction of their own (the iteration divides by both
    distances; near ones are no trouble)."""
    w = w.copy()
    for _ in range(4):
        _, first = np.unique(w, return_index=True)
        close = np.ones(w.size, dtype=bool)
        close[first] = False
        close |= np.isin(w, poles)
        if not close.any():
            break
        k = np.flatnonzero(close)
        w[k] += 1e-12 * np.abs(w[k]) * np.exp(2j * np.pi * (k + 1) / (w.size + 1.5))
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
    import scipy.linalg

    J0, J1, J2 = jacobian(a0), jacobian(a1), jacobian(a2)
    n = J0.shape[0]
    scale = scipy.linalg.matrix_balance(J0, permute=False, separate=True)[1][0]
    D = (J2 - J0) / (a2 - a0)
    size = max(_balanced_norm(J, scale) for J in (J0, J1, J2))
    if _balanced_norm(J1 - J0 - (a1 - a0) * D, scale) > ROUNDING * size:
        return None
    reach = float(np.max(np.abs(values - a0)))
    rows, cols = np.flatnonzero(np.any(D != 0, axis=1)), np.flatnonzero(np.any(D != 0, axis=0))
    # the slope's nonzero block (a few contacts' rows), balanced: its rank to rounding
    Db = D[np.ix_(rows, cols)] * (scale[None, cols] / scale[rows, None])
    U, sigma, Vt = np.linalg.svd(Db)
    U, Vt = U * scale[rows, None], Vt / scale[None, cols]  # D = diag(scale) Db diag(scale)^-1
    r = int(np.sum(sigma * reach > EPS * size))
    if r > (max_rank if max_rank is not None else n // 8):
        return None
    US, V = np.zeros((n, r)), np.zeros((r, n))
    US[rows] = U[:, :r] * sigma[:r]
    V[:, cols] = Vt[:r]
    return AffineFamily(float(a0), J0, US, V, reach, scale)
