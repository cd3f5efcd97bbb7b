"""Adaptive stiff integration of any :class:`~brakevib.model.system.System`, with its
tangent (variational) dynamics, for the runs a fixed RK4 step would make too costly.

A regularised friction law (``tanh``, eps = 1e-3 m/s) has a mode of |lambda| ~ mu_s N /
(eps m) while a contact sticks: about 6.5e7 1/s for the brake at 15 kN, so RK4 needs
steps below 4e-8 s although the motion itself varies on 1e-5 s. An implicit method with
the system's analytic Jacobian steps over that mode. Here it is LSODA (Hindmarsh,
ODEPACK, 1983; Petzold, SIAM J. Sci. Stat. Comput. 4, 1983, switching automatically
between Adams and BDF formulas) through :func:`scipy.integrate.odeint`, whose steps run
in compiled code between output times.

Every function mirrors a fixed-step kernel on the grid ``t0 + i dt`` (``dt`` the grid
interval, not a step: the solver chooses its own) and returns as they do -1 on success,
else the grid steps done when the state became NaN/inf, left the box ``|z_i| <= bound``
or the solver failed:

1. :func:`state_segment` -- :func:`~brakevib.integrate.rk4.rk4_segment`: the state,
   sampled every ``every`` grid steps;
2. :func:`tangent_segment` -- :func:`~brakevib.dynamics._kernels.tangent_segment`: the
   state with tangent vectors W, dW/dt = J(t, z) W, and the integral of trace J,
   re-orthonormalised every ``every`` grid steps (Benettin et al. 1980). The Newton
   matrix of the extended system is exact: J on the diagonal blocks, the coupling
   d(J W)/dz by forward differences of the analytic Jacobian;
3. :func:`two_trajectory_segment` -- the two-trajectory kernel: a reference and a
   neighbour integrated as one system (block-diagonal Jacobian), pulled back to ``d0``
   every ``every`` grid steps.

The solver restarts at each re-orthonormalisation (the tangent vectors change there), so
intervals of many grid steps cost least.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ..model.system import System

METHOD = "LSODA"
RTOL = 1e-8
"""Default relative tolerance of the adaptive runs."""
ATOL = 1e-12
"""Default absolute tolerance, in the states' units (SI for the brake: m, m/s)."""


FD_STEP = 1e-7
"""Relative forward-difference step of d(J W)/dz in the Newton matrix."""
MAX_STEPS = 10_000_000
"""Steps the solver may take between two output times before it gives up."""


def _solve(fun, jac, times: np.ndarray, y0: np.ndarray, rtol: float, atol: float, bound: float,
           states: int | None = None) -> tuple[np.ndarray, int]:  # fmt: skip
    """The solution at ``times`` (the first the start, row 0 = ``y0``), by ODEPACK's LSODA
    (scipy's odeint: its steps run in compiled code, only ``fun`` and ``jac`` are
    called back), and the index of the first row where it failed or one of the first
    ``states`` entries (all when None: not the tangent vectors) left the box, or -1."""
    import warnings

    from scipy.integrate import odeint

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a failure is reported by the return value
        y, info = odeint(fun, y0, times, Dfun=jac, rtol=rtol, atol=atol, tfirst=True, full_output=True,
                         mxstep=MAX_STEPS)  # fmt: skip
    bad = ~np.all(np.isfinite(y), axis=1) | ~np.all(np.abs(y[:, :states]) <= bound, axis=1)
    if info["message"] != "Integration successful.":
        bad[1:] |= times[1:] > np.max(info["tcur"])  # the rows it did not reach
    return y, int(np.argmax(bad)) if bad.any() else -1


def _state_functions(system: System, p: np.ndarray):
    n = system.dimension
    dz = np.empty(n)
    J = np.zeros((n, n))

    def fun(t, z):
        system.rhs(t, np.ascontiguousarray(z), p, dz)
        return dz.copy()

    def jac(t, z):
        system.jacobian(t, np.ascontiguousarray(z), p, J)
        return J.copy()

    return fun, jac


def state_segment(system: System, z: np.ndarray, p: np.ndarray, t0: float, dt: float, n_out: int, every: int,
                  out: np.ndarray, bound: float, rtol: float = RTOL, atol: float = ATOL) -> int:  # fmt: skip
    """Advance ``z`` in place over ``n_out * every`` grid steps of ``dt`` from ``t0``; the
    state every ``every`` grid steps into the rows of ``out``."""
    fun, jac = _state_functions(system, p)
    y, failed = _solve(fun, jac, t0 + dt * every * np.arange(n_out + 1), z.copy(), rtol, atol, bound)
    if failed >= 0:
        return max(1, failed * every)
    out[:n_out] = y[1:]
    z[:] = y[-1]
    return -1


def _tangent_functions(system: System, p: np.ndarray, k: int):
    """dy/dt and the Jacobian of the extended state y = (z, W column after column, the
    integral of trace J): the system's kernels, then the compiled rest (:mod:`._stiff_kernels`)."""
    from ._stiff_kernels import tangent_newton, tangent_tail

    n = system.dimension
    m = n + n * k + 1
    J = np.zeros((n, n))
    Jh = np.zeros((n, n, n))  # the Jacobian at z + h_c e_c, for each c

    def fun(t, y):
        out = np.empty(m)
        system.rhs(t, y[:n], p, out[:n])
        system.jacobian(t, y[:n], p, J)
        tangent_tail(J, y, k, out)
        return out

    def jac(t, y):
        z = y[:n]
        system.jacobian(t, z, p, J)
        h = FD_STEP * np.maximum(1.0, np.abs(z))
        for c in range(n):
            zc = z.copy()
            zc[c] += h[c]
            system.jacobian(t, zc, p, Jh[c])
        A = np.empty((m, m))
        tangent_newton(J, Jh, h, y, k, A)
        return A

    return fun, jac


def tangent_segment(system: System, z: np.ndarray, W: np.ndarray, p: np.ndarray, t0: float, dt: float,
                    n_intervals: int, every: int, weights: np.ndarray, logs: np.ndarray, divergence: np.ndarray,
                    bound: float, rtol: float = RTOL, atol: float = ATOL) -> int:  # fmt: skip
    """Advance ``z`` and the tangent vectors (columns of ``W``) in place over
    ``n_intervals`` intervals of ``every`` grid steps; after each, W = Q R in the
    ``weights`` norm (W becomes Q) with ``logs[interval, j]`` = log R_jj, and
    ``divergence[interval]`` the integral of trace J over it (as the RK4 kernel)."""
    n, k = W.shape
    root = np.sqrt(weights)[:, None]
    fun, jac = _tangent_functions(system, p, k)
    span = every * dt
    for interval in range(n_intervals):
        start = t0 + interval * span
        y0 = np.concatenate((z, W.T.ravel(), [0.0]))
        y, failed = _solve(fun, jac, np.array([start, start + span]), y0, rtol, atol, bound, n)
        if failed >= 0:
            return (interval + 1) * every
        y = y[-1]
        z[:] = y[:n]
        W[:] = y[n:n + n * k].reshape(k, n).T
        divergence[interval] = y[-1]
        q, r = np.linalg.qr(root * W)
        diagonal = np.diag(r)
        if not np.all(np.isfinite(diagonal) & (diagonal != 0.0)):
            return (interval + 1) * every
        logs[interval, :] = np.log(np.abs(diagonal))
        W[:] = q * np.sign(diagonal) / root
    return -1


def two_trajectory_segment(system: System, z: np.ndarray, zp: np.ndarray, p: np.ndarray, t0: float, dt: float,
                           n_intervals: int, every: int, d0: float, weights: np.ndarray, logs: np.ndarray,
                           bound: float, rtol: float = RTOL, atol: float = ATOL) -> int:  # fmt: skip
    """Advance a reference ``z`` and a neighbour ``zp`` in place over ``n_intervals``
    intervals of ``every`` grid steps; after each, ``logs[interval]`` = log(d / d0) and
    ``zp`` is pulled back to ``d0`` along the separation (as the RK4 kernel)."""
    n = system.dimension
    f1, j1 = _state_functions(system, p)

    def fun(t, y):
        return np.concatenate((f1(t, y[:n]), f1(t, y[n:])))

    def jac(t, y):
        A = np.zeros((2 * n, 2 * n))
        A[:n, :n] = j1(t, y[:n])
        A[n:, n:] = j1(t, y[n:])
        return A

    span = every * dt
    for interval in range(n_intervals):
        start = t0 + interval * span
        y, failed = _solve(fun, jac, np.array([start, start + span]), np.concatenate((z, zp)), rtol, atol, bound)
        if failed >= 0:
            return (interval + 1) * every
        z[:] = y[-1, :n]
        zp[:] = y[-1, n:]
        d = math.sqrt(float(np.sum(weights * (zp - z) ** 2)))
        if not (0.0 < d < math.inf):
            return (interval + 1) * every
        logs[interval] = math.log(d / d0)
        zp[:] = z + (zp - z) * (d0 / d)
    return -1
