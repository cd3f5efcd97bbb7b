"""Integrate any :class:`~brakevib.model.system.System` over time.

:func:`integrate` is the one entry point: fixed-step RK4 (compiled, the paper's method,
the default), scipy's adaptive DOP853 as an independent reference, or the adaptive stiff
integrator with the analytic Jacobian (``adaptive``, :mod:`.stiff`; which of RK4 and it a
run uses: :func:`.choice.choose_integrator`), all sampled on the same output grid. A run that diverges raises :class:`DivergenceError` saying when; a
fixed step too large for RK4's stability region raises :class:`StepSizeError` before any
work is done (see :func:`check_step`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable, Iterable, Iterator

import numpy as np

from ..errors import DivergenceError, ParameterError, StepSizeError

if TYPE_CHECKING:
    from ..model.system import System

METHODS = ("rk4", "dop853", "adaptive")
DEFAULT_BOUND = 1e3
"""Divergence bound on every state entry, SI (1 km, 1 km/s): far beyond any brake motion."""


@dataclass(frozen=True)
class Trajectory:
    """Samples of one integration: ``times`` (n,) in s and ``states`` (n, dimension)."""

    times: np.ndarray
    states: np.ndarray
    method: str
    dt: float | None
    sample_interval: float


def output_grid(duration: float, dt: float, sample_rate: float | None) -> tuple[int, int]:
    """(number of output samples after t = 0, RK4 steps between samples).

    The sample interval is the multiple of ``dt`` nearest to 1/``sample_rate`` (every step
    when ``sample_rate`` is None or faster than 1/dt).
    """
    if not (math.isfinite(duration) and duration > 0):
        raise ParameterError(f"duration = {duration!r}: must be a positive time in s")
    if not (math.isfinite(dt) and dt > 0):
        raise ParameterError(f"dt = {dt!r}: must be a positive time step in s")
    if dt > duration:
        raise ParameterError(f"dt = {dt:g} s is longer than the duration {duration:g} s")
    if sample_rate is not None and not (math.isfinite(sample_rate) and sample_rate > 0):
        raise ParameterError(f"sample_rate = {sample_rate!r}: must be a positive rate in Hz")
    every = 1 if sample_rate is None else max(1, round(1.0 / (sample_rate * dt)))
    n_out = int(round(duration / dt)) // every
    if n_out < 1:
        raise ParameterError(f"duration = {duration:g} s holds no output sample at this sample rate")
    return n_out, every


def rk4_amplification(w: np.ndarray) -> np.ndarray:
    """|R(w)| of classic RK4, R(w) = 1 + w + w^2/2 + w^3/6 + w^4/24 (w = lambda dt)."""
    return np.abs(1 + w + w**2 / 2 + w**3 / 6 + w**4 / 24)


def check_step(system: System, p: np.ndarray, states: Iterable[np.ndarray], dt: float) -> None:
    """Raise :class:`StepSizeError` if RK4 with step ``dt`` is unstable for a decaying mode.

    The modes are the eigenvalues of the Jacobian at each of ``states`` (the caller picks
    states the run will visit, e.g. sliding and sticking). A mode that decays in the model
    (Re lambda <= 0) must not grow in RK4: |R(lambda dt)| <= 1.
    """
    worst = None
    for z in states:
        lam = np.linalg.eigvals(system.jac(0.0, z, p))
        lam = lam[lam.real <= 0]
        if lam.size == 0:
            continue
        bad = rk4_amplification(lam * dt) > 1 + 1e-12
        if bad.any():
            fastest = lam[np.argmax(np.abs(lam))]
            worst = fastest if worst is None or abs(fastest) > abs(worst) else worst
    if worst is not None:
        # RK4's stability interval is about 2.78 on the real axis, 2.83 on the imaginary one
        limit = 2.78 / abs(worst)
        raise StepSizeError(
            f"dt = {dt:g} s is too large for RK4: the mode at {abs(worst.imag) / (2 * math.pi):.4g} Hz "
            f"(|lambda| = {abs(worst):.3g} 1/s) needs dt below about {limit:.2g} s"
        )


def integrate(
    system: System,
    p: np.ndarray,
    z0: np.ndarray,
    duration: float,
    *,
    dt: float = 1e-5,
    sample_rate: float | None = None,
    method: str = "rk4",
    rtol: float = 1e-10,
    atol: float = 1e-13,
    bound: float = DEFAULT_BOUND,
    progress: Callable[[float], None] | None = None,
) -> Trajectory:
    """Integrate ``system`` from ``z0`` at t = 0 for ``duration`` seconds.

    The output grid is t = k * every * dt (k = 0 .. n) for both methods (``output_grid``);
    ``dop853`` and ``adaptive`` use ``rtol``/``atol`` and evaluate their dense output on
    that grid.
    ``progress`` is called with the fraction done. Raises :class:`DivergenceError`.
    """
    if method not in METHODS:
        raise ParameterError(f"unknown method {method!r}; known: {', '.join(METHODS)}")
    n_out, every = output_grid(duration, dt, sample_rate)
    interval = every * dt
    times = np.arange(n_out + 1) * interval
    z0 = _initial(system, z0)
    p = np.ascontiguousarray(p, dtype=float)
    if method == "rk4":
        states = _rk4(system, p, z0, dt, n_out, every, bound, progress)
    elif method == "adaptive":
        states = _stiff(system, p, z0, interval, n_out, rtol, atol, bound)
    else:
        states = _dop853(system, p, z0, times, rtol, atol, bound)
    return Trajectory(times=times, states=states, method=method, dt=dt if method == "rk4" else None,
                      sample_interval=interval)  # fmt: skip


def rk4_blocks(
    system: System,
    p: np.ndarray,
    z0: np.ndarray,
    duration: float,
    *,
    dt: float = 1e-5,
    sample_rate: float | None = None,
    bound: float = DEFAULT_BOUND,
    progress: Callable[[float], None] | None = None,
) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """The RK4 record of :func:`integrate` one segment at a time, in bounded memory.

    Yields ``(times, states)`` blocks: first the row at t = 0, then segments of about
    2e5 steps, each continued from the last state of the one before. The segments are
    fixed by the output grid alone, so the concatenated blocks are bit for bit the
    record :func:`integrate` returns. ``states`` is a buffer reused for the next block:
    copy what you keep. The arguments are checked before the first block is asked for;
    a divergence raises :class:`DivergenceError` when its segment is reached.
    """
    n_out, every = output_grid(duration, dt, sample_rate)
    z0 = _initial(system, z0)
    return _rk4_blocks(system, np.ascontiguousarray(p, dtype=float), z0, dt, n_out, every, bound, progress)


def _initial(system: System, z0) -> np.ndarray:
    z0 = np.array(z0, dtype=float)
    if z0.shape != (system.dimension,):
        raise ParameterError(f"initial state has shape {z0.shape}, system {system.name!r} needs ({system.dimension},)")
    return z0


def _rk4_blocks(system, p, z0, dt, n_out, every, bound, progress):
    from .rk4 import rk4_segment

    interval = every * dt
    yield np.zeros(1), z0[None].copy()
    z = z0.copy()
    # segments of about 2e5 steps keep the progress display alive and the memory bounded
    rows_per_segment = max(1, 200_000 // every)
    buffer = np.empty((min(rows_per_segment, n_out), z0.size))
    row = 0
    while row < n_out:
        rows = min(rows_per_segment, n_out - row)
        block = buffer[:rows]
        t0 = row * every * dt
        failed = rk4_segment(system.rhs, z, p, t0, dt, rows, every, block, bound)
        if failed >= 0:
            t_fail = t0 + failed * dt
            raise DivergenceError(
                f"the run diverged at t = {t_fail:.6g} s (a state became NaN, inf or exceeded {bound:g} in SI); "
                f"try a smaller step than dt = {dt:g} s",
                time=t_fail,
            )
        yield np.arange(row + 1, row + 1 + rows) * interval, block
        row += rows
        if progress is not None:
            progress(row / n_out)


def _rk4(system, p, z0, dt, n_out, every, bound, progress) -> np.ndarray:
    states = np.empty((n_out + 1, z0.size))
    row = 0
    for _, block in _rk4_blocks(system, p, z0, dt, n_out, every, bound, progress):
        states[row : row + len(block)] = block
        row += len(block)
    return states


def _stiff(system, p, z0, interval, n_out, rtol, atol, bound) -> np.ndarray:
    from .stiff import state_segment

    states = np.empty((n_out + 1, z0.size))
    states[0] = z0
    failed = state_segment(system, z0.copy(), p, 0.0, interval, n_out, 1, states[1:], bound, rtol, atol)
    if failed >= 0:
        t_fail = failed * interval
        raise DivergenceError(f"the adaptive run diverged at t = {t_fail:.6g} (a state became NaN, inf or exceeded "
                              f"{bound:g}, or the solver failed)", time=t_fail)  # fmt: skip
    return states


def _dop853(system, p, z0, times, rtol, atol, bound) -> np.ndarray:
    from scipy.integrate import solve_ivp

    dz = np.empty(z0.size)

    def fun(t, z):
        system.rhs(t, np.ascontiguousarray(z), p, dz)
        return dz.copy()

    def runaway(t, z):
        return bound - np.max(np.abs(z))

    runaway.terminal = True
    sol = solve_ivp(fun, (0.0, times[-1]), z0, method="DOP853", t_eval=times, rtol=rtol, atol=atol, events=runaway)
    if sol.status != 0 or sol.y.shape[1] != times.size or not np.all(np.isfinite(sol.y)):
        t_fail = float(sol.t[-1]) if sol.t.size else 0.0
        raise DivergenceError(f"the DOP853 reference run failed at t = {t_fail:.6g} s: {sol.message}", time=t_fail)
    return np.ascontiguousarray(sol.y.T)
