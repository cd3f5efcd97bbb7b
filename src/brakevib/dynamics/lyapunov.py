"""Lyapunov exponents of any :class:`~brakevib.model.system.System`.

Two independent methods:

* :func:`lyapunov_spectrum` -- the first K exponents from the tangent (variational)
  dynamics dW/dt = J(z) W, integrated in the same RK4 stages as the state, with QR
  (Gram-Schmidt) re-orthonormalisation at a fixed interval (Benettin, Galgani, Giorgilli &
  Strelcyn, Meccanica 15, 1980; Shimada & Nagashima, Prog. Theor. Phys. 61, 1979);
* :func:`two_trajectory` -- the largest exponent from a reference trajectory and a
  neighbour at distance d0, renormalised at a fixed interval (Benettin, Galgani &
  Strelcyn, Phys. Rev. A 14, 1976). It needs no Jacobian, so it also sees what the
  tangent method misses: the jumps of a non-smooth friction law (``sgn``), which the
  tangent dynamics would need saltation matrices for.

Both discard a ``transient`` of the state first, let the directions ``align`` for a while
without counting their stretching (optional), start from seeded random directions, and
return a :class:`LyapunovResult` with the convergence history and an uncertainty: the
standard error of the mean over ``blocks`` equal blocks of the run. Exponents are in 1/s
for the brake (1 / time unit of the system in general), largest first.

Lengths in tangent space are measured in the norm |w|^2 = sum_i (w_i / scale_i)^2. The
exponents do not depend on the norm, but their convergence does: in a mechanical system
whose state mixes displacements and velocities, the Euclidean norm of an oscillating
tangent vector swings by the factor omega every period, which adds an error of about
log(omega) / T. Scaling the velocities by 1/omega (``scale``) removes it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import xarray as xr

from ..errors import DivergenceError, ParameterError
from ..integrate import DEFAULT_BOUND
from ..integrate.rk4 import rk4_segment
from ..model.system import System
from ._kernels import tangent_segment, two_trajectory_segment

METHODS = ("tangent", "two-trajectory")
HISTORY_POINTS = 200
"""At most this many points of the convergence history are kept."""
STEPS_PER_CALL = 200_000
"""Compiled calls are cut into pieces of about this many steps, for the progress display."""


@dataclass(frozen=True)
class LyapunovResult:
    """Exponents (largest first) with their uncertainty and convergence history.

    ``exponents`` and ``uncertainty`` have shape (K,); ``history`` (m, K) is the running
    estimate at times ``history_time`` (m,) after the transient; ``block_exponents``
    (blocks, K) the estimate of each block; ``divergence`` the time average of the trace
    of the Jacobian along the trajectory (tangent method only, else NaN).
    """

    exponents: np.ndarray
    uncertainty: np.ndarray
    history_time: np.ndarray
    history: np.ndarray
    block_exponents: np.ndarray
    method: str
    divergence: float = math.nan
    settings: dict = field(default_factory=dict)

    @property
    def largest(self) -> float:
        return float(self.exponents[0])

    def to_dataset(self, system: System | None = None) -> xr.Dataset:
        """The result as a Dataset: dims ``exponent`` (1..K), ``checkpoint``, ``block``."""
        k = self.exponents.size
        index = xr.Variable("exponent", np.arange(1, k + 1), {"long_name": "exponent index, largest first"})
        unit = "1/s" if system is not None and system.name == "brake" else "1/time"
        data = {
            "exponents": ("exponent", self.exponents, {"units": unit, "long_name": "Lyapunov exponent"}),
            "uncertainty": ("exponent", self.uncertainty,
                            {"units": unit, "long_name": "standard error of the mean over blocks"}),
            "history": (("checkpoint", "exponent"), self.history, {"units": unit, "long_name": "running estimate"}),
            "block_exponents": (("block", "exponent"), self.block_exponents,
                                {"units": unit, "long_name": "estimate of each block"}),
        }  # fmt: skip
        coords = {
            "exponent": index,
            "history_time": ("checkpoint", self.history_time, {"units": "s" if unit == "1/s" else "",
                                                               "long_name": "time after the transient"}),
        }  # fmt: skip
        attrs = {"method": self.method, "divergence": self.divergence, **self.settings}
        if system is not None:
            attrs["system"] = system.name
        return xr.Dataset(data, coords=coords, attrs=attrs)


def _steps(name: str, value: float, dt: float, allow_zero: bool = False) -> int:
    if not math.isfinite(value) or value < 0 or (value == 0 and not allow_zero):
        raise ParameterError(f"{name} = {value!r}: must be a {'non-negative' if allow_zero else 'positive'} time")
    return int(round(value / dt))


def _check(system: System, p: np.ndarray, z0: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    if not (math.isfinite(dt) and dt > 0):
        raise ParameterError(f"dt = {dt!r}: must be a positive time step")
    z = np.array(z0, dtype=float)
    if z.shape != (system.dimension,):
        raise ParameterError(f"initial state has shape {z.shape}, system {system.name!r} needs ({system.dimension},)")
    return z, np.ascontiguousarray(p, dtype=float)


def discard_transient(system: System, p: np.ndarray, z: np.ndarray, dt: float, transient: float,
                      bound: float = DEFAULT_BOUND) -> tuple[np.ndarray, float]:  # fmt: skip
    """(state, time) after integrating ``z`` for ``transient`` with RK4 steps of ``dt``."""
    n = _steps("transient", transient, dt, allow_zero=True)
    z = np.array(z, dtype=float)
    out = np.empty((1, z.size))
    done = 0
    while done < n:
        chunk = min(STEPS_PER_CALL, n - done)
        failed = rk4_segment(system.rhs, z, p, done * dt, dt, 1, chunk, out, bound)
        if failed >= 0:
            t = (done + failed) * dt
            raise DivergenceError(f"the run diverged during the transient at t = {t:.6g}", time=t)
        done += chunk
    return z, n * dt


def _blocks(logs: np.ndarray, interval: float, blocks: int) -> tuple[np.ndarray, np.ndarray]:
    """Block estimates (blocks, K) and the standard error of their mean (K,)."""
    n = logs.shape[0]
    blocks = max(1, min(blocks, n))
    edges = np.linspace(0, n, blocks + 1).astype(int)
    est = np.array([logs[a:b].sum(axis=0) / ((b - a) * interval) for a, b in zip(edges[:-1], edges[1:])])
    if blocks < 2:
        return est, np.full(logs.shape[1], math.nan)
    return est, est.std(axis=0, ddof=1) / math.sqrt(blocks)


def _history(logs: np.ndarray, interval: float) -> tuple[np.ndarray, np.ndarray]:
    cum = np.cumsum(logs, axis=0)
    times = interval * np.arange(1, logs.shape[0] + 1)
    pick = np.unique(np.linspace(0, logs.shape[0] - 1, min(HISTORY_POINTS, logs.shape[0])).astype(int))
    return times[pick], cum[pick] / times[pick, None]


def initial_directions(dimension: int, k: int, seed: int, scale: np.ndarray | None = None) -> np.ndarray:
    """K directions (columns) orthonormal in the ``scale``-weighted norm, drawn from a
    seeded normal distribution."""
    rng = np.random.default_rng(seed)
    q, r = np.linalg.qr(rng.standard_normal((dimension, k)))
    q = q * np.sign(np.diag(r))
    if scale is not None:
        q = q * np.asarray(scale, dtype=float)[:, None]
    return np.ascontiguousarray(q)


def unit_direction(direction, weights: np.ndarray) -> np.ndarray:
    """``direction`` scaled to unit length in the norm |w|^2 = sum_i weights_i w_i^2 (the
    neighbour's offset of the two-trajectory method, here and in :mod:`brakevib.ensemble`)."""
    d = np.asarray(direction, dtype=float)
    return d / math.sqrt(float(np.sum(weights * d * d)))


def _weights(system: System, scale) -> tuple[np.ndarray | None, np.ndarray]:
    if scale is None:
        return None, np.ones(system.dimension)
    s = np.array(scale, dtype=float)
    if s.shape != (system.dimension,) or not np.all(np.isfinite(s)) or not np.all(s > 0):
        raise ParameterError(f"scale must hold {system.dimension} positive numbers, one per state")
    return s, 1.0 / s**2


def lyapunov_spectrum(
    system: System,
    p: np.ndarray,
    z0: np.ndarray,
    *,
    k: int | None = None,
    dt: float,
    duration: float,
    transient: float = 0.0,
    reorthonormalize: float | None = None,
    align: float = 0.0,
    scale: np.ndarray | None = None,
    seed: int = 0,
    blocks: int = 10,
    bound: float = DEFAULT_BOUND,
    progress: Callable[[float], None] | None = None,
) -> LyapunovResult:
    """The first ``k`` Lyapunov exponents (all when None) by the tangent-space method.

    Integrates ``duration`` after a ``transient`` (both in the system's time unit), RK4
    step ``dt``, re-orthonormalising every ``reorthonormalize`` (default 10 steps); the
    first ``align`` of the duration's start evolves the directions uncounted (it is
    extra time, after the transient). ``scale``: per-state scales of the tangent norm.
    """
    z, p = _check(system, p, z0, dt)
    n = system.dimension
    k = n if k is None else int(k)
    if not 1 <= k <= n:
        raise ParameterError(f"spectrum size {k}: must be between 1 and the dimension {n} of {system.name!r}")
    every = 10 if reorthonormalize is None else max(1, _steps("reorthonormalisation interval", reorthonormalize, dt))
    n_intervals = _steps("duration", duration, dt) // every
    if n_intervals < 1:
        raise ParameterError(f"duration = {duration:g} is shorter than one re-orthonormalisation interval")
    scale, weights = _weights(system, scale)
    z, t0 = discard_transient(system, p, z, dt, transient, bound)
    W = initial_directions(n, k, seed, scale)
    n_align = _steps("align", align, dt, allow_zero=True) // every
    logs = np.zeros((n_align + n_intervals, k))
    divergence = np.zeros(n_align + n_intervals)
    total_intervals = n_align + n_intervals
    per_call = max(1, STEPS_PER_CALL // every)
    done = 0
    while done < total_intervals:
        m = min(per_call, total_intervals - done)
        failed = tangent_segment(system.rhs, system.jacobian, z, W, p, t0 + done * every * dt, dt, m, every,
                                 weights, logs[done:done + m], divergence[done:done + m], bound)  # fmt: skip
        if failed >= 0:
            t = t0 + (done * every + failed) * dt
            raise DivergenceError(f"the tangent run diverged at t = {t:.6g} (state or tangent vectors)", time=t)
        done += m
        if progress is not None:
            progress(done / total_intervals)
    logs, divergence = logs[n_align:], divergence[n_align:]
    interval = every * dt
    order = np.argsort(-logs.sum(axis=0), kind="stable")
    logs = logs[:, order]
    est, err = _blocks(logs, interval, blocks)
    h_t, h = _history(logs, interval)
    total = n_intervals * interval
    settings = dict(dt=dt, duration=total, transient=transient, align=n_align * interval,
                    reorthonormalization_interval=interval, seed=seed, blocks=est.shape[0],
                    scaled_norm=scale is not None)  # fmt: skip
    return LyapunovResult(
        exponents=logs.sum(axis=0) / total, uncertainty=err, history_time=h_t, history=h, block_exponents=est,
        method="tangent", divergence=float(divergence.sum() / total), settings=settings,
    )  # fmt: skip


def two_trajectory(
    system: System,
    p: np.ndarray,
    z0: np.ndarray,
    *,
    dt: float,
    duration: float,
    transient: float = 0.0,
    renormalize: float | None = None,
    d0: float = 1e-9,
    align: float = 0.0,
    scale: np.ndarray | None = None,
    seed: int = 0,
    blocks: int = 10,
    bound: float = DEFAULT_BOUND,
    progress: Callable[[float], None] | None = None,
) -> LyapunovResult:
    """The largest Lyapunov exponent by Benettin's two-trajectory method.

    The neighbour starts at distance ``d0`` (Euclidean, in the state's units: pick it far
    below the attractor's size and far above round-off) in a seeded random direction and
    is pulled back to ``d0`` every ``renormalize`` (default 10 steps). Distances are
    in the ``scale``-weighted norm; ``align`` as in :func:`lyapunov_spectrum`.
    """
    z, p = _check(system, p, z0, dt)
    if not (math.isfinite(d0) and d0 > 0):
        raise ParameterError(f"d0 = {d0!r}: must be a positive distance")
    every = 10 if renormalize is None else max(1, _steps("renormalisation interval", renormalize, dt))
    n_intervals = _steps("duration", duration, dt) // every
    if n_intervals < 1:
        raise ParameterError(f"duration = {duration:g} is shorter than one renormalisation interval")
    scale, weights = _weights(system, scale)
    z, t0 = discard_transient(system, p, z, dt, transient, bound)
    zp = z + d0 * unit_direction(initial_directions(system.dimension, 1, seed, scale)[:, 0], weights)
    n_align = _steps("align", align, dt, allow_zero=True) // every
    total_intervals = n_align + n_intervals
    logs = np.zeros(total_intervals)
    per_call = max(1, STEPS_PER_CALL // (2 * every))
    done = 0
    while done < total_intervals:
        m = min(per_call, total_intervals - done)
        failed = two_trajectory_segment(system.rhs, z, zp, p, t0 + done * every * dt, dt, m, every, d0, weights,
                                        logs[done:done + m], bound)  # fmt: skip
        if failed >= 0:
            t = t0 + (done * every + failed) * dt
            raise DivergenceError(f"the two-trajectory run diverged at t = {t:.6g}", time=t)
        done += m
        if progress is not None:
            progress(done / total_intervals)
    logs = logs[n_align:]
    interval = every * dt
    logs = logs[:, None]
    est, err = _blocks(logs, interval, blocks)
    h_t, h = _history(logs, interval)
    total = n_intervals * interval
    settings = dict(dt=dt, duration=total, transient=transient, align=n_align * interval,
                    renormalization_interval=interval, d0=d0, seed=seed, blocks=est.shape[0],
                    scaled_norm=scale is not None)  # fmt: skip
    return LyapunovResult(
        exponents=logs.sum(axis=0) / total, uncertainty=err, history_time=h_t, history=h, block_exponents=est,
        method="two-trajectory", settings=settings,
    )  # fmt: skip


def largest_lyapunov(system: System, p: np.ndarray, z0: np.ndarray, *, method: str = "tangent",
                     **kwargs) -> LyapunovResult:  # fmt: skip
    """The largest exponent by ``method`` (``tangent`` or ``two-trajectory``)."""
    if method == "tangent":
        kwargs.pop("d0", None)
        renorm = kwargs.pop("renormalize", None)
        kwargs.setdefault("reorthonormalize", renorm)
        return lyapunov_spectrum(system, p, z0, k=1, **kwargs)
    if method == "two-trajectory":
        reorth = kwargs.pop("reorthonormalize", None)
        kwargs.setdefault("renormalize", reorth)
        return two_trajectory(system, p, z0, **kwargs)
    raise ParameterError(f"unknown Lyapunov method {method!r}; known: {', '.join(METHODS)}")
