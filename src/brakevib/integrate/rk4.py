"""Classic fourth-order Runge-Kutta with a fixed step, compiled, the paper's method.

The kernel takes any system's right-hand side as a first-class function (see
:mod:`brakevib.model.system`), so it is compiled once and cached on disk.
"""

from __future__ import annotations

import numba as nb
import numpy as np
from numba import types

from ..model.system import RhsType, compiled_on_first_use

_SIGNATURE = types.int64(
    RhsType, types.float64[::1], types.float64[::1], types.float64, types.float64,
    types.int64, types.int64, types.float64[:, ::1], types.float64,
)  # fmt: skip


@nb.njit(cache=True)
def rk4_step(rhs, z, p, t, dt, k1, k2, k3, k4, tmp):
    """One classic RK4 step of ``z`` in place from time ``t``; ``k1 .. k4`` and ``tmp``
    are work arrays of z's size (``k1`` keeps dz/dt at the start of the step)."""
    n = z.size
    half = 0.5 * dt
    rhs(t, z, p, k1)
    for i in range(n):
        tmp[i] = z[i] + half * k1[i]
    rhs(t + half, tmp, p, k2)
    for i in range(n):
        tmp[i] = z[i] + half * k2[i]
    rhs(t + half, tmp, p, k3)
    for i in range(n):
        tmp[i] = z[i] + dt * k3[i]
    rhs(t + dt, tmp, p, k4)
    sixth = dt / 6.0
    for i in range(n):
        z[i] += sixth * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i])


@compiled_on_first_use(_SIGNATURE)
def rk4_segment(rhs, z, p, t0, dt, n_out, every, out, bound):
    """Advance ``z`` in place by ``n_out * every`` RK4 steps of ``dt`` from time ``t0``.

    After every ``every`` steps the state is written to the next row of ``out``. Returns
    -1 on success, or the number of steps done when the state became NaN/inf or left
    the box |z_i| <= ``bound`` (the rows written so far are valid).
    """
    n = z.size
    k1 = np.empty(n)
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    tmp = np.empty(n)
    step = 0
    for row in range(n_out):
        for _ in range(every):
            rk4_step(rhs, z, p, t0 + step * dt, dt, k1, k2, k3, k4, tmp)
            step += 1
            for i in range(n):
                if not (abs(z[i]) <= bound):
                    return step
        for i in range(n):
            out[row, i] = z[i]
    return -1
