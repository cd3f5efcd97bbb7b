"""A linear system dz/dt = A z of any dimension, whose Lyapunov exponents are the real
parts of A's eigenvalues: the simplest exact check of every exponent algorithm.

The matrix travels in the parameter vector (row-major, ``a00, a01, ...``), so one
compiled kernel serves every dimension; :func:`linear_system` builds the System and its
parameter vector for a given matrix.
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from .system import System, jacobian_kernel, rhs_kernel


@rhs_kernel
def linear_rhs(t, z, p, dz):
    n = z.size
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += p[i * n + j] * z[j]
        dz[i] = s


@jacobian_kernel
def linear_jacobian(t, z, p, J):
    n = z.size
    for i in range(n):
        for j in range(n):
            J[i, j] = p[i * n + j]


def linear_system(matrix) -> tuple[System, np.ndarray]:
    """(System, parameter vector) of dz/dt = ``matrix`` z."""
    a = np.asarray(matrix, dtype=float)
    if a.ndim != 2 or a.shape[0] != a.shape[1] or a.shape[0] < 1:
        raise ParameterError(f"a linear system needs a square matrix, got shape {a.shape}")
    n = a.shape[0]
    names = tuple(f"a{i}{j}" for i in range(n) for j in range(n))
    system = System(
        name=f"linear{n}",
        state_names=tuple(f"z{i}" for i in range(n)),
        state_units=("",) * n,
        state_long_names=tuple(f"state {i}" for i in range(n)),
        parameter_names=names,
        defaults=tuple(a.ravel()),
        rhs=linear_rhs,
        jacobian=linear_jacobian,
        description=f"linear system dz/dt = A z, n = {n}",
    )
    return system, np.ascontiguousarray(a.ravel())
