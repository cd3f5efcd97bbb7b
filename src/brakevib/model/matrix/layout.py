"""The packed parameter vector of a matrix model: what the compiled kernels read.

All float64; integers stored as floats::

    p = head (H = len(parameter_names) named entries) + tail + [H]     # p[-1] = H (footer)

    head: speed [m/s], pressure [N], friction_law (kernel code of contact 0, for records),
          eps [m/s], then per contact j (name s): k_s [N/m], c_s [N s/m], mu_s_s, mu_m_s,
          v_m_s [m/s], delta_s [s/m]            (contact j's block starts at 4 + 6 j),
          last (index H - 1): deceleration [m/s^2] (a braking stop: v(t) = max(speed -
          deceleration t, 0), :func:`sliding_speed`; 0: constant speed)
    tail, from T = H:
      T+0: n (dofs), T+1: nc (contacts)
      T+2+2j: friction kernel code of contact j (:mod:`brakevib.model.friction`: its law
              with the run's sgn/tanh treatment), T+3+2j: unilateral (1.0 / 0.0)
      V = T+2+2nc: vectors of length n, in turn: Ml = M^-1 l; then per contact j:
              n_j, t_j, Mn_j = M^-1 n_j, Mt_j = M^-1 t_j
      S = V + n (1 + 4 nc): three CSR matrices in turn: A_K = M^-1 K, A_C = M^-1 C, C;
              each [nnz, indptr (n+1), indices (nnz), data (nnz)], exact zeros not stored.
      L (after C, :func:`load_start`): the load vector l (n), for the pressure power p l . dq
              of the energy books (:mod:`.modes`).
      E = L + n, only in a vector with entries of the matrices set as quantities
              (:mod:`.entries`): the override record, the count e and e rows (matrix code,
              row, column, value) of the file's matrices M, C, K and load l
              (:data:`MATRIX_CODES`) that the vector's differ in; the kernels never read it,
              the Python that needs the matrices themselves (steady sliding, energies)
              applies it to the file's (:func:`overrides`). Such a vector stores the CSR
              matrices on a pattern that depends on which entries are set, never on their
              values (:func:`tail`'s ``keep``), so vectors that set the same entries have
              one length.

The named head is what users set and vary (a sweep writes a head entry, never the tail);
the tail is the model's data, fixed but for the friction codes a run's treatment picks.
:func:`offsets` gives the kernels every offset at once (inlined, numba).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ..speed_profile import braking_speed

SPEED, PRESSURE, LAW, EPS = 0, 1, 2, 3
CONTACT0, CONTACT_BLOCK = 4, 6
K, C, MU_S, MU_M, V_M, DELTA = range(CONTACT_BLOCK)
"""Offsets inside a contact's block of the head (``CONTACT0 + CONTACT_BLOCK * j + K``)."""
CONTACT_FIELDS = ("k", "c", "mu_s", "mu_m", "v_m", "delta")
"""The names of a contact's head entries: ``FIELD_NAME`` for contact ``NAME``."""


def head_names(contact_names) -> tuple[str, ...]:
    """The named head of a model with these contacts (module docstring)."""
    return ("speed", "pressure", "friction_law", "eps") + tuple(
        f"{field}_{name}" for name in contact_names for field in CONTACT_FIELDS
    ) + ("deceleration",)


def deceleration_index(p: np.ndarray) -> int:
    """Index of the deceleration in the packed vector ``p``: the head's last entry, H - 1."""
    return int(p[-1]) - 1


MATRIX_CODES = {"mass": 0, "damping": 1, "stiffness": 2, "load": 3}
"""The code of each of a model's arrays in the override record (module docstring)."""


def _csr(matrix: np.ndarray, keep: np.ndarray | None = None) -> np.ndarray:
    """[nnz, indptr, indices, data] of ``matrix``, row by row, exact zeros left out but
    where ``keep`` (a boolean mask) holds."""
    n = matrix.shape[0]
    stored = matrix != 0 if keep is None else (matrix != 0) | keep
    indptr = [0]
    indices: list[int] = []
    data: list[float] = []
    for i in range(n):
        (cols,) = np.nonzero(stored[i])
        indices.extend(cols.tolist())
        data.extend(matrix[i, cols].tolist())
        indptr.append(len(indices))
    return np.concatenate([[float(len(indices))], np.array(indptr, float), np.array(indices, float),
                           np.array(data, float)])  # fmt: skip


def tail(mass: np.ndarray, damping: np.ndarray, stiffness: np.ndarray, load: np.ndarray, normals, tangentials,
         codes, unilateral, keep=(None, None, None), record: np.ndarray | None = None) -> np.ndarray:  # fmt: skip
    """The tail of the packed vector (module docstring) of a model, without the footer;
    ``keep``: masks of A_K, A_C, C stored where zero too; ``record``: the override
    record's rows (e, 4), appended after the load."""
    n, nc = mass.shape[0], len(normals)
    ints = np.empty(2 + 2 * nc)
    ints[0], ints[1] = n, nc
    ints[2::2] = codes
    ints[3::2] = [1.0 if u else 0.0 for u in unilateral]
    vectors = [np.linalg.solve(mass, load)]
    for nj, tj in zip(normals, tangentials):
        vectors += [nj, tj, np.linalg.solve(mass, nj), np.linalg.solve(mass, tj)]
    parts = [ints, *[np.asarray(v, dtype=float) for v in vectors]]
    parts += [_csr(np.linalg.solve(mass, stiffness), keep[0]), _csr(np.linalg.solve(mass, damping), keep[1]),
              _csr(damping, keep[2])]  # fmt: skip
    parts.append(np.asarray(load, dtype=float))
    if record is not None:
        parts += [[float(len(record))], np.asarray(record, dtype=float).reshape(-1)]
    return np.concatenate(parts)


def assemble(head: np.ndarray, data: np.ndarray) -> np.ndarray:
    """The packed vector: ``head`` + tail ``data`` + the footer H."""
    return np.concatenate([np.asarray(head, dtype=float), data, [float(len(head))]])


def code_index(p: np.ndarray, j: int) -> int:
    """Index of contact ``j``'s friction code in the packed vector ``p``."""
    return int(p[-1]) + 2 + 2 * j


def unpack(p: np.ndarray) -> dict:
    """The tail of ``p`` as arrays (for Python callers and tests): n, nc, codes,
    unilateral, Ml, per-contact n, t, Mn, Mt (arrays nc x n), the dense A_K, A_C, C, and
    the load l."""
    T = int(p[-1])
    n, nc = int(p[T]), int(p[T + 1])
    V = T + 2 + 2 * nc
    vec = p[V:V + n * (1 + 4 * nc)].reshape(1 + 4 * nc, n)
    out = dict(n=n, nc=nc, codes=p[T + 2:V:2].astype(int), unilateral=p[T + 3:V:2] != 0.0, Ml=vec[0],
               normal=vec[1::4], tangential=vec[2::4], Mn=vec[3::4], Mt=vec[4::4])  # fmt: skip
    s = V + n * (1 + 4 * nc)
    for name in ("A_K", "A_C", "C"):
        nnz = int(p[s])
        indptr = p[s + 1:s + 2 + n].astype(int)
        indices = p[s + 2 + n:s + 2 + n + nnz].astype(int)
        data = p[s + 2 + n + nnz:s + 2 + n + 2 * nnz]
        dense = np.zeros((n, n))
        for i in range(n):
            dense[i, indices[indptr[i]:indptr[i + 1]]] = data[indptr[i]:indptr[i + 1]]
        out[name] = dense
        s += 2 + n + 2 * nnz
    out["load"] = p[s:s + n]
    out["overrides"] = overrides(p)
    return out


def overrides(p: np.ndarray) -> np.ndarray:
    """The override record of ``p`` (module docstring): rows (matrix code, row, column,
    value), (0, 4) for a vector of the file's matrices."""
    n, nc, T, V, SK, SC, SD = offsets.py_func(p)
    E = load_start.py_func(p, n, SD) + n
    if E >= p.size - 1:
        return np.zeros((0, 4))
    e = int(p[E])
    return np.asarray(p[E + 1:E + 1 + 4 * e], dtype=float).reshape(e, 4)


# -- compiled accessors (inlined into the kernels of this package) --------------------------


@nb.njit(cache=True, inline="always")
def offsets(p):
    """(n, nc, T, V, SK, SC, SD): dofs, contacts, where the tail, the vectors and the CSR
    matrices A_K, A_C, C start (module docstring)."""
    T = int(p[p.size - 1])
    n = int(p[T])
    nc = int(p[T + 1])
    V = T + 2 + 2 * nc
    SK = V + n * (1 + 4 * nc)
    SC = SK + 2 + n + 2 * int(p[SK])
    SD = SC + 2 + n + 2 * int(p[SC])
    return n, nc, T, V, SK, SC, SD


@nb.njit(cache=True, inline="always")
def sliding_speed(t, p, T):
    """(v, dv/dt) of the sliding counterpart at time ``t`` [m/s, m/s^2] (``T`` from
    :func:`offsets`): the speed, or a braking stop at the deceleration p[T - 1] to rest,
    the arithmetic of the brake's :func:`~brakevib.model.brake.scalar.disc_speed`."""
    return braking_speed(t, p[SPEED], p[T - 1])


@nb.njit(cache=True, inline="always")
def load_start(p, n, SD):
    """Where the load vector l starts (after the CSR matrix C at ``SD``, :func:`offsets`)."""
    return SD + 2 + n + 2 * int(p[SD])


@nb.njit(cache=True, inline="always")
def contact_vectors(n, V, j):
    """Where contact ``j``'s n_j, t_j, Mn_j, Mt_j start (``V`` from :func:`offsets`)."""
    base = V + n * (1 + 4 * j)
    return base, base + n, base + 2 * n, base + 3 * n


@nb.njit(cache=True, inline="always")
def csr_row_product(p, S, n, i, x, offset):
    """Row ``i`` of the CSR matrix at ``S`` times ``x[offset:offset + n]``, summed in
    stored order."""
    ip = S + 1
    idx = S + 2 + n
    dat = idx + int(p[S])
    a = 0.0
    for k in range(int(p[ip + i]), int(p[ip + i + 1])):
        a += p[dat + k] * x[offset + int(p[idx + k])]
    return a


@nb.njit(cache=True, inline="always")
def dot(p, start, n, x, offset):
    """sum_i p[start + i] x[offset + i], summed in order from i = 0."""
    s = 0.0
    for i in range(n):
        s += p[start + i] * x[offset + i]
    return s


@nb.njit(cache=True, inline="always")
def friction_parameters(p, j):
    """(k, c, mu_s, mu_m, alpha, beta, delta) of contact ``j``: alpha = 1.5 (mu_s - mu_m)
    / v_m, beta = 0.5 (mu_s - mu_m) / v_m^3 (the cubic law's, as the brake's)."""
    b = CONTACT0 + CONTACT_BLOCK * j
    mu_s, mu_m, v_m = p[b + MU_S], p[b + MU_M], p[b + V_M]
    return (p[b + K], p[b + C], mu_s, mu_m, 1.5 * (mu_s - mu_m) / v_m, 0.5 * (mu_s - mu_m) / (v_m * v_m * v_m),
            p[b + DELTA])  # fmt: skip
